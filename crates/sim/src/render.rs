//! Pictures and data of a run: the arena with every trail (PNG and SVG) and the trails as CSV.
//!
//! Why tiny-skia: a pure-Rust rasteriser with anti-aliased strokes and PNG output in one small
//! dependency. It has no text, so the PNG carries no labels; the SVG (written by hand, no
//! dependency) repeats the picture with a legend.

use std::fmt::Write as _;

use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Stroke, StrokeDash, Transform};

use crate::geom::{Shape, Vec2};
use crate::scenario::Kind;
use crate::world::World;

/// What can go wrong while rendering.
#[derive(Debug, thiserror::Error)]
pub enum RenderError {
    /// The picture would be empty or too large.
    #[error("cannot make a {0}x{1} picture")]
    Size(u32, u32),
    /// PNG encoding failed.
    #[error("PNG encoding: {0}")]
    Png(String),
}

/// Distinct colours (Tableau 10, then darker variants), by robot index.
pub const PALETTE: [(u8, u8, u8); 12] = [
    (31, 119, 180),
    (214, 39, 40),
    (44, 160, 44),
    (148, 103, 189),
    (255, 127, 14),
    (23, 190, 207),
    (227, 119, 194),
    (140, 86, 75),
    (188, 189, 34),
    (127, 127, 127),
    (0, 60, 120),
    (120, 20, 20),
];

/// The colour of robot `i`.
pub fn colour(i: usize) -> (u8, u8, u8) {
    PALETTE[i % PALETTE.len()]
}

struct View {
    lo: Vec2,
    scale: f64,
    h_px: f64,
    pad: f64,
}

impl View {
    fn new(w: &World, max_px: u32) -> Self {
        let s = &w.scenario().world;
        let pad = 12.0;
        let scale = (f64::from(max_px) - 2.0 * pad) / s.width.max(s.height);
        Self {
            lo: Vec2::new(0.0, 0.0),
            scale,
            h_px: s.height * scale + 2.0 * pad,
            pad,
        }
    }
    fn px(&self, p: Vec2) -> (f32, f32) {
        (
            ((p.x - self.lo.x) * self.scale + self.pad) as f32,
            (self.h_px - self.pad - (p.y - self.lo.y) * self.scale) as f32,
        )
    }
    fn size(&self, w: &World) -> (u32, u32) {
        let s = &w.scenario().world;
        (
            (s.width * self.scale + 2.0 * self.pad).ceil() as u32,
            self.h_px.ceil() as u32,
        )
    }
}

fn paint(r: u8, g: u8, b: u8, a: u8) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(Color::from_rgba8(r, g, b, a));
    p.anti_alias = true;
    p
}

fn circle(v: &View, c: Vec2, r: f64) -> Option<tiny_skia::Path> {
    let (x, y) = v.px(c);
    PathBuilder::from_circle(x, y, (r * v.scale) as f32)
}

