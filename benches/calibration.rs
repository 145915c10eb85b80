//! Parametric calibration of 1,000 poses (registration, identifiability
//! analysis and Levenberg-Marquardt), the figure the README quotes.

use criterion::{Criterion, criterion_group, criterion_main};
use gpcal_calibrate::parametric::{ParametricOptions, calibrate};
use gpcal_calibrate::simulate::{ErrorKinds, SimulationOptions, Simulator, sample_joints, stream};
use gpcal_kinematics::builtin;

fn parametric(c: &mut Criterion) {
    let mut group = c.benchmark_group("calibration");
    group.sample_size(10);
    for (name, errors) in [("puma560", "geometric"), ("ur10", "all")] {
        let nominal = builtin(name).unwrap();
        let options = SimulationOptions {
            errors: ErrorKinds::parse(errors).unwrap(),
            ..SimulationOptions::default()
        };
        let twin = Simulator::new(&nominal, &options);
        let joints = sample_joints(&nominal, 1000, &mut stream(1, 1)).unwrap();
        let set = twin.measure(&joints, &vec![20.0; joints.len()], 1).unwrap();
        group.bench_function(format!("parametric_1000_poses/{name}_{errors}"), |b| {
            b.iter(|| calibrate(&nominal, &set, &ParametricOptions::default()).unwrap())
        });
    }
    group.finish();
}

criterion_group!(benches, parametric);
criterion_main!(benches);
