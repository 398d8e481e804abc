//! A grid's figures, from its runs' `metrics.csv`: `learning_curves.png` (one panel per task, one line per variant:
//! the evaluation return's mean over seeds with a ± std band against env steps; the legend gives seeds and mean
//! wall hours), `learning_curves_wall.png` (the same against wall-clock hours, the mean over seeds at each
//! evaluation) and `success.png` (the final evaluation's success rate per task and variant, mean ± std over seeds).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result};
use plotters::prelude::*;

use crate::plot::{COLORS, ensure_font};
use crate::summary::RunRow;

/// Mean and standard deviation over seeds at one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// Env steps.
    pub step: f64,
    /// Mean over the seeds that have a value there.
    pub mean: f64,
    /// Population standard deviation over them.
    pub std: f64,
    /// Mean wall-clock hours over those seeds when they reached the step.
    pub hours: f64,
}

/// The x axis of a learning-curve figure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Env steps.
    Steps,
    /// Wall-clock hours.
    Hours,
}

impl Axis {
    fn of(self, p: &Point) -> f64 {
        match self {
            Axis::Steps => p.step,
            Axis::Hours => p.hours,
        }
    }
}

/// One variant's line on one task's panel.
pub struct Band {
    /// Legend label.
    pub label: String,
    /// The variant's place among every variant of the figure (first appearance), which picks its colour: one
    /// variant has one colour in every panel and in `success.png`.
    pub colour: usize,
    /// The points, by step.
    pub points: Vec<Point>,
}

/// Mean and population standard deviation.
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len().max(1) as f64;
    let m = v.iter().sum::<f64>() / n;
    let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n;
    (m, var.sqrt())
}

/// `m ± sd` to `digits` decimals, or `m` alone when `n` (the number of seeds) is one: one seed has no spread.
pub fn mean_std_label(m: f64, sd: f64, n: usize, digits: usize) -> String {
    match n {
        1 => format!("{m:.digits$}"),
        _ => format!("{m:.digits$} ± {sd:.digits$}"),
    }
}

/// One evaluation row of a run's `metrics.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalRow {
    /// Env steps.
    pub step: u64,
    /// `eval_return_mean`.
    pub ret: f64,
    /// Success by the return threshold (`eval_success_return`; the task's own flag, `eval_success_rate`, for runs
    /// from before it was logged), where the run logs one.
    pub success: Option<f64>,
    /// Wall seconds when the row was written.
    pub wall: f64,
}

/// Every evaluation row of `path`, and the last `wall_s`.
pub fn read_eval(path: &Path) -> Result<(Vec<EvalRow>, f64)> {
    // A run that has not written its first row yet (just started, here or in another `--jobs` process) has a
    // manifest but no metrics.csv: no points. Any other read error is one.
    if !path.exists() {
        return Ok((Vec::new(), 0.0));
    }
    let mut rd =
        csv::Reader::from_path(path).with_context(|| format!("reading {}", path.display()))?;
    let h = rd.headers()?.clone();
    let col = |n: &str| h.iter().position(|x| x == n);
    let (s, e, w) = (col("step"), col("eval_return_mean"), col("wall_s"));
    let succ = col("eval_success_return").or_else(|| col("eval_success_rate"));
    let (mut pts, mut wall) = (Vec::new(), 0.0);
    for rec in rd.records() {
        let rec = rec.with_context(|| format!("reading {}", path.display()))?;
        let get = |c: Option<usize>| {
            c.and_then(|c| rec.get(c))
                .and_then(|v| v.parse::<f64>().ok())
        };
        if let Some(x) = get(w) {
            wall = x;
        }
        if let (Some(step), Some(ret)) = (get(s), get(e)) {
            pts.push(EvalRow {
                step: step as u64,
                ret,
                success: get(succ),
                wall,
            });
        }
    }
    Ok((pts, wall))
}

/// Steps as a person reads them: 0.5M, 12M, 200k.
pub fn steps_label(x: f64) -> String {
    if x.abs() >= 1e6 {
        let s = format!("{:.1}", x / 1e6);
        format!("{}M", s.trim_end_matches(".0"))
    } else if x.abs() >= 1e3 {
        let s = format!("{:.1}", x / 1e3);
        format!("{}k", s.trim_end_matches(".0"))
    } else {
        format!("{x:.0}")
    }
}

