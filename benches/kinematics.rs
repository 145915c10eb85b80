//! Forward kinematics, the closed-form solution set and numeric IK, per call.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use gpcal_kinematics::ik::numeric;
use gpcal_kinematics::{Geometry, builtin};

fn kinematics(c: &mut Criterion) {
    let q = [0.3, 0.7, -0.9, 0.4, -1.1, 0.6];
    for name in ["puma560", "ur10"] {
        let robot = builtin(name).unwrap();
        let target = robot.fk(&q).unwrap();
        c.bench_function(&format!("kinematics/fk/{name}"), |b| {
            b.iter(|| robot.fk(black_box(&q)).unwrap())
        });
        c.bench_function(&format!("kinematics/jacobian/{name}"), |b| {
            b.iter(|| robot.jacobian(black_box(&q)).unwrap())
        });
        c.bench_function(&format!("kinematics/ik_all/{name}"), |b| {
            b.iter(|| robot.ik_all(black_box(&target)).unwrap())
        });

        // A calibrated (perturbed) model: numeric IK to 1e-10 m from the nominal solution.
        let mut perturbed = robot.clone();
        for (i, joint) in perturbed.joints.iter_mut().enumerate() {
            if let Geometry::Dh { d, a, .. } = &mut joint.geometry {
                *d += 4e-4 * (i as f64 - 2.5);
                *a += 3e-4;
            }
        }
        let target = perturbed.fk(&q).unwrap();
        let seed = robot.ik(&target, &q).unwrap().q;
        let options = numeric::Options::default();
        c.bench_function(&format!("kinematics/numeric_ik/{name}"), |b| {
            b.iter(|| numeric::solve(&perturbed, black_box(&target), &seed, &options).unwrap())
        });
    }
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
