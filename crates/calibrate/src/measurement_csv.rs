//! The measurement CSV format: read and written by gpcal.
//!
//! One row per pose; columns in any order, each name ending in its unit:
//!
//! | columns | meaning |
//! |---|---|
//! | `q1_rad .. qN_rad` (or `_deg`; `_m`/`_mm` for prismatic joints) | commanded joints |
//! | `x_m, y_m, z_m` (or `_mm`) | measured tool-point position, measurement frame |
//! | `roll_rad, pitch_rad, yaw_rad` (or `_deg`), optional | measured orientation, fixed axes `Rz(yaw) Ry(pitch) Rx(roll)` |
//! | `std_x_m, std_y_m, std_z_m` (or `_mm`), optional | per-axis standard deviation of the position |
//! | anything else, e.g. `temperature_c` | extra inputs, kept by name |
//!
//! Units are read from each header, so files in mm and degrees load as they are;
//! `CsvUnits` chooses the units gpcal writes.

use std::path::Path;

use glam::DVec3;
use gpcal_kinematics::{JointKind, rotation_from_rpy, rpy_from_rotation};
use gpcal_vm::Dataset;

use crate::error::CalibrateError;
use crate::measurement::{Measurement, MeasurementSet};

/// Units for writing: angles in degrees instead of radians, lengths in mm instead of m.
#[derive(Clone, Copy, Debug, Default)]
pub struct CsvUnits {
    pub degrees: bool,
    pub mm: bool,
}

/// Splits `name_unit` into the name and the factor to SI (rad, m), if the suffix is a unit.
fn split_unit(column: &str) -> Option<(&str, f64)> {
    let (name, unit) = column.rsplit_once('_')?;
    let factor = match unit {
        "rad" | "m" => 1.0,
        "deg" => std::f64::consts::PI / 180.0,
        "mm" => 1e-3,
        _ => return None,
    };
    Some((name, factor))
}

/// Reads a measurement file. `robot` (name, joint count) checks the joint columns.
pub fn read_measurements(
    path: &Path,
    robot: Option<(&str, usize)>,
) -> Result<MeasurementSet, CalibrateError> {
    let text = std::fs::read_to_string(path).map_err(|reason| CalibrateError::Io {
        path: path.to_owned(),
        reason,
    })?;
    parse_measurements(&text, path, robot)
}

/// Reads measurements from CSV text; `path` only labels errors.
pub fn parse_measurements(
    text: &str,
    path: &Path,
    robot: Option<(&str, usize)>,
) -> Result<MeasurementSet, CalibrateError> {
    let header = text.lines().next().unwrap_or("");
    if header.contains(';') && !header.contains(',') {
        return Err(CalibrateError::BadHeader {
            path: path.to_owned(),
            message: "the header is separated by `;`: gpcal reads comma-separated files \
                      (convert IPA laser-tracker files with `gpcal import ipa`)"
                .into(),
        });
    }
    let data = gpcal_vm::csv::read_csv_from::<f64, _>(text.as_bytes(), path)?;
    from_dataset(&data, path, robot)
}

struct Located {
    index: usize,
    factor: f64,
}

