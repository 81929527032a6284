//! Scalar expressions of the reference position and the load parameter, as written in scene
//! files: `theta = "1 + 0.3*r"`, `displacement = ["0", "0.1*t*z", "0"]`.
//!
//! Grammar (recursive descent, compiled once to a small tree):
//!
//! ```text
//! expr    := term (('+' | '-') term)*
//! term    := unary (('*' | '/') unary)*
//! unary   := ('-' | '+') unary | power
//! power   := primary ('^' unary)?          right-associative: 2^3^2 = 2^9
//! primary := number | variable | 'pi' | function '(' expr (',' expr)* ')' | '(' expr ')'
//! ```
//!
//! Numbers are decimal with an optional exponent (`2`, `0.5`, `.5`, `1e-3`, `2.5E+2`).
//! Variables: `x`, `y`, `z` (components of the reference position X), `r` = |X| and `t`
//! (the load parameter, 0 to 1). Functions: `sqrt exp log sin cos tan abs tanh` (one
//! argument; `log` is the natural logarithm) and `min max pow` (two arguments). The unary
//! minus binds more loosely than `^`: `-2^2` is −4, as in mathematics.
//!
//! Nesting is bounded: parentheses, function calls, unary signs and the exponent of `^`
//! each open one level, and at most [`MAX_NESTING`] levels may be open at once (`((x))` has
//! two, `--x` two, `2^3^2` two); deeper expressions are an error at the column where the
//! limit is passed. Left-associative chains (`1 + 2 + ... + n`) open no level and may be
//! of any length. An expression is compiled to postfix code and evaluated on a value stack
//! without recursion, so neither parsing nor evaluation recurses deeper than the limit.

use std::fmt;
use std::str::FromStr;

/// The most levels of nesting an expression may have: parentheses, function calls, unary
/// signs and exponents of `^` each open one. Real formulas stay far below it; the bound keeps
/// the parser's recursion (and its stack) small whatever the input.
pub const MAX_NESTING: usize = 64;

/// A parse error: what is wrong and the 1-based character column where it was found.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("column {column}: {message}")]
pub struct ExprError {
    /// 1-based column (in characters) of the problem within the expression.
    pub column: usize,
    /// What is wrong.
    pub message: String,
}

