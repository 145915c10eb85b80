//! Program -> infix text with minimal parentheses.

use crate::op::Op;
use crate::program::Program;

// Binding strength of what a piece of text is, loosest first.
const SUM: u8 = 1;
const PRODUCT: u8 = 2;
const UNARY: u8 = 3;
const POWER: u8 = 4;
const ATOM: u8 = 5;

/// Infix text of a program whose code is well-formed (as a validated program's is).
/// Variable `k` prints as `names[k]` (in backquotes when it is not a plain
/// identifier), or `xk` past the end of `names`.
pub fn print(program: &Program, names: &[String]) -> String {
    print_with(program, names, None)
}

/// Infix text for reading, every constant rounded to `significant` digits
/// (the text no longer parses back to the same bits: for screens, not files).
pub fn print_rounded(program: &Program, names: &[String], significant: usize) -> String {
    print_with(program, names, Some(significant.max(1)))
}

fn print_with(program: &Program, names: &[String], significant: Option<usize>) -> String {
    let constant = |value: f64| match significant {
        Some(digits) => constant(round(value, digits)),
        None => constant(value),
    };
    // Built bottom-up with an explicit stack: no recursion, so any depth is fine.
    let mut stack: Vec<(String, u8)> = Vec::with_capacity(16);
    for instr in &program.code {
        let piece = match instr.op {
            Op::Var => (variable_name(instr.arg as usize, names), ATOM),
            Op::Const => constant(program.constants[instr.arg as usize]),
            // Printed as the product it equals (it parses back to `c x Mul`).
            Op::Weighted => {
                let weight = wrap(constant(program.constants[instr.weight as usize]), PRODUCT);
                let name = variable_name(instr.arg as usize, names);
                (format!("{weight} * {name}"), PRODUCT)
            }
            op if op.arity() == 2 => {
                let b = stack.pop().expect("well-formed code");
                let a = stack.pop().expect("well-formed code");
                match op {
                    Op::Add | Op::Sub | Op::Mul | Op::Div => {
                        let (symbol, level) = match op {
                            Op::Add => ("+", SUM),
                            Op::Sub => ("-", SUM),
                            Op::Mul => ("*", PRODUCT),
                            _ => ("/", PRODUCT),
                        };
                        // Left-associative: the right side needs parentheses at equal strength.
                        let left = wrap(a, level);
                        let right = wrap(b, level + 1);
                        (format!("{left} {symbol} {right}"), level)
                    }
                    _ => (format!("{}({}, {})", op.name(), a.0, b.0), ATOM),
                }
            }
            Op::Neg => {
                let a = stack.pop().expect("well-formed code");
                (format!("-{}", wrap(a, UNARY)), UNARY)
            }
            Op::Square => {
                let a = stack.pop().expect("well-formed code");
                (format!("{}^2", wrap(a, ATOM)), POWER)
            }
            op => {
                let a = stack.pop().expect("well-formed code");
                (format!("{}({})", op.name(), a.0), ATOM)
            }
        };
        stack.push(piece);
    }
    stack.pop().map(|(text, _)| text).unwrap_or_default()
}

fn variable_name(index: usize, names: &[String]) -> String {
    match names.get(index) {
        Some(name) => variable_text(name),
        None => format!("x{index}"),
    }
}

/// A name as infix text: plain when the tokenizer reads it back as one name,
/// else in backquotes with backquotes doubled.
pub(crate) fn variable_text(name: &str) -> String {
    let mut chars = name.chars();
    let plain = chars.next().is_some_and(|c| c.is_alphabetic() || c == '_')
        && chars.all(|c| c.is_alphanumeric() || c == '_');
    if plain {
        name.to_string()
    } else {
        format!("`{}`", name.replace('`', "``"))
    }
}

fn wrap((text, level): (String, u8), needed: u8) -> String {
    if level < needed {
        format!("({text})")
    } else {
        text
    }
}

/// `value` to `digits` significant digits (through its decimal text, so it
/// prints as short as the rounding says).
fn round(value: f64, digits: usize) -> f64 {
    if !value.is_finite() || value == 0.0 {
        return value;
    }
    format!("{value:.*e}", digits - 1).parse().unwrap_or(value)
}

/// Shortest text that parses back to the same bits; a negative value prints
/// as a unary minus on its magnitude (the parser folds it back).
fn constant(value: f64) -> (String, u8) {
    let magnitude = value.abs();
    let digits = if magnitude == 0.0 || (1e-4..1e15).contains(&magnitude) {
        format!("{magnitude}")
    } else {
        format!("{magnitude:e}")
    };
    if value.is_sign_negative() {
        (format!("-{digits}"), UNARY)
    } else {
        (digits, ATOM)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rounded_constants_print_short() {
        let names: Vec<String> = vec!["x".into()];
        let program = crate::infix::parse("0.12345678901234567 * x + 98765.4321 - 1.5e-7", &names)
            .expect("test formula parses");
        assert_eq!(
            print_rounded(&program, &names, 4),
            "0.1235 * x + 98770 - 1.5e-7"
        );
    }
}
