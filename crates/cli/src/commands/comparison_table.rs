//! What `gpcal calibrate` prints: the comparison table, what each method
//! identified and evolved, and the poses a score left out.

use anyhow::Result;
use gpcal_calibrate::cell::Cell;
use gpcal_calibrate::comparison::{Comparison, Poses};
use gpcal_calibrate::joint_errors;
use gpcal_calibrate::methods::{Correction, Method};
use gpcal_calibrate::parametric::Estimate;
use gpcal_calibrate::params::Part;
use gpcal_kinematics::Robot;

/// The comparison table, then what each method identified and evolved.
pub fn print(comparison: &Comparison, nominal: &Robot, poses: &Poses) -> Result<()> {
    say!(
        "{}: {} fitting poses, {} validation poses ({})",
        nominal.name,
        poses.fit.len(),
        poses.validation.len(),
        poses.split
    );
    say!("compensation: {}", comparison.compensation_basis);
    let (header, rows) = results_table(comparison);
    // Every column as wide as its widest cell (the method's `hybrid-forward`);
    // bars after the validation and compensation groups.
    let widths: Vec<usize> = (0..header.len())
        .map(|c| {
            rows.iter()
                .map(|r| r[c].len())
                .chain([header[c].len()])
                .max()
                .unwrap_or(0)
        })
        .collect();
    let line = |cells: &[String]| {
        let mut text = String::new();
        for (c, cell) in cells.iter().enumerate() {
            let w = widths[c];
            match c {
                0 => text.push_str(&format!("{cell:<w$}")),
                5 | 8 => text.push_str(&format!(" | {cell:>w$}")),
                _ => text.push_str(&format!(" {cell:>w$}")),
            }
        }
        text
    };
    say!("{}", line(&header));
    for row in &rows {
        say!("{}", line(row));
    }
    say!("(mm; validation = forward accuracy on held-out poses)");
    print_identified(comparison)?;
    print_left_out(comparison)
}

/// The comparison as a table: a header and one row per method (mm, s).
pub fn results_table(comparison: &Comparison) -> (Vec<String>, Vec<Vec<String>>) {
    let header = [
        "method",
        "val mean",
        "rms",
        "p95",
        "max",
        "comp mean",
        "rms",
        "p95",
        "train mean",
        "fit s",
    ]
    .map(String::from)
    .to_vec();
    let rows = comparison
        .methods
        .iter()
        .map(|s| {
            let (v, c) = (&s.validation.forward, &s.validation.compensation);
            let mut row = vec![s.fitted.method.name().to_string()];
            row.extend(
                [
                    v.mean,
                    v.rms,
                    v.p95,
                    v.max,
                    c.mean,
                    c.rms,
                    c.p95,
                    s.train.forward.mean,
                ]
                .map(|x| format!("{x:.4}")),
            );
            row.push(format!("{:.3}", s.fitted.fit_s));
            row
        })
        .collect();
    (header, rows)
}

/// The parametric fit's conditioning, joint error terms and evolved programs.
fn print_identified(comparison: &Comparison) -> Result<()> {
    for s in &comparison.methods {
        let c = &s.fitted.calibration;
        if s.fitted.method != Method::Parametric {
            continue;
        }
        let fixed = c.fixed_names();
        say!(
            "parametric: fixed as unidentifiable: {}; condition number {:.3e}, O1 {:.4}, {} iterations",
            if fixed.is_empty() {
                "none".to_string()
            } else {
                fixed.join(", ")
            },
            c.identifiability.condition_number,
            c.identifiability.observability_o1,
            c.iterations
        );
        print_estimates(&c.estimates)?;
    }
    for s in &comparison.methods {
        if let Some(check) = &s.fitted.joint_error_choice {
            say!(
                "{}: joint error model {} (held-out RMS {:.4} mm with it, {:.4} mm without)",
                s.fitted.method.name(),
                if check.kept {
                    "kept"
                } else {
                    "left out: no joint errors the poses show"
                },
                check.with_rms_m * 1e3,
                check.without_rms_m * 1e3
            );
        }
        if let Some(coefficients) = &s.fitted.calibration.joint_error_coefficients {
            let largest: Vec<String> = joint_errors::terms(coefficients)
                .into_iter()
                .take(4)
                .map(|(joint, term, v)| format!("j{joint} {term} {:.3} mrad", v * 1e3))
                .collect();
            say!(
                "{}: geometry identified with a joint error model (largest terms: {})",
                s.fitted.method.name(),
                largest.join(", ")
            );
        }
    }
    for s in &comparison.methods {
        let Some(extrapolation) = &s.extrapolation else {
            continue;
        };
        let unit = match &s.fitted.correction {
            Some(gpcal_calibrate::methods::Correction::Forward(_)) => ("mm", 1e3),
            _ => ("mrad", 1e3),
        };
        match extrapolation.worst() {
            Some(o) if extrapolation.poses > 0 => say!(
                "{}: away from the fitting poses ({} poses outside their joint ranges) the largest correction is {} {:.4} {} (on the fitting poses {:.4}, clamped at {:.4})",
                s.fitted.method.name(),
                extrapolation.poses,
                o.output,
                o.outside_max * unit.1,
                unit.0,
                o.fitted_max * unit.1,
                o.bound * unit.1
            ),
            _ => say!(
                "{}: the fitting poses span every joint's limits: no pose lies outside them",
                s.fitted.method.name()
            ),
        }
    }
    for s in &comparison.methods {
        let Some(correction) = &s.fitted.correction else {
            continue;
        };
        for p in correction.programs() {
            // Scaling folded in, simplified, constants rounded: for reading
            // (MODEL.json and the report keep every digit).
            let formula = gpcal_evolve::regression::scaled_formula(&p.model);
            say!(
                "{} {} (length {}): {}",
                s.fitted.method.name(),
                p.output,
                p.length(),
                gpcal_vm::infix::print_rounded(
                    &formula,
                    correction.names(),
                    gpcal_evolve::regression::DISPLAY_DIGITS
                )
            );
        }
    }
    Ok(())
}