/// The bands of every (task, variant) in `rows`, tasks and variants in order of first appearance.
pub fn bands(root: &Path, rows: &[RunRow]) -> Result<Vec<(String, Vec<Band>)>> {
    let mut order: Vec<(String, Vec<String>)> = Vec::new();
    for r in rows {
        match order.iter_mut().find(|(t, _)| *t == r.task) {
            Some((_, vs)) if !vs.contains(&r.variant) => vs.push(r.variant.clone()),
            Some(_) => {}
            None => order.push((r.task.clone(), vec![r.variant.clone()])),
        }
    }
    let mut panels = Vec::new();
    for (task, variants) in order {
        let mut lines = Vec::new();
        for v in variants {
            let mut by_step: BTreeMap<u64, Vec<(f64, f64)>> = BTreeMap::new();
            let (mut seeds, mut wall) = (0, 0.0);
            for r in rows.iter().filter(|r| r.task == task && r.variant == v) {
                let (pts, w) = read_eval(&root.join(&r.run).join("metrics.csv"))?;
                seeds += 1;
                wall += w;
                for p in pts {
                    by_step.entry(p.step).or_default().push((p.ret, p.wall));
                }
            }
            let points = by_step
                .into_iter()
                .map(|(s, yw)| {
                    let ys: Vec<f64> = yw.iter().map(|x| x.0).collect();
                    let ws: Vec<f64> = yw.iter().map(|x| x.1).collect();
                    let (mean, std) = mean_std(&ys);
                    Point {
                        step: s as f64,
                        mean,
                        std,
                        hours: mean_std(&ws).0 / 3600.0,
                    }
                })
                .collect();
            let hours = wall / f64::from(seeds.max(1)) / 3600.0;
            lines.push(Band {
                colour: variant_colour(rows, &v),
                label: format!(
                    "{v} ({seeds} seed{}, {hours:.2} h)",
                    if seeds == 1 { "" } else { "s" }
                ),
                points,
            });
        }
        panels.push((task, lines));
    }
    Ok(panels)
}

/// Writes `learning_curves.png`, `learning_curves_wall.png` and `success.png` into `root`.
pub fn figures(root: &Path, title: &str, rows: &[RunRow]) -> Result<()> {
    figures_to(root, root, title, rows)
}

/// [`figures`] for runs whose `run` paths are relative to `root`, written into `out`.
pub fn figures_to(root: &Path, out: &Path, title: &str, rows: &[RunRow]) -> Result<()> {
    if rows.is_empty() {
        return Ok(());
    }
    let panels = bands(root, rows)?;
    curves(
        &panels,
        title,
        Axis::Steps,
        &out.join("learning_curves.png"),
    )?;
    curves(
        &panels,
        title,
        Axis::Hours,
        &out.join("learning_curves_wall.png"),
    )?;
    success(rows, title, &out.join("success.png"))
}

fn grid_shape(n: usize) -> (usize, usize) {
    let cols = n.clamp(1, 3);
    (n.div_ceil(cols), cols)
}

/// The font size (at most `max`, at least 10) at which `text` fits in `width` pixels, taking a glyph as 0.55 of
/// the size wide on average (sans-serif).
fn title_size(text: &str, width: u32, max: u32) -> u32 {
    let fit = (f64::from(width) * 0.95 / (0.55 * text.chars().count().max(1) as f64)) as u32;
    fit.clamp(10, max)
}

