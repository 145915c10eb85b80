//! Infix text -> Program, with errors that point at the column.

use thiserror::Error;

use super::FUNCTION_NAMES;
use crate::op::Op;
use crate::program::{Instr, Program};

/// A syntax error at a 1-based character column.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
#[error("column {column}: {message}")]
pub struct ParseError {
    pub column: usize,
    pub message: String,
}

/// Largest integer exponent `^` accepts (it expands to repeated squaring).
const MAX_EXPONENT: u32 = 16;
/// Deepest nesting of parentheses and unary minus accepted (bounds recursion).
const MAX_NESTING: usize = 256;

/// Longest program a text may expand to (powers copy their base): the VM's limit.
const MAX_INSTRUCTIONS: usize = crate::MAX_LENGTH;

/// Parse infix text. Variables are `names` (a name that is not a plain
/// identifier is written in backquotes, `` `x-1` ``); with no names, `x<k>`
/// is variable `k`.
pub fn parse(text: &str, names: &[String]) -> Result<Program, ParseError> {
    let tokens = tokenize(text)?;
    let mut parser = Parser {
        tokens,
        at: 0,
        names,
        program: Program::default(),
        nesting: 0,
        end: text.chars().count() + 1,
    };
    parser.expr()?;
    if let Some(token) = parser.tokens.get(parser.at) {
        return Err(error(
            token.column,
            format!(
                "unexpected {} after the end of the expression",
                token.kind.describe()
            ),
        ));
    }
    Ok(parser.program)
}

#[derive(Clone, Debug, PartialEq)]
enum Kind {
    Number(f64),
    Ident(String),
    /// A backquoted name: always a variable, never a function.
    Quoted(String),
    Symbol(char),
}

impl Kind {
    fn describe(&self) -> String {
        match self {
            Kind::Number(v) => format!("number `{v}`"),
            Kind::Ident(name) | Kind::Quoted(name) => format!("name `{name}`"),
            Kind::Symbol(c) => format!("`{c}`"),
        }
    }
}

#[derive(Clone, Debug)]
struct Token {
    kind: Kind,
    column: usize,
    /// The token's source text (numbers keep it to tell `2` from `2.0`).
    text: String,
}

fn error(column: usize, message: String) -> ParseError {
    ParseError { column, message }
}

fn tokenize(text: &str) -> Result<Vec<Token>, ParseError> {
    let chars: Vec<char> = text.chars().collect();
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let column = i + 1;
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_digit() || chars[i] == '.') {
                i += 1;
            }
            if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
                let mut j = i + 1;
                if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
                    j += 1;
                }
                if j < chars.len() && chars[j].is_ascii_digit() {
                    i = j;
                    while i < chars.len() && chars[i].is_ascii_digit() {
                        i += 1;
                    }
                }
            }
            let literal: String = chars[start..i].iter().collect();
            let value = literal
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| error(column, format!("`{literal}` is not a finite number")))?;
            tokens.push(Token {
                kind: Kind::Number(value),
                column,
                text: literal,
            });
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            let name: String = chars[start..i].iter().collect();
            tokens.push(Token {
                kind: Kind::Ident(name.clone()),
                column,
                text: name,
            });
        } else if c == '`' {
            // A quoted name; a doubled backquote stands for one.
            let mut name = String::new();
            i += 1;
            loop {
                match chars.get(i) {
                    None => return Err(error(column, "unclosed quoted name".to_string())),
                    Some('`') if chars.get(i + 1) == Some(&'`') => {
                        name.push('`');
                        i += 2;
                    }
                    Some('`') => {
                        i += 1;
                        break;
                    }
                    Some(&other) => {
                        name.push(other);
                        i += 1;
                    }
                }
            }
            tokens.push(Token {
                kind: Kind::Quoted(name.clone()),
                column,
                text: name,
            });
        } else if "+-*/^(),".contains(c) {
            tokens.push(Token {
                kind: Kind::Symbol(c),
                column,
                text: c.to_string(),
            });
            i += 1;
        } else {
            return Err(error(column, format!("unexpected character `{c}`")));
        }
    }
    Ok(tokens)
}

