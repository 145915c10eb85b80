//! The instruction set: what each opcode means, its arity and its name.

/// One VM operation. The discriminant is the opcode byte of the binary encoding.
///
/// Semantics for finite inputs (`MAX` is the largest finite value of the
/// evaluation type, `sat(v)` clamps `v` into `[-MAX, MAX]`):
///
/// | op | arity | result |
/// |----|-------|--------|
/// | `Var k` | 0 | column `k` of the dataset |
/// | `Const k` | 0 | constant `k` of the program's pool |
/// | `Weighted k, j` | 0 | `sat(c_j * x_k)`: variable `k` scaled by pool constant `j` |
/// | `Add` | 2 | `sat(a + b)` |
/// | `Sub` | 2 | `sat(a - b)` |
/// | `Mul` | 2 | `sat(a * b)` |
/// | `Div` | 2 | `sat(a / b)` if `abs(b) > 0.001`, else `1` (gplearn's protected division) |
/// | `Aq` | 2 | `a / sqrt(1 + b*b)` (analytic quotient; `b*b` may overflow to infinity, giving 0) |
/// | `Neg` | 1 | `-a` |
/// | `Square` | 1 | `sat(a * a)` |
/// | `Abs` | 1 | `abs(a)` |
/// | `Sin` | 1 | `sin(a)`, in `[-1, 1]` |
/// | `Cos` | 1 | `cos(a)`, in `[-1, 1]` |
/// | `Tanh` | 1 | `tanh(a)` |
/// | `Exp` | 1 | `sat(exp(a))`, `0` far below the range |
/// | `Log` | 1 | `ln(abs(a))` if `abs(a) > 0.001`, else `0` |
/// | `Sqrt` | 1 | `sqrt(abs(a))` |
///
/// Every operation maps finite inputs to a finite output (the closure property
/// of the seed paper), so a valid program on finite data never yields NaN or
/// infinity. Binary operations take `a` as the earlier operand in postfix
/// order: `x0 x1 Sub` is `x0 - x1`.
///
/// `Weighted` is Operon's weighted leaf: one node with the value of
/// `c_j x_k Mul`, so length limits count it once and local search can scale
/// every input without structure search having to build the product.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Op {
    Var = 0,
    Const = 1,
    Add = 2,
    Sub = 3,
    Mul = 4,
    Div = 5,
    Aq = 6,
    Neg = 7,
    Square = 8,
    Abs = 9,
    Sin = 10,
    Cos = 11,
    Tanh = 12,
    Exp = 13,
    Log = 14,
    Sqrt = 15,
    Weighted = 16,
}

impl Op {
    /// Every operation, in opcode order.
    pub const ALL: [Op; 17] = [
        Op::Var,
        Op::Const,
        Op::Add,
        Op::Sub,
        Op::Mul,
        Op::Div,
        Op::Aq,
        Op::Neg,
        Op::Square,
        Op::Abs,
        Op::Sin,
        Op::Cos,
        Op::Tanh,
        Op::Exp,
        Op::Log,
        Op::Sqrt,
        Op::Weighted,
    ];

    /// The arithmetic function set: `+ - * /` (Operon's "arithmetic" benchmark set).
    pub const ARITHMETIC: [Op; 4] = [Op::Add, Op::Sub, Op::Mul, Op::Div];

    /// Every function (non-leaf) operation, in opcode order (they sit between
    /// the two plain leaves and `Weighted`).
    pub const FUNCTIONS: [Op; 14] = {
        let mut functions = [Op::Add; 14];
        let mut i = 0;
        while i < 14 {
            functions[i] = Op::ALL[i + 2];
            i += 1;
        }
        functions
    };

    /// The operation for an opcode byte, if there is one.
    #[inline]
    pub fn from_code(code: u8) -> Option<Op> {
        Op::ALL.get(code as usize).copied()
    }

    /// The opcode byte.
    #[inline]
    pub fn code(self) -> u8 {
        self as u8
    }

    /// How many operands the operation pops.
    #[inline]
    pub fn arity(self) -> usize {
        match self {
            Op::Var | Op::Const | Op::Weighted => 0,
            Op::Add | Op::Sub | Op::Mul | Op::Div | Op::Aq => 2,
            _ => 1,
        }
    }

    /// Whether this is a leaf (a terminal: variable, constant or weighted variable).
    #[inline]
    pub fn is_leaf(self) -> bool {
        self.arity() == 0
    }

    /// The name used in function sets and in infix (`sin`, `aq`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Op::Var => "var",
            Op::Const => "const",
            Op::Add => "add",
            Op::Sub => "sub",
            Op::Mul => "mul",
            Op::Div => "div",
            Op::Aq => "aq",
            Op::Neg => "neg",
            Op::Square => "square",
            Op::Abs => "abs",
            Op::Sin => "sin",
            Op::Cos => "cos",
            Op::Tanh => "tanh",
            Op::Exp => "exp",
            Op::Log => "log",
            Op::Sqrt => "sqrt",
            Op::Weighted => "weighted",
        }
    }

    /// The operation with this [`name`](Op::name), if any.
    pub fn from_name(name: &str) -> Option<Op> {
        Op::ALL.iter().copied().find(|op| op.name() == name)
    }

    /// Function names (a function set as users write it), each trimmed; an
    /// unknown name or a leaf is an error that lists the known functions.
    pub fn parse_functions<'a>(
        names: impl IntoIterator<Item = &'a str>,
    ) -> Result<Vec<Op>, String> {
        names
            .into_iter()
            .map(|n| {
                Op::from_name(n.trim())
                    .filter(|op| !op.is_leaf())
                    .ok_or_else(|| {
                        let known: Vec<&str> = Op::FUNCTIONS.iter().map(|o| o.name()).collect();
                        format!("unknown function `{n}` (known: {})", known.join(","))
                    })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_names_round_trip() {
        for op in Op::ALL {
            assert_eq!(Op::from_code(op.code()), Some(op));
            assert_eq!(Op::from_name(op.name()), Some(op));
        }
        assert_eq!(Op::from_code(17), None);
        assert_eq!(Op::from_name("pow"), None);
        assert_eq!(
            Op::parse_functions([" sin", "add"]),
            Ok(vec![Op::Sin, Op::Add])
        );
        let error = Op::parse_functions(["x0"]).unwrap_err();
        assert!(
            error.starts_with("unknown function `x0` (known: add,"),
            "{error}"
        );
    }

    #[test]
    fn functions_are_exactly_the_non_leaves() {
        let non_leaves: Vec<Op> = Op::ALL.into_iter().filter(|op| !op.is_leaf()).collect();
        assert_eq!(non_leaves, Op::FUNCTIONS.to_vec());
    }
}