/// A variable of an expression.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Var {
    /// X₁, the first component of the reference position.
    X,
    /// X₂.
    Y,
    /// X₃.
    Z,
    /// |X|, the distance of the reference position from the origin.
    R,
    /// The load parameter t ∈ [0, 1].
    T,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Func1 {
    Sqrt,
    Exp,
    Log,
    Sin,
    Cos,
    Tan,
    Abs,
    Tanh,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Func2 {
    Min,
    Max,
    Pow,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Func {
    One(Func1),
    Two(Func2),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

/// One instruction of a compiled expression: the tree in postfix order, evaluated on a
/// value stack (no recursion at evaluation, however long the expression).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Const(f64),
    Var(Var),
    Neg,
    Bin(BinOp),
    Call1(Func1),
    Call2(Func2),
}

impl Op {
    /// How the instruction changes the height of the value stack.
    fn stack_change(self) -> isize {
        match self {
            Op::Const(_) | Op::Var(_) => 1,
            Op::Neg | Op::Call1(_) => 0,
            Op::Bin(_) | Op::Call2(_) => -1,
        }
    }
}

fn apply_bin(op: BinOp, a: f64, b: f64) -> f64 {
    match op {
        BinOp::Add => a + b,
        BinOp::Sub => a - b,
        BinOp::Mul => a * b,
        BinOp::Div => a / b,
        BinOp::Pow => a.powf(b),
    }
}

fn apply1(f: Func1, a: f64) -> f64 {
    match f {
        Func1::Sqrt => a.sqrt(),
        Func1::Exp => a.exp(),
        Func1::Log => a.ln(),
        Func1::Sin => a.sin(),
        Func1::Cos => a.cos(),
        Func1::Tan => a.tan(),
        Func1::Abs => a.abs(),
        Func1::Tanh => a.tanh(),
    }
}

fn apply2(f: Func2, a: f64, b: f64) -> f64 {
    match f {
        Func2::Min => a.min(b),
        Func2::Max => a.max(b),
        Func2::Pow => a.powf(b),
    }
}

/// Value-stack slots kept on the machine stack at evaluation; deeper expressions (rare: it
/// takes nesting) use a heap buffer.
const INLINE_STACK: usize = 16;

/// A compiled expression of x, y, z, r = |X| and t. Cheap to evaluate, `Send + Sync`, and
/// remembers its source text (which is what it serializes to).
///
/// ```
/// use immergrow::scene::expr::Expr;
///
/// let theta: Expr = "1 + 0.3*r".parse().unwrap();
/// assert!((theta.eval([0.6, 0.8, 0.0], 1.0) - 1.3).abs() < 1e-15);
/// assert!(!theta.uses_t());
/// let err = "1 + * 2".parse::<Expr>().unwrap_err();
/// assert_eq!(err.column, 5);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Expr {
    source: String,
    /// The expression in postfix order.
    code: Vec<Op>,
    /// The largest height of the value stack while `code` runs.
    stack: usize,
}

impl Expr {
    /// Parses `source`; the error names the 1-based column of the problem. Expressions may
    /// nest at most [`MAX_NESTING`] levels deep.
    pub fn parse(source: &str) -> Result<Self, ExprError> {
        let tokens = tokenize(source)?;
        let mut parser = Parser {
            tokens,
            pos: 0,
            depth: 0,
            code: Vec::new(),
            height: 0,
            max_height: 0,
        };
        parser.expr()?;
        if let Some(tok) = parser.peek() {
            return Err(ExprError {
                column: tok.column,
                message: format!("unexpected {} after the end of the expression", tok.kind.describe()),
            });
        }
        Ok(Self {
            source: source.to_owned(),
            code: parser.code,
            stack: parser.max_height,
        })
    }

    /// A constant expression, written as `value` (shortest round-trip form).
    pub fn constant(value: f64) -> Self {
        Self {
            source: format!("{value:?}"),
            code: vec![Op::Const(value)],
            stack: 1,
        }
    }

    /// The value at the reference position `x` and load parameter `t`. Follows IEEE
    /// arithmetic: `log(-1)` is NaN and `1/0` is infinite; callers check finiteness.
    pub fn eval(&self, x: [f64; 3], t: f64) -> f64 {
        if self.stack <= INLINE_STACK {
            self.run(&mut [0.0; INLINE_STACK], x, t)
        } else {
            self.run(&mut vec![0.0; self.stack], x, t)
        }
    }

    /// Runs the postfix code on `stack` (at least `self.stack` slots): each instruction
    /// pops its operands and pushes its result; the parser checked the heights, so that
    /// every operand is there and the result is the one value left.
    fn run(&self, stack: &mut [f64], x: [f64; 3], t: f64) -> f64 {
        let mut top = 0;
        for op in &self.code {
            match *op {
                Op::Const(c) => {
                    stack[top] = c;
                    top += 1;
                }
                Op::Var(v) => {
                    stack[top] = match v {
                        Var::X => x[0],
                        Var::Y => x[1],
                        Var::Z => x[2],
                        Var::R => (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt(),
                        Var::T => t,
                    };
                    top += 1;
                }
                Op::Neg => stack[top - 1] = -stack[top - 1],
                Op::Call1(f) => stack[top - 1] = apply1(f, stack[top - 1]),
                Op::Bin(op) => {
                    top -= 1;
                    stack[top - 1] = apply_bin(op, stack[top - 1], stack[top]);
                }
                Op::Call2(f) => {
                    top -= 1;
                    stack[top - 1] = apply2(f, stack[top - 1], stack[top]);
                }
            }
        }
        stack[0]
    }

    /// The source text as written.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Whether the expression mentions `var`.
    pub fn uses(&self, var: Var) -> bool {
        self.code.contains(&Op::Var(var))
    }

    /// Whether the expression mentions the load parameter `t`.
    pub fn uses_t(&self) -> bool {
        self.uses(Var::T)
    }

    /// The number of operations (numbers, variables, operators and calls) of the
    /// expression: the cost of one evaluation.
    pub fn size(&self) -> usize {
        self.code.len()
    }
}

impl FromStr for Expr {
    type Err = ExprError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Self::parse(s)
    }
}

impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.source)
    }
}

