//! Import of the IPA UR10 laser-tracker series (Landgraf et al., CASE 2021):
//! `;`-separated, decimal commas, tracker positions in mm, a T-Mac marker on
//! the flange, commanded joints in rad, environment temperature in deg C.
//!
//! Kept: the six commanded joints, the measured marker position (converted to
//! m, still in the tracker frame), per-axis standard deviations where the
//! series has them, and the temperature (`temperature_c`). The tracker's
//! orientation angles are not imported: the files do not state their
//! convention, and position is what the calibration uses. Rows with an empty
//! or missing cell are skipped and reported, never zero-filled.

use std::path::Path;

use glam::DVec3;

use crate::error::CalibrateError;
use crate::measurement::TEMPERATURE_COLUMN;
use crate::measurement::{Measurement, MeasurementSet};

const JOINTS: [&str; 6] = [
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
];
const POSITION: [&str; 3] = ["measurement_x", "measurement_y", "measurement_z"];
const STD: [&str; 3] = [
    "measurement_std_x",
    "measurement_std_y",
    "measurement_std_z",
];
const TEMPERATURE: &str = "measurement_temperature";

/// A row left out, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SkippedRow {
    pub line: usize,
    pub column: String,
}

/// The converted measurements and the rows skipped.
#[derive(Clone, Debug)]
pub struct IpaImport {
    pub set: MeasurementSet,
    pub skipped: Vec<SkippedRow>,
}

/// Reads an IPA measurement file.
pub fn read_ipa(path: &Path) -> Result<IpaImport, CalibrateError> {
    // Bounded: a tracker series is megabytes, a device may never end.
    let bytes =
        gpcal_table::files::read_bytes(path, 1 << 32).map_err(|reason| CalibrateError::Io {
            path: path.to_owned(),
            reason,
        })?;
    let text = String::from_utf8_lossy(&bytes);
    parse_ipa(&text, path)
}

/// Parses IPA text; `path` labels errors.
pub fn parse_ipa(text: &str, path: &Path) -> Result<IpaImport, CalibrateError> {
    // Lines may end in \n, \r\n or a lone \r.
    let text = text.replace("\r\n", "\n").replace('\r', "\n");
    let mut lines = text.lines().enumerate();
    let header = lines
        .next()
        .map(|(_, l)| l.trim_start_matches('\u{feff}'))
        .filter(|l| !l.trim().is_empty())
        .ok_or_else(|| CalibrateError::BadFile {
            path: path.to_owned(),
            message: "the file is empty (expected a `;`-separated header)".into(),
        })?;
    let layout = IpaLayout::of(header, path)?;
    let mut measurements = Vec::new();
    let mut skipped = Vec::new();
    for (index, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        match layout.row(line, index + 1)? {
            Ok(m) => measurements.push(m),
            Err(gap) => skipped.push(gap),
        }
    }
    if measurements.is_empty() {
        return Err(CalibrateError::BadFile {
            path: path.to_owned(),
            message: format!("no complete rows ({} skipped)", skipped.len()),
        });
    }
    Ok(IpaImport {
        set: MeasurementSet {
            extra_names: vec![TEMPERATURE_COLUMN.into()],
            unreadable: Vec::new(),
            markers: Vec::new(),
            measurements,
        },
        skipped,
    })
}

/// The columns an IPA file's rows are read from, in the order a row's
/// values are kept: six joints, the position, the temperature, then the
/// standard deviations when the file has them.
struct IpaLayout<'a> {
    path: &'a Path,
    names: Vec<&'a str>,
    wanted: Vec<usize>,
    has_std: bool,
}

