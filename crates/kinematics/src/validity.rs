//! What every robot description must satisfy, whichever file it came from:
//! finite numbers of a plausible size, ordered limits, unit axes, ±1
//! directions. TOML and URDF loading both end here, so both refuse the same.

use glam::DAffine3;

use crate::link::{Geometry, Joint, JointKind};
use crate::robot::Robot;

/// Largest length a description may hold (m): no arm, gantry or tool is a
/// kilometre long, and values beyond are unit errors that overflow downstream.
pub const MAX_LENGTH_M: f64 = 1000.0;
/// Largest angle a description may hold (rad): beyond, sin and cos lose every digit.
pub const MAX_ANGLE_RAD: f64 = 1000.0;
/// Most joints a chain may have.
pub const MAX_JOINTS: usize = 64;

/// A number as a message shows it: plain when ordinary, in exponent form when
/// huge or tiny (`1e300`, not three hundred digits).
pub fn shown_number(v: f64) -> String {
    let m = v.abs();
    if m != 0.0 && m.is_finite() && !(1e-4..1e9).contains(&m) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn length(field: &str, v: f64) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("`{field}` is {v}, not a finite number"));
    }
    if v.abs() > MAX_LENGTH_M {
        return Err(format!(
            "`{field}` is {} m, beyond {MAX_LENGTH_M} m (a unit error?)",
            shown_number(v)
        ));
    }
    Ok(())
}

fn angle(field: &str, v: f64) -> Result<(), String> {
    if !v.is_finite() {
        return Err(format!("`{field}` is {v}, not a finite number"));
    }
    if v.abs() > MAX_ANGLE_RAD {
        return Err(format!(
            "`{field}` is {} rad, beyond {MAX_ANGLE_RAD} rad",
            shown_number(v)
        ));
    }
    Ok(())
}

/// A joint value: an angle for revolute joints, a length for prismatic ones.
fn joint_value(kind: JointKind, field: &str, v: f64) -> Result<(), String> {
    match kind {
        JointKind::Revolute => angle(field, v),
        JointKind::Prismatic => length(field, v),
    }
}

/// A frame's translation and rotation (`what` names it: `[base]`, `origin`).
pub fn check_frame(what: &str, t: &DAffine3) -> Result<(), String> {
    for (axis, v) in ["x", "y", "z"].iter().zip(t.translation.to_array()) {
        length(&format!("{what}.xyz ({axis})"), v)?;
    }
    let r = t.matrix3;
    let orthonormal = (r.transpose() * r).abs_diff_eq(glam::DMat3::IDENTITY, 1e-6)
        && (r.determinant() - 1.0).abs() < 1e-6;
    if !orthonormal {
        return Err(format!("{what}'s rotation is not a rotation"));
    }
    Ok(())
}

/// One joint's geometry, offset, direction and limits.
pub fn check_joint(j: &Joint) -> Result<(), String> {
    match j.geometry {
        Geometry::Dh { d, a, alpha } => {
            length("dh.d", d)?;
            length("dh.a", a)?;
            angle("dh.alpha", alpha)?;
        }
        Geometry::ModifiedDh { a, alpha, d } => {
            length("mdh.a", a)?;
            angle("mdh.alpha", alpha)?;
            length("mdh.d", d)?;
        }
        Geometry::Hayati { d, a, alpha, beta } => {
            length("hayati.d", d)?;
            length("hayati.a", a)?;
            angle("hayati.alpha", alpha)?;
            angle("hayati.beta", beta)?;
        }
        Geometry::Origin { origin, axis } => {
            check_frame("origin", &origin)?;
            if !axis.is_finite() || (axis.length() - 1.0).abs() > 1e-9 {
                return Err(format!("`axis` {axis} is not a unit direction"));
            }
        }
    }
    joint_value(j.kind, "offset", j.offset)?;
    if j.direction != 1.0 && j.direction != -1.0 {
        return Err(format!("`direction` must be 1 or -1, not {}", j.direction));
    }
    joint_value(j.kind, "limits", j.limits.0)?;
    joint_value(j.kind, "limits", j.limits.1)?;
    if j.limits.0 >= j.limits.1 {
        return Err(format!(
            "`limits` reversed or empty: min {} is not below max {}",
            j.limits.0, j.limits.1
        ));
    }
    Ok(())
}

impl Robot {
    /// Whether the description is usable; else the joint (1-based, 0 for the
    /// base, tool or chain) and what is wrong.
    pub fn check_description(&self) -> Result<(), (usize, String)> {
        if self.joints.is_empty() {
            return Err((0, "no joints".into()));
        }
        if self.joints.len() > MAX_JOINTS {
            return Err((
                0,
                format!(
                    "{} joints; at most {MAX_JOINTS} are supported",
                    self.joints.len()
                ),
            ));
        }
        check_frame("[base]", &self.base).map_err(|m| (0, m))?;
        check_frame("[tool]", &self.tool).map_err(|m| (0, m))?;
        for (i, j) in self.joints.iter().enumerate() {
            check_joint(j).map_err(|m| (i + 1, m))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::{BUILTIN_NAMES, builtin};

    #[test]
    fn builtins_pass_and_absurd_values_do_not() {
        for name in BUILTIN_NAMES {
            builtin(name).unwrap().check_description().unwrap();
        }
        let mut robot = builtin("puma560").unwrap();
        robot.joints[1].geometry = Geometry::Dh {
            d: 0.0,
            a: 1e300,
            alpha: 0.0,
        };
        let (joint, message) = robot.check_description().unwrap_err();
        assert_eq!(joint, 2);
        assert!(
            message.contains("`dh.a` is 1e300 m, beyond 1000 m"),
            "{message}"
        );
        let mut robot = builtin("puma560").unwrap();
        robot.tool.translation.y = f64::NAN;
        assert!(
            robot
                .check_description()
                .unwrap_err()
                .1
                .contains("[tool].xyz (y)")
        );
    }
}
