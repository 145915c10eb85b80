//! What the parametric fit identified: each free deviation from the nominal
//! geometry with one standard error from the fit's covariance (lengths and
//! angles apart: their units differ). A bar that spans zero is a deviation
//! the poses could not tell from none.

use anyhow::Result;
use gpcal_calibrate::parametric::Estimate;
use plotters::prelude::*;

use super::style::{HEIGHT, WIDTH, colour, tick};

pub fn parameters(estimates: &[Estimate]) -> Result<String> {
    let free: Vec<&Estimate> = estimates.iter().filter(|e| !e.fixed).collect();
    let lengths: Vec<&Estimate> = free
        .iter()
        .copied()
        .filter(|e| e.parameter.quantity.is_length())
        .collect();
    let angles: Vec<&Estimate> = free
        .iter()
        .copied()
        .filter(|e| !e.parameter.quantity.is_length())
        .collect();
    let fixed: Vec<String> = estimates
        .iter()
        .filter(|e| e.fixed)
        .map(|e| e.parameter.to_string())
        .collect();
    let mut svg = String::new();
    {
        // A row per parameter, names written level on the left.
        let rows = lengths.len().max(angles.len()) as u32;
        let height = HEIGHT.max(120 + 26 * rows);
        let root = SVGBackend::with_string(&mut svg, (WIDTH + 140, height)).into_drawing_area();
        root.fill(&WHITE)?;
        let title = if fixed.is_empty() {
            "Identified deviations (one standard error)".to_string()
        } else {
            format!(
                "Identified deviations (one standard error); fixed: {}",
                fixed.join(", ")
            )
        };
        let root = root.titled(&title, ("sans-serif", 18))?;
        let panels = root.split_evenly((1, 2));
        panel(&panels[0], &lengths, "length (mm)", 1)?;
        panel(&panels[1], &angles, "angle (mrad)", 2)?;
        root.present()?;
    }
    Ok(svg)
}

fn panel(
    area: &DrawingArea<SVGBackend<'_>, plotters::coord::Shift>,
    estimates: &[&Estimate],
    unit: &str,
    colour_index: usize,
) -> Result<()> {
    // Lengths in mm and angles in mrad: both scale by 1e3 from m and rad.
    let rows: Vec<(String, f64, f64)> = estimates
        .iter()
        .map(|e| (e.parameter.to_string(), e.delta * 1e3, e.sigma * 1e3))
        .rev() // the first parameter on top
        .collect();
    let top = rows
        .iter()
        .map(|(_, d, s)| d.abs() + s)
        .fold(0.0f64, f64::max)
        .max(1e-6)
        * 1.15;
    let n = rows.len().max(1) as i32;
    let mut chart = ChartBuilder::on(area)
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(90)
        .build_cartesian_2d(-top..top, (0..n).into_segmented())?;
    let names: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
    chart
        .configure_mesh()
        .x_desc(unit)
        .x_labels(7)
        .y_labels(rows.len().max(1))
        .y_label_style(("sans-serif", 13))
        .y_label_formatter(&|v| match v {
            SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => {
                names.get(*i as usize).cloned().unwrap_or_default()
            }
            SegmentValue::Last => String::new(),
        })
        .x_label_formatter(&|v| tick(*v))
        .draw()?;
    chart.draw_series(LineSeries::new(
        [(0.0, SegmentValue::Exact(0)), (0.0, SegmentValue::Last)],
        BLACK.mix(0.4).stroke_width(1),
    ))?;
    let c = colour(colour_index);
    chart.draw_series(rows.iter().enumerate().map(|(i, (_, d, s))| {
        ErrorBar::new_horizontal(
            SegmentValue::CenterOf(i as i32),
            d - s,
            *d,
            d + s,
            c.stroke_width(2),
            10,
        )
    }))?;
    chart.draw_series(rows.iter().enumerate().map(|(i, (_, d, _))| {
        Circle::new((*d, SegmentValue::CenterOf(i as i32)), 4, c.filled())
    }))?;
    Ok(())
}
