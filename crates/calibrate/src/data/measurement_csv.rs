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
//! | `marker`, optional | the name of the marker (nest, target) measured, when several were |
//! | anything else, e.g. `temperature_c` | extra inputs, kept by name |
//!
//! Units are read from each header, so files in mm and degrees load as they are;
//! [`Units`] chooses the units gpcal writes.

use std::path::Path;

use glam::DVec3;
use gpcal_kinematics::{JointKind, Robot, rotation_from_rpy, rpy_from_rotation};
use gpcal_table::units::{Quantity, Unit, find_quantity, split_unit, wrong_unit};
use gpcal_table::{Cells, Table};

use super::units::Units;
use crate::error::CalibrateError;
use crate::measurement::{Measurement, MeasurementSet};

/// Largest position magnitude a measurement may have (m): laser trackers reach
/// tens of metres, so anything beyond is a unit or export error, and would
/// drown every solver downstream in overflow.
pub const MAX_POSITION_M: f64 = 1000.0;
/// Largest standard deviation a position may carry (m).
pub const MAX_STD_M: f64 = 1.0;
/// The column naming each pose's marker.
pub const MARKER_COLUMN: &str = "marker";

/// Reads a measurement file. `robot` checks the joint columns (count and
/// units) and every commanded joint against its limits.
pub fn read_measurements(
    path: &Path,
    robot: Option<&Robot>,
) -> Result<MeasurementSet, CalibrateError> {
    let table = gpcal_table::read_table_keeping_text::<f64>(path, &[MARKER_COLUMN])?;
    from_table(&table, robot)
}

/// Reads measurements from CSV text; `path` only labels errors.
pub fn parse_measurements(
    text: &str,
    path: &Path,
    robot: Option<&Robot>,
) -> Result<MeasurementSet, CalibrateError> {
    let table = gpcal_table::read_table_keeping_text_from::<f64, _>(
        text.as_bytes(),
        path,
        &[MARKER_COLUMN],
    )?;
    from_table(&table, robot)
}

/// Where the measurement columns are in a table's header, and the factor
/// to SI of each.
struct Layout {
    joints: Vec<Located>,
    position: [Located; 3],
    orientation: Option<[Located; 3]>,
    std: Option<[Located; 3]>,
    /// The `marker` column.
    marker: Option<usize>,
    /// Other columns holding numbers: extra inputs, kept by name.
    extra: Vec<usize>,
    /// Other columns that do not (notes, ids): left out, with the reason.
    unreadable: Vec<usize>,
}

struct Located {
    index: usize,
    factor: f64,
}

/// The header as the layout is read from it: names, and which are taken.
struct Header<'a> {
    path: &'a Path,
    names: &'a [String],
    used: Vec<bool>,
}