fn from_dataset(
    data: &Dataset<f64>,
    path: &Path,
    robot: Option<(&str, usize)>,
) -> Result<MeasurementSet, CalibrateError> {
    let names = data.names();
    let mut used = vec![false; names.len()];
    let mut find = |base: &str| -> Result<Option<Located>, CalibrateError> {
        let mut found = None;
        for (index, column) in names.iter().enumerate() {
            if let Some((name, factor)) = split_unit(column)
                && name == base
            {
                if found.is_some() {
                    return Err(CalibrateError::BadHeader {
                        path: path.to_owned(),
                        message: format!("`{base}` appears twice (with different units)"),
                    });
                }
                used[index] = true;
                found = Some(Located { index, factor });
            }
        }
        Ok(found)
    };
    let require = |found: Option<Located>, base: &str| -> Result<Located, CalibrateError> {
        found.ok_or_else(|| CalibrateError::MissingColumn {
            path: path.to_owned(),
            column: format!("{base}_m"),
        })
    };

    let mut joints = Vec::new();
    while let Some(located) = find(&format!("q{}", joints.len() + 1))? {
        joints.push(located);
    }
    if joints.is_empty() {
        return Err(CalibrateError::MissingColumn {
            path: path.to_owned(),
            column: "q1_rad".into(),
        });
    }
    if let Some((robot, expected)) = robot
        && joints.len() != expected
    {
        return Err(CalibrateError::JointCount {
            path: path.to_owned(),
            robot: robot.to_string(),
            found: joints.len(),
            expected,
        });
    }
    let x = find("x")?;
    let x = require(x, "x")?;
    let y = find("y")?;
    let y = require(y, "y")?;
    let z = find("z")?;
    let z = require(z, "z")?;
    let orientation = [find("roll")?, find("pitch")?, find("yaw")?];
    let orientation = match orientation {
        [Some(r), Some(p), Some(w)] => Some([r, p, w]),
        [None, None, None] => None,
        _ => {
            return Err(CalibrateError::BadHeader {
                path: path.to_owned(),
                message: "orientation needs all of roll, pitch and yaw columns".into(),
            });
        }
    };
    let std = [find("std_x")?, find("std_y")?, find("std_z")?];
    let std = match std {
        [Some(a), Some(b), Some(c)] => Some([a, b, c]),
        [None, None, None] => None,
        _ => {
            return Err(CalibrateError::BadHeader {
                path: path.to_owned(),
                message: "standard deviations need all of std_x, std_y and std_z columns".into(),
            });
        }
    };
    let extra: Vec<usize> = (0..names.len()).filter(|&i| !used[i]).collect();
    let value = |l: &Located, row: usize| data.column(l.index)[row] * l.factor;

    let mut measurements = Vec::with_capacity(data.rows());
    for row in 0..data.rows() {
        let position_std = match &std {
            Some(s) => {
                let v = DVec3::new(value(&s[0], row), value(&s[1], row), value(&s[2], row));
                if let Some(axis) = (0..3).find(|&k| v[k] <= 0.0) {
                    return Err(CalibrateError::BadCell {
                        path: path.to_owned(),
                        line: row + 2,
                        column: names[s[axis].index].clone(),
                        message: format!("standard deviation {} must be positive", v[axis]),
                    });
                }
                Some(v)
            }
            None => None,
        };
        measurements.push(Measurement {
            q: joints.iter().map(|l| value(l, row)).collect(),
            position: DVec3::new(value(&x, row), value(&y, row), value(&z, row)),
            orientation: orientation.as_ref().map(|o| {
                rotation_from_rpy([value(&o[0], row), value(&o[1], row), value(&o[2], row)])
            }),
            position_std,
            extra: extra.iter().map(|&i| data.column(i)[row]).collect(),
        });
    }
    Ok(MeasurementSet {
        extra_names: extra.iter().map(|&i| names[i].clone()).collect(),
        measurements,
    })
}