/// The arena with every robot's trail as a PNG: walls dark grey, obstacles grey, one colour
/// per robot (chasers solid, targets dashed), a hollow circle at each start, a filled disc with
/// a heading tick at each end, a black ring at each capture. `max_px` is the longer side.
pub fn png(w: &World, max_px: u32) -> Result<Vec<u8>, RenderError> {
    let v = View::new(w, max_px);
    let (wp, hp) = v.size(w);
    let mut pm = Pixmap::new(wp, hp).ok_or(RenderError::Size(wp, hp))?;
    pm.fill(Color::from_rgba8(250, 250, 247, 255));
    let t = Transform::identity();
    // A 10 cm floor grid.
    let s = &w.scenario().world;
    let grid = paint(228, 228, 222, 255);
    let thin = Stroke {
        width: 1.0,
        ..Stroke::default()
    };
    let mut pb = PathBuilder::new();
    let mut x = 10.0;
    while x < s.width {
        let (a, b) = (v.px(Vec2::new(x, 0.0)), v.px(Vec2::new(x, s.height)));
        pb.move_to(a.0, a.1);
        pb.line_to(b.0, b.1);
        x += 10.0;
    }
    let mut y = 10.0;
    while y < s.height {
        let (a, b) = (v.px(Vec2::new(0.0, y)), v.px(Vec2::new(s.width, y)));
        pb.move_to(a.0, a.1);
        pb.line_to(b.0, b.1);
        y += 10.0;
    }
    if let Some(p) = pb.finish() {
        pm.stroke_path(&p, &grid, &thin, t, None);
    }
    // Obstacles: boxes and cylinders filled, walls stroked.
    let fill = paint(150, 150, 150, 255);
    for b in &s.boxes {
        let c = crate::world::box_corners(b.center, b.size, b.angle_deg);
        let mut pb = PathBuilder::new();
        let p0 = v.px(c[0]);
        pb.move_to(p0.0, p0.1);
        for q in &c[1..] {
            let p = v.px(*q);
            pb.line_to(p.0, p.1);
        }
        pb.close();
        if let Some(p) = pb.finish() {
            pm.fill_path(&p, &fill, FillRule::Winding, t, None);
        }
    }
    for c in &s.cylinder {
        if let Some(p) = circle(&v, Vec2::new(c.center[0], c.center[1]), c.radius) {
            pm.fill_path(&p, &fill, FillRule::Winding, t, None);
        }
    }
    let wall = paint(60, 60, 60, 255);
    let wall_stroke = Stroke {
        width: 3.0,
        line_cap: tiny_skia::LineCap::Round,
        ..Stroke::default()
    };
    let arena_walls = 4;
    for sh in w.statics().iter().take(arena_walls + s.wall.len()) {
        if let Shape::Segment { a, b } = sh {
            let mut pb = PathBuilder::new();
            let (pa, pbb) = (v.px(*a), v.px(*b));
            pb.move_to(pa.0, pa.1);
            pb.line_to(pbb.0, pbb.1);
            if let Some(p) = pb.finish() {
                pm.stroke_path(&p, &wall, &wall_stroke, t, None);
            }
        }
    }
    // Trails.
    for (i, r) in w.robots().iter().enumerate() {
        let (cr, cg, cb) = colour(i);
        let pts = r.trail().points();
        let mut pb = PathBuilder::new();
        if let Some(first) = pts.first() {
            let p = v.px(first.p);
            pb.move_to(p.0, p.1);
            for q in &pts[1..] {
                let p = v.px(q.p);
                pb.line_to(p.0, p.1);
            }
            let p = v.px(r.position());
            pb.line_to(p.0, p.1);
        }
        let mut stroke = Stroke {
            width: 2.0,
            line_join: tiny_skia::LineJoin::Round,
            ..Stroke::default()
        };
        if r.kind() == Kind::Target {
            stroke.dash = StrokeDash::new(vec![6.0, 4.0], 0.0);
        }
        if let Some(p) = pb.finish() {
            pm.stroke_path(&p, &paint(cr, cg, cb, 220), &stroke, t, None);
        }
        // Start: hollow circle.
        if let Some(first) = pts.first() {
            if let Some(p) = circle(&v, first.p, w.scenario().body.radius) {
                let st = Stroke {
                    width: 2.0,
                    ..Stroke::default()
                };
                pm.fill_path(&p, &paint(255, 255, 255, 255), FillRule::Winding, t, None);
                pm.stroke_path(&p, &paint(cr, cg, cb, 255), &st, t, None);
            }
        }
        // End: filled disc with a white heading tick.
        let rad = w.scenario().body.radius;
        if let Some(p) = circle(&v, r.position(), rad) {
            pm.fill_path(&p, &paint(cr, cg, cb, 255), FillRule::Winding, t, None);
            let mut pb = PathBuilder::new();
            let a = v.px(r.position());
            let b = v.px(r.position() + r.heading_vec() * rad);
            pb.move_to(a.0, a.1);
            pb.line_to(b.0, b.1);
            if let Some(p) = pb.finish() {
                let st = Stroke {
                    width: 2.0,
                    ..Stroke::default()
                };
                pm.stroke_path(&p, &paint(255, 255, 255, 255), &st, t, None);
            }
        }
    }
    // Captures: a black ring.
    for c in w.captures() {
        if let Some(p) = circle(&v, c.at, w.scenario().body.radius * 2.2) {
            let st = Stroke {
                width: 2.0,
                ..Stroke::default()
            };
            pm.stroke_path(&p, &paint(0, 0, 0, 255), &st, t, None);
        }
    }
    pm.encode_png().map_err(|e| RenderError::Png(e.to_string()))
}