impl Header<'_> {
    fn bad(&self, message: String) -> CalibrateError {
        CalibrateError::BadHeader {
            path: self.path.to_owned(),
            message,
        }
    }

    /// A quantity's column, which must carry a unit of the right kind.
    fn find(
        &mut self,
        base: &str,
        quantity: Option<Quantity>,
    ) -> Result<Option<Located>, CalibrateError> {
        let Some((index, unit)) = find_quantity(self.names, base).map_err(|m| self.bad(m))? else {
            return Ok(None);
        };
        self.used[index] = true;
        let unit: Unit = unit.ok_or_else(|| {
            let suffixes: Vec<&str> = match quantity {
                Some(q) => q.suffixes().to_vec(),
                None => [Quantity::Angle, Quantity::Length]
                    .iter()
                    .flat_map(|q| q.suffixes())
                    .collect(),
            };
            let choices: Vec<String> = suffixes.iter().map(|s| format!("`{base}_{s}`")).collect();
            let (last, rest) = choices.split_last().expect("units have suffixes");
            self.bad(format!(
                "column `{base}` has no unit: name it {} or {last}",
                rest.join(", ")
            ))
        })?;
        if let Some(q) = quantity
            && unit.quantity != q
        {
            let message = wrong_unit(&self.names[index], unit, q, &format!("`{base}`"));
            return Err(self.bad(message));
        }
        Ok(Some(Located {
            index,
            factor: unit.to_si,
        }))
    }

    /// Three columns that come together or not at all (`what` says which).
    fn triple(
        &mut self,
        bases: [&str; 3],
        quantity: Quantity,
        what: &str,
    ) -> Result<Option<[Located; 3]>, CalibrateError> {
        let found = [
            self.find(bases[0], Some(quantity))?,
            self.find(bases[1], Some(quantity))?,
            self.find(bases[2], Some(quantity))?,
        ];
        match found {
            [Some(a), Some(b), Some(c)] => Ok(Some([a, b, c])),
            [None, None, None] => Ok(None),
            _ => Err(self.bad(what.into())),
        }
    }

    /// A position axis's column, which must be there.
    fn require(&mut self, base: &str) -> Result<Located, CalibrateError> {
        self.find(base, Some(Quantity::Length))?
            .ok_or_else(|| CalibrateError::MissingColumn {
                path: self.path.to_owned(),
                column: format!("{base}_m"),
            })
    }

    /// Joint columns: every `q<k>` in the header, which must be q1 .. qN
    /// (N the robot's joints when it is given).
    fn joints(&mut self, robot: Option<&Robot>) -> Result<Vec<Located>, CalibrateError> {
        let present: std::collections::HashSet<usize> = self
            .names
            .iter()
            .filter_map(|n| {
                let base = split_unit(n).map_or(n.as_str(), |(b, _)| b);
                base.strip_prefix('q')
                    .filter(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
                    .and_then(|d| d.parse::<usize>().ok())
            })
            .collect();
        let highest = present.iter().copied().max().unwrap_or(0);
        let count = robot.map(Robot::dof).unwrap_or(highest).max(1);
        if let (Some(robot), true) = (robot, highest > count) {
            return Err(CalibrateError::JointCount {
                path: self.path.to_owned(),
                robot: robot.name.clone(),
                found: highest,
                expected: count,
            });
        }
        // The first joint without a column (found in as many steps as there
        // are columns, whatever index a header names).
        let no_column = |header: &Self, i: usize| {
            let prismatic = robot.is_some_and(|r| r.joints[i - 1].kind == JointKind::Prismatic);
            let (si, other) = if prismatic {
                ("m", "mm")
            } else {
                ("rad", "deg")
            };
            header.bad(format!(
                "no column for joint {i} of {count} (`q{i}_{si}` or `q{i}_{other}`)"
            ))
        };
        if let Some(i) = (1..=count).find(|i| !present.contains(i)) {
            return Err(no_column(self, i));
        }
        let mut joints = Vec::with_capacity(count);
        for i in 1..=count {
            let quantity = robot.map(|r| match r.joints[i - 1].kind {
                JointKind::Revolute => Quantity::Angle,
                JointKind::Prismatic => Quantity::Length,
            });
            // `q01` counts as present above but is not `q1`'s name.
            let found = self.find(&format!("q{i}"), quantity)?;
            joints.push(found.ok_or_else(|| no_column(self, i))?);
        }
        Ok(joints)
    }
}

impl Layout {
    fn of(table: &Table<f64>, robot: Option<&Robot>) -> Result<Layout, CalibrateError> {
        let names = table.names();
        let mut header = Header {
            path: table.path(),
            names,
            used: vec![false; names.len()],
        };
        if names.len() == 1 && names[0].contains(';') {
            return Err(header.bad(
                "the header is separated by `;`: gpcal reads comma-separated files \
                 (convert IPA laser-tracker files with `gpcal import ipa`)"
                    .into(),
            ));
        }
        let joints = header.joints(robot)?;
        let position = [
            header.require("x")?,
            header.require("y")?,
            header.require("z")?,
        ];
        let orientation = header.triple(
            ["roll", "pitch", "yaw"],
            Quantity::Angle,
            "orientation needs all of roll, pitch and yaw columns",
        )?;
        let std = header.triple(
            ["std_x", "std_y", "std_z"],
            Quantity::Length,
            "standard deviations need all of std_x, std_y and std_z columns",
        )?;
        let marker = names.iter().position(|n| n == MARKER_COLUMN);
        if let Some(k) = marker {
            header.used[k] = true;
        }
        let (extra, unreadable) = (0..names.len())
            .filter(|&i| !header.used[i])
            .partition(|&i| table.check(i, Cells::Finite).is_ok());
        Ok(Layout {
            joints,
            position,
            orientation,
            std,
            marker,
            extra,
            unreadable,
        })
    }
}

