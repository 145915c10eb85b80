//! One joint and the link it moves: geometry conventions and their transforms.

use glam::{DAffine3, DMat3, DVec3};

use crate::trig::{sin_cos, twist_sin_cos};

/// Whether a joint rotates or slides.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Prismatic,
}

/// How a link's geometry is described. Each yields the transform from the
/// previous frame to this joint's frame, given the joint's motion variable.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Geometry {
    /// Standard Denavit-Hartenberg: `Rz(theta) Tz(d) Tx(a) Rx(alpha)`.
    Dh { d: f64, a: f64, alpha: f64 },
    /// Modified DH (Craig): `Rx(alpha) Tx(a) Rz(theta) Tz(d)`.
    ModifiedDh { a: f64, alpha: f64, d: f64 },
    /// Standard DH followed by Hayati's `Ry(beta)`: `Rz(theta) Tz(d) Tx(a) Rx(alpha) Ry(beta)`.
    /// For nearly parallel consecutive axes, where DH's `d` blows up; keep `d` near 0 there.
    Hayati {
        d: f64,
        a: f64,
        alpha: f64,
        beta: f64,
    },
    /// A fixed origin transform followed by motion about (or along) a unit axis,
    /// as URDF describes joints.
    Origin { origin: DAffine3, axis: DVec3 },
}

/// A joint with its link geometry.
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    pub name: String,
    pub kind: JointKind,
    pub geometry: Geometry,
    /// Added to the (direction-scaled) joint value: the home offset.
    pub offset: f64,
    /// +1 or -1: the controller's sign convention relative to the model.
    pub direction: f64,
    /// Joint limits in controller units (rad or m): `(min, max)`.
    pub limits: (f64, f64),
}

impl Joint {
    /// A revolute standard-DH joint with direction +1.
    pub fn revolute_dh(
        name: &str,
        d: f64,
        a: f64,
        alpha: f64,
        offset: f64,
        limits: (f64, f64),
    ) -> Joint {
        Joint {
            name: name.to_string(),
            kind: JointKind::Revolute,
            geometry: Geometry::Dh { d, a, alpha },
            offset,
            direction: 1.0,
            limits,
        }
    }

    /// The model's motion variable (angle or displacement) for controller value `q`.
    #[inline]
    pub fn motion(&self, q: f64) -> f64 {
        self.direction * q + self.offset
    }

    /// Transform from the previous frame to this joint's frame at controller value `q`.
    #[inline]
    pub fn transform(&self, q: f64) -> DAffine3 {
        let m = self.motion(q);
        let (theta, extra_d) = match self.kind {
            JointKind::Revolute => (m, 0.0),
            JointKind::Prismatic => (0.0, m),
        };
        match self.geometry {
            Geometry::Dh { d, a, alpha } => dh(theta, d + extra_d, a, alpha),
            Geometry::Hayati { d, a, alpha, beta } => {
                dh(theta, d + extra_d, a, alpha) * DAffine3::from_rotation_y(beta)
            }
            Geometry::ModifiedDh { a, alpha, d } => modified_dh(theta, d + extra_d, a, alpha),
            Geometry::Origin { origin, axis } => {
                origin
                    * match self.kind {
                        JointKind::Revolute => DAffine3::from_axis_angle(axis, m),
                        JointKind::Prismatic => DAffine3::from_translation(axis * m),
                    }
            }
        }
    }

    /// `t * self.transform(q)`, fused for standard DH (the common case in fk):
    /// about 30 flops instead of a general 3x4 product. Always inlined: returned
    /// through memory, the 96-byte pose stalls on store forwarding.
    #[inline(always)]
    pub fn then(&self, t: &DAffine3, q: f64) -> DAffine3 {
        self.then_with(t, q, sin_cos(self.motion(q)))
    }

    /// [`then`](Self::then) given `(sin, cos)` of this joint's motion angle,
    /// computed ahead (fk computes every joint's first, independently).
    #[inline(always)]
    pub(crate) fn then_with(&self, t: &DAffine3, q: f64, (st, ct): (f64, f64)) -> DAffine3 {
        match (self.kind, self.geometry) {
            (JointKind::Revolute, Geometry::Dh { d, a, alpha }) => {
                let (sa, ca) = twist_sin_cos(alpha);
                let (tx, ty, tz) = (t.matrix3.x_axis, t.matrix3.y_axis, t.matrix3.z_axis);
                let u = tx * ct + ty * st;
                let v = ty * ct - tx * st;
                DAffine3 {
                    matrix3: DMat3::from_cols(u, v * ca + tz * sa, tz * ca - v * sa),
                    translation: t.translation + u * a + tz * d,
                }
            }
            _ => *t * self.transform(q),
        }
    }

