//! How far a pose is from a singularity, for choosing measurement poses.

use gpcal_kinematics::Robot;

/// Smallest singular value of the 6 x n geometric Jacobian with its linear rows
/// divided by the robot's reach, so lengths and angles weigh alike. 0 at a
/// singularity; about 1 in well-conditioned poses.
pub fn conditioning(robot: &Robot, q: &[f64]) -> f64 {
    let Ok(jacobian) = robot.jacobian(q) else {
        return 0.0;
    };
    let reach = reach(robot).max(1e-3);
    let n = jacobian.columns.len();
    if n == 0 {
        return 0.0;
    }
    let matrix = nalgebra::DMatrix::from_fn(6, n, |row, column| {
        let v = jacobian.columns[column][row];
        if row < 3 { v / reach } else { v }
    });
    let singular = matrix.singular_values();
    if n < 6 {
        return singular.iter().copied().fold(f64::INFINITY, f64::min);
    }
    singular.min()
}

/// Sum of the link lengths: a scale for the workspace.
pub fn reach(robot: &Robot) -> f64 {
    use gpcal_kinematics::Geometry;
    robot
        .joints
        .iter()
        .map(|j| match j.geometry {
            Geometry::Dh { d, a, .. }
            | Geometry::Hayati { d, a, .. }
            | Geometry::ModifiedDh { a, d, .. } => a.abs() + d.abs(),
            Geometry::Origin { origin, .. } => origin.translation.length(),
        })
        .sum::<f64>()
        + robot.tool.translation.length()
}

/// Smallest scaled singular value a sampled pose must keep (away from
/// singularities), and a pose an inverse layer fits on.
pub const MIN_CONDITIONING: f64 = 0.05;
