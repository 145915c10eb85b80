//! What every plot shares: the canvas, colours, a legend beside the data
//! (never over it) and tick labels people read at a glance.

use plotters::coord::Shift;
use plotters::prelude::*;

pub const WIDTH: u32 = 960;
pub const HEIGHT: u32 = 540;
/// The legend's column on the right of every plot.
const LEGEND_WIDTH: u32 = 190;

pub const COLOURS: [RGBColor; 6] = [
    RGBColor(90, 90, 90),
    RGBColor(200, 60, 50),
    RGBColor(40, 110, 200),
    RGBColor(40, 160, 80),
    RGBColor(150, 80, 190),
    RGBColor(230, 150, 20),
];

pub fn colour(k: usize) -> RGBColor {
    COLOURS[k % COLOURS.len()]
}

pub type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
pub type DrawError = DrawingAreaErrorKind<std::io::Error>;

/// How a legend entry marks its series.
#[derive(Clone, Copy)]
pub enum Mark {
    Line,
    Dot,
}

/// A white canvas split into the plot area and the legend column beside it.
pub fn canvas(svg: &mut String, size: (u32, u32)) -> Result<(Area<'_>, Area<'_>), DrawError> {
    let root = SVGBackend::with_string(svg, size).into_drawing_area();
    root.fill(&WHITE)?;
    Ok(root.split_horizontally(size.0 - LEGEND_WIDTH))
}

/// The legend drawn into its own column, one entry per series.
pub fn legend(area: &Area<'_>, entries: &[(String, RGBColor, Mark)]) -> Result<(), DrawError> {
    let font = ("sans-serif", 15).into_font();
    for (k, (name, colour, mark)) in entries.iter().enumerate() {
        let y = 60 + 24 * k as i32;
        match mark {
            Mark::Line => area.draw(&PathElement::new(
                vec![(8, y), (30, y)],
                colour.stroke_width(3),
            ))?,
            Mark::Dot => area.draw(&Circle::new((19, y), 5, colour.filled()))?,
        }
        area.draw(&Text::new(name.clone(), (38, y - 8), font.clone()))?;
    }
    Ok(())
}

/// A tick value as people write it: `0.01`, `0.5`, `20`, `1e-5`.
pub fn tick(v: f64) -> String {
    let magnitude = v.abs();
    if v == 0.0 {
        return "0".into();
    }
    if !(1e-3..1e5).contains(&magnitude) {
        let text = format!("{v:.0e}");
        return text.replace("e0", "").replace("e-0", "e-");
    }
    // Three significant digits, trailing zeros dropped.
    let decimals = (2 - magnitude.log10().floor() as i32).max(0) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// The smallest and largest positive finite values, widened a little, for a
/// log axis (a decade around `fallback` when there are none).
pub fn log_range(values: impl Iterator<Item = f64>, fallback: f64) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if lo.is_finite() && hi > lo {
        (lo * 0.8, hi * 1.25)
    } else if lo.is_finite() {
        (lo * 0.5, lo * 2.0)
    } else {
        (fallback / 10.0, fallback * 10.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_read_as_written() {
        assert_eq!(tick(0.01), "0.01");
        assert_eq!(tick(0.5), "0.5");
        assert_eq!(tick(20.0), "20");
        assert_eq!(tick(0.0123456), "0.0123");
        assert_eq!(tick(1e-5), "1e-5");
        assert_eq!(tick(2e6), "2e6");
        assert_eq!(tick(0.0), "0");
    }
}
