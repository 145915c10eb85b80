//! Whether what is left depends on a joint: every validation pose's error
//! against each joint's value, before (the nominal model) and after (the
//! saved method). A trend in one panel is an unmodelled effect of that joint
//! (a gear error, gravity on a link).

use anyhow::Result;
use plotters::prelude::*;

use super::PlotData;
use super::style::{HEIGHT, Mark, WIDTH, canvas, colour, legend, log_range, tick};

pub fn error_vs_joint(data: &PlotData) -> Result<String> {
    let dof = data.prismatic.len().max(1);
    let columns = dof.min(3);
    let rows = dof.div_ceil(columns);
    let before = data.methods.iter().position(|m| m.name == "nominal");
    let shown: Vec<usize> = before
        .into_iter()
        .chain(Some(data.best).filter(|b| Some(*b) != before))
        .collect();
    let all = shown
        .iter()
        .flat_map(|&k| data.methods[k].errors_mm.iter().copied());
    let (lo, hi) = log_range(all, 1.0);
    let mut svg = String::new();
    {
        let height = (HEIGHT / 2 * rows as u32).max(HEIGHT);
        let (plot, side) = canvas(&mut svg, (WIDTH + 120, height))?;
        let plot = plot.titled(
            &format!("{}: position error against each joint", data.robot),
            ("sans-serif", 22),
        )?;
        let panels = plot.split_evenly((rows, columns));
        for (j, panel) in panels.iter().enumerate().take(dof) {
            let (scale, unit) = if data.prismatic[j] {
                (1e3, "mm")
            } else {
                (180.0 / std::f64::consts::PI, "deg")
            };
            let values: Vec<f64> = data.joints.iter().map(|q| q[j] * scale).collect();
            let (a, b) = values
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(*v), b.max(*v))
                });
            let (a, b) = if a.is_finite() && b > a {
                (a - 0.02 * (b - a), b + 0.02 * (b - a))
            } else {
                (-1.0, 1.0)
            };
            let mut chart = ChartBuilder::on(panel)
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(52)
                .build_cartesian_2d(a..b, (lo..hi).log_scale())?;
            chart
                .configure_mesh()
                .x_desc(format!("q{} ({unit})", j + 1))
                .y_desc("error (mm)")
                .x_labels(5)
                .x_label_formatter(&|v| tick(*v))
                .y_label_formatter(&|v| tick(*v))
                .draw()?;
            for &k in &shown {
                let errors = &data.methods[k].errors_mm;
                chart.draw_series(
                    values
                        .iter()
                        .zip(errors)
                        .filter(|(_, e)| e.is_finite())
                        .map(|(&v, &e)| Circle::new((v, e.max(lo)), 2, colour(k).filled())),
                )?;
            }
        }
        let entries: Vec<_> = shown
            .iter()
            .map(|&k| (data.methods[k].name.to_string(), colour(k), Mark::Dot))
            .collect();
        legend(&side, &entries)?;
        side.present()?;
    }
    Ok(svg)
}