fn curves(panels: &[(String, Vec<Band>)], title: &str, axis: Axis, out: &Path) -> Result<()> {
    ensure_font();
    let (nr, nc) = grid_shape(panels.len());
    ltc_core::write_atomic_with(out, |tmp| -> Result<()> {
        let root =
            BitMapBackend::new(tmp, (520 * nc as u32, 60 + 400 * nr as u32)).into_drawing_area();
        root.fill(&WHITE)?;
        let heading = format!("{title}: evaluation return (mean ± std over seeds)");
        let size = title_size(&heading, 520 * nc as u32, 24);
        let root = root.titled(&heading, ("sans-serif", size))?;
        for (area, (task, lines)) in root.split_evenly((nr, nc)).iter().zip(panels) {
            let pts = lines.iter().flat_map(|l| &l.points);
            let x_min: f64 = match axis {
                Axis::Steps => 1.0,
                Axis::Hours => 1e-3,
            };
            let (mut x1, mut y0, mut y1) = (x_min, f64::INFINITY, f64::NEG_INFINITY);
            for p in pts {
                x1 = x1.max(axis.of(p));
                y0 = y0.min(p.mean - p.std);
                y1 = y1.max(p.mean + p.std);
            }
            if !y0.is_finite() {
                (y0, y1) = (0.0, 1.0);
            }
            let pad = ((y1 - y0) * 0.05).max(1e-3);
            let mut chart = ChartBuilder::on(area)
                .caption(task, ("sans-serif", 18))
                .margin(10)
                .x_label_area_size(36)
                .y_label_area_size(68)
                .build_cartesian_2d(0.0..x1 * 1.02, (y0 - pad)..(y1 + pad))?;
            chart
                .configure_mesh()
                .x_desc(match axis {
                    Axis::Steps => "env steps",
                    Axis::Hours => "wall-clock hours",
                })
                .y_desc("eval return")
                .x_label_formatter(&|x| match axis {
                    Axis::Steps => steps_label(*x),
                    Axis::Hours => format!("{x:.2}"),
                })
                .label_style(("sans-serif", 13))
                .draw()?;
            for l in lines {
                let c = COLORS[l.colour % COLORS.len()];
                let mut poly: Vec<(f64, f64)> = l
                    .points
                    .iter()
                    .map(|p| (axis.of(p), p.mean + p.std))
                    .collect();
                poly.extend(l.points.iter().rev().map(|p| (axis.of(p), p.mean - p.std)));
                chart.draw_series(std::iter::once(Polygon::new(poly, c.mix(0.18).filled())))?;
                chart
                    .draw_series(LineSeries::new(
                        l.points.iter().map(|p| (axis.of(p), p.mean)),
                        c.stroke_width(2),
                    ))?
                    .label(l.label.clone())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 12))
                .draw()?;
        }
        root.present()?;
        Ok(())
    })
    .with_context(|| format!("writing {}", out.display()))
}

/// Final success per (task, variant) over the finished runs: (mean, std, seeds), in percent.
pub fn success_table(rows: &[RunRow]) -> Vec<(String, String, f64, f64, usize)> {
    let mut out: Vec<(String, String, Vec<f64>)> = Vec::new();
    for r in rows {
        let Some(s) = r.final_eval_success_rate else {
            continue;
        };
        match out
            .iter_mut()
            .find(|(t, v, _)| *t == r.task && *v == r.variant)
        {
            Some((_, _, xs)) => xs.push(100.0 * s),
            None => out.push((r.task.clone(), r.variant.clone(), vec![100.0 * s])),
        }
    }
    out.into_iter()
        .map(|(t, v, xs)| {
            let (m, s) = mean_std(&xs);
            (t, v, m, s, xs.len())
        })
        .collect()
}

/// `variant`'s place among the variants of `rows` in order of first appearance: its colour in every figure.
fn variant_colour(rows: &[RunRow], variant: &str) -> usize {
    let mut seen: Vec<&str> = Vec::new();
    for r in rows {
        if r.variant == variant {
            return seen.len();
        }
        if !seen.contains(&r.variant.as_str()) {
            seen.push(&r.variant);
        }
    }
    seen.len()
}

