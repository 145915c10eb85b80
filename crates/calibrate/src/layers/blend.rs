//! The mean of several evolved models as one program over the same inputs.

use gpcal_evolve::model::Model;
use gpcal_vm::{Instr, Op, Program};

/// `(m_1 + ... + m_k) / k`, each with its scaling, as one unscaled model.
pub fn mean_of(models: &[&Model]) -> Model {
    let share = 1.0 / models.len().max(1) as f64;
    let mut code: Vec<Instr> = Vec::new();
    let mut constants: Vec<f64> = Vec::new();
    let mut intercept = 0.0;
    let mut terms = 0;
    for model in models {
        let (slope, b) = model.scaling;
        intercept += share * b;
        if slope == 0.0 {
            continue;
        }
        let shift = constants.len() as u16;
        code.extend(model.program.code.iter().map(|&instr| match instr.op {
            Op::Const => Instr::constant(instr.arg + shift),
            Op::Weighted => Instr::weighted(instr.arg, instr.weight + shift),
            _ => instr,
        }));
        constants.extend(&model.program.constants);
        code.push(Instr::constant(constants.len() as u16));
        constants.push(share * slope);
        code.push(Instr::function(Op::Mul));
        if terms > 0 {
            code.push(Instr::function(Op::Add));
        }
        terms += 1;
    }
    code.push(Instr::constant(constants.len() as u16));
    constants.push(intercept);
    if terms > 0 {
        code.push(Instr::function(Op::Add));
    }
    Model {
        program: Program::new(code, constants),
        scaling: (1.0, 0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gpcal_vm::Dataset;

    #[test]
    fn the_mean_program_predicts_the_mean_of_its_parts() {
        let x = vec![-1.5, 0.0, 0.3, 2.0];
        let y = vec![0.5, -2.0, 1.0, 4.0];
        let data = Dataset::from_columns(vec!["x".into(), "y".into()], vec![x, y]).unwrap();
        // 0.5 * (x * y + 3) - 1, a weighted leaf 2 * y scaled by -1, and a
        // part that beat nothing (slope zero, intercept only).
        let a = Model {
            program: Program::new(
                vec![
                    Instr::var(0),
                    Instr::var(1),
                    Instr::function(Op::Mul),
                    Instr::constant(0),
                    Instr::function(Op::Add),
                ],
                vec![3.0],
            ),
            scaling: (0.5, -1.0),
        };
        let b = Model {
            program: Program::new(
                vec![Instr::weighted(1, 0), Instr::function(Op::Sin)],
                vec![2.0],
            ),
            scaling: (-1.0, 0.25),
        };
        let c = Model {
            program: Program::new(vec![Instr::var(0)], vec![]),
            scaling: (0.0, 0.7),
        };
        let parts = [&a, &b, &c];
        let mean = mean_of(&parts);
        let got = mean.predict(&data).unwrap();
        let each: Vec<Vec<f64>> = parts.iter().map(|m| m.predict(&data).unwrap()).collect();
        for (row, value) in got.iter().enumerate() {
            let want = each.iter().map(|p| p[row]).sum::<f64>() / 3.0;
            assert!(
                (value - want).abs() < 1e-12,
                "row {row}: {value} against {want}"
            );
        }
    }
}
