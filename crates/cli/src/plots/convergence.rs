//! How each evolved output converged: the root of its best training MSE per
//! generation, in the output's own unit (mrad for a joint correction, mm for
//! a position), so the curve says how far the correction still is from the
//! residual it models.

use anyhow::Result;
use plotters::prelude::*;

use super::Curve;
use super::style::{HEIGHT, Mark, WIDTH, canvas, colour, legend, log_range, tick};

pub fn convergence(method: &str, curves: &[Curve]) -> Result<String> {
    let generations = curves.iter().map(|c| c.rms.len()).max().unwrap_or(1).max(2);
    let (lo, hi) = log_range(curves.iter().flat_map(|c| c.rms.iter().copied()), 1.0);
    let mut units: Vec<&str> = curves.iter().map(|c| c.unit).collect();
    units.dedup();
    let mut svg = String::new();
    {
        let (plot, side) = canvas(&mut svg, (WIDTH, HEIGHT))?;
        let mut chart = ChartBuilder::on(&plot)
            .caption(
                format!("{method}: training RMS of each output per generation"),
                ("sans-serif", 22),
            )
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(64)
            .build_cartesian_2d(0usize..generations - 1, (lo..hi).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("generation")
            .y_desc(format!(
                "RMS after linear scaling ({}, log scale)",
                units.join(" or ")
            ))
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        let mut entries = Vec::new();
        for (k, curve) in curves.iter().enumerate() {
            chart.draw_series(LineSeries::new(
                curve
                    .rms
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_finite() && **v > 0.0)
                    .map(|(g, v)| (g, *v)),
                colour(k + 1).stroke_width(2),
            ))?;
            entries.push((
                format!("{} ({})", curve.output, curve.unit),
                colour(k + 1),
                Mark::Line,
            ));
        }
        legend(&side, &entries)?;
        plot.present()?;
    }
    Ok(svg)
}
