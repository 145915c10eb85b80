//! Robot description files (TOML): the same content as the built-ins, so a
//! built-in can be printed, edited and loaded back.
//!
//! ```toml
//! name = "Puma 560"
//! source = "where the numbers come from"
//!
//! [base]                 # optional; tool likewise
//! xyz = [0.0, 0.0, 0.0]  # m
//! rpy = [0.0, 0.0, 0.0]  # rad, fixed axes: R = Rz(yaw) Ry(pitch) Rx(roll)
//!
//! [[joint]]
//! name = "j1"
//! type = "revolute"      # or "prismatic"
//! dh = { d = 0.67183, a = 0.0, alpha = 1.5707963267948966 }
//! # or mdh = { a, alpha, d }, hayati = { d, a, alpha, beta },
//! # or origin = { xyz, rpy, axis }
//! offset = 0.0           # rad (m for prismatic)
//! direction = 1          # optional, +1 or -1
//! limits = [-2.79, 2.79] # rad (m)
//! mass_kg = 17.4         # optional, every joint or none: the link it moves
//! com = [-0.36, 0.006, 0.23]  # its centre of mass (m) in that link's frame
//!
//! [payload]              # optional: what the tool carries
//! mass_kg = 2.0
//! com = [0.0, 0.0, 0.05] # m, in the tool frame
//! ```

use std::path::Path;

use glam::{DAffine3, DMat3, DVec3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use crate::link::{Geometry, Joint, JointKind};
use crate::mass::{LinkMass, Masses, Payload};
use crate::robot::Robot;

/// A description that could not be read, with the place in the file.
#[derive(Debug, Error)]
pub enum DescriptionError {
    #[error("cannot read {path}: {reason}")]
    Io {
        path: String,
        reason: std::io::Error,
    },
    #[error("{path}: {message}")]
    Syntax { path: String, message: String },
    #[error("{path}, line {line} (joint {joint}): {message}")]
    Joint {
        path: String,
        line: usize,
        joint: usize,
        message: String,
    },
    #[error("{path}: {message}")]
    Robot { path: String, message: String },
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotFile {
    name: String,
    #[serde(default)]
    source: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    base: Option<FrameFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    tool: Option<FrameFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    payload: Option<PayloadFile>,
    joint: Vec<JointFile>,
}

#[derive(Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
struct PayloadFile {
    mass_kg: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    com: Option<Vec<f64>>,
}

#[derive(Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
struct FrameFile {
    xyz: Vec<f64>,
    rpy: Vec<f64>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointFile {
    name: String,
    #[serde(rename = "type")]
    kind: KindFile,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    dh: Option<DhFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mdh: Option<MdhFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    hayati: Option<HayatiFile>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    origin: Option<OriginFile>,
    offset: f64,
    #[serde(default = "plus_one")]
    direction: f64,
    limits: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mass_kg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    com: Option<Vec<f64>>,
}

fn plus_one() -> f64 {
    1.0
}

#[derive(Serialize, Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum KindFile {
    Revolute,
    Prismatic,
}

#[derive(Serialize, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct DhFile {
    d: f64,
    a: f64,
    alpha: f64,
}

#[derive(Serialize, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct MdhFile {
    a: f64,
    alpha: f64,
    d: f64,
}

#[derive(Serialize, Deserialize, Clone, Copy)]
#[serde(deny_unknown_fields)]
struct HayatiFile {
    d: f64,
    a: f64,
    alpha: f64,
    beta: f64,
}

#[derive(Serialize, Deserialize, Clone)]
#[serde(deny_unknown_fields)]
struct OriginFile {
    xyz: Vec<f64>,
    rpy: Vec<f64>,
    axis: Vec<f64>,
}

/// Rotation from fixed-axis roll, pitch, yaw: `Rz(yaw) Ry(pitch) Rx(roll)`.
pub fn rotation_from_rpy(rpy: [f64; 3]) -> DMat3 {
    DMat3::from_rotation_z(rpy[2]) * DMat3::from_rotation_y(rpy[1]) * DMat3::from_rotation_x(rpy[0])
}

