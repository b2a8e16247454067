//! A uniform grid of buckets for range culling, rebuilt by counting sort.
//!
//! Why a uniform grid: the robots are all the same size and spread over a bounded arena, so
//! a grid whose cell is at least the largest interaction range finds every neighbour in the
//! 3×3 block around a cell. Rebuilding costs O(n) per step with no allocation after the first
//! (counting sort into flat arrays), and the order of items in a cell is the robot index order,
//! so iteration is deterministic.

use crate::geom::Vec2;

/// Buckets of item indices over a rectangle.
#[derive(Clone, Debug)]
pub struct Grid {
    origin: Vec2,
    inv_cell: f64,
    nx: usize,
    ny: usize,
    /// `(nx - 1, ny - 1)` as floats.
    last: (f64, f64),
    starts: Vec<u32>,
    items: Vec<u32>,
    cell_of: Vec<u32>,
    end: Vec<u32>,
}

impl Grid {
    /// A grid covering `min..max` with square cells of (at least) `cell` cm.
    pub fn new(min: Vec2, max: Vec2, cell: f64) -> Self {
        let cell = cell.max(1.0);
        let nx = (((max.x - min.x) / cell).ceil() as usize).clamp(1, 4096);
        let ny = (((max.y - min.y) / cell).ceil() as usize).clamp(1, 4096);
        Self {
            origin: min,
            inv_cell: 1.0 / cell,
            nx,
            ny,
            last: ((nx - 1) as f64, (ny - 1) as f64),
            starts: vec![0; nx * ny + 1],
            items: Vec::new(),
            cell_of: Vec::new(),
            end: Vec::new(),
        }
    }

    /// The cell coordinates of a point (clamped into the grid).
    pub fn coords(&self, p: Vec2) -> (usize, usize) {
        // Truncation is floor for positive values (and avoids a libm call in the hot loop).
        let cx = (p.x - self.origin.x) * self.inv_cell;
        let cy = (p.y - self.origin.y) * self.inv_cell;
        // Clamped first (NaN to 0), then truncated through `i32` (at most 4096 cells a side):
        // a cheaper conversion than to `usize`, the same cell.
        let cx = cx.max(0.0).min(self.last.0) as i32 as usize;
        let cy = cy.max(0.0).min(self.last.1) as i32 as usize;
        (cx, cy)
    }

    /// Put point items into their cells.
    pub fn rebuild_points(&mut self, points: impl Iterator<Item = Vec2>) {
        self.cell_of.clear();
        for p in points {
            let (cx, cy) = self.coords(p);
            self.cell_of.push((cy * self.nx + cx) as u32);
        }
        self.fill();
    }

    /// Put box items (`min, max`) into every cell they overlap.
    pub fn rebuild_boxes(&mut self, boxes: &[(Vec2, Vec2)]) {
        // Box items may occupy many cells: list (cell, item) pairs, then counting-sort them.
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        for (i, (lo, hi)) in boxes.iter().enumerate() {
            let (x0, y0) = self.coords(*lo);
            let (x1, y1) = self.coords(*hi);
            for cy in y0..=y1 {
                for cx in x0..=x1 {
                    pairs.push(((cy * self.nx + cx) as u32, i as u32));
                }
            }
        }
        self.fill_pairs(&pairs);
    }