/// The same picture as SVG, with a legend.
pub fn svg(w: &World, max_px: u32) -> String {
    let v = View::new(w, max_px);
    let (wp, hp) = v.size(w);
    let s = &w.scenario().world;
    let legend_h = 18 * w.robots().len().min(16) as u32 + 10;
    let mut o = String::new();
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{wp}" height="{}" viewBox="0 0 {wp} {}" font-family="sans-serif" font-size="12">"#,
        hp + legend_h,
        hp + legend_h
    );
    let _ = writeln!(o, r##"<rect width="100%" height="100%" fill="#fafaf7"/>"##);
    for b in &s.boxes {
        let c = crate::world::box_corners(b.center, b.size, b.angle_deg);
        let pts: Vec<String> = c
            .iter()
            .map(|q| {
                let p = v.px(*q);
                format!("{:.1},{:.1}", p.0, p.1)
            })
            .collect();
        let _ = writeln!(
            o,
            r##"<polygon points="{}" fill="#969696"/>"##,
            pts.join(" ")
        );
    }
    for c in &s.cylinder {
        let p = v.px(Vec2::new(c.center[0], c.center[1]));
        let _ = writeln!(
            o,
            r##"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="#969696"/>"##,
            p.0,
            p.1,
            c.radius * v.scale
        );
    }
    for sh in w.statics().iter().take(4 + s.wall.len()) {
        if let Shape::Segment { a, b } = sh {
            let (pa, pb) = (v.px(*a), v.px(*b));
            let _ = writeln!(
                o,
                r##"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#3c3c3c" stroke-width="3" stroke-linecap="round"/>"##,
                pa.0, pa.1, pb.0, pb.1
            );
        }
    }
    let rad = w.scenario().body.radius * v.scale;
    for (i, r) in w.robots().iter().enumerate() {
        let (cr, cg, cb) = colour(i);
        let mut pts: Vec<String> = r
            .trail()
            .points()
            .iter()
            .map(|q| {
                let p = v.px(q.p);
                format!("{:.1},{:.1}", p.0, p.1)
            })
            .collect();
        let end = v.px(r.position());
        pts.push(format!("{:.1},{:.1}", end.0, end.1));
        let dash = if r.kind() == Kind::Target {
            r#" stroke-dasharray="6 4""#
        } else {
            ""
        };
        let _ = writeln!(
            o,
            r#"<polyline points="{}" fill="none" stroke="rgb({cr},{cg},{cb})" stroke-width="2"{dash}/>"#,
            pts.join(" ")
        );
        if let Some(first) = r.trail().points().first() {
            let p = v.px(first.p);
            let _ = writeln!(
                o,
                r#"<circle cx="{:.1}" cy="{:.1}" r="{rad:.1}" fill="white" stroke="rgb({cr},{cg},{cb})" stroke-width="2"/>"#,
                p.0, p.1
            );
        }
        let _ = writeln!(
            o,
            r#"<circle cx="{:.1}" cy="{:.1}" r="{rad:.1}" fill="rgb({cr},{cg},{cb})"/>"#,
            end.0, end.1
        );
        if i < 16 {
            let y = hp + 16 + 18 * i as u32;
            let kind = match r.kind() {
                Kind::Chaser => "chaser",
                Kind::Target => "target",
            };
            let _ = writeln!(
                o,
                r#"<line x1="12" y1="{}" x2="40" y2="{}" stroke="rgb({cr},{cg},{cb})" stroke-width="3"{dash}/><text x="46" y="{}">robot {i}: {kind} ID {} — {} contacts</text>"#,
                y - 4,
                y - 4,
                y,
                r.id(),
                r.contacts()
            );
        }
    }
    for c in w.captures() {
        let p = v.px(c.at);
        let _ = writeln!(
            o,
            r#"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="none" stroke="black" stroke-width="2"><title>chaser {} captured target {} at {:.2} s</title></circle>"#,
            p.0,
            p.1,
            rad * 2.2,
            c.chaser,
            c.target,
            c.time_ms as f64 / 1000.0
        );
    }
    o.push_str("</svg>\n");
    o
}