impl serde::Serialize for Expr {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(&self.source)
    }
}

#[derive(Debug, Clone, PartialEq)]
enum TokenKind {
    Number(f64),
    Ident(String),
    Op(char),
    LParen,
    RParen,
    Comma,
}

impl TokenKind {
    fn describe(&self) -> String {
        match self {
            TokenKind::Number(v) => format!("number {v}"),
            TokenKind::Ident(name) => format!("`{name}`"),
            TokenKind::Op(c) => format!("`{c}`"),
            TokenKind::LParen => "`(`".into(),
            TokenKind::RParen => "`)`".into(),
            TokenKind::Comma => "`,`".into(),
        }
    }
}

#[derive(Debug, Clone)]
struct Token {
    kind: TokenKind,
    /// 1-based character column of the token's first character.
    column: usize,
}

fn tokenize(source: &str) -> Result<Vec<Token>, ExprError> {
    let chars: Vec<char> = source.chars().collect();
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let column = i + 1;
        if c.is_whitespace() {
            i += 1;
            continue;
        }
        let kind = if c.is_ascii_digit() || c == '.' {
            let (value, end) = number(&chars, i)?;
            i = end;
            TokenKind::Number(value)
        } else if c.is_ascii_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_ascii_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            TokenKind::Ident(chars[start..i].iter().collect())
        } else {
            i += 1;
            match c {
                '+' | '-' | '*' | '/' | '^' => TokenKind::Op(c),
                '(' => TokenKind::LParen,
                ')' => TokenKind::RParen,
                ',' => TokenKind::Comma,
                _ => {
                    return Err(ExprError {
                        column,
                        message: format!("unexpected character `{c}`"),
                    })
                }
            }
        };
        tokens.push(Token { kind, column });
    }
    Ok(tokens)
}

/// Scans a decimal number starting at `start`: digits, an optional fraction and an
/// optional exponent. Returns the value and the index after it.
fn number(chars: &[char], start: usize) -> Result<(f64, usize), ExprError> {
    let malformed = |end: usize| ExprError {
        column: start + 1,
        message: format!("malformed number `{}`", chars[start..end].iter().collect::<String>()),
    };
    let digits = |mut i: usize| {
        while i < chars.len() && chars[i].is_ascii_digit() {
            i += 1;
        }
        i
    };
    let mut i = digits(start);
    let mut mantissa_digits = i - start;
    if i < chars.len() && chars[i] == '.' {
        let after = digits(i + 1);
        mantissa_digits += after - (i + 1);
        i = after;
    }
    if mantissa_digits == 0 {
        return Err(malformed(i));
    }
    if i < chars.len() && (chars[i] == 'e' || chars[i] == 'E') {
        let mut j = i + 1;
        if j < chars.len() && (chars[j] == '+' || chars[j] == '-') {
            j += 1;
        }
        let end = digits(j);
        if end == j {
            return Err(malformed(end.max(i + 1)));
        }
        i = end;
    }
    // A number glued to a letter (`2x`, `1.5e3y`) is a typo, not an implicit product.
    if i < chars.len() && (chars[i].is_ascii_alphabetic() || chars[i] == '_' || chars[i] == '.') {
        let mut end = i;
        while end < chars.len() && (chars[end].is_ascii_alphanumeric() || chars[end] == '_' || chars[end] == '.') {
            end += 1;
        }
        return Err(malformed(end));
    }
    let text: String = chars[start..i].iter().collect();
    text.parse::<f64>().map(|v| (v, i)).map_err(|_| malformed(i))
}

struct Parser {
    tokens: Vec<Token>,
    pos: usize,
    /// Levels of nesting entered and not yet left (at most [`MAX_NESTING`]).
    depth: usize,
    /// The postfix code emitted so far.
    code: Vec<Op>,
    /// The height of the value stack after `code`, and its largest value.
    height: usize,
    max_height: usize,
}

