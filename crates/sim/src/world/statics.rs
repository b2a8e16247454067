//! The static shapes: arena walls, extra walls, box edges and cylinders, and their groups
//! (one per obstacle) for line-of-sight tests.

use crate::geom::{self, Shape, Vec2};
use crate::scenario::Scenario;

/// The static shapes of a scenario: arena walls, extra walls, box edges, cylinders.
pub fn static_shapes(s: &Scenario) -> Vec<Shape> {
    let (w, h) = (s.world.width, s.world.height);
    let v = |x: f64, y: f64| Vec2::new(x, y);
    let mut out = vec![
        Shape::Segment {
            a: v(0.0, 0.0),
            b: v(w, 0.0),
        },
        Shape::Segment {
            a: v(w, 0.0),
            b: v(w, h),
        },
        Shape::Segment {
            a: v(w, h),
            b: v(0.0, h),
        },
        Shape::Segment {
            a: v(0.0, h),
            b: v(0.0, 0.0),
        },
    ];
    for wall in &s.world.wall {
        out.push(Shape::Segment {
            a: v(wall.from[0], wall.from[1]),
            b: v(wall.to[0], wall.to[1]),
        });
    }
    for b in &s.world.boxes {
        let c = box_corners(b.center, b.size, b.angle_deg);
        for i in 0..4 {
            out.push(Shape::Segment {
                a: c[i],
                b: c[(i + 1) % 4],
            });
        }
    }
    for c in &s.world.cylinder {
        out.push(Shape::Circle {
            c: v(c.center[0], c.center[1]),
            r: c.radius,
        });
    }
    out
}

/// A group of static shapes (a wall, a box's four edges, a cylinder) inside one circle.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Obstacle {
    pub(crate) c: Vec2,
    pub(crate) r: f64,
    /// The bounding circle's box, widened by rounding (`c ∓ (r + 1e-6)`).
    pub(crate) lo: Vec2,
    pub(crate) hi: Vec2,
    pub(crate) first: u32,
    pub(crate) end: u32,
}

/// The obstacle groups of [`static_shapes`], in the same order, without the arena walls.
pub(crate) fn obstacle_groups(s: &Scenario, statics: &[Shape]) -> Vec<Obstacle> {
    let mut out = Vec::new();
    let mut k = 4;
    let mut push = |first: usize, n: usize, c: Vec2, r: f64| {
        let r = r + 1e-9;
        let m = r + 1e-6;
        out.push(Obstacle {
            c,
            r,
            lo: Vec2::new(c.x - m, c.y - m),
            hi: Vec2::new(c.x + m, c.y + m),
            first: first as u32,
            end: (first + n) as u32,
        });
    };
    for _ in &s.world.wall {
        if let Shape::Segment { a, b } = statics[k] {
            push(k, 1, (a + b) * 0.5, (b - a).len() * 0.5);
        }
        k += 1;
    }
    for b in &s.world.boxes {
        let half = Vec2::new(b.size[0], b.size[1]).len() * 0.5;
        push(k, 4, Vec2::new(b.center[0], b.center[1]), half);
        k += 4;
    }
    for c in &s.world.cylinder {
        push(k, 1, Vec2::new(c.center[0], c.center[1]), c.radius);
        k += 1;
    }
    out
}

/// The corners of a box, counter-clockwise.
pub fn box_corners(center: [f64; 2], size: [f64; 2], angle_deg: f64) -> [Vec2; 4] {
    let r = geom::unit(angle_deg.to_radians());
    let c = Vec2::new(center[0], center[1]);
    let (hx, hy) = (size[0] * 0.5, size[1] * 0.5);
    [(-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy)].map(|(x, y)| c + Vec2::new(x, y).rotate(r))
}

/// Whether `p` is inside a solid obstacle of the scenario (a box or a cylinder) or outside its
/// arena: a spot no robot's centre can be at. (A box is four segments among the static
/// shapes, and a segment has no inside, so the shapes alone cannot tell.)
pub(crate) fn in_solid(s: &Scenario, p: Vec2) -> bool {
    let (w, h) = (s.world.width, s.world.height);
    if !(p.x > 0.0 && p.y > 0.0 && p.x < w && p.y < h) {
        return true;
    }
    let in_box = |b: &crate::scenario::spec::BoxSpec| {
        let c = box_corners(b.center, b.size, b.angle_deg);
        // Counter-clockwise corners: inside is left of every edge.
        (0..4).all(|i| (c[(i + 1) % 4] - c[i]).cross(p - c[i]) > 0.0)
    };
    s.world.boxes.iter().any(in_box)
        || s.world
            .cylinder
            .iter()
            .any(|c| (p - Vec2::new(c.center[0], c.center[1])).len_sq() < c.radius * c.radius)
}

/// Whether `p` is inside a cylinder (segments have no inside).
pub(crate) fn inside(s: &Shape, p: Vec2) -> bool {
    match *s {
        Shape::Circle { c, r } => (p - c).len_sq() < r * r,
        Shape::Segment { .. } => false,
    }
}