/// Every trail point as CSV: `robot,id,kind,t_ms,x_cm,y_cm` (the current pose last).
pub fn trails_csv(w: &World) -> String {
    let mut o = String::from("robot,id,kind,t_ms,x_cm,y_cm\n");
    for (i, r) in w.robots().iter().enumerate() {
        let kind = match r.kind() {
            Kind::Chaser => "chaser",
            Kind::Target => "target",
        };
        for p in r.trail().points() {
            let _ = writeln!(
                o,
                "{i},{},{kind},{},{:.3},{:.3}",
                r.id(),
                p.t_ms,
                p.p.x,
                p.p.y
            );
        }
        let p = r.position();
        let _ = writeln!(
            o,
            "{i},{},{kind},{},{:.3},{:.3}",
            r.id(),
            w.time_ms(),
            p.x,
            p.y
        );
    }
    o
}

/// One line of a plot: points, colour, label.
pub struct Series<'a> {
    /// `(x, y)` points.
    pub points: &'a [(f64, f64)],
    /// RGB colour.
    pub colour: (u8, u8, u8),
    /// Label (SVG legend).
    pub label: &'a str,
}

struct Frame {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    w: f64,
    h: f64,
    m: f64,
}

impl Frame {
    fn new(series: &[Series<'_>], w: u32, h: u32) -> Self {
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, 0.0f64, 0.0f64);
        for s in series {
            for &(x, y) in s.points {
                x0 = x0.min(x);
                x1 = x1.max(x);
                y0 = y0.min(y);
                y1 = y1.max(y);
            }
        }
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        if y1 <= y0 {
            y1 = y0 + 1.0;
        }
        let pad = (y1 - y0) * 0.08;
        Self {
            x0,
            x1,
            y0: y0 - pad,
            y1: y1 + pad,
            w: f64::from(w),
            h: f64::from(h),
            m: 50.0,
        }
    }
    fn px(&self, x: f64, y: f64) -> (f32, f32) {
        let fx = self.m + (x - self.x0) / (self.x1 - self.x0) * (self.w - 1.5 * self.m);
        let fy = self.h - self.m - (y - self.y0) / (self.y1 - self.y0) * (self.h - 1.5 * self.m);
        (fx as f32, fy as f32)
    }
}

