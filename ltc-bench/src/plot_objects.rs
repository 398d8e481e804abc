//! `per_object_<task>.png`: the protocol's success per object (Table 1's bars) and META with the disturbance
//! (Table 2's), one bar per variant (the mean over seeds), the paper's LTC number as a black tick where it gives one.

use std::path::Path;

use anyhow::{Context, Result};
use plotters::prelude::*;

use crate::plot::{COLORS, ensure_font};

/// One group of bars: its label, each variant's success (%), the paper's LTC value.
pub struct Group {
    /// `train META`, `apple`, `test META (disturbed)`, …
    pub label: String,
    /// Success per variant, in `variants` order (`None`: not measured).
    pub values: Vec<Option<f64>>,
    /// The paper's LTC number for this row.
    pub paper: Option<f64>,
}

/// Writes one task's figure to `out`.
pub fn figure(task: &str, variants: &[&str], groups: &[Group], out: &Path) -> Result<()> {
    ensure_font();
    let (ng, nv) = (groups.len().max(1), variants.len().max(1));
    let width = (34 * ng * nv + 70 * ng).clamp(700, 3200) as u32;
    ltc_core::write_atomic_with(out, |tmp| -> Result<()> {
        let root = BitMapBackend::new(tmp, (width, 560)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{task}: success per object (%), the protocol's eval.csv; black ticks: the paper's LTC"),
                ("sans-serif", 20),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..ng as f64, 0.0..105.0)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(ng * 2 + 1)
            .x_label_formatter(&|x| {
                let i = x.floor() as usize;
                let centre = (x - x.floor() - 0.5).abs() < 0.01;
                match groups.get(i) {
                    Some(g) if centre => g.label.clone(),
                    _ => String::new(),
                }
            })
            .y_desc("success %")
            .label_style(("sans-serif", 13))
            .draw()?;
        let w = 0.8 / nv as f64;
        for (vi, v) in variants.iter().enumerate() {
            let c = COLORS[vi % COLORS.len()];
            let bars: Vec<(f64, f64)> = groups
                .iter()
                .enumerate()
                .filter_map(|(gi, g)| g.values[vi].map(|y| (gi as f64 + 0.1 + w * vi as f64, y)))
                .collect();
            chart
                .draw_series(
                    bars.iter()
                        .map(|&(x, y)| Rectangle::new([(x, 0.0), (x + w * 0.9, y)], c.filled())),
                )?
                .label(v.to_string())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 12, y + 5)], c.filled()));
        }
        chart.draw_series(groups.iter().enumerate().filter_map(|(gi, g)| {
            g.paper.map(|y| {
                let x = gi as f64;
                PathElement::new(vec![(x + 0.08, y), (x + 0.92, y)], BLACK.stroke_width(2))
            })
        }))?;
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
