//! How the validation error is distributed: the cumulative share of poses
//! within each error (methods differ by orders of magnitude, so on a log
//! axis), and the error of each pose.

use anyhow::Result;
use plotters::prelude::*;

use super::PlotData;
use super::style::{HEIGHT, Mark, WIDTH, canvas, colour, legend, log_range, tick};

/// The log axis every method's errors fit on (mm).
fn error_range(data: &PlotData) -> (f64, f64) {
    log_range(
        data.methods
            .iter()
            .flat_map(|m| m.errors_mm.iter().copied()),
        1.0,
    )
}

/// One step curve per method: the share of all validation poses whose error
/// is at most x. Poses a model predicts nothing for never count, so such a
/// curve ends below 1.
pub fn cdf(data: &PlotData) -> Result<String> {
    let (lo, hi) = error_range(data);
    let mut svg = String::new();
    {
        let (plot, side) = canvas(&mut svg, (WIDTH, HEIGHT))?;
        let mut chart = ChartBuilder::on(&plot)
            .caption(
                format!("{}: validation position error", data.robot),
                ("sans-serif", 22),
            )
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(56)
            .build_cartesian_2d((lo..hi).log_scale(), 0.0..1.0)?;
        chart
            .configure_mesh()
            .x_desc("error (mm, log scale)")
            .y_desc("share of poses within")
            .x_label_formatter(&|v| tick(*v))
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        let mut entries = Vec::new();
        for (k, method) in data.methods.iter().enumerate() {
            let mut sorted: Vec<f64> = method
                .errors_mm
                .iter()
                .copied()
                .filter(|e| e.is_finite())
                .collect();
            sorted.sort_by(f64::total_cmp);
            let n = method.errors_mm.len().max(1) as f64;
            let mut points = vec![(lo, 0.0)];
            for (i, &e) in sorted.iter().enumerate() {
                let e = e.max(lo);
                points.push((e, i as f64 / n));
                points.push((e, (i + 1) as f64 / n));
            }
            points.push((hi, sorted.len() as f64 / n));
            chart.draw_series(LineSeries::new(points, colour(k).stroke_width(2)))?;
            entries.push((method.name.to_string(), colour(k), Mark::Line));
        }
        legend(&side, &entries)?;
        plot.present()?;
    }
    Ok(svg)
}

/// Each validation pose's error, every method, on a log axis.
pub fn per_pose(data: &PlotData) -> Result<String> {
    let poses = data
        .methods
        .iter()
        .map(|m| m.errors_mm.len())
        .max()
        .unwrap_or(1)
        .max(1);
    let (lo, hi) = error_range(data);
    let mut svg = String::new();
    {
        let (plot, side) = canvas(&mut svg, (WIDTH, HEIGHT))?;
        let mut chart = ChartBuilder::on(&plot)
            .caption("Position error of each validation pose", ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(56)
            .build_cartesian_2d(0usize..poses, (lo..hi).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("validation pose")
            .y_desc("error (mm, log scale)")
            .y_label_formatter(&|v| tick(*v))
            .draw()?;
        let mut entries = Vec::new();
        for (k, method) in data.methods.iter().enumerate() {
            chart.draw_series(
                method
                    .errors_mm
                    .iter()
                    .enumerate()
                    .filter(|(_, e)| e.is_finite())
                    .map(|(i, &e)| Circle::new((i, e.max(lo)), 2, colour(k).filled())),
            )?;
            entries.push((method.name.to_string(), colour(k), Mark::Dot));
        }
        legend(&side, &entries)?;
        plot.present()?;
    }
    Ok(svg)
}