/// Poses a score left out, and why.
fn print_left_out(comparison: &Comparison) -> Result<()> {
    if let Some(s) = comparison.methods.first()
        && s.validation.singular > 0
    {
        note!(
            "note: {} validation pose(s) at a singularity left out of every score (every method)",
            s.validation.singular
        );
    }
    for s in &comparison.methods {
        let name = s.fitted.method.name();
        if let Some(Correction::Inverse(layer)) = &s.fitted.correction
            && layer.skipped > 0
        {
            note!(
                "note: {name}: {} fitting pose(s) left out (base IK unreachable, in another configuration or near a singularity)",
                layer.skipped
            );
        }
        if s.validation.unreachable > 0 {
            warn!(
                "warning: {name}: no joints within limits for {} validation target(s) (left out of compensation)",
                s.validation.unreachable
            );
        }
        if s.validation.unpredicted > 0 {
            warn!(
                "warning: {name}: no forward prediction for {} validation pose(s) (left out of val)",
                s.validation.unpredicted
            );
        }
    }
    Ok(())
}

/// The identified deviations with their standard errors (lengths in mm,
/// angles in mrad), the fixed parameters named as such.
fn print_estimates(estimates: &[Estimate]) -> Result<()> {
    say!(
        "  {:<12} {:>16} {:>12} {:>10}",
        "parameter",
        "nominal",
        "deviation",
        "std error"
    );
    for e in estimates {
        let (scale, unit) = if e.parameter.quantity.is_length() {
            (1e3, "mm")
        } else {
            (1e3, "mrad")
        };
        let name = e.parameter.to_string();
        if e.fixed {
            say!(
                "  {name:<12} {:>11.4} {unit:<4} {:>12} {:>10}",
                e.nominal * scale,
                "fixed",
                "-"
            );
        } else {
            say!(
                "  {name:<12} {:>11.4} {unit:<4} {:>12.4} {:>10.4}",
                e.nominal * scale,
                e.delta * scale,
                e.sigma * scale
            );
        }
    }
    Ok(())
}

/// Everything `calibrate` prints about its comparison: the table, the
/// parameters, whether gravity terms were on, and the best model's cell
/// (which it returns).
pub fn print_all(comparison: &Comparison, nominal: &Robot, poses: &Poses) -> Result<Cell> {
    print(comparison, nominal, poses)?;
    if comparison.gravity.starts_with("off") {
        warn!(
            "warning: gravity terms {}: torque and deflection inputs and compliance terms are left out (give mass_kg and com per joint, or --payload-kg)",
            comparison.gravity
        );
    }
    let best = comparison.best();
    let c = &best.fitted.calibration;
    let cell = Cell::from_measured(nominal, &c.robot).with_markers(&c.marker_names, &c.markers);
    print_cell(&cell, &best.fitted.calibration.estimates)?;
    Ok(cell)
}

/// Where the best model puts the device's frame and the marker (the robot
/// itself keeps its description's base and tool), and what that means for
/// the tool when the poses could not place the flange.
fn print_cell(cell: &Cell, estimates: &[Estimate]) -> Result<()> {
    let frame = |t: &glam::DAffine3| {
        let p = t.translation * 1e3;
        let rpy = gpcal_kinematics::rpy_from_rotation(&t.matrix3).map(f64::to_degrees);
        format!(
            "xyz [{:.3}, {:.3}, {:.3}] mm, rpy [{:.4}, {:.4}, {:.4}] deg",
            p.x, p.y, p.z, rpy[0], rpy[1], rpy[2]
        )
    };
    say!(
        "\ndevice frame <- robot frame: {}",
        frame(&cell.measurement_from_robot)
    );
    if cell.markers.is_empty() {
        say!("marker on the flange: {}", frame(&cell.marker));
    }
    for (name, marker) in &cell.markers {
        say!("marker `{name}` on the flange: {}", frame(marker));
    }
    // Markers whose offsets are fitted cannot tell the last link's own
    // geometry from those offsets (a rigid change of the flange frame moves
    // every marker alike): what stays nominal there moves the tool, unseen,
    // by its lever arm.
    let last = cell.robot.dof().saturating_sub(1);
    let unseen: Vec<String> = estimates
        .iter()
        .filter(|e| e.fixed && e.parameter.part == Part::Joint(last))
        .map(|e| e.parameter.to_string())
        .collect();
    let apart = (cell.robot.tool.translation - cell.marker.translation).length();
    if !unseen.is_empty() && apart > 0.01 {
        warn!(
            "warning: the tool is {:.0} mm from the marker and the poses could not identify {}: tool targets carry their nominal error (no marker can place what lies beyond the last joint's axis; measure with a marker at the tool point and aim at it with `apply --point marker`)",
            apart * 1e3,
            unseen.join(", ")
        );
    }
    Ok(())
}