/// Roll, pitch, yaw of a rotation (inverse of [`rotation_from_rpy`]; pitch in [-pi/2, pi/2]).
pub fn rpy_from_rotation(r: &DMat3) -> [f64; 3] {
    let pitch = (-r.x_axis.z).clamp(-1.0, 1.0).asin();
    if r.x_axis.z.abs() < 1.0 - 1e-12 {
        [
            r.y_axis.z.atan2(r.z_axis.z),
            pitch,
            r.x_axis.y.atan2(r.x_axis.x),
        ]
    } else {
        // Gimbal lock: roll and yaw share one rotation; put it all in yaw.
        [0.0, pitch, (-r.y_axis.x).atan2(r.y_axis.y)]
    }
}

/// `values` as exactly `N` numbers; `field` names them in the error.
fn exactly<const N: usize>(field: &str, values: &[f64]) -> Result<[f64; N], String> {
    <[f64; N]>::try_from(values)
        .map_err(|_| format!("`{field}` needs {N} numbers, found {}", values.len()))
}

fn frame_to_affine(which: &str, frame: &FrameFile) -> Result<DAffine3, String> {
    let xyz = exactly::<3>(&format!("{which}.xyz"), &frame.xyz)?;
    let rpy = exactly::<3>(&format!("{which}.rpy"), &frame.rpy)?;
    if let Some(v) = xyz.iter().chain(&rpy).find(|v| !v.is_finite()) {
        return Err(format!("{which} has {v}, not a finite number"));
    }
    Ok(DAffine3 {
        matrix3: rotation_from_rpy(rpy),
        translation: DVec3::from_array(xyz),
    })
}

fn affine_to_frame(t: &DAffine3) -> Option<FrameFile> {
    (*t != DAffine3::IDENTITY).then(|| FrameFile {
        xyz: t.translation.to_array().to_vec(),
        rpy: rpy_from_rotation(&t.matrix3).to_vec(),
    })
}

/// A TOML error on one line: the parser's message and where it points.
pub fn toml_message(text: &str, error: &toml::de::Error) -> String {
    let message = error.message().trim().to_string();
    match error.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!("line {line}, column {column}: {message}")
        }
        None => message,
    }
}

impl Robot {
    /// Read a description file.
    pub fn from_file(path: &Path) -> Result<Robot, DescriptionError> {
        let text = read_description(path)?;
        Robot::from_toml(&text, &path.display().to_string())
    }

    /// A built-in robot by name, or a description file by path: URDF when
    /// its name ends in `.urdf`, gpcal's TOML otherwise (what every `--robot`
    /// and `gpcal.Robot(...)` takes).
    pub fn load(spec: &str) -> Result<Robot, DescriptionError> {
        if let Some(robot) = crate::builtin(spec) {
            return Ok(robot);
        }
        let path = Path::new(spec);
        if !path.exists() {
            return Err(DescriptionError::Robot {
                path: spec.to_string(),
                message: format!(
                    "neither a built-in robot ({}) nor a description file",
                    crate::BUILTIN_NAMES.join(", ")
                ),
            });
        }
        let is_urdf = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"));
        if is_urdf {
            Robot::from_urdf_file(path, None)
        } else {
            Robot::from_file(path)
        }
    }

    /// Parse description text; `path` labels errors.
    pub fn from_toml(text: &str, path: &str) -> Result<Robot, DescriptionError> {
        let file: RobotFile = toml::from_str(text).map_err(|e| DescriptionError::Syntax {
            path: path.to_string(),
            message: toml_message(text, &e),
        })?;
        let joint_lines = joint_header_lines(text);
        if file.joint.is_empty() {
            return Err(DescriptionError::Robot {
                path: path.to_string(),
                message: "no [[joint]] tables".into(),
            });
        }
        let mut joints = Vec::with_capacity(file.joint.len());
        for (index, j) in file.joint.iter().enumerate() {
            let fail = |message: String| DescriptionError::Joint {
                path: path.to_string(),
                line: joint_lines.get(index).copied().unwrap_or(0),
                joint: index + 1,
                message,
            };
            joints.push(joint_from_file(j).map_err(fail)?);
        }
        let frame = |which: &str, f: &Option<FrameFile>| match f {
            Some(f) => frame_to_affine(which, f).map_err(|message| DescriptionError::Robot {
                path: path.to_string(),
                message,
            }),
            None => Ok(DAffine3::IDENTITY),
        };
        // A problem at joint j (1-based; 0: the file as a whole), with its line.
        let at_joint = |(joint, message): (usize, String)| match joint {
            0 => DescriptionError::Robot {
                path: path.to_string(),
                message,
            },
            j => DescriptionError::Joint {
                path: path.to_string(),
                line: joint_lines.get(j - 1).copied().unwrap_or(0),
                joint: j,
                message,
            },
        };
        let masses = masses_from_file(&file).map_err(at_joint)?;
        let robot = Robot {
            name: file.name.clone(),
            source: file.source.clone(),
            joints,
            base: frame("[base]", &file.base)?,
            tool: frame("[tool]", &file.tool)?,
            masses,
        };
        robot.check_description().map_err(at_joint)?;
        Ok(robot)
    }

