//! Hand-written 2-D geometry: vectors, circles and segments.
//!
//! Why not parry2d: the world has only two shapes (circles and segments), every query is a
//! circle–segment, circle–circle or ray test of a few lines, and keeping it to `+ − × ÷ √`
//! (all IEEE-exact) makes the results bit-identical on every machine. No trigonometry here.

use core::ops::{Add, Mul, Neg, Sub};

/// A 2-D vector or point, in cm.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Vec2 {
    /// x (to the right).
    pub x: f64,
    /// y (up).
    pub y: f64,
}

impl Vec2 {
    /// A vector.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }
    /// Dot product.
    pub fn dot(self, o: Self) -> f64 {
        self.x * o.x + self.y * o.y
    }
    /// 2-D cross product (z of the 3-D one).
    pub fn cross(self, o: Self) -> f64 {
        self.x * o.y - self.y * o.x
    }
    /// Squared length.
    pub fn len_sq(self) -> f64 {
        self.dot(self)
    }
    /// Length.
    pub fn len(self) -> f64 {
        self.len_sq().sqrt()
    }
    /// Rotate by the unit vector `r = (cos a, sin a)`.
    pub fn rotate(self, r: Self) -> Self {
        Self::new(self.x * r.x - self.y * r.y, self.x * r.y + self.y * r.x)
    }
    /// Perpendicular, turned left (90° counter-clockwise).
    pub fn perp(self) -> Self {
        Self::new(-self.y, self.x)
    }
}

impl Add for Vec2 {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y)
    }
}
impl Sub for Vec2 {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y)
    }
}
impl Mul<f64> for Vec2 {
    type Output = Self;
    fn mul(self, k: f64) -> Self {
        Self::new(self.x * k, self.y * k)
    }
}
impl Neg for Vec2 {
    type Output = Self;
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y)
    }
}

/// A fixed shape of the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A wall segment from `a` to `b` (zero thickness).
    Segment {
        /// One end.
        a: Vec2,
        /// The other end.
        b: Vec2,
    },
    /// A cylinder.
    Circle {
        /// Centre.
        c: Vec2,
        /// Radius.
        r: f64,
    },
}

impl Shape {
    /// Bounding box `(min, max)`.
    pub fn bbox(&self) -> (Vec2, Vec2) {
        match *self {
            Shape::Segment { a, b } => (
                Vec2::new(a.x.min(b.x), a.y.min(b.y)),
                Vec2::new(a.x.max(b.x), a.y.max(b.y)),
            ),
            Shape::Circle { c, r } => (Vec2::new(c.x - r, c.y - r), Vec2::new(c.x + r, c.y + r)),
        }
    }

    /// The point of the shape nearest to `p`.
    pub fn closest(&self, p: Vec2) -> Vec2 {
        match *self {
            Shape::Segment { a, b } => closest_on_segment(p, a, b),
            Shape::Circle { c, r } => {
                let d = p - c;
                let l = d.len();
                if l > 0.0 {
                    c + d * (r / l)
                } else {
                    c + Vec2::new(r, 0.0)
                }
            }
        }
    }

    /// First hit of the ray `o + t·d` (unit `d`) with `0 ≤ t ≤ tmax`.
    pub fn ray(&self, o: Vec2, d: Vec2, tmax: f64) -> Option<f64> {
        match *self {
            Shape::Segment { a, b } => ray_segment(o, d, a, b, tmax),
            Shape::Circle { c, r } => ray_circle(o, d, c, r, tmax),
        }
    }

    /// Whether the open segment `p → q` passes through the shape.
    pub fn blocks(&self, p: Vec2, q: Vec2) -> bool {
        match *self {
            Shape::Segment { a, b } => segments_cross(p, q, a, b),
            Shape::Circle { c, r } => segment_hits_circle(p, q, c, r),
        }
    }

    /// Push a circle at `p` of radius `rad` out of the shape: the correction, if they overlap.
    pub fn push_out(&self, p: Vec2, rad: f64) -> Option<Vec2> {
        match *self {
            Shape::Segment { a, b } => {
                let q = closest_on_segment(p, a, b);
                let d = p - q;
                let l2 = d.len_sq();
                if l2 >= rad * rad {
                    return None;
                }
                let l = l2.sqrt();
                if l > 1e-12 {
                    Some(d * ((rad - l) / l))
                } else {
                    // Centre exactly on the wall: push along the wall's left normal.
                    let n = (b - a).perp();
                    Some(n * (rad / n.len()))
                }
            }
            Shape::Circle { c, r } => push_apart(p, c, rad + r),
        }
    }
}