/// A line plot as PNG: axes, a dashed zero line, one coloured line per series (no text:
/// see [`plot_svg`] for the labelled version).
pub fn plot_png(series: &[Series<'_>], w: u32, h: u32) -> Result<Vec<u8>, RenderError> {
    let f = Frame::new(series, w, h);
    let mut pm = Pixmap::new(w, h).ok_or(RenderError::Size(w, h))?;
    pm.fill(Color::WHITE);
    let t = Transform::identity();
    let axis = paint(40, 40, 40, 255);
    let st = Stroke {
        width: 1.5,
        ..Stroke::default()
    };
    let mut pb = PathBuilder::new();
    let (a, b, c) = (f.px(f.x0, f.y1), f.px(f.x0, f.y0), f.px(f.x1, f.y0));
    pb.move_to(a.0, a.1);
    pb.line_to(b.0, b.1);
    pb.line_to(c.0, c.1);
    if let Some(p) = pb.finish() {
        pm.stroke_path(&p, &axis, &st, t, None);
    }
    let mut pb = PathBuilder::new();
    let (a, b) = (f.px(f.x0, 0.0), f.px(f.x1, 0.0));
    pb.move_to(a.0, a.1);
    pb.line_to(b.0, b.1);
    if let Some(p) = pb.finish() {
        let dashed = Stroke {
            width: 1.0,
            dash: StrokeDash::new(vec![5.0, 4.0], 0.0),
            ..Stroke::default()
        };
        pm.stroke_path(&p, &paint(120, 120, 120, 255), &dashed, t, None);
    }
    for s in series {
        let mut pb = PathBuilder::new();
        for (k, &(x, y)) in s.points.iter().enumerate() {
            let p = f.px(x, y);
            if k == 0 {
                pb.move_to(p.0, p.1);
            } else {
                pb.line_to(p.0, p.1);
            }
        }
        if let Some(p) = pb.finish() {
            let (r, g, b) = s.colour;
            let line = Stroke {
                width: 2.0,
                line_join: tiny_skia::LineJoin::Round,
                ..Stroke::default()
            };
            pm.stroke_path(&p, &paint(r, g, b, 255), &line, t, None);
        }
    }
    pm.encode_png().map_err(|e| RenderError::Png(e.to_string()))
}

/// The same plot as SVG, with a title, axis labels, tick values and a legend.
pub fn plot_svg(
    series: &[Series<'_>],
    w: u32,
    h: u32,
    title: &str,
    x_label: &str,
    y_label: &str,
) -> String {
    let f = Frame::new(series, w, h);
    let mut o = String::new();
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12"><rect width="100%" height="100%" fill="white"/>"#
    );
    let _ = writeln!(
        o,
        r#"<text x="{}" y="18" text-anchor="middle" font-size="14">{title}</text>"#,
        w / 2
    );
    let (a, b, c) = (f.px(f.x0, f.y1), f.px(f.x0, f.y0), f.px(f.x1, f.y0));
    let _ = writeln!(
        o,
        r#"<polyline points="{},{} {},{} {},{}" fill="none" stroke="black"/>"#,
        a.0, a.1, b.0, b.1, c.0, c.1
    );
    let (z0, z1) = (f.px(f.x0, 0.0), f.px(f.x1, 0.0));
    let _ = writeln!(
        o,
        r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="gray" stroke-dasharray="5 4"/>"#,
        z0.0, z0.1, z1.0, z1.1
    );
    for k in 0..=4 {
        let x = f.x0 + (f.x1 - f.x0) * f64::from(k) / 4.0;
        let y = f.y0 + (f.y1 - f.y0) * f64::from(k) / 4.0;
        let px = f.px(x, f.y0);
        let py = f.px(f.x0, y);
        let _ = writeln!(
            o,
            r#"<text x="{}" y="{}" text-anchor="middle">{x:.2}</text><text x="{}" y="{}" text-anchor="end">{y:.1}</text>"#,
            px.0,
            px.1 + 16.0,
            py.0 - 4.0,
            py.1 + 4.0
        );
    }
    let _ = writeln!(
        o,
        r#"<text x="{}" y="{}" text-anchor="middle">{x_label}</text>"#,
        w / 2,
        h - 8
    );
    let _ = writeln!(
        o,
        r#"<text x="14" y="{}" transform="rotate(-90 14 {})" text-anchor="middle">{y_label}</text>"#,
        h / 2,
        h / 2
    );
    for (i, s) in series.iter().enumerate() {
        let (r, g, b) = s.colour;
        let pts: Vec<String> = s
            .points
            .iter()
            .map(|&(x, y)| {
                let p = f.px(x, y);
                format!("{:.1},{:.1}", p.0, p.1)
            })
            .collect();
        let _ = writeln!(
            o,
            r#"<polyline points="{}" fill="none" stroke="rgb({r},{g},{b})" stroke-width="2"/>"#,
            pts.join(" ")
        );
        let y = 36 + 16 * i;
        let _ = writeln!(
            o,
            r#"<line x1="{}" y1="{y}" x2="{}" y2="{y}" stroke="rgb({r},{g},{b})" stroke-width="3"/><text x="{}" y="{}">{}</text>"#,
            w - 220,
            w - 196,
            w - 190,
            y + 4,
            s.label
        );
    }
    o.push_str("</svg>\n");
    o
}