impl<'a> IpaLayout<'a> {
    fn of(header: &'a str, path: &'a Path) -> Result<IpaLayout<'a>, CalibrateError> {
        if !header.contains(';') {
            return Err(CalibrateError::BadHeader {
                path: path.to_owned(),
                message: "no `;` in the header: this is not an IPA measurement file \
                          (gpcal's own format is read directly, without import)"
                    .into(),
            });
        }
        let names: Vec<&str> = header.split(';').map(str::trim).collect();
        let column = |name: &str| -> Result<usize, CalibrateError> {
            names
                .iter()
                .position(|n| *n == name)
                .ok_or_else(|| CalibrateError::MissingColumn {
                    path: path.to_owned(),
                    column: name.to_string(),
                })
        };
        let mut wanted = Vec::with_capacity(13);
        for name in JOINTS.iter().chain(&POSITION).chain([&TEMPERATURE]) {
            wanted.push(column(name)?);
        }
        let std: Option<Vec<usize>> = STD.iter().map(|n| column(n).ok()).collect();
        let has_std = std.is_some();
        wanted.extend(std.unwrap_or_default());
        Ok(IpaLayout {
            path,
            names,
            wanted,
            has_std,
        })
    }

    fn bad_cell(&self, line: usize, k: usize, message: String) -> CalibrateError {
        CalibrateError::BadCell {
            path: self.path.to_owned(),
            line,
            column: self.names[k].to_string(),
            message,
        }
    }

    /// The number in cell `k`, `None` when it is empty or missing; decimal
    /// commas are read as points.
    fn value(&self, cells: &[&str], k: usize, line: usize) -> Result<Option<f64>, CalibrateError> {
        let Some(cell) = cells.get(k).filter(|c| !c.is_empty()) else {
            return Ok(None);
        };
        let shown = gpcal_table::error::shown(cell);
        let parsed: f64 = cell
            .replace(',', ".")
            .parse()
            .map_err(|_| self.bad_cell(line, k, format!("{shown} is not a number")))?;
        if !parsed.is_finite() {
            return Err(self.bad_cell(line, k, format!("{shown} is not finite")));
        }
        Ok(Some(parsed))
    }

    /// File line `line` as a measurement, or the first column it lacks.
    fn row(
        &self,
        line: &str,
        number: usize,
    ) -> Result<Result<Measurement, SkippedRow>, CalibrateError> {
        use crate::measurement_csv::{MAX_POSITION_M, MAX_STD_M};
        let cells: Vec<&str> = line.split(';').map(str::trim).collect();
        let mut values = Vec::with_capacity(self.wanted.len());
        for &k in &self.wanted {
            match self.value(&cells, k, number)? {
                Some(v) => values.push(v),
                None => {
                    return Ok(Err(SkippedRow {
                        line: number,
                        column: self.names[k].to_string(),
                    }));
                }
            }
        }
        let mm = |k: usize| values[k] * 1e-3;
        let bad = |k: usize, message: String| self.bad_cell(number, self.wanted[k], message);
        if let Some(k) = (6..9).find(|&k| mm(k).abs() > MAX_POSITION_M) {
            return Err(bad(
                k,
                format!(
                    "{} mm is beyond {MAX_POSITION_M} m from the tracker",
                    gpcal_kinematics::validity::shown_number(values[k])
                ),
            ));
        }
        if self.has_std
            && let Some(k) = (10..13).find(|&k| !(mm(k) > 0.0 && mm(k) <= MAX_STD_M))
        {
            return Err(bad(
                k,
                format!(
                    "standard deviation {} mm must be positive and at most {} mm",
                    values[k],
                    MAX_STD_M * 1e3
                ),
            ));
        }
        Ok(Ok(Measurement {
            q: values[..6].to_vec(),
            position: DVec3::new(mm(6), mm(7), mm(8)),
            orientation: None,
            position_std: self.has_std.then(|| DVec3::new(mm(10), mm(11), mm(12))),
            extra: vec![values[9]],
            marker: 0,
            marker_offset: glam::DAffine3::IDENTITY,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str = "Timestamp;Goal x;shoulder_pan_joint;shoulder_lift_joint;elbow_joint;wrist_1_joint;wrist_2_joint;wrist_3_joint;measurement_temperature;measurement_x;measurement_y;measurement_z";

    #[test]
    fn decimal_commas_and_millimetres_are_converted() {
        let text =
            format!("{HEADER}\n1;0,5;0,1;-1,5;1,0;0,0;0,2;-0,3;23,5;2361,9831;-1368,5;119,4\n");
        let import = parse_ipa(&text, Path::new("a.csv")).unwrap();
        let m = &import.set.measurements[0];
        assert_eq!(m.q, [0.1, -1.5, 1.0, 0.0, 0.2, -0.3]);
        assert!((m.position - DVec3::new(2.3619831, -1.3685, 0.1194)).length() < 1e-12);
        assert_eq!(m.extra, [23.5]);
        assert!(m.position_std.is_none());
    }

    #[test]
    fn rows_with_missing_values_are_reported_and_skipped() {
        let text = format!(
            "{HEADER}\n1;0;0,1;0;0;0;0;0;20;1;2;3\n2;0;0,1;0;;0;0;0;20;1;2;3\n3;0;0,1;0;0;0;0;0;20;1;2\n"
        );
        let import = parse_ipa(&text, Path::new("a.csv")).unwrap();
        assert_eq!(import.set.len(), 1);
        assert_eq!(
            import.skipped,
            [
                SkippedRow {
                    line: 3,
                    column: "elbow_joint".into()
                },
                SkippedRow {
                    line: 4,
                    column: "measurement_z".into()
                },
            ]
        );
    }

    #[test]
    fn bad_files_name_the_problem() {
        let path = Path::new("ipa.csv");
        let bad = |text: &str| parse_ipa(text, path).unwrap_err().to_string();
        assert!(bad("").contains("empty"));
        assert!(bad("a,b,c\n1,2,3\n").contains("no `;`"));
        assert!(bad("a;b\n1;2\n").contains("missing column `shoulder_pan_joint`"));
        let text = format!("{HEADER}\n1;0;0,1;0;x;0;0;0;20;1;2;3\n");
        let error = bad(&text);
        assert!(
            error.contains("line 2, column `elbow_joint`: `x` is not a number"),
            "{error}"
        );
        let std_header = format!("{HEADER};measurement_std_x;measurement_std_y;measurement_std_z");
        for (std, expected) in [
            (
                "0;0,1;0,1",
                "measurement_std_x`: standard deviation 0 mm must be positive",
            ),
            ("0,1;-1;0,1", "measurement_std_y`: standard deviation -1 mm"),
        ] {
            let text = format!("{std_header}\r1;0;0,1;0;0;0;0;0;20;1;2;3;{std}\r");
            let error = bad(&text);
            assert!(
                error.contains(&format!("line 2, column `{expected}")),
                "{error}"
            );
        }
        let text = format!("{HEADER}\n1;0;0,1;0;0;0;0;0;20;1;2;3e300\n");
        assert!(
            bad(&text).contains("column `measurement_z`: 3e300 mm is beyond"),
            "{}",
            bad(&text)
        );
    }

    /// The real series, when the shared data is present.
    #[test]
    fn the_shared_series_import() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/ipa-ur10");
        let file = root.join("Series_D/measurements_iso_cubes.csv");
        if !file.exists() {
            eprintln!("skipped: {} is absent", file.display());
            return;
        }
        let import = read_ipa(&file).unwrap();
        assert_eq!(import.set.len() + import.skipped.len(), 632);
        assert!(import.set.has_std());
        assert!(
            import
                .set
                .measurements
                .iter()
                .all(|m| m.position.length() > 1.0)
        );
    }
}
