//! SVG plots of calibration errors (plotters): a histogram of validation errors
//! per method, the error of every validation pose, and the convergence of each
//! evolved output.

use std::path::Path;

use anyhow::Result;
use plotters::prelude::*;

use crate::output::Outputs;

const COLOURS: [RGBColor; 6] = [
    RGBColor(200, 60, 50),
    RGBColor(40, 110, 200),
    RGBColor(40, 160, 80),
    RGBColor(150, 80, 190),
    RGBColor(230, 150, 20),
    RGBColor(90, 90, 90),
];

/// Every file the plots of `methods` may write into `dir`.
pub fn planned_files(dir: &Path, methods: &[&str]) -> Vec<std::path::PathBuf> {
    let mut files = vec![dir.join("histogram.svg"), dir.join("per_pose.svg")];
    files.extend(
        methods
            .iter()
            .map(|m| dir.join(format!("convergence_{m}.svg"))),
    );
    files
}

/// Stages `histogram.svg` and `per_pose.svg` in `dir` for `(method, errors in m)`.
pub fn write_plots(outputs: &mut Outputs, dir: &Path, series: &[(&str, &[f64])]) -> Result<()> {
    outputs.directory(dir);
    let mm: Vec<(&str, Vec<f64>)> = series
        .iter()
        .map(|(name, e)| {
            (
                *name,
                e.iter()
                    .map(|v| v * 1e3)
                    .filter(|v| v.is_finite())
                    .collect(),
            )
        })
        .collect();
    let top = mm
        .iter()
        .flat_map(|(_, e)| e.iter().copied())
        .fold(0.0f64, f64::max)
        .max(1e-6)
        * 1.05;
    outputs.stage(&dir.join("histogram.svg"), histogram(&mm, top)?);
    outputs.stage(&dir.join("per_pose.svg"), per_pose(&mm, top)?);
    Ok(())
}

/// Bins on a log scale: methods differ by orders of magnitude (mm against um).
fn histogram(series: &[(&str, Vec<f64>)], top: f64) -> Result<String> {
    const BINS: usize = 40;
    let bottom = series
        .iter()
        .flat_map(|(_, e)| e.iter().copied())
        .filter(|v| *v > 0.0)
        .fold(top, f64::min)
        .min(top / 10.0)
        * 0.95;
    let ratio = (top / bottom).ln() / BINS as f64;
    let edge = |b: usize| bottom * (ratio * b as f64).exp();
    let counts: Vec<Vec<u32>> = series
        .iter()
        .map(|(_, e)| {
            let mut c = vec![0u32; BINS];
            for v in e {
                let b = ((v.max(bottom) / bottom).ln() / ratio) as usize;
                c[b.min(BINS - 1)] += 1;
            }
            c
        })
        .collect();
    let highest = counts.iter().flatten().copied().max().unwrap_or(1).max(1);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 540)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Validation position error per method", ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(56)
            .build_cartesian_2d((bottom..top).log_scale(), 0u32..highest + highest / 10 + 1)?;
        chart
            .configure_mesh()
            .x_desc("error (mm, log scale)")
            .y_desc("poses")
            .draw()?;
        for (k, ((name, _), c)) in series.iter().zip(&counts).enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            chart
                .draw_series(c.iter().enumerate().map(|(b, &n)| {
                    Rectangle::new([(edge(b), 0), (edge(b + 1), n)], colour.mix(0.45).filled())
                }))?
                .label(*name)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled())
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
    }
    Ok(svg)
}

fn per_pose(series: &[(&str, Vec<f64>)], top: f64) -> Result<String> {
    let poses = series
        .iter()
        .map(|(_, e)| e.len())
        .max()
        .unwrap_or(1)
        .max(1);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 540)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption("Position error of each validation pose", ("sans-serif", 22))
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(56)
            .build_cartesian_2d(0usize..poses, 0.0..top)?;
        chart
            .configure_mesh()
            .x_desc("validation pose")
            .y_desc("error (mm)")
            .draw()?;
        for (k, (name, e)) in series.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            chart
                .draw_series(
                    e.iter()
                        .enumerate()
                        .map(|(i, &v)| Circle::new((i, v), 2, colour.filled())),
                )?
                .label(*name)
                .legend(move |(x, y)| Circle::new((x + 6, y), 4, colour.filled()));
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
    }
    Ok(svg)
}

/// Best training fitness per generation of each output (log scale), one line each.
pub fn write_convergence(
    outputs: &mut Outputs,
    path: &Path,
    method: &str,
    curves: &[(&str, &[f64])],
) -> Result<()> {
    let generations = curves
        .iter()
        .map(|(_, c)| c.len())
        .max()
        .unwrap_or(1)
        .max(2);
    let positive = curves
        .iter()
        .flat_map(|(_, c)| c.iter().copied())
        .filter(|v| v.is_finite() && *v > 0.0);
    let (lo, hi) = positive.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    let (lo, hi) = if lo.is_finite() && hi > lo {
        (lo * 0.9, hi * 1.1)
    } else {
        (1e-12, 1.0)
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 540)).into_drawing_area();
        root.fill(&WHITE)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("{method}: best training MSE per generation"),
                ("sans-serif", 22),
            )
            .margin(16)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d(0usize..generations - 1, (lo..hi).log_scale())?;
        chart
            .configure_mesh()
            .x_desc("generation")
            .y_desc("MSE (log scale)")
            .draw()?;
        for (k, (name, curve)) in curves.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            chart
                .draw_series(LineSeries::new(
                    curve
                        .iter()
                        .enumerate()
                        .filter(|(_, v)| v.is_finite() && **v > 0.0)
                        .map(|(g, v)| (g, *v)),
                    colour.stroke_width(2),
                ))?
                .label(*name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 14, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()?;
        root.present()?;
    }
    outputs.stage(path, svg);
    Ok(())
}
