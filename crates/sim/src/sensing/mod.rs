//! The sense phase: every robot's distance readings ([`distance`]) and IR frame ([`ir`]),
//! and the neighbour scan both start from.
//!
//! Each robot's readings depend only on the shared positions and payloads and on its own noise
//! stream, so the work is split into chunks of robots (run on rayon's pool in large worlds)
//! without changing a bit. Phase 1 scans each robot's neighbours, finds its IR links to
//! higher-index robots and casts its distance rays (and lists collision candidates for the next
//! step); phase 2 builds its IR frame from the links of both directions and, in a control
//! step, steps its brain right away.

use rayon::prelude::*;
use teachbots_brain::{Config, Payload};

use crate::geom::Shape;
use crate::geom::Vec2;
use crate::grid::Grid;
use crate::rng::Noise;
use crate::world::params::Params;
use crate::world::physics::body_back;
use crate::world::statics::Obstacle;
use crate::world::{PARALLEL_MIN_ROBOTS, Robot, World, control_step};

pub mod distance;
pub mod ir;
pub(crate) mod verlet;

use distance::RayShape;
use ir::{Heard, IrAcc};

/// What the sense phase does once a robot's IR frame is built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum AfterSensing {
    /// Nothing more (readings only).
    Nothing,
    /// Step the robot's controller on its readings (the control phase).
    Control,
}

impl World {
    // ---- sense ------------------------------------------------------------------------

    /// Whether this world runs its per-robot sense and control work on rayon's pool.
    pub(crate) fn parallel_now(&self) -> bool {
        self.parallel
            && self.robots.len() >= PARALLEL_MIN_ROBOTS
            && rayon::current_num_threads() > 1
    }

    /// The sense phase alone: every robot's readings (after a placement or a jump).
    pub(crate) fn sense(&mut self) {
        self.sense_phase(AfterSensing::Nothing);
    }

    /// The sense and control phases of a step: every robot's readings, and each robot's
    /// controller stepped right after its own IR frame is built (it reads only its own
    /// readings; the payloads transmitted in this step were copied to `tx` first).
    pub(crate) fn sense_and_control(&mut self) {
        self.sense_phase(AfterSensing::Control);
    }

    fn sense_phase(&mut self, after: AfterSensing) {
        // The thread's own buffers; a thread that is already in a sense phase (a rayon worker
        // that took another world's step while waiting inside a large world's) gets fresh ones.
        WORK.with(|w| match w.try_borrow_mut() {
            Ok(mut w) => self.sense_phase_with(after, &mut w),
            Err(_) => self.sense_phase_with(after, &mut SenseWork::default()),
        });
    }