impl Parser {
    fn peek(&self) -> Option<&Token> {
        self.tokens.get(self.pos)
    }

    fn next(&mut self) -> Option<Token> {
        let tok = self.tokens.get(self.pos).cloned();
        self.pos += 1;
        tok
    }

    /// Column just past the last token, for "unexpected end" errors.
    fn end_column(&self) -> usize {
        self.tokens.last().map_or(1, |t| {
            t.column
                + match &t.kind {
                    TokenKind::Ident(s) => s.chars().count(),
                    _ => 1,
                }
        })
    }

    fn peek_op(&self, ops: &[char]) -> Option<char> {
        match self.peek() {
            Some(Token {
                kind: TokenKind::Op(c), ..
            }) if ops.contains(c) => Some(*c),
            _ => None,
        }
    }

    /// Appends one instruction, keeping track of the value stack's height.
    fn emit(&mut self, op: Op) {
        self.height = self.height.saturating_add_signed(op.stack_change());
        self.max_height = self.max_height.max(self.height);
        self.code.push(op);
    }

    /// Runs `inner` one level of nesting deeper; the level is opened by the token at
    /// `column`. Every recursion of the parser passes through here, so that its depth is
    /// bounded by [`MAX_NESTING`] whatever the input.
    fn nested(
        &mut self,
        column: usize,
        inner: impl FnOnce(&mut Self) -> Result<(), ExprError>,
    ) -> Result<(), ExprError> {
        if self.depth >= MAX_NESTING {
            return Err(ExprError {
                column,
                message: format!(
                    "the expression nests deeper than {MAX_NESTING} levels (parentheses, function calls, signs \
                     and powers each open one)"
                ),
            });
        }
        self.depth += 1;
        let result = inner(self);
        self.depth -= 1;
        result
    }

    fn expr(&mut self) -> Result<(), ExprError> {
        self.term()?;
        while let Some(op) = self.peek_op(&['+', '-']) {
            self.pos += 1;
            self.term()?;
            self.emit(Op::Bin(if op == '+' { BinOp::Add } else { BinOp::Sub }));
        }
        Ok(())
    }

    fn term(&mut self) -> Result<(), ExprError> {
        self.unary()?;
        while let Some(op) = self.peek_op(&['*', '/']) {
            self.pos += 1;
            self.unary()?;
            self.emit(Op::Bin(if op == '*' { BinOp::Mul } else { BinOp::Div }));
        }
        Ok(())
    }

    fn unary(&mut self) -> Result<(), ExprError> {
        let Some(sign) = self.peek_op(&['-', '+']) else {
            return self.power();
        };
        let column = self.peek().map_or(1, |t| t.column);
        self.pos += 1;
        self.nested(column, Self::unary)?;
        if sign == '-' {
            self.emit(Op::Neg);
        }
        Ok(())
    }

    fn power(&mut self) -> Result<(), ExprError> {
        self.primary()?;
        if self.peek_op(&['^']).is_some() {
            let column = self.peek().map_or(1, |t| t.column);
            self.pos += 1;
            // The exponent is a unary: right-associative, and 2^-1 is allowed.
            self.nested(column, Self::unary)?;
            self.emit(Op::Bin(BinOp::Pow));
        }
        Ok(())
    }

    fn primary(&mut self) -> Result<(), ExprError> {
        let end = self.end_column();
        let Some(tok) = self.next() else {
            return Err(ExprError {
                column: end,
                message: "unexpected end of the expression: a number, variable or `(` is missing".into(),
            });
        };
        match tok.kind {
            TokenKind::Number(v) => {
                self.emit(Op::Const(v));
                Ok(())
            }
            TokenKind::LParen => {
                self.nested(tok.column, Self::expr)?;
                self.expect_rparen(tok.column)
            }
            TokenKind::Ident(name) => self.identifier(&name, tok.column),
            other => Err(ExprError {
                column: tok.column,
                message: format!("unexpected {}: a number, variable or `(` is expected", other.describe()),
            }),
        }
    }