fn success(rows: &[RunRow], title: &str, out: &Path) -> Result<()> {
    ensure_font();
    let table = success_table(rows);
    let mut tasks: Vec<&str> = Vec::new();
    let mut variants: Vec<&str> = Vec::new();
    for (t, v, ..) in &table {
        if !tasks.contains(&t.as_str()) {
            tasks.push(t);
        }
        if !variants.contains(&v.as_str()) {
            variants.push(v);
        }
    }
    let (nt, nv) = (tasks.len().max(1), variants.len().max(1));
    ltc_core::write_atomic_with(out, |tmp| -> Result<()> {
        let width = (160 * nt * nv).clamp(600, 2400) as u32;
        let root = BitMapBackend::new(tmp, (width, 520)).into_drawing_area();
        root.fill(&WHITE)?;
        let heading = format!("{title}: final success rate (%), mean ± std over seeds");
        let mut chart = ChartBuilder::on(&root)
            .caption(&heading, ("sans-serif", title_size(&heading, width, 20)))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..nt as f64, 0.0..105.0)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(nt * 2 + 1)
            .x_label_formatter(&|x| {
                let i = x.floor() as usize;
                if (x - x.floor() - 0.5).abs() < 0.01 && i < tasks.len() {
                    tasks[i].to_string()
                } else {
                    String::new()
                }
            })
            .y_desc("success %")
            .label_style(("sans-serif", 14))
            .draw()?;
        let w = 0.8 / nv as f64;
        for (vi, v) in variants.iter().enumerate() {
            let c = COLORS[variant_colour(rows, v) % COLORS.len()];
            let bars: Vec<_> = table.iter().filter(|r| r.1 == *v).collect();
            let x0 = |t: &str| {
                tasks.iter().position(|x| *x == t).unwrap_or(0) as f64 + 0.1 + w * vi as f64
            };
            chart
                .draw_series(bars.iter().map(|r| {
                    Rectangle::new([(x0(&r.0), 0.0), (x0(&r.0) + w * 0.9, r.2)], c.filled())
                }))?
                .label(v.to_string())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
            chart.draw_series(bars.iter().map(|r| {
                let xm = x0(&r.0) + w * 0.45;
                PathElement::new(
                    vec![(xm, (r.2 - r.3).max(0.0)), (xm, (r.2 + r.3).min(100.0))],
                    BLACK.stroke_width(1),
                )
            }))?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()?;
        root.present()?;
        Ok(())
    })
    .with_context(|| format!("writing {}", out.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mean_std_label_drops_the_spread_of_one_seed_only() {
        assert_eq!(mean_std_label(45.84, 0.0, 1, 1), "45.8");
        assert_eq!(mean_std_label(20.7, 14.93, 3, 1), "20.7 ± 14.9");
        assert_eq!(
            mean_std_label(1.5, 0.0, 2, 2),
            "1.50 ± 0.00",
            "two equal seeds keep their zero spread"
        );
    }

    #[test]
    fn a_run_without_metrics_yet_has_no_points_and_a_broken_file_is_an_error() {
        let dir = std::env::temp_dir().join(format!("ltc-plot-grid-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("mkdir");
        let (pts, wall) = read_eval(&dir.join("metrics.csv")).expect("absent: no rows yet");
        assert!(pts.is_empty() && wall == 0.0);
        std::fs::write(dir.join("bad.csv"), "step,eval_return_mean\n1,2,3\n").expect("write");
        assert!(
            read_eval(&dir.join("bad.csv")).is_err(),
            "a malformed file is reported"
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_variant_keeps_its_colour_in_every_panel() {
        let row = |task: &str, variant: &str| RunRow {
            run: format!("{task}/{variant}/seed_0"),
            task: task.into(),
            variant: variant.into(),
            seed: 0,
            env_steps: 1,
            status: "finished".into(),
            final_eval_return_mean: Some(1.0),
            final_eval_return_std: Some(0.0),
            final_eval_success_rate: Some(0.0),
            wall_s: 1.0,
            git_revision: "abc".into(),
        };
        // The second task has only the second variant: it draws in the second colour, not the first.
        let rows = [
            row("a", "ppo"),
            row("a", "ltc"),
            row("b", "ltc"),
            row("b", "trpo"),
        ];
        let dir = std::env::temp_dir().join(format!("ltc-plot-colour-{}", std::process::id()));
        let panels = bands(&dir, &rows).expect("runs without metrics have no points");
        let colours: Vec<Vec<usize>> = panels
            .iter()
            .map(|(_, ls)| ls.iter().map(|l| l.colour).collect())
            .collect();
        assert_eq!(colours, vec![vec![0, 1], vec![1, 2]]);
        assert_eq!(variant_colour(&rows, "trpo"), 2);
    }

    #[test]
    fn a_long_title_gets_a_smaller_font_and_a_short_one_keeps_its_size() {
        let short = "x: evaluation return";
        assert_eq!(title_size(short, 520, 24), 24);
        let long = "catch_baselines: evaluation return (mean ± std over seeds)";
        let size = title_size(long, 520, 24);
        assert!(size < 24, "{size}");
        assert!(0.55 * f64::from(size) * long.chars().count() as f64 <= 520.0);
        assert_eq!(title_size(&"y".repeat(1000), 520, 24), 10, "never below 10");
    }

    #[test]
    fn steps_read_at_a_glance() {
        assert_eq!(steps_label(500_000.0), "500k");
        assert_eq!(steps_label(1_500.0), "1.5k");
        assert_eq!(steps_label(1_500_000.0), "1.5M");
        assert_eq!(steps_label(12_000_000.0), "12M");
        assert_eq!(steps_label(0.0), "0");
    }

    #[test]
    fn mean_std_is_the_population_one() {
        let (m, s) = mean_std(&[1.0, 3.0]);
        assert!((m - 2.0).abs() < 1e-12 && (s - 1.0).abs() < 1e-12);
    }
}
