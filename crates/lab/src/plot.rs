//! Figures: line charts (reward records, learning curves), histograms (capture times) and
//! Q-table heat maps, as PNG.
//!
//! plotters draws them with its `ab_glyph` text backend and a font that ships inside a
//! crates.io package (`epaint_default_fonts`' Ubuntu Light), so figures look the same on every
//! machine and no system font is needed. Each figure is drawn to a temporary file beside the
//! target and renamed into place.

use std::path::{Path, PathBuf};
use std::sync::Once;

use plotters::prelude::*;

/// A figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct PlotError {
    /// The figure's file.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

/// Colours for series and robots, chosen to stay apart for colour-blind readers
/// (Okabe–Ito).
pub const PALETTE: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(240, 228, 66),
    RGBColor(0, 0, 0),
];

fn init_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

fn tmp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.tmp.png"))
}

/// Draw into a PNG at `path` (atomically) with `draw` on the root area.
pub fn png<F>(path: &Path, size: (u32, u32), draw: F) -> Result<(), PlotError>
where
    F: FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), String>,
{
    init_fonts();
    let err = |message: String| PlotError {
        path: path.to_owned(),
        message,
    };
    if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).map_err(|e| err(e.to_string()))?;
    }
    let tmp = tmp_path(path);
    {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
        draw(&root).map_err(err)?;
        root.present().map_err(|e| err(e.to_string()))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(e.to_string())
    })
}

type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn msg(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// The frame every chart shares: caption, margins, axis areas.
fn chart<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    title: &str,
    x: std::ops::Range<f64>,
    y: std::ops::Range<f64>,
) -> Result<Chart<'a, 'b>, String> {
    ChartBuilder::on(root)
        .caption(title, ("sans-serif", 26))
        .margin(16)
        .x_label_area_size(44)
        .y_label_area_size(64)
        .build_cartesian_2d(x, y)
        .map_err(msg)
}

/// The legend every chart shares, at `pos`.
fn legend<'a, 'b: 'a>(c: &mut Chart<'a, 'b>, pos: SeriesLabelPosition) -> Result<(), String> {
    c.configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .label_font(("sans-serif", 16))
        .position(pos)
        .draw()
        .map_err(msg)
}

/// One line of a line chart.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

fn bounds(series: &[Series]) -> ((f64, f64), (f64, f64)) {
    let pts = series.iter().flat_map(|s| s.points.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return ((0.0, 1.0), (0.0, 1.0));
    }
    let pad = ((y1 - y0) * 0.05).max(1e-9);
    ((x0, x1.max(x0 + 1e-9)), (y0 - pad, y1 + pad))
}

/// A line chart with a legend.
pub fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), PlotError> {
    line_chart_legend(
        path,
        title,
        x_label,
        y_label,
        series,
        SeriesLabelPosition::LowerRight,
    )
}

/// [`line_chart`] with the legend at `at` (where the lines leave room).
pub fn line_chart_legend(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    at: SeriesLabelPosition,
) -> Result<(), PlotError> {
    let ((x0, x1), (y0, y1)) = bounds(series);
    png(path, (960, 540), |root| {
        let s = |e: &dyn std::fmt::Display| e.to_string();
        let mut chart = chart(root, title, x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| s(&e))?;
        for (i, ser) in series.iter().enumerate() {
            let c = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(
                    ser.points.iter().copied(),
                    c.stroke_width(2),
                ))
                .map_err(|e| s(&e))?
                .label(ser.label.clone())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], c.stroke_width(3)));
        }
        if series.len() > 1 || series.iter().any(|s| !s.label.is_empty()) {
            legend(&mut chart, at)?;
        }
        Ok(())
    })
}

/// A histogram of `values` in bins of `bin` starting at 0; `marks` are vertical reference
/// lines (label, x), e.g. the paper's six capture times.
pub fn histogram(
    path: &Path,
    title: &str,
    x_label: &str,
    values: &[f64],
    bin: f64,
    marks: &[(String, f64)],
) -> Result<(), PlotError> {
    let max_v = values
        .iter()
        .copied()
        .chain(marks.iter().map(|m| m.1))
        .fold(bin, f64::max);
    let nbins = (max_v / bin).floor() as usize + 1;
    let mut counts = vec![0_u32; nbins];
    for &v in values {
        let i = ((v / bin).floor().max(0.0) as usize).min(nbins - 1);
        counts[i] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1);
    let x1 = nbins as f64 * bin;
    png(path, (960, 540), |root| {
        let s = |e: &dyn std::fmt::Display| e.to_string();
        let mut chart = chart(root, title, 0.0..x1, 0.0..(f64::from(top) * 1.12))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc("trials")
            .y_label_formatter(&|v| format!("{v:.0}"))
            .label_style(("sans-serif", 16))
            .axis_desc_style(("sans-serif", 18))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| s(&e))?;
        chart
            .draw_series(counts.iter().enumerate().map(|(i, &c)| {
                let x = i as f64 * bin;
                let mut r = Rectangle::new(
                    [(x, 0.0), (x + bin, f64::from(c))],
                    PALETTE[0].mix(0.8).filled(),
                );
                r.set_margin(0, 0, 1, 1);
                r
            }))
            .map_err(|e| s(&e))?;
        for (i, (label, x)) in marks.iter().enumerate() {
            let c = PALETTE[1 + i % (PALETTE.len() - 1)];
            chart
                .draw_series(std::iter::once(PathElement::new(
                    [(*x, 0.0), (*x, f64::from(top) * 1.05)],
                    c.stroke_width(2),
                )))
                .map_err(|e| s(&e))?
                .label(label.clone())
                .legend(move |(x, y)| PathElement::new([(x, y), (x + 24, y)], c.stroke_width(3)));
        }
        if !marks.is_empty() {
            legend(&mut chart, SeriesLabelPosition::UpperRight)?;
        }
        Ok(())
    })
}