    /// Put disc items (`centre, reach`) into every cell with a point closer than `reach` to
    /// the centre (in index order within a cell). The grid's outer cells count as reaching to
    /// infinity beyond its edges, since [`coords`](Self::coords) clamps a point outside the grid
    /// into them: so every item within `reach` of a point is listed in that point's cell.
    pub fn rebuild_discs(&mut self, discs: &[(Vec2, f64)]) {
        let cell = 1.0 / self.inv_cell;
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        for (i, &(c, reach)) in discs.iter().enumerate() {
            let m = Vec2::new(reach, reach);
            let (x0, y0) = self.coords(c - m);
            let (x1, y1) = self.coords(c + m);
            for cy in y0..=y1 {
                for cx in x0..=x1 {
                    // The cell's box (unbounded past the grid's edges), and the distance to it.
                    let lo_x = if cx == 0 {
                        f64::NEG_INFINITY
                    } else {
                        self.origin.x + cx as f64 * cell
                    };
                    let hi_x = if cx + 1 == self.nx {
                        f64::INFINITY
                    } else {
                        self.origin.x + (cx + 1) as f64 * cell
                    };
                    let lo_y = if cy == 0 {
                        f64::NEG_INFINITY
                    } else {
                        self.origin.y + cy as f64 * cell
                    };
                    let hi_y = if cy + 1 == self.ny {
                        f64::INFINITY
                    } else {
                        self.origin.y + (cy + 1) as f64 * cell
                    };
                    let dx = (lo_x - c.x).max(c.x - hi_x).max(0.0);
                    let dy = (lo_y - c.y).max(c.y - hi_y).max(0.0);
                    // Widened a little: a superset is harmless, a miss is not.
                    let r = reach * (1.0 + 1e-9) + 1e-6;
                    if dx * dx + dy * dy < r * r {
                        pairs.push(((cy * self.nx + cx) as u32, i as u32));
                    }
                }
            }
        }
        self.fill_pairs(&pairs);
    }

    /// The counting sort of (cell, item) pairs (item order kept within a cell).
    fn fill_pairs(&mut self, pairs: &[(u32, u32)]) {
        self.starts.iter_mut().for_each(|s| *s = 0);
        for &(c, _) in pairs {
            self.starts[c as usize + 1] += 1;
        }
        for i in 1..self.starts.len() {
            self.starts[i] += self.starts[i - 1];
        }
        self.items = vec![0; pairs.len()];
        let mut next = self.starts.clone();
        for &(c, i) in pairs {
            self.items[next[c as usize] as usize] = i;
            next[c as usize] += 1;
        }
    }

    fn fill(&mut self) {
        self.starts.iter_mut().for_each(|s| *s = 0);
        for &c in &self.cell_of {
            self.starts[c as usize + 1] += 1;
        }
        for i in 1..self.starts.len() {
            self.starts[i] += self.starts[i - 1];
        }
        self.items.resize(self.cell_of.len(), 0);
        // Fill back to front with decrementing ends, so each cell keeps index order.
        self.end.clear();
        self.end.extend_from_slice(&self.starts[1..]);
        for (i, &c) in self.cell_of.iter().enumerate().rev() {
            self.end[c as usize] -= 1;
            self.items[self.end[c as usize] as usize] = i as u32;
        }
    }

    /// Cells along x and y.
    pub fn dims(&self) -> (usize, usize) {
        (self.nx, self.ny)
    }

    /// The items of one cell.
    pub fn cell(&self, cx: usize, cy: usize) -> &[u32] {
        let c = cy * self.nx + cx;
        &self.items[self.starts[c] as usize..self.starts[c + 1] as usize]
    }

    /// The items of the cells `x0..=x1` of row `cy`, in cell order: one slice, since a row's
    /// cells are stored one after another.
    pub fn row(&self, cy: usize, x0: usize, x1: usize) -> &[u32] {
        let c = cy * self.nx;
        &self.items[self.starts[c + x0] as usize..self.starts[c + x1 + 1] as usize]
    }

    /// The items of the 3×3 cells around `p`'s cell (clipped to the grid), row by row: up to
    /// three slices, in the order of the cells.
    pub fn around(&self, p: Vec2) -> impl Iterator<Item = &[u32]> {
        let (cx, cy) = self.coords(p);
        let (x0, x1) = (cx.saturating_sub(1), (cx + 1).min(self.nx - 1));
        (cy.saturating_sub(1)..=(cy + 1).min(self.ny - 1)).map(move |y| self.row(y, x0, x1))
    }