    /// The description as TOML text ([`Robot::from_toml`] reads it back).
    pub fn to_toml(&self) -> String {
        let file = RobotFile {
            name: self.name.clone(),
            source: self.source.clone(),
            base: affine_to_frame(&self.base),
            tool: affine_to_frame(&self.tool),
            payload: self.masses.payload.map(|p| PayloadFile {
                mass_kg: p.mass_kg,
                com: Some(p.com_m.to_vec()),
            }),
            joint: self
                .joints
                .iter()
                .enumerate()
                .map(|(i, j)| {
                    let mut file = joint_to_file(j);
                    if let Some(link) = self.masses.links.as_ref().and_then(|l| l.get(i)) {
                        file.mass_kg = Some(link.mass_kg);
                        file.com = Some(link.com_m.to_vec());
                    }
                    file
                })
                .collect(),
        };
        toml::to_string(&file).expect("descriptions always serialise")
    }
}

/// The file's masses: every joint's or none, each mass with its centre of
/// mass, the payload with its own. Errors name the joint (1-based; 0: the file).
fn masses_from_file(file: &RobotFile) -> Result<Masses, (usize, String)> {
    let point = |c: &Option<Vec<f64>>, what: &str| -> Result<Option<[f64; 3]>, String> {
        match c {
            None => Ok(None),
            Some(v) if v.len() == 3 => Ok(Some([v[0], v[1], v[2]])),
            Some(v) => Err(format!("{what} has {} values, x, y, z wanted (m)", v.len())),
        }
    };
    let with_mass = file.joint.iter().filter(|j| j.mass_kg.is_some()).count();
    let links = if with_mass == 0 {
        if let Some(k) = file.joint.iter().position(|j| j.com.is_some()) {
            return Err((k + 1, "com without mass_kg".into()));
        }
        None
    } else {
        let mut links = Vec::with_capacity(file.joint.len());
        for (k, j) in file.joint.iter().enumerate() {
            let Some(mass_kg) = j.mass_kg else {
                return Err((
                    k + 1,
                    format!(
                        "no mass_kg, but {with_mass} other joint(s) have one: give every joint's link mass or none"
                    ),
                ));
            };
            let com_m = point(&j.com, "com")
                .map_err(|m| (k + 1, m))?
                .ok_or_else(|| {
                    (
                        k + 1,
                        "mass_kg without com (its centre of mass, m, in the link's frame)"
                            .to_string(),
                    )
                })?;
            links.push(LinkMass { mass_kg, com_m });
        }
        Some(links)
    };
    let payload = match &file.payload {
        None => None,
        Some(p) => Some(Payload {
            mass_kg: p.mass_kg,
            com_m: point(&p.com, "[payload] com")
                .map_err(|m| (0, m))?
                .ok_or_else(|| (0, "[payload] has a mass but no com (its centre of mass, m, in the tool frame)".to_string()))?,
        }),
    };
    let masses = Masses { links, payload };
    masses.check(file.joint.len()).map_err(|m| (0, m))?;
    Ok(masses)
}

/// Largest description file read: far beyond any robot, and a bound for a
/// device that never ends.
const DESCRIPTION_LIMIT: u64 = 64 << 20;