/// The follow table as a [`qtable_heatmap`]: its nine states by name, its four actions.
pub fn follow_table_heatmap(
    path: &Path,
    title: &str,
    t: &teachbots_brain::FollowTable,
) -> Result<(), PlotError> {
    let labels: Vec<String> = (0..9)
        .map(|i| {
            teachbots_brain::FollowState::from_index(i)
                .label()
                .to_string()
        })
        .collect();
    let rows: Vec<Vec<u8>> = t.rows().iter().map(|r| r.to_vec()).collect();
    qtable_heatmap(
        path,
        title,
        &labels,
        &["right", "left", "forward", "stop"],
        &rows,
    )
}

/// The avoidance table as a [`qtable_heatmap`]: its sixteen states by the sensors on
/// (`FL+R`, …, `clear`), its three actions.
pub fn avoid_table_heatmap(
    path: &Path,
    title: &str,
    t: &teachbots_brain::AvoidTable,
) -> Result<(), PlotError> {
    let labels: Vec<String> = (0..16)
        .map(|i| {
            let n = ["FL", "FR", "L", "R"];
            let on: Vec<&str> = (0..4).filter(|b| i & (1 << b) != 0).map(|b| n[b]).collect();
            if on.is_empty() {
                "clear".to_string()
            } else {
                on.join("+")
            }
        })
        .collect();
    let rows: Vec<Vec<u8>> = t.rows().iter().map(|r| r.to_vec()).collect();
    qtable_heatmap(path, title, &labels, &["right", "left", "forward"], &rows)
}

/// A Q-table as a heat map: one row per state, one column per action, the value written in
/// each cell and the greedy action outlined.
pub fn qtable_heatmap(
    path: &Path,
    title: &str,
    state_labels: &[String],
    action_labels: &[&str],
    rows: &[Vec<u8>],
) -> Result<(), PlotError> {
    let (ns, na) = (rows.len(), action_labels.len());
    let cell_w = 110_i32;
    let cell_h = 34_i32;
    let left = 170_i32;
    let topm = 80_i32;
    let w = (left + cell_w * na as i32 + 30) as u32;
    let h = (topm + cell_h * ns as i32 + 40) as u32;
    png(path, (w, h), |root| {
        let s = |e: &dyn std::fmt::Display| e.to_string();
        root.draw(&Text::new(title, (16, 14), ("sans-serif", 22)))
            .map_err(|e| s(&e))?;
        for (a, label) in action_labels.iter().enumerate() {
            let x = left + cell_w * a as i32 + 10;
            root.draw(&Text::new(*label, (x, topm - 26), ("sans-serif", 17)))
                .map_err(|e| s(&e))?;
        }
        for (st, row) in rows.iter().enumerate() {
            let y = topm + cell_h * st as i32;
            let label = state_labels
                .get(st)
                .cloned()
                .unwrap_or_else(|| st.to_string());
            root.draw(&Text::new(label, (12, y + 8), ("sans-serif", 16)))
                .map_err(|e| s(&e))?;
            let best = greedy(row);
            for (a, &v) in row.iter().enumerate() {
                let x = left + cell_w * a as i32;
                let t = f64::from(v) / 240.0;
                let fill = RGBColor(
                    (255.0 - t * 255.0) as u8,
                    (255.0 - t * 141.0) as u8,
                    (255.0 - t * 77.0) as u8,
                );
                root.draw(&Rectangle::new(
                    [(x, y), (x + cell_w - 2, y + cell_h - 2)],
                    fill.filled(),
                ))
                .map_err(|e| s(&e))?;
                if a == best {
                    root.draw(&Rectangle::new(
                        [(x + 1, y + 1), (x + cell_w - 3, y + cell_h - 3)],
                        PALETTE[1].stroke_width(3),
                    ))
                    .map_err(|e| s(&e))?;
                }
                let colour = if t > 0.6 { WHITE } else { BLACK };
                root.draw(&Text::new(
                    v.to_string(),
                    (x + cell_w / 2 - 14, y + 8),
                    ("sans-serif", 16).into_font().color(&colour),
                ))
                .map_err(|e| s(&e))?;
            }
        }
        Ok(())
    })
}

/// The greedy action of a row with the brain's tie rule (lowest index).
fn greedy(row: &[u8]) -> usize {
    let mut best = 0;
    for (a, &v) in row.iter().enumerate() {
        if v > row[best] {
            best = a;
        }
    }
    best
}