/// The correction that moves `p` to distance `min_d` from `c`, if it is nearer.
pub fn push_apart(p: Vec2, c: Vec2, min_d: f64) -> Option<Vec2> {
    let d = p - c;
    let l2 = d.len_sq();
    if l2 >= min_d * min_d {
        return None;
    }
    let l = l2.sqrt();
    if l > 1e-12 {
        Some(d * ((min_d - l) / l))
    } else {
        Some(Vec2::new(min_d, 0.0))
    }
}

/// The point of segment `a–b` nearest to `p`.
pub fn closest_on_segment(p: Vec2, a: Vec2, b: Vec2) -> Vec2 {
    let ab = b - a;
    let l2 = ab.len_sq();
    if l2 <= 0.0 {
        return a;
    }
    let t = ((p - a).dot(ab) / l2).clamp(0.0, 1.0);
    a + ab * t
}

/// First hit of ray `o + t·d` (unit `d`) with segment `a–b`, `0 ≤ t ≤ tmax`.
pub fn ray_segment(o: Vec2, d: Vec2, a: Vec2, b: Vec2, tmax: f64) -> Option<f64> {
    ray_segment_e(o, d, a, b - a, tmax)
}

/// [`ray_segment`] with the segment given as `a → a + e` (`e = b − a`, computed once).
#[inline]
pub fn ray_segment_e(o: Vec2, d: Vec2, a: Vec2, e: Vec2, tmax: f64) -> Option<f64> {
    let den = d.cross(e);
    if den == 0.0 {
        return None;
    }
    // t = tn/den and u = un/den; compare before dividing (one division, on hits only).
    let ao = a - o;
    let (tn, un) = (ao.cross(e), ao.cross(d));
    let (tn, un, den) = if den < 0.0 {
        (-tn, -un, -den)
    } else {
        (tn, un, den)
    };
    if tn < 0.0 || un < 0.0 || un > den || tn > tmax * den {
        return None;
    }
    Some(tn / den)
}

/// First hit of ray `o + t·d` (unit `d`) with the circle `(c, r)`; 0 if `o` is inside.
pub fn ray_circle(o: Vec2, d: Vec2, c: Vec2, r: f64, tmax: f64) -> Option<f64> {
    let oc = o - c;
    let cq = oc.len_sq() - r * r;
    if cq <= 0.0 {
        return Some(0.0);
    }
    let b = oc.dot(d);
    if b >= 0.0 {
        return None;
    }
    let disc = b * b - cq;
    if disc < 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    (t <= tmax).then_some(t.max(0.0))
}

/// Whether segments `p–q` and `a–b` cross (touching ends count).
pub fn segments_cross(p: Vec2, q: Vec2, a: Vec2, b: Vec2) -> bool {
    let r = q - p;
    let s = b - a;
    let den = r.cross(s);
    if den == 0.0 {
        return false;
    }
    let ap = a - p;
    let (tn, un) = (ap.cross(s), ap.cross(r));
    let (tn, un, den) = if den < 0.0 {
        (-tn, -un, -den)
    } else {
        (tn, un, den)
    };
    tn >= 0.0 && un >= 0.0 && tn <= den && un <= den
}

/// Whether segment `p–q` passes within `r` of `c`.
pub fn segment_hits_circle(p: Vec2, q: Vec2, c: Vec2, r: f64) -> bool {
    (closest_on_segment(c, p, q) - c).len_sq() < r * r
}

/// A unit vector at angle `a` (radians), through `libm` so every machine gets the same bits.
pub fn unit(a: f64) -> Vec2 {
    Vec2::new(libm::cos(a), libm::sin(a))
}

/// Rotate the unit heading `h` by the small angle `delta` (|delta| ≪ 1) without
/// trigonometry: a 5th-order Taylor rotation, renormalised. Exact to ~1e-13 for the
/// per-sub-step turns of a robot (< 0.05 rad), and deterministic (only `+ × ÷ √`).
pub fn turn_small(h: Vec2, delta: f64) -> Vec2 {
    let d2 = delta * delta;
    let c = 1.0 - d2 * 0.5 + d2 * d2 / 24.0;
    let s = delta * (1.0 - d2 / 6.0 + d2 * d2 / 120.0);
    let n = h.rotate(Vec2::new(c, s));
    n * (1.0 / n.len())
}