/// A description file's text, read with a bound on its size.
pub(crate) fn read_description(path: &Path) -> Result<String, DescriptionError> {
    use std::io::Read;
    let fail = |reason: std::io::Error| DescriptionError::Io {
        path: path.display().to_string(),
        reason,
    };
    let file = std::fs::File::open(path).map_err(fail)?;
    let mut bytes = Vec::new();
    file.take(DESCRIPTION_LIMIT + 1)
        .read_to_end(&mut bytes)
        .map_err(fail)?;
    if bytes.len() as u64 > DESCRIPTION_LIMIT {
        return Err(fail(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("larger than {DESCRIPTION_LIMIT} bytes, more than a description holds"),
        )));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        fail(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        ))
    })?;
    // Editors on some systems save a byte-order mark; TOML and XML readers refuse it.
    Ok(text
        .strip_prefix('\u{feff}')
        .map_or(text.clone(), str::to_string))
}

/// 1-based line of each `[[joint]]` header, in order.
fn joint_header_lines(text: &str) -> Vec<usize> {
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.trim() == "[[joint]]")
        .map(|(i, _)| i + 1)
        .collect()
}

fn joint_from_file(j: &JointFile) -> Result<Joint, String> {
    let given = [
        j.dh.is_some(),
        j.mdh.is_some(),
        j.hayati.is_some(),
        j.origin.is_some(),
    ]
    .iter()
    .filter(|g| **g)
    .count();
    if given != 1 {
        return Err(format!(
            "needs exactly one of `dh`, `mdh`, `hayati`, `origin` (found {given})"
        ));
    }
    let geometry = if let Some(DhFile { d, a, alpha }) = j.dh {
        Geometry::Dh { d, a, alpha }
    } else if let Some(MdhFile { a, alpha, d }) = j.mdh {
        Geometry::ModifiedDh { a, alpha, d }
    } else if let Some(HayatiFile { d, a, alpha, beta }) = j.hayati {
        Geometry::Hayati { d, a, alpha, beta }
    } else {
        let o = j.origin.as_ref().expect("counted above");
        let xyz = exactly::<3>("origin.xyz", &o.xyz)?;
        let rpy = exactly::<3>("origin.rpy", &o.rpy)?;
        let axis = DVec3::from_array(exactly::<3>("origin.axis", &o.axis)?);
        if !axis.is_finite() || axis.length() <= 1e-9 {
            return Err("`origin.axis` must be a non-zero vector".into());
        }
        if let Some(v) = xyz.iter().chain(&rpy).find(|v| !v.is_finite()) {
            return Err(format!("`origin` has {v}, not a finite number"));
        }
        Geometry::Origin {
            origin: DAffine3 {
                matrix3: rotation_from_rpy(rpy),
                translation: DVec3::from_array(xyz),
            },
            // A unit axis keeps its bits, so a written description reads back unchanged.
            axis: if (axis.length() - 1.0).abs() < 1e-12 {
                axis
            } else {
                axis.normalize()
            },
        }
    };
    let limits = exactly::<2>("limits", &j.limits)?;
    Ok(Joint {
        name: j.name.clone(),
        kind: match j.kind {
            KindFile::Revolute => JointKind::Revolute,
            KindFile::Prismatic => JointKind::Prismatic,
        },
        geometry,
        offset: j.offset,
        direction: j.direction,
        limits: (limits[0], limits[1]),
    })
}

