//! Infix printing and parsing read each other exactly.

use crate::common;

use common::*;
use gpcal_vm::infix::{parse, print};
use gpcal_vm::reference::{Kernels, evaluate_row};
use gpcal_vm::{Dataset, Scratch};
use proptest::prelude::*;

fn names() -> Vec<String> {
    vec!["alpha".into(), "q2".into(), "temp_c".into()]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn print_parse_print_is_identity(seed in any::<u64>(), named in any::<bool>()) {
        let names = if named { names() } else { vec![] };
        let p = program(seed, 3, ALL_FUNCTIONS, 64);
        let text = print(&p, &names);
        let parsed = parse(&text, &names).map_err(|e| TestCaseError::fail(format!("{text}: {e}")))?;
        prop_assert_eq!(print(&parsed, &names), text.clone());
        // The parsed program computes the same values, to the bit.
        let data: Dataset<f64> = dataset(seed, 3, 20, 3.0);
        for r in 0..data.rows() {
            let row = row(&data, r);
            let a = evaluate_row(&p, &row, Kernels::Vm);
            let b = evaluate_row(&parsed, &row, Kernels::Vm);
            prop_assert_eq!(a.to_bits(), b.to_bits(), "{}", text);
        }
    }

    #[test]
    fn constants_survive_printing_bit_for_bit(value in any::<f64>().prop_filter("finite", |v| v.is_finite())) {
        let p = gpcal_vm::Program::new(vec![gpcal_vm::Instr::constant(0)], vec![value]);
        let parsed = parse(&print(&p, &[]), &[]).unwrap();
        prop_assert_eq!(parsed.constants[0].to_bits(), value.to_bits());
    }

    /// Any column name, plain or not (spaces, operators, quotes, backquotes,
    /// function names, other scripts), prints so that it reads back as itself.
    #[test]
    fn every_name_reads_back_as_the_same_variable(
        seed in any::<u64>(),
        raw in proptest::collection::vec("[a-z0-9 _`\"+*/(),^x-]{1,8}|sin|x1|\\PC{1,6}", 3),
    ) {
        let mut names: Vec<String> = Vec::new();
        for (i, name) in raw.into_iter().enumerate() {
            names.push(if names.contains(&name) { format!("{name}{i}") } else { name });
        }
        let p = program(seed, 3, ALL_FUNCTIONS, 32);
        let text = print(&p, &names);
        let parsed = parse(&text, &names).map_err(|e| TestCaseError::fail(format!("{text}: {e}")))?;
        prop_assert_eq!(print(&parsed, &names), text.clone());
        let data: Dataset<f64> = dataset(seed, 3, 8, 3.0);
        for r in 0..data.rows() {
            let row = row(&data, r);
            prop_assert_eq!(
                evaluate_row(&p, &row, Kernels::Vm).to_bits(),
                evaluate_row(&parsed, &row, Kernels::Vm).to_bits(),
                "{}", text
            );
        }
    }

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,60}") {
        let _ = parse(&text, &names());
    }
}

fn eval(text: &str, names: &[String], row: &[f64]) -> f64 {
    let p = parse(text, names)
        .unwrap()
        .validate(names.len().max(4))
        .unwrap();
    let columns = (0..names.len().max(4))
        .map(|k| vec![row.get(k).copied().unwrap_or(0.0)])
        .collect();
    let data = Dataset::from_unnamed_columns(columns).unwrap();
    let mut out = [0.0];
    p.evaluate(&data, &mut out, &mut Scratch::new()).unwrap();
    out[0]
}

#[test]
fn ordinary_formulas_mean_what_they_say() {
    let x = [0.3, 1.7, -2.0, 4.0];
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    assert!(close(
        eval("sin(x1)*2.5 - x3/x2", &[], &x),
        1.7f64.sin() * 2.5 - 4.0 / -2.0
    ));
    assert_eq!(eval("x0^2", &[], &x), 0.09);
    assert!(close(eval("x1^3", &[], &x), 1.7f64.powi(3)));
    assert!(close(eval("x3^5", &[], &x), 1024.0));
    assert_eq!(eval("x2^0", &[], &x), 1.0);
    assert_eq!(eval("-x1^2", &[], &x), -(1.7f64 * 1.7));
    assert_eq!(eval("2 - -3", &[], &x), 5.0);
    assert_eq!(eval("8 / 2 / 2", &[], &x), 2.0);
    assert_eq!(eval("1 - 2 - 3", &[], &x), -4.0);
    assert_eq!(eval("1 / 0", &[], &x), 1.0, "protected division");
    assert!(close(eval("aq(x3, x2)", &[], &x), 4.0 / 5f64.sqrt()));
    let names = names();
    assert_eq!(eval("alpha * q2 + temp_c", &names, &x), 0.3 * 1.7 + -2.0);
}

#[test]
fn errors_point_at_the_column() {
    let cases = [
        ("x0 + ", 6, "expected a number"),
        ("sin x0", 1, "needs its arguments in parentheses"),
        ("(x0 + 1", 8, "expected `)`"),
        ("x0 $ 2", 4, "unexpected character `$`"),
        ("foo(x0)", 1, "unknown function `foo`"),
        ("x0 ^ 2.5", 6, "whole-number exponent"),
        ("bogus * 2", 1, "unknown variable `bogus`"),
        ("aq(x0)", 6, "expected `,`"),
        ("x0 x1", 4, "unexpected name `x1`"),
        ("x0^2^2", 5, "chained `^`"),
        ("1e999", 1, "not a finite number"),
    ];
    for (text, column, fragment) in cases {
        let e = parse(text, &[]).unwrap_err();
        assert_eq!(e.column, column, "{text}: {e}");
        assert!(e.message.contains(fragment), "{text}: {e}");
    }
    let e = parse("`x-1 + 2", &[]).unwrap_err();
    assert!(e.message.contains("unclosed quoted name"), "{e}");
}

#[test]
fn positions_stand_for_variables_only_without_names() {
    // With a header, `x1` is the column called x1 or an error, never the second column.
    let names: Vec<String> = vec!["x".into(), "y".into()];
    let e = parse("x1 + 1", &names).unwrap_err();
    assert!(
        e.message.contains("unknown variable `x1` (known: x, y)"),
        "{e}"
    );
    let names: Vec<String> = vec!["x1".into(), "x2".into(), "y".into()];
    assert!(parse("x0", &names).is_err());
    assert_eq!(parse("x2", &names).unwrap().code, [gpcal_vm::Instr::var(1)]);
    assert_eq!(parse("x2", &[]).unwrap().code, [gpcal_vm::Instr::var(2)]);
}

#[test]
fn powers_are_bounded_before_they_are_expanded() {
    // Nested powers multiply: 14 levels of ^15 would be 15^14 copies of x0.
    let nested = (0..14).fold("x0".to_string(), |inner, _| format!("({inner})^15"));
    assert!(nested.len() < 100);
    let e = parse(&nested, &[]).unwrap_err();
    assert!(
        e.message
            .contains("expands to more than 65535 instructions"),
        "{e}"
    );
    // Up to the limit they still expand: (x0^15)^15 is 15*15 copies and some products.
    assert!(parse("(x0^15)^15", &[]).is_ok());
}