/// One row's values in SI, checked: positions within [`MAX_POSITION_M`],
/// standard deviations positive and within [`MAX_STD_M`], joints within
/// the robot's limits.
struct Rows<'a> {
    table: &'a Table<f64>,
    /// Every column's values, looked up once (empty where not numbers).
    columns: Vec<&'a [f64]>,
    layout: &'a Layout,
    robot: Option<&'a Robot>,
}

impl Rows<'_> {
    fn value(&self, l: &Located, row: usize) -> f64 {
        self.columns[l.index][row] * l.factor
    }

    fn triple(&self, ls: &[Located; 3], row: usize) -> DVec3 {
        DVec3::new(
            self.value(&ls[0], row),
            self.value(&ls[1], row),
            self.value(&ls[2], row),
        )
    }

    fn bad_cell(&self, row: usize, index: usize, message: String) -> CalibrateError {
        CalibrateError::BadCell {
            path: self.table.path().to_owned(),
            line: self.table.line_of(row),
            column: self.table.names()[index].clone(),
            message,
        }
    }

    fn measurement(&self, row: usize) -> Result<Measurement, CalibrateError> {
        let layout = self.layout;
        let shown = gpcal_kinematics::validity::shown_number;
        let position_std = match &layout.std {
            Some(s) => {
                let v = self.triple(s, row);
                if let Some(axis) = (0..3).find(|&k| !(v[k] > 0.0 && v[k] <= MAX_STD_M)) {
                    return Err(self.bad_cell(
                        row,
                        s[axis].index,
                        format!(
                            "standard deviation {} m must be positive and at most {MAX_STD_M} m",
                            shown(v[axis])
                        ),
                    ));
                }
                Some(v)
            }
            None => None,
        };
        let position = self.triple(&layout.position, row);
        if let Some(axis) = (0..3).find(|&k| position[k].abs() > MAX_POSITION_M) {
            return Err(self.bad_cell(
                row,
                layout.position[axis].index,
                format!(
                    "position {} m is beyond {MAX_POSITION_M} m from the measurement frame (a unit error?)",
                    shown(position[axis])
                ),
            ));
        }
        let q: Vec<f64> = layout.joints.iter().map(|l| self.value(l, row)).collect();
        self.check_limits(&q, row)?;
        let extra = layout.extra.iter().map(|&i| self.columns[i][row]);
        Ok(Measurement {
            q,
            position,
            orientation: layout.orientation.as_ref().map(|o| {
                let v = self.triple(o, row);
                rotation_from_rpy([v.x, v.y, v.z])
            }),
            position_std,
            extra: extra.collect(),
            marker: 0,
            marker_offset: glam::DAffine3::IDENTITY,
        })
    }

    fn check_limits(&self, q: &[f64], row: usize) -> Result<(), CalibrateError> {
        let Some(robot) = self.robot else {
            return Ok(());
        };
        let Some(k) = (0..q.len()).find(|&k| {
            let (lo, hi) = robot.joints[k].limits;
            !(lo..=hi).contains(&q[k])
        }) else {
            return Ok(());
        };
        let (lo, hi) = robot.joints[k].limits;
        Err(CalibrateError::BadFile {
            path: self.table.path().to_owned(),
            message: format!(
                "line {}: joint {} = {} is outside {}'s limits [{lo}, {hi}]; \
                 give a robot description with the controller's limits",
                self.table.line_of(row),
                k + 1,
                q[k],
                robot.name
            ),
        })
    }
}

