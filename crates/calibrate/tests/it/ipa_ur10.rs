//! Parametric and hybrid calibration of the real UR10 (IPA laser-tracker series), when
//! `../shared/data/ipa-ur10` is present; skipped (and says so) otherwise.

use std::path::{Path, PathBuf};

use gpcal_calibrate::evaluate::{Reality, RobotModel, accuracy};
use gpcal_calibrate::gp_fit::GpSettings;
use gpcal_calibrate::ipa::read_ipa;
use gpcal_calibrate::methods::{Method, fit_all};
use gpcal_calibrate::parametric::{ParametricOptions, calibrate};
use gpcal_calibrate::split::holdout;
use gpcal_kinematics::builtin;

fn series(name: &str) -> Option<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/ipa-ur10");
    let file = std::fs::read_dir(root.join(name)).ok()?.find_map(|e| {
        let path = e.ok()?.path();
        let name = path.file_name()?.to_str()?;
        name.starts_with("measurements_").then_some(path)
    })?;
    Some(file)
}

#[test]
fn parametric_ur10_reaches_the_published_accuracy() {
    let nominal = builtin("ur10").unwrap();
    for name in ["Series_D", "Series_A"] {
        let Some(file) = series(name) else {
            eprintln!("skipped: ../shared/data/ipa-ur10/{name} is absent");
            continue;
        };
        let set = read_ipa(&file).unwrap().set;
        // Series A's 11,910 poses give the same mean on every split (0.393 to
        // 0.400 mm over five): two splits tell; Series D's 632 vary more.
        let splits = if name == "Series_A" { 2 } else { 5 };
        let mut means = Vec::new();
        for seed in 1..=splits {
            let (fit, validation) = holdout(set.len(), 0.5, seed);
            let (fit, validation) = (set.select(&fit), set.select(&validation));
            let registered = calibrate(
                &nominal,
                &fit,
                &ParametricOptions {
                    geometry: false,
                    ..Default::default()
                },
            )
            .unwrap();
            let calibrated = calibrate(&nominal, &fit, &ParametricOptions::default()).unwrap();
            let reality = Reality::FirstOrder(&registered.robot);
            let before = accuracy(
                &RobotModel {
                    robot: &registered.robot,
                },
                &validation,
                &reality,
            );
            let after = accuracy(
                &RobotModel {
                    robot: &calibrated.robot,
                },
                &validation,
                &reality,
            );
            eprintln!(
                "{name} seed {seed}: nominal mean {:.3} rms {:.3} | parametric mean {:.3} rms {:.3} p95 {:.3} max {:.3} | comp {:.3} | fixed {:?} cond {:.0}",
                before.forward.mean,
                before.forward.rms,
                after.forward.mean,
                after.forward.rms,
                after.forward.p95,
                after.forward.max,
                after.compensation.mean,
                calibrated.fixed_names(),
                calibrated.identifiability.condition_number
            );
            means.push(after.forward.mean);
        }
        let mean = means.iter().sum::<f64>() / means.len() as f64;
        eprintln!("{name}: parametric validation mean over {splits} splits {mean:.3} mm");
        assert!(mean <= 0.45, "{name}: {mean}");
    }
}

/// The hybrid (geometry with a joint error model, then evolved per-joint
/// corrections) against parametric calibration on the real UR10's Series D,
/// a random 50/50 split, default settings. On every one of
/// `benches/ur10_ipa.sh`'s five splits the hybrid leaves about half of
/// parametric's error, so one split asserts the gain (not the evolution's
/// last digits) at a fifth of the cost.
#[test]
fn hybrid_ur10_beats_parametric_on_held_out_poses() {
    let nominal = builtin("ur10").unwrap();
    let Some(file) = series("Series_D") else {
        eprintln!("skipped: ../shared/data/ipa-ur10/Series_D is absent");
        return;
    };
    let set = read_ipa(&file).unwrap().set;
    let (mut parametric, mut hybrid) = (0.0, 0.0);
    const SPLITS: u64 = 1;
    for seed in 1..=SPLITS {
        let (fit, validation) = holdout(set.len(), 0.5, seed);
        let (fit, validation) = (set.select(&fit), set.select(&validation));
        let fitted = fit_all(
            &[Method::Parametric, Method::Hybrid],
            &nominal,
            &fit,
            &ParametricOptions::default(),
            &GpSettings::default(),
        )
        .unwrap();
        let reality = Reality::FirstOrder(&fitted[0].calibration.registered);
        let score = |k: usize| accuracy(fitted[k].model().as_ref(), &validation, &reality);
        let (p, h) = (score(0), score(1));
        eprintln!(
            "Series_D seed {seed}: parametric mean {:.3} | hybrid mean {:.3} comp {:.3}",
            p.forward.mean, h.forward.mean, h.compensation.mean
        );
        parametric += p.forward.mean / SPLITS as f64;
        hybrid += h.forward.mean / SPLITS as f64;
    }
    eprintln!(
        "Series_D over {SPLITS} splits: parametric {parametric:.3} mm, hybrid {hybrid:.3} mm"
    );
    assert!(
        hybrid <= 0.8 * parametric,
        "parametric {parametric}, hybrid {hybrid}"
    );
}