fn joint_to_file(j: &Joint) -> JointFile {
    let mut file = JointFile {
        name: j.name.clone(),
        kind: match j.kind {
            JointKind::Revolute => KindFile::Revolute,
            JointKind::Prismatic => KindFile::Prismatic,
        },
        dh: None,
        mdh: None,
        hayati: None,
        origin: None,
        mass_kg: None,
        com: None,
        offset: j.offset,
        direction: j.direction,
        limits: vec![j.limits.0, j.limits.1],
    };
    match j.geometry {
        Geometry::Dh { d, a, alpha } => file.dh = Some(DhFile { d, a, alpha }),
        Geometry::ModifiedDh { a, alpha, d } => file.mdh = Some(MdhFile { a, alpha, d }),
        Geometry::Hayati { d, a, alpha, beta } => {
            file.hayati = Some(HayatiFile { d, a, alpha, beta })
        }
        Geometry::Origin { origin, axis } => {
            file.origin = Some(OriginFile {
                xyz: origin.translation.to_array().to_vec(),
                rpy: rpy_from_rotation(&origin.matrix3).to_vec(),
                axis: axis.to_array().to_vec(),
            })
        }
    }
    file
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::{BUILTIN_NAMES, builtin};

    #[test]
    fn builtins_round_trip_through_toml() {
        for name in BUILTIN_NAMES {
            let mut robot = builtin(name).unwrap();
            robot.tool = DAffine3::from_translation(DVec3::new(0.0, 0.01, 0.1))
                * DAffine3::from_rotation_x(0.2);
            let text = robot.to_toml();
            let back = Robot::from_toml(&text, "t.toml").unwrap();
            assert_eq!(back.joints, robot.joints, "{name}");
            assert!(back.tool.abs_diff_eq(robot.tool, 1e-15));
            assert_eq!(back.to_toml(), text);
        }
    }

    #[test]
    fn rpy_round_trips() {
        for rpy in [[0.1, -0.4, 2.0], [-3.0, 1.2, -0.5], [0.0, 0.0, 0.0]] {
            let back = rpy_from_rotation(&rotation_from_rpy(rpy));
            for k in 0..3 {
                assert!((back[k] - rpy[k]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn bad_descriptions_name_the_place() {
        let good = builtin("puma560").unwrap().to_toml();
        let msg = |text: &str| Robot::from_toml(text, "r.toml").unwrap_err().to_string();
        // Limits reversed on joint 2.
        let mut lines: Vec<String> = good.lines().map(String::from).collect();
        let headers: Vec<usize> = lines
            .iter()
            .enumerate()
            .filter(|(_, l)| *l == "[[joint]]")
            .map(|(i, _)| i)
            .collect();
        let limits_line = (headers[1]..headers[2])
            .find(|&i| lines[i].starts_with("limits"))
            .unwrap();
        lines[limits_line] = "limits = [1.0, -1.0]".into();
        let text = lines.join("\n");
        assert_eq!(
            msg(&text),
            format!(
                "r.toml, line {} (joint 2): `limits` reversed or empty: min 1 is not below max -1",
                headers[1] + 1
            )
        );
        // Non-finite number.
        let text = good.replacen("offset = 0.0", "offset = nan", 1);
        assert!(
            msg(&text).contains("(joint 1): `offset` is NaN, not a finite number"),
            "{}",
            msg(&text)
        );
        // Unknown and missing fields come with the parser's line and column.
        let text = good.replacen("offset = 0.0", "offset = 0.0\nspeed = 3", 1);
        assert!(
            msg(&text).contains("unknown field `speed`"),
            "{}",
            msg(&text)
        );
        assert!(msg(&text).contains("line"), "{}", msg(&text));
        let text = good.replacen("offset = 0.0\n", "", 1);
        assert!(
            msg(&text).contains("missing field `offset`"),
            "{}",
            msg(&text)
        );
        // Two geometries on one joint.
        let text = good.replacen(
            "[joint.dh]",
            "[joint.mdh]\na = 0.0\nalpha = 0.0\nd = 0.0\n\n[joint.dh]",
            1,
        );
        assert!(
            msg(&text).contains("needs exactly one of"),
            "{}",
            msg(&text)
        );
        assert!(msg("name = \"x\"\njoint = []\n").contains("no [[joint]] tables"));
        // Arrays of the wrong length are refused, never cut or padded.
        let text = good.replacen("limits = [", "limits = [0.5, ", 1);
        assert!(
            msg(&text).contains("(joint 1): `limits` needs 2 numbers, found 3"),
            "{}",
            msg(&text)
        );
        // Absurd sizes and bad directions, with the joint's line.
        let text = good.replacen("a = 0.0\n", "a = 1e300\n", 1);
        assert!(msg(&text).contains("beyond 1000 m"), "{}", msg(&text));
        let text = good.replacen("direction = 1.0", "direction = 0.5", 1);
        assert!(
            msg(&text).contains("(joint 1): `direction` must be 1 or -1, not 0.5"),
            "{}",
            msg(&text)
        );
        // Every message is one line.
        for text in [
            good.replacen("offset = 0.0", "offset = ", 1),
            "name = [".to_string(),
        ] {
            assert!(!msg(&text).contains('\n'), "{}", msg(&text));
            assert!(msg(&text).contains("line "), "{}", msg(&text));
        }
    }
}