/// The set as CSV text in `units`. `kinds` gives each joint's kind (prismatic
/// joints are lengths); missing entries count as revolute.
pub fn write_measurements(set: &MeasurementSet, kinds: &[JointKind], units: CsvUnits) -> String {
    let angle = if units.degrees { "deg" } else { "rad" };
    let length = if units.mm { "mm" } else { "m" };
    let to_angle = |v: f64| if units.degrees { v.to_degrees() } else { v };
    let to_length = |v: f64| if units.mm { v * 1e3 } else { v };
    let prismatic = |i: usize| kinds.get(i) == Some(&JointKind::Prismatic);

    let mut header: Vec<String> = (0..set.dof())
        .map(|i| format!("q{}_{}", i + 1, if prismatic(i) { length } else { angle }))
        .collect();
    header.extend(["x", "y", "z"].map(|a| format!("{a}_{length}")));
    if set.has_orientation() {
        header.extend(["roll", "pitch", "yaw"].map(|a| format!("{a}_{angle}")));
    }
    if set.has_std() {
        header.extend(["std_x", "std_y", "std_z"].map(|a| format!("{a}_{length}")));
    }
    header.extend(set.extra_names.iter().cloned());

    let mut out = header.join(",");
    out.push('\n');
    let mut cells: Vec<f64> = Vec::new();
    for m in &set.measurements {
        cells.clear();
        cells.extend(m.q.iter().enumerate().map(|(i, &v)| {
            if prismatic(i) {
                to_length(v)
            } else {
                to_angle(v)
            }
        }));
        cells.extend(m.position.to_array().map(to_length));
        if let (true, Some(r)) = (set.has_orientation(), &m.orientation) {
            cells.extend(rpy_from_rotation(r).map(to_angle));
        }
        if let (true, Some(s)) = (set.has_std(), &m.position_std) {
            cells.extend(s.to_array().map(to_length));
        }
        cells.extend(&m.extra);
        let line: Vec<String> = cells.iter().map(|v| v.to_string()).collect();
        out.push_str(&line.join(","));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLE: &str =
        "q1_deg,q2_deg,x_mm,y_mm,z_mm,temperature_c\n90,0,1000,2,3,21.5\n0,45,10,20,30,22\n";

    #[test]
    fn units_come_from_headers() {
        let set = parse_measurements(SAMPLE, Path::new("s.csv"), Some(("two", 2))).unwrap();
        assert_eq!(set.len(), 2);
        assert!((set.measurements[0].q[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((set.measurements[0].position.x - 1.0).abs() < 1e-15);
        assert_eq!(set.extra_names, ["temperature_c"]);
        assert_eq!(set.measurements[1].extra, [22.0]);
    }

    #[test]
    fn write_then_read_round_trips() {
        let set = parse_measurements(SAMPLE, Path::new("s.csv"), None).unwrap();
        for units in [
            CsvUnits::default(),
            CsvUnits {
                degrees: true,
                mm: true,
            },
        ] {
            let text = write_measurements(&set, &[], units);
            let back = parse_measurements(&text, Path::new("w.csv"), None).unwrap();
            for (a, b) in set.measurements.iter().zip(&back.measurements) {
                assert!((a.position - b.position).length() < 1e-15);
                assert!(a.q.iter().zip(&b.q).all(|(x, y)| (x - y).abs() < 1e-15));
                assert_eq!(a.extra, b.extra);
            }
        }
    }

    #[test]
    fn bad_files_name_the_problem() {
        let path = Path::new("bad.csv");
        let cases = [
            ("q1_rad;q2_rad;x_m\n1;2;3\n", "separated by `;`"),
            ("q1_rad,x_m,y_m\n1,2,3\n", "missing column `z_m`"),
            ("x_m,y_m,z_m\n1,2,3\n", "missing column `q1_rad`"),
            ("q1_rad,x_m,y_m,z_m\n1,2,oops,3\n", "line 2, column `y_m`"),
            ("q1_rad,x_m,y_m,z_m\n1,2,NaN,3\n", "line 2, column `y_m`"),
            (
                "q1_rad,x_m,y_m,z_m,roll_rad\n1,2,3,4,5\n",
                "roll, pitch and yaw",
            ),
            ("q1_rad,x_m,x_mm,y_m,z_m\n1,2,3,4,5\n", "appears twice"),
            (
                "q1_rad,x_m,y_m,z_m,std_x_m,std_y_m,std_z_m\n1,2,3,4,0,1,1\n",
                "must be positive",
            ),
        ];
        for (text, expected) in cases {
            let error = parse_measurements(text, path, None)
                .unwrap_err()
                .to_string();
            assert!(error.contains(expected), "{text:?}: {error}");
            assert!(error.contains("bad.csv"), "{error}");
        }
        let error = parse_measurements(SAMPLE, path, Some(("puma560", 6)))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("2 joint columns but robot `puma560` has 6"),
            "{error}"
        );
    }
}
