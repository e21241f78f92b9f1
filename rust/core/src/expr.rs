//! User-defined model terms: an arithmetic expression over named variables, parsed once and
//! evaluated inside the integrator as a small stack program (no Python call per step).
//!
//! Grammar (precedence climbing):
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := '-' unary | power
//! power   := atom ('^' unary)?
//! atom    := number | name | name '(' expr (',' expr)* ')' | '(' expr ')'
//! ```
//!
//! Functions: sin cos tan exp log sqrt abs tanh sign step (Heaviside, step(0) = 0.5) min max pow
//! clamp(x, lo, hi). Constants: pi. Variables are resolved against a list of names at parse
//! time; an unknown name, a wrong argument count or a syntax error is an `InvalidInput` error that
//! says where.

use crate::error::SolveError;

#[derive(Clone, Copy, Debug)]
enum Op {
    Const(f64),
    Var(usize),
    Neg,
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    F1(fn(f64) -> f64),
    Min,
    Max,
    Clamp,
}

/// A compiled expression.
#[derive(Clone, Debug)]
pub struct Expr {
    source: String,
    program: Vec<Op>,
    max_stack: usize,
}

const STACK: usize = 64;

impl Expr {
    /// Parse `source` with the variables `names` (their order is the order of `eval`'s slice).
    pub fn parse(source: &str, names: &[&str]) -> Result<Expr, SolveError> {
        let tokens = tokenize(source)?;
        let mut p = Parser { tokens, pos: 0, names, program: Vec::new(), source };
        p.expr()?;
        if p.pos != p.tokens.len() {
            return Err(p.error("unexpected text after the end of the expression"));
        }
        let max_stack = stack_depth(&p.program);
        if max_stack > STACK {
            return Err(SolveError::InvalidInput(format!("expression {source:?} is nested too deeply")));
        }
        Ok(Expr { source: source.to_string(), program: p.program, max_stack })
    }

    pub fn source(&self) -> &str {
        &self.source
    }

    /// Evaluate with the variable values in the order of the names given to `parse`.
    #[inline]
    pub fn eval(&self, vars: &[f64]) -> f64 {
        let mut st = [0.0f64; STACK];
        let mut n = 0usize;
        for op in &self.program {
            match *op {
                Op::Const(c) => {
                    st[n] = c;
                    n += 1;
                }
                Op::Var(i) => {
                    st[n] = vars.get(i).copied().unwrap_or(f64::NAN);
                    n += 1;
                }
                Op::Neg => st[n - 1] = -st[n - 1],
                Op::F1(f) => st[n - 1] = f(st[n - 1]),
                Op::Clamp => {
                    n -= 2;
                    st[n - 1] = st[n - 1].max(st[n]).min(st[n + 1]);
                }
                binary => {
                    n -= 1;
                    let (a, b) = (st[n - 1], st[n]);
                    st[n - 1] = match binary {
                        Op::Add => a + b,
                        Op::Sub => a - b,
                        Op::Mul => a * b,
                        Op::Div => a / b,
                        Op::Pow => a.powf(b),
                        Op::Min => a.min(b),
                        Op::Max => a.max(b),
                        _ => f64::NAN,
                    };
                }
            }
        }
        if n == 1 {
            st[0]
        } else {
            f64::NAN
        }
    }

    /// Which variables the expression reads (indices into the names given to `parse`).
    pub fn variables(&self) -> Vec<usize> {
        let mut v: Vec<usize> = self.program.iter().filter_map(|op| if let Op::Var(i) = op { Some(*i) } else { None }).collect();
        v.sort_unstable();
        v.dedup();
        v
    }

    /// Stack depth the program needs (checked at parse time).
    pub fn stack_depth(&self) -> usize {
        self.max_stack
    }
}

fn stack_depth(program: &[Op]) -> usize {
    let (mut n, mut max) = (0i64, 0i64);
    for op in program {
        n += match op {
            Op::Const(_) | Op::Var(_) => 1,
            Op::Neg | Op::F1(_) => 0,
            Op::Clamp => -2,
            _ => -1,
        };
        max = max.max(n);
    }
    max as usize
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Sym(char),
}

