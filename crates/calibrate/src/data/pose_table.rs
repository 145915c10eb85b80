//! Joint vectors and poses from a table, read by column name and unit.
//!
//! A column named `q2_deg` holds degrees whatever the command line says, and
//! `x_mm` millimetres: the units a user gives only apply to columns without
//! one (`q2`, `x`). Columns are found by name, so a file `gpcal fk` wrote reads
//! into `gpcal ik` as it is; by position only where the header names none of
//! the quantities gpcal knows (a bare matrix of numbers).

use glam::DAffine3;
use gpcal_kinematics::JointKind;
use gpcal_table::units::{Quantity, Unit, find_quantity, split_unit, wrong_unit};
use gpcal_table::{Cells, Table};

use super::units::Units;
use crate::error::CalibrateError;

/// Names of the pose quantities, in the order a pose lists them.
pub const POSE_NAMES: [&str; 6] = ["x", "y", "z", "roll", "pitch", "yaw"];

/// Where each value of a row comes from, and its factor to SI.
#[derive(Clone, Debug, PartialEq)]
pub struct Located {
    pub indices: Vec<usize>,
    pub to_si: Vec<f64>,
}

impl Located {
    /// Row `row`'s values, in SI.
    pub fn row(&self, columns: &[&[f64]], row: usize) -> Vec<f64> {
        columns
            .iter()
            .zip(&self.to_si)
            .map(|(c, f)| c[row] * f)
            .collect()
    }
}