    fn sense_phase_with(&mut self, after: AfterSensing, work: &mut SenseWork) {
        let control = after == AfterSensing::Control;
        let now = self.time_ms() as u32;
        let cfg = self.cfg;
        let n = self.robots.len();
        let parallel = self.parallel_now();
        // One pass over the robots first: in a step, each robot's body back from the physics
        // sub-steps, its contact count and its pen point; and compact copies of what the
        // neighbour scans read, so that they touch a few bytes per robot, not a whole `Robot`
        // (this keeps 1 000-robot worlds in cache): positions and headings, carriers and
        // payloads, IR-grid cells.
        let settle_at = control.then(|| self.time_ms());
        self.pos.resize(n, Vec2::default());
        self.dirs.resize(n, Vec2::default());
        self.tx.resize(n, (0, Payload::plain(0)));
        self.coarse.resize(n, (0, 0));
        let g = &self.ir_grid;
        let bodies = &self.bodies[..];
        // Serial: on the pool, the pens' appends (fresh memory) cost more than they saved.
        let compact = self
            .pos
            .iter_mut()
            .zip(&mut self.dirs)
            .zip(&mut self.tx)
            .zip(&mut self.coarse);
        for (i, (r, (((p, d), t), c))) in self.robots.iter_mut().zip(compact).enumerate() {
            if let Some(at) = settle_at {
                // The body from the sub-steps.
                body_back(bodies, i, r);
                settle(r, at);
            }
            (*p, *d) = (r.pos, r.dir);
            *t = (r.id, r.payload);
            let (cx, cy) = g.coords(r.pos);
            *c = (cx as u32, cy as u32);
        }
        // Each robot's neighbour candidates: the lists kept across steps, rebuilt when the
        // robots have moved too far.
        let p = &*self.p;
        let scan = (p.ir_range + p.radius).max(p.radius + p.ds_range + p.radius);
        self.verlet.update(&self.pos, scan, self.bounds);
        // Work is split into chunks of robots, each with its own scratch buffers; a robot's
        // readings depend only on the shared positions and its own noise stream, never on
        // the chunking, so serial and parallel runs give the same bits.
        let chunks = if parallel {
            rayon::current_num_threads() * 8
        } else {
            1
        };
        let cs = n.div_ceil(chunks).max(1);
        let SenseWork {
            found,
            distance,
            scratches,
        } = work;
        if scratches.len() < chunks {
            scratches.resize_with(chunks, Scratch::default);
        }
        if found.len() != n {
            found.resize_with(n, Found::default);
        }
        distance.resize(n, [0; 4]);
        let World {
            p,
            statics,
            obstacles,
            obst_near,
            static_near,
            reach_boxes,
            ir_grid,
            coarse,
            verlet,
            pos,
            dirs,
            tx,
            robots,
            noise,
            near_pairs,
            near_static,
            ..
        } = self;
        let ctx = SenseCtx {
            p,
            statics,
            obstacles,
            obst_near,
            static_near,
            reach_boxes,
            ir_grid,
            coarse,
            verlet,
            pos,
            dirs,
            tx,
            found: &[],
        };
        // Phase 1: neighbours, IR links to higher-index robots, distance readings, collision
        // candidates for the next step. From the compact copies alone: no robot is read.
        let near_phase =
            |c: usize, ns: &mut [Noise], fs: &mut [Found], ds: &mut [[u8; 4]], sc: &mut Scratch| {
                near_chunk(&ctx, c * cs, ns, fs, ds, sc)
            };
        if parallel {
            noise
                .par_chunks_mut(cs)
                .zip(found.par_chunks_mut(cs))
                .zip(distance.par_chunks_mut(cs))
                .zip(scratches.par_iter_mut())
                .enumerate()
                .for_each(|(c, (((ns, fs), ds), sc))| near_phase(c, ns, fs, ds, sc));
        } else {
            near_phase(0, noise, found, distance, &mut scratches[0]);
        }
        // Each robot's lower-index partners, ascending: its IR links are those, then its own
        // (higher ones, in scan order).
        for f in found.iter_mut() {
            f.lower.clear();
        }
        for i in 0..n {
            let (lo, hi) = found.split_at_mut(i + 1);
            for &j in &lo[i].links {
                hi[j as usize - i - 1].lower.push(i as u32);
            }
        }
        // Phase 2: IR frames.
        let ctx = SenseCtx {
            found: &found[..],
            ..ctx
        };
        let ir_phase =
            |c: usize, rs: &mut [Robot], ns: &mut [Noise], ds: &[[u8; 4]], sc: &mut Scratch| {
                ir_chunk(&ctx, c * cs, rs, ns, ds, sc, control.then_some((now, &cfg)))
            };
        if parallel {
            robots
                .par_chunks_mut(cs)
                .zip(noise.par_chunks_mut(cs))
                .zip(distance.par_chunks(cs))
                .zip(scratches.par_iter_mut())
                .enumerate()
                .for_each(|(c, (((rs, ns), ds), sc))| ir_phase(c, rs, ns, ds, sc));
        } else {
            ir_phase(0, robots, noise, distance, &mut scratches[0]);
        }
        // Collision candidates in (robot, other) order.
        near_pairs.clear();
        near_static.clear();
        for (i, f) in found.iter().enumerate() {
            // Mostly none.
            if !f.pairs.is_empty() {
                near_pairs.extend(f.pairs.iter().map(|&j| (i as u32, j)));
            }
            if !f.statics.is_empty() {
                near_static.extend(f.statics.iter().map(|&k| (i as u32, k)));
            }
        }
    }
}

crate::lanes::two_copies! {
    /// Phase 1 for a run of robots (the first of them robot `first`): neighbours, IR links to
    /// higher-index robots, distance readings (into `ds`), collision candidates.
    fn near_chunk(
        ctx: &SenseCtx<'_>,
        first: usize,
        ns: &mut [Noise],
        fs: &mut [Found],
        ds: &mut [[u8; 4]],
        sc: &mut Scratch,
    ) {
        for (k, ((nz, f), d)) in ns.iter_mut().zip(fs).zip(ds).enumerate() {
            let i = first + k;
            *d = ctx.near_and_distance(i, ctx.pos[i], ctx.dirs[i], nz, sc, f);
        }
    }
}

