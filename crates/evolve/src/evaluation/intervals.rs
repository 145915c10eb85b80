//! Interval arithmetic over the box the training data spans (Keijzer 2003):
//! a program whose denominator, or whose logarithm's argument, can reach zero
//! somewhere in that box has a pole between the training rows, where its
//! protected operation answers with a constant no data ever checked.
//! Such programs are refused before they are scored.

use gpcal_vm::{Op, Program};

/// `[lo, hi]`; `lo > hi` never occurs, infinities may.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    /// `[lo, hi]`, or everything when an infinity cancelled (`inf - inf`).
    fn new(lo: f64, hi: f64) -> Interval {
        if lo.is_nan() || hi.is_nan() {
            Interval::EVERYTHING
        } else {
            Interval { lo, hi }
        }
    }

    fn point(v: f64) -> Interval {
        Interval { lo: v, hi: v }
    }

    fn hull(values: [f64; 4]) -> Interval {
        if values.iter().any(|v| v.is_nan()) {
            return Interval::EVERYTHING;
        }
        Interval {
            lo: values.iter().copied().fold(f64::INFINITY, f64::min),
            hi: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        }
    }

    const EVERYTHING: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    fn contains_zero(&self) -> bool {
        self.lo <= 0.0 && self.hi >= 0.0
    }

    fn scale(self, c: f64) -> Interval {
        Interval::hull([self.lo * c, self.hi * c, self.lo * c, self.hi * c])
    }

    fn magnitudes(self) -> (f64, f64) {
        let (a, b) = (self.lo.abs(), self.hi.abs());
        if self.contains_zero() {
            (0.0, a.max(b))
        } else {
            (a.min(b), a.max(b))
        }
    }
}

/// The range of each column, for [`free_of_poles`].
pub fn column_ranges<T: Copy + Into<f64>>(columns: &[Vec<T>]) -> Vec<Interval> {
    columns
        .iter()
        .map(|c| Interval {
            lo: c.iter().map(|&v| v.into()).fold(f64::INFINITY, f64::min),
            hi: c
                .iter()
                .map(|&v| v.into())
                .fold(f64::NEG_INFINITY, f64::max),
        })
        .collect()
}