fn from_table(table: &Table<f64>, robot: Option<&Robot>) -> Result<MeasurementSet, CalibrateError> {
    let layout = Layout::of(table, robot)?;
    // Every used column must hold numbers everywhere: said with its first bad cell.
    let used = layout.joints.iter().chain(&layout.position);
    let optional = layout.orientation.iter().chain(&layout.std).flatten();
    for l in used.chain(optional) {
        table.check(l.index, Cells::Finite)?;
    }
    let rows = Rows {
        table,
        columns: (0..table.names().len())
            .map(|k| table.column(k, Cells::Finite).unwrap_or(&[]))
            .collect(),
        layout: &layout,
        robot,
    };
    let mut measurements: Vec<Measurement> = (0..table.rows())
        .map(|row| rows.measurement(row))
        .collect::<Result<_, _>>()?;
    let markers = match layout.marker {
        Some(k) => marker_names(table, k, &mut measurements)?,
        None => Vec::new(),
    };
    let names = table.names();
    Ok(MeasurementSet {
        markers,
        extra_names: layout.extra.iter().map(|&i| names[i].clone()).collect(),
        unreadable: layout
            .unreadable
            .iter()
            .map(|&i| {
                let reason = table
                    .check(i, Cells::Finite)
                    .expect_err("partitioned as unreadable")
                    .to_string();
                (names[i].clone(), reason)
            })
            .collect(),
        measurements,
    })
}