struct Parser<'a> {
    tokens: Vec<Token>,
    at: usize,
    names: &'a [String],
    program: Program,
    nesting: usize,
    /// Column just past the end of the text, for "expected ... at the end" errors.
    end: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<&Kind> {
        self.tokens.get(self.at).map(|t| &t.kind)
    }

    fn peek_symbol(&self, symbol: char) -> bool {
        self.peek() == Some(&Kind::Symbol(symbol))
    }

    fn column(&self) -> usize {
        self.tokens.get(self.at).map_or(self.end, |t| t.column)
    }

    fn expect(&mut self, symbol: char) -> Result<(), ParseError> {
        if self.peek_symbol(symbol) {
            self.at += 1;
            Ok(())
        } else {
            Err(error(
                self.column(),
                format!("expected `{symbol}`, found {}", self.found()),
            ))
        }
    }

    fn found(&self) -> String {
        self.tokens
            .get(self.at)
            .map_or_else(|| "the end of the text".to_string(), |t| t.kind.describe())
    }

    fn emit(&mut self, op: Op) {
        self.program.code.push(Instr::function(op));
    }

    /// Refuse a program that would grow past the VM's limit by `more` instructions.
    fn room_for(&self, more: usize, column: usize) -> Result<(), ParseError> {
        if self.program.code.len().saturating_add(more) > MAX_INSTRUCTIONS {
            return Err(error(
                column,
                format!("the expression expands to more than {MAX_INSTRUCTIONS} instructions"),
            ));
        }
        Ok(())
    }

    fn push_constant(&mut self, value: f64) -> Result<(), ParseError> {
        self.room_for(1, self.column())?;
        let index = u16::try_from(self.program.constants.len())
            .map_err(|_| error(self.column(), "more than 65536 constants".to_string()))?;
        self.program.constants.push(value);
        self.program.code.push(Instr::constant(index));
        Ok(())
    }

    fn nested<R>(
        &mut self,
        f: impl FnOnce(&mut Self) -> Result<R, ParseError>,
    ) -> Result<R, ParseError> {
        if self.nesting >= MAX_NESTING {
            return Err(error(
                self.column(),
                format!("nesting deeper than {MAX_NESTING}"),
            ));
        }
        self.nesting += 1;
        let result = f(self);
        self.nesting -= 1;
        result
    }

    fn expr(&mut self) -> Result<(), ParseError> {
        self.term()?;
        loop {
            let op = if self.peek_symbol('+') {
                Op::Add
            } else if self.peek_symbol('-') {
                Op::Sub
            } else {
                return Ok(());
            };
            self.at += 1;
            self.term()?;
            self.emit(op);
        }
    }

    fn term(&mut self) -> Result<(), ParseError> {
        self.unary()?;
        loop {
            let op = if self.peek_symbol('*') {
                Op::Mul
            } else if self.peek_symbol('/') {
                Op::Div
            } else {
                return Ok(());
            };
            self.at += 1;
            self.unary()?;
            self.emit(op);
        }
    }

    fn unary(&mut self) -> Result<(), ParseError> {
        if !self.peek_symbol('-') {
            return self.power();
        }
        self.at += 1;
        // `-2.5` is the constant -2.5 (as the printer writes negative constants),
        // unless a `^` binds the literal first: `-2^2` is -(2^2).
        if let Some(Kind::Number(value)) = self.peek().cloned()
            && !matches!(
                self.tokens.get(self.at + 1).map(|t| &t.kind),
                Some(Kind::Symbol('^'))
            )
        {
            self.at += 1;
            return self.push_constant(-value);
        }
        self.nested(|p| p.unary())?;
        self.emit(Op::Neg);
        Ok(())
    }

    fn power(&mut self) -> Result<(), ParseError> {
        let base_start = self.program.code.len();
        self.atom()?;
        if !self.peek_symbol('^') {
            return Ok(());
        }
        self.at += 1;
        let column = self.column();
        let exponent = match self.tokens.get(self.at) {
            Some(Token {
                kind: Kind::Number(v),
                text,
                ..
            }) if !text.contains(['.', 'e', 'E']) && *v <= MAX_EXPONENT as f64 => *v as u32,
            _ => {
                return Err(error(
                    column,
                    format!(
                        "`^` takes a whole-number exponent from 0 to {MAX_EXPONENT}, found {}",
                        self.found()
                    ),
                ));
            }
        };
        self.at += 1;
        if self.peek_symbol('^') {
            return Err(error(
                self.column(),
                "chained `^`: add parentheses".to_string(),
            ));
        }
        // The expansion copies the base once per set bit and level: bound it
        // before building it (nested powers multiply).
        let base_length = self.program.code.len() - base_start;
        let copies = exponent.count_ones() as usize + exponent.max(1).ilog2() as usize;
        self.room_for(base_length.saturating_mul(copies + 1), column)?;
        self.expand_power(base_start, exponent);
        Ok(())
    }

    /// Replace the base just parsed (code from `base_start`) by base^exponent,
    /// by repeated squaring; exponent 2 is exactly one `square`.
    fn expand_power(&mut self, base_start: usize, exponent: u32) {
        let base = Program {
            code: self.program.code.split_off(base_start),
            constants: Vec::new(),
        };
        if exponent == 0 {
            // x^0 = 1; the base's constants stay in the pool, unused.
            let _ = self.push_constant(1.0);
            return;
        }
        // Emit base^e for e >= 1 as postfix, copying the base's code each time it is needed.
        fn emit_power(code: &mut Vec<Instr>, base: &[Instr], e: u32) {
            if e == 1 {
                code.extend_from_slice(base);
            } else if e.is_multiple_of(2) {
                emit_power(code, base, e / 2);
                code.push(Instr::function(Op::Square));
            } else {
                emit_power(code, base, e - 1);
                code.extend_from_slice(base);
                code.push(Instr::function(Op::Mul));
            }
        }
        emit_power(&mut self.program.code, &base.code, exponent);
    }

    fn atom(&mut self) -> Result<(), ParseError> {
        let column = self.column();
        let Some(token) = self.tokens.get(self.at).cloned() else {
            return Err(error(
                column,
                "expected a number, variable, function or `(`, found the end of the text"
                    .to_string(),
            ));
        };
        self.at += 1;
        match token.kind {
            Kind::Number(value) => self.push_constant(value),
            Kind::Symbol('(') => {
                self.nested(|p| p.expr())?;
                self.expect(')')
            }
            Kind::Ident(name) if self.peek_symbol('(') => self.call(&name, column),
            Kind::Ident(name) => self.variable(&name, column),
            Kind::Quoted(name) => self.variable(&name, column),
            other => {
                self.at -= 1;
                Err(error(
                    column,
                    format!(
                        "expected a number, variable, function or `(`, found {}",
                        other.describe()
                    ),
                ))
            }
        }
    }

    fn call(&mut self, name: &str, column: usize) -> Result<(), ParseError> {
        let Some(&(_, op)) = FUNCTION_NAMES.iter().find(|(n, _)| *n == name) else {
            let known: Vec<&str> = FUNCTION_NAMES.iter().map(|(n, _)| *n).collect();
            return Err(error(
                column,
                format!("unknown function `{name}` (known: {})", known.join(", ")),
            ));
        };
        self.expect('(')?;
        for argument in 0..op.arity() {
            if argument > 0 {
                self.expect(',')?;
            }
            self.nested(|p| p.expr())?;
        }
        if self.peek_symbol(',') {
            return Err(error(
                self.column(),
                format!("`{name}` takes {} argument(s)", op.arity()),
            ));
        }
        self.expect(')')?;
        self.emit(op);
        Ok(())
    }

    fn variable(&mut self, name: &str, column: usize) -> Result<(), ParseError> {
        // `x<k>` by position only without names: with a header, `x1` could
        // mean a column of that name, never silently another one.
        let index = self.names.iter().position(|n| n == name).or_else(|| {
            name.strip_prefix('x')
                .filter(|d| {
                    self.names.is_empty() && !d.is_empty() && d.chars().all(|c| c.is_ascii_digit())
                })
                .and_then(|d| d.parse().ok())
        });
        match index.and_then(|i: usize| u16::try_from(i).ok()) {
            Some(i) => {
                self.program.code.push(Instr::var(i));
                Ok(())
            }
            None if FUNCTION_NAMES.iter().any(|(n, _)| *n == name) => Err(error(
                column,
                format!("function `{name}` needs its arguments in parentheses"),
            )),
            None => Err(error(
                column,
                if self.names.is_empty() {
                    format!("unknown variable `{name}` (use x0, x1, ...)")
                } else {
                    format!(
                        "unknown variable `{name}` (known: {})",
                        known_names(self.names)
                    )
                },
            )),
        }
    }
}

/// The names for an error message: the first few and a count, each as the printer writes it.
fn known_names(names: &[String]) -> String {
    const LISTED: usize = 12;
    let mut shown: Vec<String> = names
        .iter()
        .take(LISTED)
        .map(|n| super::print::variable_text(n))
        .collect();
    if names.len() > LISTED {
        shown.push(format!("... {} in all", names.len()));
    }
    shown.join(", ")
}