crate::lanes::two_copies! {
    /// Phase 2 for a run of robots (the first of them robot `first`): the distance readings
    /// of phase 1 (`ds`) and the IR frames into the readings, and in a control step
    /// (`control`: the time and the brain configuration) each robot's controller.
    fn ir_chunk(
        ctx: &SenseCtx<'_>,
        first: usize,
        rs: &mut [Robot],
        ns: &mut [Noise],
        ds: &[[u8; 4]],
        sc: &mut Scratch,
        control: Option<(u32, &Config)>,
    ) {
        for (k, ((r, nz), d)) in rs.iter_mut().zip(ns).zip(ds).enumerate() {
            r.raw.distance = *d;
            ctx.ir_frame(first + k, r, nz, sc);
            if let Some((now, cfg)) = control {
                control_step(r, now, cfg);
            }
        }
    }
}

/// The read-only state every robot's sense work shares in one step.
#[derive(Clone, Copy)]
pub(crate) struct SenseCtx<'a> {
    p: &'a Params,
    statics: &'a [Shape],
    obstacles: &'a [Obstacle],
    obst_near: &'a Grid,
    static_near: &'a Grid,
    reach_boxes: &'a [(Vec2, Vec2)],
    ir_grid: &'a Grid,
    coarse: &'a [(u32, u32)],
    verlet: &'a verlet::Verlet,
    pos: &'a [Vec2],
    dirs: &'a [Vec2],
    tx: &'a [(u8, Payload)],
    /// Each robot's links (phase 2).
    found: &'a [Found],
}

/// The sense phase's working memory, which holds nothing from one step to the next: each
/// robot's lists (`Found`) and one set of scratch buffers per chunk of robots.
///
/// Why per thread, not per world: a batch of small worlds stepped one after another (the
/// Python `VecWorld`) then reuses one set of buffers that stays in the cache, where buffers of
/// their own would be a few kilobytes more per world to bring back in at every step. Nothing
/// is read from them before it is written in the same phase, so which buffers a step gets
/// changes no result.
#[derive(Debug, Default)]
pub(crate) struct SenseWork {
    found: Vec<Found>,
    /// Each robot's distance readings, from phase 1 to phase 2.
    distance: Vec<[u8; 4]>,
    scratches: Vec<Scratch>,
}

thread_local! {
    static WORK: std::cell::RefCell<SenseWork> = std::cell::RefCell::new(SenseWork::default());
}

/// Scratch buffers for the sense work of a run of robots (one per chunk).
#[derive(Clone, Debug, Default)]
pub(crate) struct Scratch {
    /// The robots within IR range plus a radius: `(index, offset, squared distance)`, in scan
    /// order.
    near: Keep<(u32, Vec2, f64)>,
    /// Robots a distance ray can reach: `(index, offset, squared distance)`.
    ray_robots: Vec<(u32, Vec2, f64)>,
    /// The static shapes and robots a distance ray can reach.
    shapes: Vec<RayShape>,
    /// Obstacles that can cut a line of sight from the robot (large worlds).
    obst: Keep<u32>,
    /// IR sums by carrier, and the carriers heard (loudness, channel).
    ir_acc: [IrAcc; 16],
    ir_heard: [Heard; 16],
}

/// A step's end for one robot, after its physics: its contact count (a contact is counted at
/// the step it starts) and its pen point.
#[inline(always)]
fn settle(r: &mut Robot, t_ms: u64) {
    let was = r.touching;
    r.touching = r.touched;
    if r.touched {
        r.contact_steps += 1;
        if !was {
            r.contacts += 1;
        }
    }
    r.trail.push(t_ms, r.pos);
}

/// `v` (relative to a robot heading `dir`) in the robot's frame: x ahead, y to the left.
pub(crate) fn to_robot(v: Vec2, dir: Vec2) -> Vec2 {
    Vec2::new(v.dot(dir), dir.cross(v))
}

/// A reused list filled without a branch per candidate: every candidate is written to the next
/// free slot, and the slot is kept only if the candidate passes.
#[derive(Clone, Debug, Default)]
pub(crate) struct Keep<T> {
    buf: Vec<T>,
    len: usize,
}