/// Measurements from arrays in memory (a Python caller's), in SI: joints
/// `q[i]`, positions `positions[i]` (m), and optionally orientations (3 x 3
/// rotations, row-major), per-axis standard deviations (m), marker names and
/// extra columns by name. They pass every check a measurement file does,
/// with the same messages (rows counted from 0 as `row i`).
pub fn from_arrays(
    q: &[Vec<f64>],
    positions: &[[f64; 3]],
    orientations: Option<&[[f64; 9]]>,
    std: Option<&[[f64; 3]]>,
    markers: Option<&[String]>,
    extra: &[(String, Vec<f64>)],
    robot: &Robot,
) -> Result<MeasurementSet, CalibrateError> {
    let rows = q.len();
    let label = "the arrays (line n is row n - 2)";
    let mismatch = |what: &str, n: usize| {
        Err(CalibrateError::Measurements(format!(
            "{label}: {what} has {n} rows, q has {rows}"
        )))
    };
    if positions.len() != rows {
        return mismatch("positions", positions.len());
    }
    if let Some(o) = orientations.filter(|o| o.len() != rows) {
        return mismatch("orientations", o.len());
    }
    if let Some(s) = std.filter(|s| s.len() != rows) {
        return mismatch("std", s.len());
    }
    if let Some(m) = markers.filter(|m| m.len() != rows) {
        return mismatch("markers", m.len());
    }
    if let Some((name, v)) = extra.iter().find(|(_, v)| v.len() != rows) {
        return mismatch(&format!("extra column `{name}`"), v.len());
    }
    if let Some((i, row)) = q.iter().enumerate().find(|(_, r)| r.len() != robot.dof()) {
        return Err(CalibrateError::Measurements(format!(
            "{label}: q row {i} has {} joints, {} has {}",
            row.len(),
            robot.name,
            robot.dof()
        )));
    }
    let kinds = robot.joint_kinds();
    // The file format is the one set of rules: the arrays are written as its
    // text (every number in its shortest exact form) and read back.
    let mut header: Vec<String> = (0..robot.dof())
        .map(|i| match kinds[i] {
            JointKind::Prismatic => format!("q{}_m", i + 1),
            JointKind::Revolute => format!("q{}_rad", i + 1),
        })
        .collect();
    header.extend(["x_m", "y_m", "z_m"].map(String::from));
    if orientations.is_some() {
        header.extend(["roll_rad", "pitch_rad", "yaw_rad"].map(String::from));
    }
    if std.is_some() {
        header.extend(["std_x_m", "std_y_m", "std_z_m"].map(String::from));
    }
    header.extend(extra.iter().map(|(n, _)| n.clone()));
    if markers.is_some() {
        header.push(MARKER_COLUMN.into());
    }
    let mut text = gpcal_table::write::header_line(&header) + "\n";
    for i in 0..rows {
        let mut cells: Vec<String> = q[i].iter().map(|v| v.to_string()).collect();
        cells.extend(positions[i].iter().map(|v| v.to_string()));
        if let Some(o) = orientations {
            let r = glam::DMat3::from_cols_array(&o[i]).transpose();
            if !r.is_finite() || !(r.transpose() * r).abs_diff_eq(glam::DMat3::IDENTITY, 1e-6) {
                return Err(CalibrateError::Measurements(format!(
                    "{label}: orientation {i} is not a rotation matrix"
                )));
            }
            cells.extend(rpy_from_rotation(&r).iter().map(|v| v.to_string()));
        }
        if let Some(s) = std {
            cells.extend(s[i].iter().map(|v| v.to_string()));
        }
        cells.extend(extra.iter().map(|(_, v)| v[i].to_string()));
        if let Some(m) = markers {
            cells.push(gpcal_table::write::csv_field(&m[i]));
        }
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    parse_measurements(&text, Path::new(label), Some(robot))
}

/// The names in column `k` (kept as text), in order of first appearance,
/// and each measurement's index among them; an empty name is refused.
fn marker_names(
    table: &Table<f64>,
    k: usize,
    measurements: &mut [Measurement],
) -> Result<Vec<String>, CalibrateError> {
    let cells = table
        .text_cells(k)
        .expect("the marker column is read as text");
    let mut names: Vec<String> = Vec::new();
    for (row, (m, cell)) in measurements.iter_mut().zip(cells).enumerate() {
        let name = cell.trim();
        if name.is_empty() {
            return Err(CalibrateError::BadCell {
                path: table.path().to_owned(),
                line: table.line_of(row),
                column: MARKER_COLUMN.into(),
                message: "no marker name".into(),
            });
        }
        m.marker = match names.iter().position(|n| n == name) {
            Some(index) => index,
            None => {
                names.push(name.to_string());
                names.len() - 1
            }
        };
    }
    Ok(names)
}

/// The set as CSV text in `units`. `kinds` gives each joint's kind (prismatic
/// joints are lengths); missing entries count as revolute.
pub fn write_measurements(set: &MeasurementSet, kinds: &[JointKind], units: Units) -> String {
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
    let named = !set.markers.is_empty();
    if named {
        header.push(MARKER_COLUMN.into());
    }

    let mut out = gpcal_table::write::header_line(&header);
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
        let mut line: Vec<String> = cells.iter().map(|v| v.to_string()).collect();
        if named {
            line.push(gpcal_table::write::csv_field(set.marker_name(m.marker)));
        }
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
        let two = gpcal_kinematics::Robot {
            joints: gpcal_kinematics::builtin("puma560").unwrap().joints[..2].to_vec(),
            ..gpcal_kinematics::builtin("puma560").unwrap()
        };
        let set = parse_measurements(SAMPLE, Path::new("s.csv"), Some(&two)).unwrap();
        assert_eq!(set.len(), 2);
        assert!((set.measurements[0].q[0] - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((set.measurements[0].position.x - 1.0).abs() < 1e-15);
        assert_eq!(set.extra_names, ["temperature_c"]);
        assert_eq!(set.measurements[1].extra, [22.0]);
    }

    #[test]
    fn arrays_read_as_their_file_would() {
        let robot = gpcal_kinematics::builtin("puma560").unwrap();
        let q = vec![
            vec![0.1, -0.2, 0.3, 0.4, -0.5, 0.6],
            vec![0.2, 0.1, -0.3, 0.0, 0.5, -1.0],
        ];
        let positions = [[1.0, 2.0, 3.0], [0.5, -0.25, 1e-3]];
        let std = [[1e-5; 3], [2e-5; 3]];
        let markers = ["A".to_string(), "B".to_string()];
        let extra = [("temperature_c".to_string(), vec![20.5, 21.0])];
        let set = from_arrays(
            &q,
            &positions,
            None,
            Some(&std),
            Some(&markers),
            &extra,
            &robot,
        )
        .unwrap();
        assert_eq!(set.measurements[1].q, q[1]);
        assert_eq!(set.measurements[1].position.to_array(), positions[1]);
        assert_eq!(set.markers, ["A", "B"]);
        assert_eq!(set.extra_names, ["temperature_c"]);
        let text = write_measurements(&set, &robot.joint_kinds(), Units::default());
        let back = parse_measurements(&text, Path::new("m.csv"), Some(&robot)).unwrap();
        assert_eq!(back, set);
        // The file's rules, with the row named.
        let mut bad = positions;
        bad[1][2] = f64::NAN;
        let e = from_arrays(&q, &bad, None, None, None, &[], &robot)
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3, column `z_m`"), "{e}");
        let far = vec![vec![0.0, 0.0, 0.0, 0.0, 0.0, 99.0], q[1].clone()];
        let e = from_arrays(&far, &positions, None, None, None, &[], &robot)
            .unwrap_err()
            .to_string();
        assert!(e.contains("outside") && e.contains("limits"), "{e}");
    }

    #[test]
    fn write_then_read_round_trips() {
        let set = parse_measurements(SAMPLE, Path::new("s.csv"), None).unwrap();
        for units in [
            Units::default(),
            Units {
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
            (
                "x_m,y_m,z_m\n1,2,3\n",
                "no column for joint 1 of 1 (`q1_rad` or `q1_deg`)",
            ),
            (
                "q1_rad,q3_rad,x_m,y_m,z_m\n1,2,3,4,5\n",
                "no column for joint 2 of 3",
            ),
            (
                "q1_rad,x,y_m,z_m\n1,2,3,4\n",
                "column `x` has no unit: name it `x_m` or `x_mm`",
            ),
            (
                "q1_rad,x_deg,y_m,z_m\n1,2,3,4\n",
                "`x_deg` is in an angle unit, but `x` is a length",
            ),
            (
                "q1_rad,x_m,y_m,z_m\n1,2,3,1e300\n",
                "line 2, column `z_m`: position 1e300 m is beyond",
            ),
            (
                "q1_rad,x_m,y_m,z_m\n1,2,3,4\n\n1,2,3,1e9\n",
                "line 4, column `z_m`",
            ),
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
        let puma = gpcal_kinematics::builtin("puma560").unwrap();
        let error = parse_measurements(SAMPLE, path, Some(&puma))
            .unwrap_err()
            .to_string();
        assert!(error.contains("no column for joint 3 of 6"), "{error}");
        let seven =
            "q1_rad,q2_rad,q3_rad,q4_rad,q5_rad,q6_rad,q7_rad,x_m,y_m,z_m\n0,0,0,0,0,0,0,1,2,3\n";
        let error = parse_measurements(seven, path, Some(&puma))
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("7 joint columns but robot `Puma 560` has 6"),
            "{error}"
        );
    }

    #[test]
    fn text_columns_are_kept_out_of_the_extras_and_named_when_asked_for() {
        let text = "id,q1_rad,x_m,y_m,z_m,temperature_c\nP1,0,1,2,3,oops\nP2,0.1,1,2,3,20\n";
        let set = parse_measurements(text, Path::new("m.csv"), None).unwrap();
        assert!(set.extra_names.is_empty());
        let error = set.with_extras(&["temperature_c".into()]).unwrap_err();
        assert!(
            error.contains("line 2, column `temperature_c`: `oops` is not a number"),
            "{error}"
        );
    }
}