    fn expect_rparen(&mut self, open_column: usize) -> Result<(), ExprError> {
        match self.next() {
            Some(Token {
                kind: TokenKind::RParen,
                ..
            }) => Ok(()),
            Some(tok) => Err(ExprError {
                column: tok.column,
                message: format!(
                    "expected `)` (for the `(` at column {open_column}), found {}",
                    tok.kind.describe()
                ),
            }),
            None => Err(ExprError {
                column: self.end_column(),
                message: format!("missing `)` for the `(` at column {open_column}"),
            }),
        }
    }

    fn identifier(&mut self, name: &str, column: usize) -> Result<(), ExprError> {
        let var = match name {
            "x" => Some(Var::X),
            "y" => Some(Var::Y),
            "z" => Some(Var::Z),
            "r" => Some(Var::R),
            "t" => Some(Var::T),
            _ => None,
        };
        if let Some(v) = var {
            self.emit(Op::Var(v));
            return Ok(());
        }
        if name == "pi" {
            self.emit(Op::Const(std::f64::consts::PI));
            return Ok(());
        }
        let func = match name {
            "sqrt" => Func::One(Func1::Sqrt),
            "exp" => Func::One(Func1::Exp),
            "log" => Func::One(Func1::Log),
            "sin" => Func::One(Func1::Sin),
            "cos" => Func::One(Func1::Cos),
            "tan" => Func::One(Func1::Tan),
            "abs" => Func::One(Func1::Abs),
            "tanh" => Func::One(Func1::Tanh),
            "min" => Func::Two(Func2::Min),
            "max" => Func::Two(Func2::Max),
            "pow" => Func::Two(Func2::Pow),
            _ => {
                return Err(ExprError {
                    column,
                    message: format!(
                        "unknown name `{name}`: variables are x, y, z, r, t; the constant is pi; functions are \
                         sqrt, exp, log, sin, cos, tan, abs, tanh, min, max, pow"
                    ),
                })
            }
        };
        let given = self.arguments(name, column)?;
        let (expected, op) = match func {
            Func::One(f) => (1, Op::Call1(f)),
            Func::Two(f) => (2, Op::Call2(f)),
        };
        if given != expected {
            return Err(ExprError {
                column,
                message: format!(
                    "`{name}` takes {expected} argument{}, {given} given",
                    if expected == 1 { "" } else { "s" }
                ),
            });
        }
        self.emit(op);
        Ok(())
    }

