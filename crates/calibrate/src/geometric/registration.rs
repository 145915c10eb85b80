//! Where the robot stands in the measurement frame, and where the marker sits
//! on the flange: closed-form first guesses for the least-squares fit.

use glam::{DAffine3, DMat3, DVec3};
use gpcal_kinematics::Robot;
use nalgebra::Matrix3;

use crate::error::CalibrateError;
use crate::measurement::MeasurementSet;

/// The rigid transform `T` minimising `sum |T from_i - to_i|^2` (Kabsch/Horn: SVD
/// of the cross-covariance, with the sign fix that keeps it a rotation).
pub fn kabsch(from: &[DVec3], to: &[DVec3]) -> DAffine3 {
    let n = from.len().min(to.len()).max(1) as f64;
    let centre_from = from.iter().copied().sum::<DVec3>() / n;
    let centre_to = to.iter().copied().sum::<DVec3>() / n;
    let mut h = Matrix3::<f64>::zeros();
    for (a, b) in from.iter().zip(to) {
        let (a, b) = (*a - centre_from, *b - centre_to);
        for r in 0..3 {
            for c in 0..3 {
                h[(r, c)] += a[r] * b[c];
            }
        }
    }
    // Bounded: absurd inputs (already refused when read) must not spin forever.
    let svd = h.try_svd(true, true, crate::SVD_EPSILON, crate::SVD_ITERATIONS);
    let Some((Some(u), Some(v_t))) = svd.map(|s| (s.u, s.v_t)) else {
        return DAffine3::from_translation(centre_to - centre_from);
    };
    let v = v_t.transpose();
    let d = (v * u.transpose()).determinant().signum();
    let fix = Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, d));
    let r = v * fix * u.transpose();
    let rotation = DMat3::from_cols_array(&[
        r[(0, 0)],
        r[(1, 0)],
        r[(2, 0)],
        r[(0, 1)],
        r[(1, 1)],
        r[(2, 1)],
        r[(0, 2)],
        r[(1, 2)],
        r[(2, 2)],
    ]);
    DAffine3 {
        matrix3: rotation,
        translation: centre_to - rotation * centre_from,
    }
}

/// Base (measurement frame <- robot base) and each marker's position on the
/// flange, from the nominal chain: alternately the best rigid fit of the
/// predicted marker positions to the measured ones, and the marker offsets
/// that best explain the measurements given that fit (linear least squares,
/// each marker from its own poses). `tool_guess` (flange frame, m) starts
/// every marker.
pub fn register(
    robot: &Robot,
    set: &MeasurementSet,
    tool_guess: DVec3,
) -> Result<(DAffine3, Vec<DVec3>), CalibrateError> {
    if set.len() < 3 {
        return Err(CalibrateError::Measurements(format!(
            "registration needs at least 3 poses, got {}",
            set.len()
        )));
    }
    let markers = set.marker_count();
    let mut count = vec![0usize; markers];
    for m in &set.measurements {
        count[m.marker] += 1;
    }
    if let Some(k) = count.iter().position(|&c| c == 0) {
        return Err(CalibrateError::Measurements(format!(
            "marker `{}` has no pose",
            set.marker_name(k)
        )));
    }
    let mut chain = robot.clone();
    chain.base = DAffine3::IDENTITY;
    chain.tool = DAffine3::IDENTITY;
    let flanges: Vec<DAffine3> = set
        .measurements
        .iter()
        .map(|m| chain.fk(&m.q))
        .collect::<Result<_, _>>()?;
    let measured: Vec<DVec3> = set.measurements.iter().map(|m| m.position).collect();
    let marker_of: Vec<usize> = set.measurements.iter().map(|m| m.marker).collect();
    let mut tools = vec![tool_guess; markers];
    let mut base = DAffine3::IDENTITY;
    for _ in 0..200 {
        let predicted: Vec<DVec3> = flanges
            .iter()
            .zip(&marker_of)
            .map(|(f, &k)| f.transform_point3(tools[k]))
            .collect();
        base = kabsch(&predicted, &measured);
        // measured = R_b (R_f t + p_f) + p_b  =>  t = mean of (R_b R_f)ᵀ (measured - R_b p_f - p_b).
        let mut sums = vec![DVec3::ZERO; markers];
        for ((f, p), &k) in flanges.iter().zip(&measured).zip(&marker_of) {
            let rotation = base.matrix3 * f.matrix3;
            sums[k] += rotation.transpose() * (*p - base.transform_point3(f.translation));
        }
        let mut change = 0.0f64;
        for k in 0..markers {
            let next = sums[k] / count[k] as f64;
            change = change.max((next - tools[k]).length());
            tools[k] = next;
        }
        if change < 1e-12 {
            break;
        }
    }
    Ok((base, tools))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::measurement::Measurement;
    use gpcal_kinematics::builtin;

    #[test]
    fn kabsch_recovers_a_rigid_motion() {
        let truth = DAffine3 {
            matrix3: DMat3::from_euler(glam::EulerRot::ZYX, 2.0, -0.4, 0.3),
            translation: DVec3::new(1.0, -2.0, 0.5),
        };
        let from: Vec<DVec3> = (0..10)
            .map(|i| DVec3::new(i as f64, (i * i) as f64 * 0.1, (i as f64).sin()))
            .collect();
        let to: Vec<DVec3> = from.iter().map(|p| truth.transform_point3(*p)).collect();
        let found = kabsch(&from, &to);
        assert!(found.abs_diff_eq(truth, 1e-12));
    }

    #[test]
    fn register_finds_base_and_marker_from_nothing() {
        let robot = builtin("irb140").unwrap();
        let base = DAffine3 {
            matrix3: DMat3::from_rotation_z(2.5),
            translation: DVec3::new(2.0, 1.5, -0.3),
        };
        let marker = DVec3::new(0.02, -0.03, 0.15);
        let set = MeasurementSet {
            extra_names: vec![],
            unreadable: Vec::new(),
            markers: Vec::new(),
            measurements: (0..30)
                .map(|i| {
                    let t = i as f64;
                    let q = vec![
                        (t * 0.7).sin(),
                        0.3 * (t * 1.3).cos(),
                        0.4 * (t * 0.9).sin(),
                        (t * 2.1).sin(),
                        0.8 * (t * 1.7).cos(),
                        (t * 0.5).sin() * 2.0,
                    ];
                    let p = base.transform_point3(robot.fk(&q).unwrap().transform_point3(marker));
                    Measurement {
                        q,
                        position: p,
                        orientation: None,
                        position_std: None,
                        extra: vec![],
                        marker: 0,
                        marker_offset: glam::DAffine3::IDENTITY,
                    }
                })
                .collect(),
        };
        let (found_base, found_markers) = register(&robot, &set, DVec3::ZERO).unwrap();
        assert!(
            (found_markers[0] - marker).length() < 1e-9,
            "{found_markers:?}"
        );
        assert!(found_base.abs_diff_eq(base, 1e-9));

        // Two markers, each pose measured with one of them: both found.
        let second = DVec3::new(0.08, 0.01, 0.05);
        let mut two = set.clone();
        two.markers = vec!["a".into(), "b".into()];
        for (i, m) in two.measurements.iter_mut().enumerate() {
            if i % 2 == 1 {
                m.marker = 1;
                m.position =
                    base.transform_point3(robot.fk(&m.q).unwrap().transform_point3(second));
            }
        }
        let (found_base, found) = register(&robot, &two, DVec3::ZERO).unwrap();
        assert!((found[0] - marker).length() < 1e-9 && (found[1] - second).length() < 1e-9);
        assert!(found_base.abs_diff_eq(base, 1e-9));
    }
}
