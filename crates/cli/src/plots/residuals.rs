//! What is left per axis of the device: the saved method's measured minus
//! predicted position of each validation pose. An offset on one axis is a
//! frame error; a spread on one axis only, a device that measures it worse.

use anyhow::Result;
use plotters::prelude::*;

use super::PlotData;
use super::style::{HEIGHT, Mark, WIDTH, canvas, colour, legend, tick};

pub fn residuals(data: &PlotData) -> Result<String> {
    let method = &data.methods[data.best];
    let axes: [Vec<(usize, f64)>; 3] = std::array::from_fn(|axis| {
        method
            .residuals_mm
            .iter()
            .enumerate()
            .filter_map(|(i, r)| r.map(|r| (i, r[axis])))
            .collect()
    });
    let poses = method.residuals_mm.len().max(1);
    let top = axes
        .iter()
        .flatten()
        .map(|(_, v)| v.abs())
        .fold(0.0f64, f64::max)
        .max(1e-9)
        * 1.1;
    let mut svg = String::new();
    {
        let (plot, side) = canvas(&mut svg, (WIDTH, HEIGHT + 180))?;
        let plot = plot.titled(
            &format!("{}: residual per axis, {}", data.robot, method.name),
            ("sans-serif", 22),
        )?;
        for (axis, panel) in plot.split_evenly((3, 1)).iter().enumerate() {
            let values = &axes[axis];
            let n = values.len().max(1) as f64;
            let mean = values.iter().map(|(_, v)| v).sum::<f64>() / n;
            let sd = (values.iter().map(|(_, v)| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
            let name = ["x", "y", "z"][axis];
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!("{name}: mean {mean:.4} mm, sd {sd:.4} mm"),
                    ("sans-serif", 15),
                )
                .margin(6)
                .x_label_area_size(30)
                .y_label_area_size(60)
                .build_cartesian_2d(0usize..poses, -top..top)?;
            chart
                .configure_mesh()
                .x_desc(if axis == 2 { "validation pose" } else { "" })
                .y_desc(format!("d{name} (mm)"))
                .y_labels(5)
                .y_label_formatter(&|v| tick(*v))
                .draw()?;
            chart.draw_series(LineSeries::new(
                [(0, 0.0), (poses, 0.0)],
                BLACK.mix(0.4).stroke_width(1),
            ))?;
            chart.draw_series(
                values
                    .iter()
                    .map(|&(i, v)| Circle::new((i, v), 2, colour(data.best).filled())),
            )?;
        }
        legend(
            &side,
            &[(method.name.to_string(), colour(data.best), Mark::Dot)],
        )?;
        side.present()?;
    }
    Ok(svg)
}