fn tokenize(s: &str) -> Result<Vec<(Tok, usize)>, SolveError> {
    let b: Vec<char> = s.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || (c == '.' && i + 1 < b.len() && b[i + 1].is_ascii_digit()) {
            let start = i;
            while i < b.len() && (b[i].is_ascii_digit() || b[i] == '.') {
                i += 1;
            }
            if i < b.len() && (b[i] == 'e' || b[i] == 'E') {
                let save = i;
                i += 1;
                if i < b.len() && (b[i] == '+' || b[i] == '-') {
                    i += 1;
                }
                if i < b.len() && b[i].is_ascii_digit() {
                    while i < b.len() && b[i].is_ascii_digit() {
                        i += 1;
                    }
                } else {
                    i = save;
                }
            }
            let text: String = b[start..i].iter().collect();
            let v: f64 = text
                .parse()
                .map_err(|_| SolveError::InvalidInput(format!("bad number {text:?} at position {start} in {s:?}")))?;
            out.push((Tok::Num(v), start));
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < b.len() && (b[i].is_alphanumeric() || b[i] == '_') {
                i += 1;
            }
            out.push((Tok::Name(b[start..i].iter().collect()), start));
        } else if "+-*/^(),".contains(c) {
            out.push((Tok::Sym(c), i));
            i += 1;
        } else {
            return Err(SolveError::InvalidInput(format!("unexpected character {c:?} at position {i} in {s:?}")));
        }
    }
    Ok(out)
}

struct Parser<'a> {
    tokens: Vec<(Tok, usize)>,
    pos: usize,
    names: &'a [&'a str],
    program: Vec<Op>,
    source: &'a str,
}

impl<'a> Parser<'a> {
    fn error(&self, what: &str) -> SolveError {
        let at = self.tokens.get(self.pos).map_or(self.source.len(), |t| t.1);
        SolveError::InvalidInput(format!("{what} at position {at} in {:?}", self.source))
    }

    fn peek_sym(&self, c: char) -> bool {
        matches!(self.tokens.get(self.pos), Some((Tok::Sym(s), _)) if *s == c)
    }

    fn expect(&mut self, c: char) -> Result<(), SolveError> {
        if self.peek_sym(c) {
            self.pos += 1;
            Ok(())
        } else {
            Err(self.error(&format!("expected '{c}'")))
        }
    }

    fn expr(&mut self) -> Result<(), SolveError> {
        self.term()?;
        while self.peek_sym('+') || self.peek_sym('-') {
            let add = self.peek_sym('+');
            self.pos += 1;
            self.term()?;
            self.program.push(if add { Op::Add } else { Op::Sub });
        }
        Ok(())
    }

    fn term(&mut self) -> Result<(), SolveError> {
        self.unary()?;
        while self.peek_sym('*') || self.peek_sym('/') {
            let mul = self.peek_sym('*');
            self.pos += 1;
            self.unary()?;
            self.program.push(if mul { Op::Mul } else { Op::Div });
        }
        Ok(())
    }

    fn unary(&mut self) -> Result<(), SolveError> {
        if self.peek_sym('-') {
            self.pos += 1;
            self.unary()?;
            self.program.push(Op::Neg);
            return Ok(());
        }
        if self.peek_sym('+') {
            self.pos += 1;
            return self.unary();
        }
        self.power()
    }

    fn power(&mut self) -> Result<(), SolveError> {
        self.atom()?;
        if self.peek_sym('^') {
            self.pos += 1;
            self.unary()?; // right-associative, binds tighter than unary minus on its left
            self.program.push(Op::Pow);
        }
        Ok(())
    }

    fn atom(&mut self) -> Result<(), SolveError> {
        let tok = self.tokens.get(self.pos).cloned();
        match tok {
            Some((Tok::Num(v), _)) => {
                self.pos += 1;
                self.program.push(Op::Const(v));
                Ok(())
            }
            Some((Tok::Sym('('), _)) => {
                self.pos += 1;
                self.expr()?;
                self.expect(')')
            }
            Some((Tok::Name(name), _)) => {
                self.pos += 1;
                if self.peek_sym('(') {
                    self.pos += 1;
                    let mut n_args = 0;
                    if !self.peek_sym(')') {
                        loop {
                            self.expr()?;
                            n_args += 1;
                            if self.peek_sym(',') {
                                self.pos += 1;
                            } else {
                                break;
                            }
                        }
                    }
                    self.expect(')')?;
                    self.function(&name, n_args)
                } else if let Some(i) = self.names.iter().position(|n| *n == name) {
                    self.program.push(Op::Var(i));
                    Ok(())
                } else if name == "pi" {
                    self.program.push(Op::Const(std::f64::consts::PI));
                    Ok(())
                } else {
                    self.pos -= 1;
                    Err(self.error(&format!("unknown name {name:?} (known: {})", self.names.join(", "))))
                }
            }
            _ => Err(self.error("expected a number, a name or '('")),
        }
    }