    /// Parses a parenthesised argument list (one level of nesting) and returns the number
    /// of arguments, whose code is emitted in order.
    fn arguments(&mut self, name: &str, column: usize) -> Result<usize, ExprError> {
        match self.next() {
            Some(Token {
                kind: TokenKind::LParen,
                column: open,
            }) => {
                let mut count = 0;
                self.nested(open, |p| {
                    p.expr()?;
                    count += 1;
                    while let Some(Token {
                        kind: TokenKind::Comma, ..
                    }) = p.peek()
                    {
                        p.pos += 1;
                        p.expr()?;
                        count += 1;
                    }
                    Ok(())
                })?;
                self.expect_rparen(open)?;
                Ok(count)
            }
            _ => Err(ExprError {
                column,
                message: format!("the function `{name}` needs its arguments in parentheses, e.g. `{name}(r)`"),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn eval(s: &str, x: [f64; 3], t: f64) -> f64 {
        Expr::parse(s).unwrap_or_else(|e| panic!("{s}: {e}")).eval(x, t)
    }

    #[test]
    fn precedence_and_associativity_follow_mathematics() {
        let x = [0.0; 3];
        assert_eq!(eval("1 + 2*3", x, 0.0), 7.0);
        assert_eq!(eval("(1 + 2)*3", x, 0.0), 9.0);
        assert_eq!(eval("2^3^2", x, 0.0), 512.0);
        assert_eq!(eval("-2^2", x, 0.0), -4.0);
        assert_eq!(eval("2^-1", x, 0.0), 0.5);
        assert_eq!(eval("8/4/2", x, 0.0), 1.0);
        assert_eq!(eval("1 - 2 - 3", x, 0.0), -4.0);
        assert_eq!(eval("--3", x, 0.0), 3.0);
        assert_eq!(eval("+3", x, 0.0), 3.0);
        assert_eq!(eval("2*-3", x, 0.0), -6.0);
    }

    #[test]
    fn numbers_variables_functions_and_pi() {
        let x = [3.0, 4.0, 12.0];
        assert_eq!(eval("1e-3", x, 0.0), 1e-3);
        assert_eq!(eval("2.5E+2", x, 0.0), 250.0);
        assert_eq!(eval(".5", x, 0.0), 0.5);
        assert_eq!(eval("5.", x, 0.0), 5.0);
        assert_eq!(eval("r", x, 0.0), 13.0);
        assert_eq!(eval("x + 10*y + 100*z + 1000*t", x, 2.0), 3.0 + 40.0 + 1200.0 + 2000.0);
        assert_eq!(eval("pi", x, 0.0), std::f64::consts::PI);
        assert_eq!(eval("min(x, y) + max(x, y)", x, 0.0), 7.0);
        assert_eq!(eval("pow(2, 10)", x, 0.0), 1024.0);
        assert_eq!(eval("abs(-x)", x, 0.0), 3.0);
        assert_eq!(eval("sqrt(x*x + y*y)", x, 0.0), 5.0);
        assert!((eval("log(exp(2))", x, 0.0) - 2.0).abs() < 1e-15);
        assert!((eval("sin(pi/2) + cos(0) + tan(0) + tanh(0)", x, 0.0) - 2.0).abs() < 1e-15);
    }

    #[test]
    fn t_dependence_is_reported() {
        assert!(Expr::parse("1 + 0.3*t*r").unwrap().uses_t());
        assert!(!Expr::parse("1 + 0.3*r").unwrap().uses_t());
        assert!(Expr::parse("x").unwrap().uses(Var::X));
    }

    #[test]
    fn errors_name_the_column() {
        let cases = [
            ("1 + * 2", 5, "unexpected `*`"),
            ("1 + q", 5, "unknown name `q`"),
            ("sqrt 2", 1, "parentheses"),
            ("(1 + 2", 7, "missing `)`"),
            ("1 + 2)", 6, "after the end"),
            ("2x", 1, "malformed number `2x`"),
            ("1e", 1, "malformed number"),
            ("1 +", 4, "unexpected end"),
            ("min(1)", 1, "takes 2 arguments, 1 given"),
            ("sin(1, 2)", 1, "takes 1 argument, 2 given"),
            ("3 $ 4", 3, "unexpected character `$`"),
            ("", 1, "unexpected end"),
            ("1 .", 3, "malformed number `.`"),
        ];
        for (src, column, text) in cases {
            let err = Expr::parse(src).unwrap_err();
            assert_eq!(err.column, column, "{src}: {err}");
            assert!(err.message.contains(text), "{src}: {err}");
        }
    }

    #[test]
    fn serializes_as_its_source_and_is_send_sync() {
        fn send_sync<T: Send + Sync>() {}
        send_sync::<Expr>();
        let e = Expr::parse("1 + 0.3*r").unwrap();
        assert_eq!(serde_json::to_string(&e).unwrap(), "\"1 + 0.3*r\"");
        assert_eq!(Expr::constant(0.25).eval([0.0; 3], 0.0), 0.25);
        assert_eq!(
            Expr::parse(Expr::constant(-1e-7).source()).unwrap().eval([0.0; 3], 0.0),
            -1e-7
        );
    }

    /// A random formula: written as text for the parser, evaluated by Rust directly.
    #[derive(Debug, Clone)]
    enum Formula {
        Const(f64),
        Var(usize),
        Add(Box<Formula>, Box<Formula>),
        Sub(Box<Formula>, Box<Formula>),
        Mul(Box<Formula>, Box<Formula>),
        Div(Box<Formula>, Box<Formula>),
        Neg(Box<Formula>),
        Sin(Box<Formula>),
        SqrtAbs(Box<Formula>),
        ExpNegAbs(Box<Formula>),
        Max(Box<Formula>, Box<Formula>),
        Square(Box<Formula>),
    }

    impl Formula {
        fn text(&self) -> String {
            match self {
                Formula::Const(c) => format!("{c:?}"),
                Formula::Var(i) => ["x", "y", "z", "t", "r"][*i].to_string(),
                Formula::Add(a, b) => format!("({}) + ({})", a.text(), b.text()),
                Formula::Sub(a, b) => format!("{} - ({})", a.text(), b.text()),
                Formula::Mul(a, b) => format!("({})*({})", a.text(), b.text()),
                Formula::Div(a, b) => format!("({}) / ({})", a.text(), b.text()),
                Formula::Neg(a) => format!("-({})", a.text()),
                Formula::Sin(a) => format!("sin({})", a.text()),
                Formula::SqrtAbs(a) => format!("sqrt(abs({}))", a.text()),
                Formula::ExpNegAbs(a) => format!("exp(-abs({}))", a.text()),
                Formula::Max(a, b) => format!("max({}, {})", a.text(), b.text()),
                Formula::Square(a) => format!("({})^2", a.text()),
            }
        }

        fn value(&self, x: [f64; 3], t: f64) -> f64 {
            match self {
                Formula::Const(c) => *c,
                Formula::Var(3) => t,
                Formula::Var(4) => (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt(),
                Formula::Var(i) => x[*i],
                Formula::Add(a, b) => a.value(x, t) + b.value(x, t),
                Formula::Sub(a, b) => a.value(x, t) - b.value(x, t),
                Formula::Mul(a, b) => a.value(x, t) * b.value(x, t),
                Formula::Div(a, b) => a.value(x, t) / b.value(x, t),
                Formula::Neg(a) => -a.value(x, t),
                Formula::Sin(a) => a.value(x, t).sin(),
                Formula::SqrtAbs(a) => a.value(x, t).abs().sqrt(),
                Formula::ExpNegAbs(a) => (-a.value(x, t).abs()).exp(),
                Formula::Max(a, b) => a.value(x, t).max(b.value(x, t)),
                Formula::Square(a) => a.value(x, t).powi(2),
            }
        }
    }

    fn formula() -> impl Strategy<Value = Formula> {
        let leaf = prop_oneof![
            (0.1..10.0f64).prop_map(Formula::Const),
            (0usize..5).prop_map(Formula::Var)
        ];
        leaf.prop_recursive(4, 32, 2, |inner| {
            let pair = || (inner.clone(), inner.clone());
            prop_oneof![
                pair().prop_map(|(a, b)| Formula::Add(Box::new(a), Box::new(b))),
                pair().prop_map(|(a, b)| Formula::Sub(Box::new(a), Box::new(b))),
                pair().prop_map(|(a, b)| Formula::Mul(Box::new(a), Box::new(b))),
                pair().prop_map(|(a, b)| Formula::Div(Box::new(a), Box::new(b))),
                pair().prop_map(|(a, b)| Formula::Max(Box::new(a), Box::new(b))),
                inner.clone().prop_map(|a| Formula::Neg(Box::new(a))),
                inner.clone().prop_map(|a| Formula::Sin(Box::new(a))),
                inner.clone().prop_map(|a| Formula::SqrtAbs(Box::new(a))),
                inner.clone().prop_map(|a| Formula::ExpNegAbs(Box::new(a))),
                inner.clone().prop_map(|a| Formula::Square(Box::new(a))),
            ]
        })
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(300))]
        #[test]
        fn evaluates_like_the_rust_formula(
            f in formula(),
            x in prop::array::uniform3(-2.0..2.0f64),
            t in 0.0..1.0f64,
        ) {
            let text = f.text();
            let expected = f.value(x, t);
            let got = Expr::parse(&text).map_err(|e| TestCaseError::fail(format!("{text}: {e}")))?.eval(x, t);
            if expected.is_finite() {
                prop_assert!((got - expected).abs() <= 1e-12 * expected.abs().max(1.0), "{} = {} != {}", text, got, expected);
            } else {
                prop_assert!(got.is_nan() == expected.is_nan() || got == expected);
            }
        }
    }
}