/// Whether a column name is one of the quantities gpcal reads (a joint or a pose value).
fn is_known_quantity(name: &str) -> bool {
    let base = split_unit(name).map_or(name, |(base, _)| base);
    POSE_NAMES.contains(&base)
        || base
            .strip_prefix('q')
            .is_some_and(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
}

fn bad_header(table: &Table<f64>, message: String) -> CalibrateError {
    CalibrateError::BadHeader {
        path: table.path().to_owned(),
        message,
    }
}

/// The factor to SI of a column for `quantity`, from its unit or the defaults.
fn factor(
    table: &Table<f64>,
    index: usize,
    unit: Option<Unit>,
    quantity: Quantity,
    default: f64,
    what: &str,
) -> Result<f64, CalibrateError> {
    match unit {
        None => Ok(default),
        Some(u) if u.quantity == quantity => Ok(u.to_si),
        Some(u) => Err(bad_header(
            table,
            wrong_unit(&table.names()[index], u, quantity, what),
        )),
    }
}

/// The joint columns for a robot with joints of `kinds`: `q1 .. qN` by name
/// (each with or without a unit), or the first N columns of a header that
/// names no known quantity.
pub fn joint_columns(
    table: &Table<f64>,
    kinds: &[JointKind],
    defaults: Units,
) -> Result<Located, CalibrateError> {
    let names = table.names();
    let found: Vec<Option<(usize, Option<Unit>)>> = (1..=kinds.len().max(1))
        .map(|i| find_quantity(names, &format!("q{i}")).map_err(|m| bad_header(table, m)))
        .collect::<Result<_, _>>()?;
    if found.iter().all(Option::is_none) {
        return positional(table, kinds.len(), "joint", |i| {
            defaults.joint_factor(kinds[i])
        });
    }
    if let Some(missing) = found.iter().position(Option::is_none) {
        let present: Vec<String> = found
            .iter()
            .flatten()
            .map(|(k, _)| format!("`{}`", names[*k]))
            .collect();
        return Err(bad_header(
            table,
            format!(
                "no column for joint {} (`q{}_{}`); the robot has {} joints and the file has {}",
                missing + 1,
                missing + 1,
                defaults.joint_suffix(kinds[missing]),
                kinds.len(),
                present.join(", ")
            ),
        ));
    }
    let extra = kinds.len() + 1;
    if let Ok(Some((k, _))) = find_quantity(names, &format!("q{extra}")) {
        return Err(bad_header(
            table,
            format!(
                "column `{}`: the robot has only {} joints",
                names[k],
                kinds.len()
            ),
        ));
    }
    let mut located = Located {
        indices: Vec::new(),
        to_si: Vec::new(),
    };
    for (i, (entry, &kind)) in found.iter().zip(kinds).enumerate() {
        let (index, unit) = entry.expect("all found");
        let quantity = match kind {
            JointKind::Revolute => Quantity::Angle,
            JointKind::Prismatic => Quantity::Length,
        };
        let what = format!(
            "joint {} ({})",
            i + 1,
            match kind {
                JointKind::Revolute => "revolute",
                JointKind::Prismatic => "prismatic",
            }
        );
        located.indices.push(index);
        located.to_si.push(factor(
            table,
            index,
            unit,
            quantity,
            defaults.joint_factor(kind),
            &what,
        )?);
    }
    Ok(located)
}

/// The pose columns `x, y, z, roll, pitch, yaw` by name (with or without
/// units), or the first six columns of a header that names no known quantity.
pub fn pose_columns(table: &Table<f64>, defaults: Units) -> Result<Located, CalibrateError> {
    let names = table.names();
    let found: Vec<Option<(usize, Option<Unit>)>> = POSE_NAMES
        .iter()
        .map(|n| find_quantity(names, n).map_err(|m| bad_header(table, m)))
        .collect::<Result<_, _>>()?;
    let default = |i: usize| {
        if i < 3 {
            defaults.length_factor()
        } else {
            defaults.angle_factor()
        }
    };
    if found.iter().all(Option::is_none) {
        return positional(table, 6, "pose", default);
    }
    if let Some(missing) = found.iter().position(Option::is_none) {
        return Err(bad_header(
            table,
            format!(
                "no column `{}_{}`: a pose needs x, y, z, roll, pitch and yaw",
                POSE_NAMES[missing],
                if missing < 3 {
                    defaults.length_suffix()
                } else {
                    defaults.angle_suffix()
                }
            ),
        ));
    }
    let mut located = Located {
        indices: Vec::new(),
        to_si: Vec::new(),
    };
    for (i, entry) in found.iter().enumerate() {
        let (index, unit) = entry.expect("all found");
        let quantity = if i < 3 {
            Quantity::Length
        } else {
            Quantity::Angle
        };
        located.indices.push(index);
        located.to_si.push(factor(
            table,
            index,
            unit,
            quantity,
            default(i),
            &format!("`{}`", POSE_NAMES[i]),
        )?);
    }
    Ok(located)
}

/// The first `n` columns, when the header names no known quantity at all.
fn positional(
    table: &Table<f64>,
    n: usize,
    what: &str,
    factor: impl Fn(usize) -> f64,
) -> Result<Located, CalibrateError> {
    let names = table.names();
    if let Some(known) = names.iter().find(|n| is_known_quantity(n)) {
        return Err(bad_header(
            table,
            format!(
                "no {what} columns by name (found `{known}`, which is not one); name them {}",
                if what == "joint" {
                    "q1, q2, ... (with _rad, _deg, _m or _mm)"
                } else {
                    "x, y, z, roll, pitch, yaw (with _m/_mm and _rad/_deg)"
                }
            ),
        ));
    }
    if names.len() < n {
        return Err(bad_header(
            table,
            format!(
                "{} columns, but a {what} needs {n} (and none is named q1 or x)",
                names.len()
            ),
        ));
    }
    Ok(Located {
        indices: (0..n).collect(),
        to_si: (0..n).map(factor).collect(),
    })
}

/// The values of every row at `located`, in SI; the columns must be finite numbers.
pub fn read_rows(table: &Table<f64>, located: &Located) -> Result<Vec<Vec<f64>>, CalibrateError> {
    let columns: Vec<&[f64]> = located
        .indices
        .iter()
        .map(|&k| table.column(k, Cells::Finite))
        .collect::<Result<_, _>>()?;
    Ok((0..table.rows())
        .map(|r| located.row(&columns, r))
        .collect())
}

/// Every row's joint vector (SI).
pub fn read_joints(
    table: &Table<f64>,
    kinds: &[JointKind],
    defaults: Units,
) -> Result<Vec<Vec<f64>>, CalibrateError> {
    read_rows(table, &joint_columns(table, kinds, defaults)?)
}

/// Every row's pose (SI).
pub fn read_poses(table: &Table<f64>, defaults: Units) -> Result<Vec<DAffine3>, CalibrateError> {
    let si = Units::default();
    Ok(read_rows(table, &pose_columns(table, defaults)?)?
        .iter()
        .map(|v| si.pose(&[v[0], v[1], v[2], v[3], v[4], v[5]]))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn table(text: &str) -> Table<f64> {
        gpcal_table::read_table_from(text.as_bytes(), Path::new("p.csv")).unwrap()
    }

    const R: JointKind = JointKind::Revolute;
    const P: JointKind = JointKind::Prismatic;

    #[test]
    fn header_units_win_over_defaults() {
        let t = table("q2_deg,q1,q3_mm\n90,0.5,250\n");
        let radians = Units::default();
        let q = read_joints(&t, &[R, R, P], radians).unwrap();
        assert!((q[0][0] - 0.5).abs() < 1e-15);
        assert!((q[0][1] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((q[0][2] - 0.25).abs() < 1e-15);
        let degrees = Units {
            degrees: true,
            mm: false,
        };
        let q = read_joints(&t, &[R, R, P], degrees).unwrap();
        assert!((q[0][0] - 0.5_f64.to_radians()).abs() < 1e-15);
    }

    #[test]
    fn poses_by_name_in_any_order_and_unit() {
        let t = table("yaw_deg,q1,x_mm,y_mm,z_mm,roll_deg,pitch_deg,note\n90,0,1000,0,500,0,0,a\n");
        let poses = read_poses(&t, Units::default()).unwrap();
        assert!((poses[0].translation.x - 1.0).abs() < 1e-15);
        assert!((poses[0].translation.z - 0.5).abs() < 1e-15);
        assert!((poses[0].matrix3.x_axis.y - 1.0).abs() < 1e-12);
    }

    #[test]
    fn position_is_used_only_without_known_names() {
        let t = table("a,b,c,d,e,f\n1,2,3,4,5,6\n");
        assert_eq!(
            pose_columns(&t, Units::default()).unwrap().indices,
            [0, 1, 2, 3, 4, 5]
        );
        // A pose file is never read as joints, nor joints as a pose.
        let t = table("x_m,y_m,z_m,roll_rad,pitch_rad,yaw_rad\n1,2,3,4,5,6\n");
        let msg = joint_columns(&t, &[R; 6], Units::default())
            .unwrap_err()
            .to_string();
        assert!(msg.contains("no joint columns by name"), "{msg}");
        let t = table("q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad\n1,2,3,4,5,6\n");
        let msg = pose_columns(&t, Units::default()).unwrap_err().to_string();
        assert!(msg.contains("no pose columns by name"), "{msg}");
    }

    #[test]
    fn wrong_or_missing_columns_are_named() {
        let msg = |text: &str, kinds: &[JointKind]| {
            joint_columns(&table(text), kinds, Units::default())
                .unwrap_err()
                .to_string()
        };
        assert!(msg("q1,q2,q4\n1,2,3\n", &[R; 3]).contains("no column for joint 3 (`q3_rad`)"));
        assert!(
            msg("q1,q2,q3\n1,2,3\n", &[R; 2]).contains("column `q3`: the robot has only 2 joints")
        );
        assert!(
            msg("q1_mm\n1\n", &[R])
                .contains("`q1_mm` is in a length unit, but joint 1 (revolute) is an angle")
        );
        assert!(msg("q1_deg\n1\n", &[P]).contains("is in an angle unit"));
        assert!(msg("q1_rad,q1_deg\n1,2\n", &[R]).contains("appears twice"));
        let msg = pose_columns(&table("x,y,z\n1,2,3\n"), Units::default())
            .unwrap_err()
            .to_string();
        assert!(msg.contains("no column `roll_rad`"), "{msg}");
    }
}