    fn function(&mut self, name: &str, n_args: usize) -> Result<(), SolveError> {
        let f1: Option<fn(f64) -> f64> = match name {
            "sin" => Some(f64::sin),
            "cos" => Some(f64::cos),
            "tan" => Some(f64::tan),
            "exp" => Some(f64::exp),
            "log" => Some(f64::ln),
            "sqrt" => Some(f64::sqrt),
            "abs" => Some(f64::abs),
            "tanh" => Some(f64::tanh),
            "sign" => Some(|x: f64| if x > 0.0 { 1.0 } else if x < 0.0 { -1.0 } else { 0.0 }),
            "step" => Some(|x: f64| if x > 0.0 { 1.0 } else if x < 0.0 { 0.0 } else { 0.5 }),
            _ => None,
        };
        let (op, want) = match (f1, name) {
            (Some(f), _) => (Op::F1(f), 1),
            (None, "min") => (Op::Min, 2),
            (None, "max") => (Op::Max, 2),
            (None, "pow") => (Op::Pow, 2),
            (None, "clamp") => (Op::Clamp, 3),
            _ => return Err(self.error(&format!("unknown function {name:?}"))),
        };
        if n_args != want {
            return Err(self.error(&format!("{name} takes {want} argument(s), got {n_args}")));
        }
        self.program.push(op);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(s: &str, vars: &[(&str, f64)]) -> f64 {
        let names: Vec<&str> = vars.iter().map(|v| v.0).collect();
        let vals: Vec<f64> = vars.iter().map(|v| v.1).collect();
        Expr::parse(s, &names).unwrap().eval(&vals)
    }

    #[test]
    fn arithmetic_precedence_and_functions() {
        assert_eq!(ev("1 + 2 * 3", &[]), 7.0);
        assert_eq!(ev("(1 + 2) * 3", &[]), 9.0);
        assert_eq!(ev("-2^2", &[]), -4.0);
        assert_eq!(ev("2^3^2", &[]), 512.0);
        assert_eq!(ev("2^-1", &[]), 0.5);
        assert_eq!(ev("10 / 4 - 1", &[]), 1.5);
        assert!((ev("k * x * exp(-t / tau)", &[("k", 2.0), ("x", 3.0), ("t", 1.0), ("tau", 2.0)]) - 6.0 * (-0.5f64).exp()).abs() < 1e-15);
        assert_eq!(ev("max(x, 0) + min(x, 0)", &[("x", -3.0)]), -3.0);
        assert_eq!(ev("clamp(x, 0, 1)", &[("x", 4.0)]), 1.0);
        assert_eq!(ev("step(x) + sign(-x)", &[("x", 2.0)]), 0.0);
        assert_eq!(ev("1.5e-3 * 2E+2", &[]), 0.3);
        assert!((ev("sin(pi / 2)", &[]) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn errors_say_what_and_where() {
        let msg = |s: &str| match Expr::parse(s, &["x"]) {
            Err(SolveError::InvalidInput(m)) => m,
            other => panic!("{other:?}"),
        };
        assert!(msg("x +").contains("expected a number"));
        assert!(msg("y * 2").contains("unknown name \"y\""));
        assert!(msg("foo(x)").contains("unknown function"));
        assert!(msg("max(x)").contains("takes 2"));
        assert!(msg("(x").contains("expected ')'"));
        assert!(msg("x $ 2").contains("unexpected character"));
        assert!(msg("x x").contains("unexpected text"));
    }

    #[test]
    fn variables_lists_what_is_read() {
        let e = Expr::parse("a * c + c", &["a", "b", "c"]).unwrap();
        assert_eq!(e.variables(), vec![0, 2]);
    }
}