impl<T: Copy + Default> Keep<T> {
    /// Empty it, for at most `max` offers through the returned filler (which sets the length
    /// when dropped; its slice and count live in registers, not behind `self`).
    fn fill(&mut self, max: usize) -> Fill<'_, T> {
        if self.buf.len() < max {
            self.buf.resize(max, T::default());
        }
        Fill {
            buf: &mut self.buf[..max],
            n: 0,
            len: &mut self.len,
        }
    }
    fn as_slice(&self) -> &[T] {
        &self.buf[..self.len]
    }
}

/// Fills a [`Keep`].
struct Fill<'a, T> {
    buf: &'a mut [T],
    n: usize,
    len: &'a mut usize,
}

impl<T: Copy> Fill<'_, T> {
    /// Write `x`; keep it if `keep`.
    #[inline(always)]
    fn offer(&mut self, x: T, keep: bool) {
        self.buf[self.n] = x;
        self.n += usize::from(keep);
    }
}

impl<T> Drop for Fill<'_, T> {
    fn drop(&mut self) {
        *self.len = self.n;
    }
}

/// What one robot's sense work found besides its readings.
#[derive(Clone, Debug, Default)]
pub(crate) struct Found {
    /// Visible transmitters with a higher index, in scan order.
    links: Vec<u32>,
    /// Robots with a lower index that see this one, ascending.
    lower: Vec<u32>,
    /// Collision candidates for the next step: robots with a higher index (ascending) …
    pairs: Vec<u32>,
    /// … and static shapes.
    statics: Vec<u32>,
}

impl SenseCtx<'_> {
    /// The order of a scan of the IR-range grid's cells (row by row, each cell in index
    /// order): robot `j`'s cell, then `j`.
    #[inline]
    fn scan_key(&self) -> impl Fn(u32) -> u64 + '_ {
        let nx = self.ir_grid.dims().0 as u64;
        move |j| {
            let (cx, cy) = self.coarse[j as usize];
            (u64::from(cy) * nx + u64::from(cx)) << 32 | u64::from(j)
        }
    }

    /// Robot `i`'s neighbours, its IR links to higher-index robots and collision candidates
    /// (into `f`), and its distance readings.
    #[cfg_attr(feature = "profile-stages", inline(never))]
    #[cfg_attr(not(feature = "profile-stages"), inline(always))]
    fn near_and_distance(
        &self,
        i: usize,
        pos: Vec2,
        dir: Vec2,
        noise: &mut Noise,
        sc: &mut Scratch,
        f: &mut Found,
    ) -> [u8; 4] {
        let p = self.p;
        let (radius, range) = (p.radius, p.ir_range);
        let reach = radius + p.ds_range;
        let ray_lim = (reach + radius) * (reach + radius);
        // Everything within IR range (plus a radius, for blockers), and within ray reach.
        let lim = ((range + radius) * (range + radius)).max(ray_lim);
        let range2 = range * range;
        // The robots the 3×3 cells of the IR-range grid around this robot hold, within `lim`:
        // from this robot's kept candidates (a superset of those within `lim`), the ones in
        // those cells.
        let cand = self.verlet.list(i);
        let (ix, iy) = self.coarse[i];
        let mut near = sc.near.fill(cand.len());
        for &j in cand {
            let v = self.pos[j as usize] - pos;
            let l2 = v.len_sq();
            let (jx, jy) = self.coarse[j as usize];
            // Branch-free: written, then kept only if it passes.
            near.offer(
                (j, v, l2),
                (l2 < lim) & (jx.abs_diff(ix) <= 1) & (jy.abs_diff(iy) <= 1),
            );
        }
        drop(near);
        // The robots a ray can reach (few, often none), from those kept, in the grid scan's
        // order.
        sc.ray_robots.clear();
        for &e in sc.near.as_slice() {
            if e.2 < ray_lim {
                sc.ray_robots.push(e);
            }
        }
        let key = self.scan_key();
        if sc.ray_robots.len() > 1 {
            verlet::sort_small(&mut sc.ray_robots, |e| key(e.0));
        }
        self.links(i, pos, range2, sc, &mut f.links);
        // IR links in the grid scan's order: the order of their noise draws and sums.
        if f.links.len() > 1 {
            verlet::sort_small(&mut f.links, |&j| key(j));
        }
        self.distance_readings(i, pos, dir, noise, sc, f)
    }
}