    /// [`around`](Self::around) as an array of three slices (empty past the grid's edge), and
    /// their total length. A grid of at most 2×2 cells gives all its items as one slice (the
    /// same items in the same order: every row, each row's cells one after another).
    #[inline]
    pub fn around_rows(&self, p: Vec2) -> ([&[u32]; 3], usize) {
        if self.nx <= 2 && self.ny <= 2 {
            return ([&self.items[..], &[], &[]], self.items.len());
        }
        let (cx, cy) = self.coords(p);
        let nx = self.nx;
        // A row of the block is one run of `items`: from the start of its first cell to the
        // end of its last (`w` cells wide); the rows are `nx` cells apart in `starts`.
        let x0 = cx.saturating_sub(1);
        let w = (cx + 1).min(nx - 1) + 1 - x0;
        let y0 = cy.saturating_sub(1);
        let rows_n = (cy + 1).min(self.ny - 1) + 1 - y0;
        let mut rows: [&[u32]; 3] = [&[]; 3];
        let mut total = 0;
        let mut c = y0 * nx + x0;
        for row in rows.iter_mut().take(rows_n) {
            let (a, b) = (self.starts[c] as usize, self.starts[c + w] as usize);
            *row = &self.items[a..b];
            total += b - a;
            c += nx;
        }
        (rows, total)
    }

    /// Call `f` for every item in the cells that the segment `p → q` passes through
    /// (Amanatides–Woo traversal). An item whose box meets the segment at a point is listed
    /// in the cell of that point, so box items that touch the segment are all seen (some
    /// twice). Stops early when `f` returns true; returns whether it did.
    pub fn any_on_segment(&self, p: Vec2, q: Vec2, mut f: impl FnMut(u32) -> bool) -> bool {
        let (mut cx, mut cy) = self.coords(p);
        let (ex, ey) = self.coords(q);
        let cell = 1.0 / self.inv_cell;
        let d = q - p;
        let (sx, sy) = (d.x.signum() as isize, d.y.signum() as isize);
        let next = |c: usize, s: isize, o: f64, pc: f64, dc: f64| {
            if dc == 0.0 {
                f64::INFINITY
            } else {
                let edge = o + (c as f64 + if s > 0 { 1.0 } else { 0.0 }) * cell;
                (edge - pc) / dc
            }
        };
        let mut tx = next(cx, sx, self.origin.x, p.x, d.x);
        let mut ty = next(cy, sy, self.origin.y, p.y, d.y);
        let dtx = if d.x == 0.0 {
            f64::INFINITY
        } else {
            cell / d.x.abs()
        };
        let dty = if d.y == 0.0 {
            f64::INFINITY
        } else {
            cell / d.y.abs()
        };
        let budget = cx.abs_diff(ex) + cy.abs_diff(ey) + 2;
        for _ in 0..budget {
            if self.cell(cx, cy).iter().any(|&i| f(i)) {
                return true;
            }
            if cx == ex && cy == ey {
                return false;
            }
            if tx < ty {
                let n = cx as isize + sx;
                if n < 0 || n as usize >= self.nx {
                    break;
                }
                cx = n as usize;
                tx += dtx;
            } else {
                let n = cy as isize + sy;
                if n < 0 || n as usize >= self.ny {
                    break;
                }
                cy = n as usize;
                ty += dty;
            }
        }
        // Rounding left the walk off course: make sure the end cell is seen.
        self.cell(ex, ey).iter().any(|&i| f(i))
    }

    /// Call `f` for every item in the cells overlapping the box `lo..hi`, cell by cell in
    /// row-major order (an item in several cells is seen several times).
    pub fn for_each_in(&self, lo: Vec2, hi: Vec2, mut f: impl FnMut(u32)) {
        let (x0, y0) = self.coords(lo);
        let (x1, y1) = self.coords(hi);
        for cy in y0..=y1 {
            for cx in x0..=x1 {
                for &i in self.cell(cx, cy) {
                    f(i);
                }
            }
        }
    }
}
