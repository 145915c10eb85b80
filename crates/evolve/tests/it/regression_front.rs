//! The regression front as a user reads it: every formula, evaluated as
//! written, gives the error reported beside it (its scaling is folded in),
//! and each selection rule picks the member it says.

use gpcal_evolve::regression::{
    Problem, ProblemSpec, RegressionSettings, RowSplit, Selection, fit,
};
use gpcal_vm::{Dataset, infix};

/// A noisy two-input problem: no formula is exact, so the front is long.
fn problem() -> Problem<f64> {
    let mut csv = String::from("a,b,y\n");
    for i in 0..300 {
        let a = (i as f64 * 0.37).sin() * 2.0;
        let b = (i as f64 * 0.11).cos();
        let noise = ((i * 7919) % 101) as f64 / 101.0 - 0.5;
        csv += &format!("{a},{b},{}\n", 1.5 * a * a - a * b + 3.0 + 0.3 * noise);
    }
    let table = gpcal_table::read_table_from::<f64, _>(csv.as_bytes(), "ab.csv".as_ref()).unwrap();
    let spec = ProblemSpec {
        target: "y".into(),
        split: RowSplit {
            holdout: Some(0.25),
            seed: 4,
            ..RowSplit::default()
        },
        ..ProblemSpec::default()
    };
    Problem::from_table(table, &spec).unwrap()
}

/// MSE of the formula text, parsed and run by the VM on `data`.
fn mse_as_printed(formula: &str, names: &[String], data: &Dataset<f64>, target: &[f64]) -> f64 {
    let program = infix::parse(formula, names)
        .unwrap()
        .validate(data.num_vars())
        .unwrap();
    let mut out = vec![0.0; data.rows()];
    program
        .evaluate(data, &mut out, &mut gpcal_vm::Scratch::new())
        .unwrap();
    out.iter()
        .zip(target)
        .map(|(p, t)| (p - t).powi(2))
        .sum::<f64>()
        / target.len() as f64
}

#[test]
fn front_formulas_compute_their_reported_errors() {
    let problem = problem();
    let mut settings = RegressionSettings {
        generations: 15,
        ..RegressionSettings::default()
    };
    settings.search.population = 300;
    settings.search.seed = 11;
    let config = settings.config(problem.inputs.len()).unwrap();
    let result = fit(
        &problem,
        &config,
        Selection::Accuracy,
        None,
        &mut |_| Ok(()),
    )
    .unwrap();
    assert!(result.front.len() >= 3, "front of {}", result.front.len());
    let (test_data, test_target) = problem.test.as_ref().unwrap();
    for entry in &result.front {
        let formula = entry.formula_text(&problem.inputs);
        let train = mse_as_printed(
            &formula,
            &problem.inputs,
            &problem.train,
            &problem.train_target,
        );
        let test = mse_as_printed(&formula, &problem.inputs, test_data, test_target);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1e-12);
        assert!(
            close(train, entry.mse_train),
            "{formula}: {train} vs {}",
            entry.mse_train
        );
        assert!(
            close(test, entry.mse_test.unwrap()),
            "{formula}: test {test}"
        );
        assert!(
            entry.formula.len() <= entry.length + 4,
            "the scaling adds at most four nodes: {formula}"
        );
    }
    // Accuracy picks the lowest training error; its scores are the model's.
    let lowest = result
        .front
        .iter()
        .map(|e| e.mse_train)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(result.front[result.chosen].mse_train, lowest);
    assert!((result.train_scores.rmse.powi(2) - lowest).abs() <= 1e-12 * lowest);

    // The same run under `best`: a member within 1.5x of the lowest error,
    // the highest scoring of those, and the model is that member.
    let best = fit(&problem, &config, Selection::Best, None, &mut |_| Ok(())).unwrap();
    assert_eq!(best.front, result.front, "the rule changes only the choice");
    let chosen = &best.front[best.chosen];
    assert!(chosen.mse_train <= 1.5 * lowest);
    for other in best.front.iter().filter(|e| e.mse_train <= 1.5 * lowest) {
        assert!(
            other.score <= chosen.score,
            "{} outscores the chosen",
            other.length
        );
    }
    assert_eq!(best.model, chosen.model);
    let scored = fit(&problem, &config, Selection::Score, None, &mut |_| Ok(())).unwrap();
    let top = scored
        .front
        .iter()
        .map(|e| e.score)
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(scored.front[scored.chosen].score, top);
}