/// Whether no division by, and no logarithm of, an interval that holds zero
/// occurs when `program` runs over every point of the box `ranges`.
/// `program` must be well formed.
pub fn free_of_poles(program: &Program, ranges: &[Interval], stack: &mut Vec<Interval>) -> bool {
    stack.clear();
    for instr in &program.code {
        let value = match instr.op {
            Op::Var => ranges[instr.arg as usize],
            Op::Const => Interval::point(program.constants[instr.arg as usize]),
            Op::Weighted => {
                ranges[instr.arg as usize].scale(program.constants[instr.weight as usize])
            }
            op if op.arity() == 2 => {
                let (b, a) = (
                    stack.pop().expect("well formed"),
                    stack.pop().expect("well formed"),
                );
                match op {
                    Op::Add => Interval::new(a.lo + b.lo, a.hi + b.hi),
                    Op::Sub => Interval::new(a.lo - b.hi, a.hi - b.lo),
                    Op::Mul => Interval::hull([a.lo * b.lo, a.lo * b.hi, a.hi * b.lo, a.hi * b.hi]),
                    Op::Div => {
                        if b.contains_zero() {
                            return false;
                        }
                        let (p, q) = (1.0 / b.hi, 1.0 / b.lo);
                        Interval::hull([a.lo * p, a.lo * q, a.hi * p, a.hi * q])
                    }
                    // a / sqrt(1 + b^2) shrinks a towards zero, never past it.
                    _ => Interval {
                        lo: a.lo.min(0.0),
                        hi: a.hi.max(0.0),
                    },
                }
            }
            op => {
                let a = stack.pop().expect("well formed");
                match op {
                    Op::Neg => Interval {
                        lo: -a.hi,
                        hi: -a.lo,
                    },
                    Op::Square => {
                        let (small, large) = a.magnitudes();
                        Interval {
                            lo: small * small,
                            hi: large * large,
                        }
                    }
                    Op::Abs => {
                        let (small, large) = a.magnitudes();
                        Interval {
                            lo: small,
                            hi: large,
                        }
                    }
                    Op::Sqrt => {
                        let (small, large) = a.magnitudes();
                        Interval {
                            lo: small.sqrt(),
                            hi: large.sqrt(),
                        }
                    }
                    Op::Log => {
                        if a.contains_zero() {
                            return false;
                        }
                        let (small, large) = a.magnitudes();
                        Interval {
                            lo: small.ln(),
                            hi: large.ln(),
                        }
                    }
                    Op::Exp => Interval {
                        lo: a.lo.exp(),
                        hi: a.hi.exp(),
                    },
                    Op::Tanh => Interval {
                        lo: a.lo.tanh(),
                        hi: a.hi.tanh(),
                    },
                    // sin, cos
                    _ => Interval { lo: -1.0, hi: 1.0 },
                }
            }
        };
        stack.push(value);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Program {
        let names: Vec<String> = vec!["x".into(), "y".into()];
        gpcal_vm::infix::parse(text, &names).expect("test formula parses")
    }

    fn free(text: &str, x: (f64, f64), y: (f64, f64)) -> bool {
        let ranges = [Interval { lo: x.0, hi: x.1 }, Interval { lo: y.0, hi: y.1 }];
        free_of_poles(&parse(text), &ranges, &mut Vec::new())
    }

    #[test]
    fn denominators_that_cross_zero_inside_the_box_are_poles() {
        let grid = (-5.0, 5.0);
        assert!(!free("cos(0.93 / x)", grid, grid));
        assert!(!free("y / (y - (sin(y) - y))", grid, grid));
        assert!(!free("x / (y - 3)", grid, (0.0, 10.0)));
        assert!(!free("log(x + y)", grid, grid));
        // Denominators that keep their sign over the box.
        assert!(free("x / (y - 3)", grid, (0.0, 2.0)));
        assert!(free("x / (x * x + 1)", (0.5, 5.0), grid));
        assert!(free("x / (cos(y) + 2)", grid, grid));
        assert!(free("sin(x) * cos(y) + x * y", grid, grid));
    }

    #[test]
    fn a_zero_on_the_boxes_edge_is_a_pole_too() {
        // An angle column from 0: protection answers there, and for every
        // denominator whose range reaches zero, wherever in the box.
        assert!(!free("x / y", (1.0, 2.0), (0.0, 22.0)));
        assert!(!free("1 / square(x)", (-1.0, 2.0), (1.0, 2.0)));
        assert!(free("x / y", (1.0, 2.0), (0.5, 22.0)));
        // An overflow that cancels (inf - inf) bounds nothing.
        assert!(!free(
            "1 / (exp(exp(x)) - exp(exp(x)) + 2)",
            (0.0, 800.0),
            (1.0, 2.0)
        ));
    }

    #[test]
    fn ranges_follow_the_operations() {
        let ranges = column_ranges(&[vec![-1.0, 2.0, 0.5], vec![3.0, 4.0, 3.5]]);
        assert_eq!(ranges[0], Interval { lo: -1.0, hi: 2.0 });
        // (x - y) is in [-5, -1]: 1 / (x - y) is defined, and so is its log.
        assert!(free_of_poles(
            &parse("log(1 / (x - y))"),
            &ranges,
            &mut Vec::new()
        ));
        // x * x over [-1, 2] by plain interval products is [-2, 4]: refused,
        // a cautious answer (square is exact: [0, 4]).
        assert!(!free_of_poles(
            &parse("1 / (x * x)"),
            &ranges,
            &mut Vec::new()
        ));
        assert!(!free_of_poles(
            &parse("1 / square(x)"),
            &ranges,
            &mut Vec::new()
        ));
        assert!(free_of_poles(
            &parse("1 / (square(x) + 1)"),
            &ranges,
            &mut Vec::new()
        ));
    }
}
