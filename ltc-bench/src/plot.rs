//! PNG plots with plotters and an embedded font (no system fonts needed): learning curves from `metrics.csv`.

use std::path::Path;
use std::sync::Once;

use anyhow::{Context, Result};
use plotters::prelude::*;

/// Registers the embedded font as `sans-serif` (once per process). Call before drawing any text.
pub fn ensure_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

/// One curve: label and (step, value) points.
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Training return points.
    pub train: Vec<(f64, f64)>,
    /// Evaluation return points (the final evaluation included).
    pub eval: Vec<(f64, f64)>,
    /// The final evaluation's point (the row marked `eval_final`).
    pub final_eval: Option<(f64, f64)>,
}

/// Reads `step`, `return_mean`, `eval_return_mean` and `eval_final` from a metrics CSV.
pub fn read_series(csv_path: &Path, label: &str) -> Result<Series> {
    let mut rd = csv::Reader::from_path(csv_path)
        .with_context(|| format!("reading {}", csv_path.display()))?;
    let h = rd.headers()?.clone();
    let col = |n: &str| h.iter().position(|x| x == n);
    let (s, r, e) = (col("step"), col("return_mean"), col("eval_return_mean"));
    let f = col("eval_final");
    let mut out = Series {
        label: label.to_owned(),
        train: Vec::new(),
        eval: Vec::new(),
        final_eval: None,
    };
    for rec in rd.records() {
        let rec = rec?;
        let get = |c: Option<usize>| {
            c.and_then(|c| rec.get(c))
                .and_then(|v| v.parse::<f64>().ok())
        };
        if let Some(step) = get(s) {
            if let Some(v) = get(r) {
                out.train.push((step, v));
            }
            if let Some(v) = get(e) {
                out.eval.push((step, v));
                if get(f) == Some(1.0) {
                    out.final_eval = Some((step, v));
                }
            }
        }
    }
    Ok(out)
}

/// The series colours, in order: the ten of matplotlib's default cycle ("tab10"), so that a results folder with
/// up to ten variants draws each in its own colour.
pub const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Draws training (lines) and evaluation (dots) returns of several series into a PNG at `out`, atomically.
pub fn learning_curve(series: &[Series], title: &str, out: &Path) -> Result<()> {
    ensure_font();
    let pts = series.iter().flat_map(|s| s.train.iter().chain(&s.eval));
    let (mut x1, mut y0, mut y1) = (1.0f64, f64::INFINITY, f64::NEG_INFINITY);
    for &(x, y) in pts {
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if !y0.is_finite() {
        (y0, y1) = (0.0, 1.0);
    }
    let pad = ((y1 - y0) * 0.05).max(1e-3);
    ltc_core::write_atomic_with(out, |tmp| -> anyhow::Result<()> {
        let root = BitMapBackend::new(tmp, (900, 560)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..x1, (y0 - pad)..(y1 + pad))?;
        chart
            .configure_mesh()
            .x_desc("environment steps")
            .y_desc("episode return")
            .label_style(("sans-serif", 14))
            .draw()?;
        for (i, s) in series.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            chart
                .draw_series(LineSeries::new(s.train.iter().copied(), c.stroke_width(2)))?
                .label(format!("{} (train, last 100 episodes)", s.label))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                });
            chart
                .draw_series(
                    s.eval
                        .iter()
                        .map(|&(x, y)| Circle::new((x, y), 4, c.filled())),
                )?
                .label(format!("{} (eval, deterministic)", s.label))
                .legend(move |(x, y)| Circle::new((x + 9, y), 4, c.filled()));
            chart
                .draw_series(
                    s.final_eval
                        .iter()
                        .map(|&(x, y)| Circle::new((x, y), 8, c.stroke_width(2))),
                )?
                .label(format!("{} (final eval)", s.label))
                .legend(move |(x, y)| Circle::new((x + 9, y), 6, c.stroke_width(2)));
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()?;
        root.present()?;
        Ok(())
    })
    .with_context(|| format!("writing {}", out.display()))
}