    /// `(before, axis, after)` with `transform(q) = before * motion(axis, m) * after`,
    /// where `motion` turns about (or slides along) the unit `axis` by the motion
    /// variable `m`: every convention in one form, for exporters.
    pub fn motion_split(&self) -> (DAffine3, DVec3, DAffine3) {
        let tz = |d: f64| DAffine3::from_translation(DVec3::new(0.0, 0.0, d));
        let tx = |a: f64| DAffine3::from_translation(DVec3::new(a, 0.0, 0.0));
        match self.geometry {
            Geometry::Dh { d, a, alpha } => (
                DAffine3::IDENTITY,
                DVec3::Z,
                tz(d) * tx(a) * DAffine3::from_rotation_x(alpha),
            ),
            Geometry::Hayati { d, a, alpha, beta } => (
                DAffine3::IDENTITY,
                DVec3::Z,
                tz(d) * tx(a) * DAffine3::from_rotation_x(alpha) * DAffine3::from_rotation_y(beta),
            ),
            Geometry::ModifiedDh { a, alpha, d } => {
                (DAffine3::from_rotation_x(alpha) * tx(a), DVec3::Z, tz(d))
            }
            Geometry::Origin { origin, axis } => (origin, axis, DAffine3::IDENTITY),
        }
    }

    /// The joint's motion axis in world coordinates, as `(point on axis, unit direction)`,
    /// given the world frames before (`previous`) and after (`this`) the joint.
    #[inline]
    pub fn world_axis(&self, previous: &DAffine3, this: &DAffine3) -> (DVec3, DVec3) {
        match self.geometry {
            // Motion comes first: the axis is the previous frame's z.
            Geometry::Dh { .. } | Geometry::Hayati { .. } => {
                (previous.translation, previous.matrix3.z_axis)
            }
            // Motion comes last (Tz(d) slides along it): the axis is this frame's z.
            Geometry::ModifiedDh { .. } => (this.translation, this.matrix3.z_axis),
            Geometry::Origin { origin, axis } => {
                let at = *previous * origin;
                (at.translation, at.matrix3 * axis)
            }
        }
    }
}

/// `Rz(theta) Tz(d) Tx(a) Rx(alpha)` in closed form.
#[inline]
fn dh(theta: f64, d: f64, a: f64, alpha: f64) -> DAffine3 {
    dh_with(sin_cos(theta), d, a, alpha)
}

/// [`dh`] given `(sin, cos)` of the joint angle (closed-form IK has them already).
#[inline]
pub(crate) fn dh_with((st, ct): (f64, f64), d: f64, a: f64, alpha: f64) -> DAffine3 {
    let (sa, ca) = twist_sin_cos(alpha);
    DAffine3 {
        matrix3: DMat3::from_cols(
            DVec3::new(ct, st, 0.0),
            DVec3::new(-st * ca, ct * ca, sa),
            DVec3::new(st * sa, -ct * sa, ca),
        ),
        translation: DVec3::new(a * ct, a * st, d),
    }
}

/// `Rx(alpha) Tx(a) Rz(theta) Tz(d)` in closed form.
#[inline]
fn modified_dh(theta: f64, d: f64, a: f64, alpha: f64) -> DAffine3 {
    let (st, ct) = sin_cos(theta);
    let (sa, ca) = twist_sin_cos(alpha);
    DAffine3 {
        matrix3: DMat3::from_cols(
            DVec3::new(ct, st * ca, st * sa),
            DVec3::new(-st, ct * ca, ct * sa),
            DVec3::new(0.0, -sa, ca),
        ),
        translation: DVec3::new(a, -d * sa, d * ca),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: &DAffine3, b: &DAffine3) -> bool {
        a.abs_diff_eq(*b, 1e-14)
    }

    #[test]
    fn closed_forms_equal_their_elementary_products() {
        let (theta, d, a, alpha, beta) = (0.7, 0.2, -0.35, 1.1, 0.03);
        let rz = DAffine3::from_rotation_z(theta);
        let tz = DAffine3::from_translation(DVec3::Z * d);
        let tx = DAffine3::from_translation(DVec3::X * a);
        let rx = DAffine3::from_rotation_x(alpha);
        assert!(close(&dh(theta, d, a, alpha), &(rz * tz * tx * rx)));
        assert!(close(
            &modified_dh(theta, d, a, alpha),
            &(rx * tx * rz * tz)
        ));
        let hayati = Joint {
            name: "j".into(),
            kind: JointKind::Revolute,
            geometry: Geometry::Hayati { d, a, alpha, beta },
            offset: 0.0,
            direction: 1.0,
            limits: (-3.0, 3.0),
        };
        assert!(close(
            &hayati.transform(theta),
            &(rz * tz * tx * rx * DAffine3::from_rotation_y(beta))
        ));
    }

    #[test]
    fn direction_and_offset_enter_the_motion() {
        let mut j = Joint::revolute_dh("j", 0.0, 1.0, 0.0, 0.5, (-3.0, 3.0));
        j.direction = -1.0;
        assert!(close(&j.transform(0.2), &dh(0.3, 0.0, 1.0, 0.0)));
    }
}
