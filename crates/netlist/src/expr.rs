//! Parameter expressions: the part of a netlist string after a leading `=`.
//!
//! Grammar, loosest binding first:
//!
//! ```text
//! expr    := or
//! or      := and ('||' and)*
//! and     := cmp ('&&' cmp)*
//! cmp     := sum (('<' | '<=' | '>' | '>=' | '==' | '!=') sum)?   (not chained)
//! sum     := product (('+' | '-') product)*
//! product := unary (('*' | '/') unary)*
//! unary   := ('-' | '+' | '!') unary | power
//! power   := primary ('^' unary)?                                 (right-assoc)
//! primary := number | `pi` | name | func '(' expr (',' expr)* ')' | '(' expr ')'
//! name    := [A-Za-z_][A-Za-z0-9_]* ('.' [A-Za-z0-9_]+)*
//! ```
//!
//! So `-2^2` is `-(2^2)` = −4 and `2^3^2` = 2^9. Comparisons and logic give
//! 1 (true) or 0 (false); any non-zero value is true.

use std::fmt;

use thiserror::Error;

use crate::units::Dimension;

/// A parsed expression.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    Num(f64),
    Ident(String),
    Neg(Box<Expr>),
    Not(Box<Expr>),
    Bin(BinOp, Box<Expr>, Box<Expr>),
    Call(Func, Vec<Expr>),
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

impl BinOp {
    pub fn symbol(self) -> &'static str {
        match self {
            Self::Add => "+",
            Self::Sub => "-",
            Self::Mul => "*",
            Self::Div => "/",
            Self::Pow => "^",
            Self::Lt => "<",
            Self::Le => "<=",
            Self::Gt => ">",
            Self::Ge => ">=",
            Self::Eq => "==",
            Self::Ne => "!=",
            Self::And => "&&",
            Self::Or => "||",
        }
    }

    fn prec(self) -> u8 {
        match self {
            Self::Or => P_OR,
            Self::And => P_AND,
            Self::Lt | Self::Le | Self::Gt | Self::Ge | Self::Eq | Self::Ne => P_CMP,
            Self::Add | Self::Sub => P_SUM,
            Self::Mul | Self::Div => P_PRODUCT,
            Self::Pow => P_POWER,
        }
    }

    fn is_comparison(self) -> bool {
        self.prec() == P_CMP
    }
}

const P_OR: u8 = 1;
const P_AND: u8 = 2;
const P_CMP: u8 = 3;
const P_SUM: u8 = 4;
const P_PRODUCT: u8 = 5;
const P_UNARY: u8 = 6;
const P_POWER: u8 = 7;
const P_ATOM: u8 = 8;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Func {
    Sin,
    Cos,
    Tan,
    Asin,
    Acos,
    Atan,
    Atan2,
    Exp,
    Log,
    Log10,
    Sqrt,
    Abs,
    Sign,
    Min,
    Max,
    /// `if(cond, a, b)`: `a` where `cond` is non-zero, else `b`.
    If,
    Tanh,
    /// `der(e)`: the time derivative, in component equations only (not in
    /// parameter expressions, which are constants of a run).
    Der,
}

impl Func {
    /// The functions of parameter expressions: the symbolic core's unary and
    /// binary operations, one for one (`der` is for equations only).
    pub const ALL: [Func; 17] = [
        Func::Sin,
        Func::Cos,
        Func::Tan,
        Func::Asin,
        Func::Acos,
        Func::Atan,
        Func::Atan2,
        Func::Exp,
        Func::Log,
        Func::Log10,
        Func::Sqrt,
        Func::Abs,
        Func::Sign,
        Func::Min,
        Func::Max,
        Func::If,
        Func::Tanh,
    ];

    pub fn name(self) -> &'static str {
        match self {
            Self::Sin => "sin",
            Self::Cos => "cos",
            Self::Tan => "tan",
            Self::Asin => "asin",
            Self::Acos => "acos",
            Self::Atan => "atan",
            Self::Atan2 => "atan2",
            Self::Exp => "exp",
            Self::Log => "log",
            Self::Log10 => "log10",
            Self::Sqrt => "sqrt",
            Self::Abs => "abs",
            Self::Sign => "sign",
            Self::Min => "min",
            Self::Max => "max",
            Self::If => "if",
            Self::Tanh => "tanh",
            Self::Der => "der",
        }
    }

    pub fn from_name(name: &str) -> Option<Func> {
        Self::ALL
            .into_iter()
            .chain([Func::Der])
            .find(|f| f.name() == name)
    }

    /// Allowed number of arguments: (min, max). `min` and `max` take two or more.
    pub fn arity(self) -> (usize, usize) {
        match self {
            Self::Atan2 => (2, 2),
            Self::Min | Self::Max => (2, usize::MAX),
            Self::If => (3, 3),
            _ => (1, 1),
        }
    }

    fn arity_text(self) -> &'static str {
        match self {
            Self::Atan2 => "2 arguments",
            Self::Min | Self::Max => "2 or more arguments",
            Self::If => "3 arguments (condition, value if true, value if false)",
            _ => "1 argument",
        }
    }
}

/// A syntax error in an expression.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("at column {}: {message}", .offset + 1)]
pub struct ExprError {
    /// 0-based character offset into the expression source.
    pub offset: usize,
    pub message: String,
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum EvalError {
    #[error("unknown name `{0}`")]
    UnknownName(String),
    #[error("`{func}` called with {got} arguments")]
    Arity { func: &'static str, got: usize },
    #[error(
        "`der()` is a time derivative: it belongs in component equations, not in a parameter value"
    )]
    Derivative,
}

/// A dimension, or "any": a plain SI number that adopts whatever dimension
/// its use needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DimOrAny {
    Dim(Dimension),
    Any,
}

#[derive(Debug, Clone, PartialEq, Error)]
pub enum DimError {
    #[error("unknown name `{0}`")]
    UnknownName(String),
    #[error("`{op}` needs operands of the same dimension, found {left} and {right}")]
    Mismatch {
        op: String,
        left: Dimension,
        right: Dimension,
    },
    #[error("{what} must be dimensionless, found {found}")]
    NotDimensionless { what: String, found: Dimension },
    #[error("a power of a quantity in {base} needs a constant exponent")]
    NonConstantExponent { base: Dimension },
    #[error("({base})^{exponent} is not a whole dimension")]
    FractionalPower { base: Dimension, exponent: f64 },
    #[error("dimension exponent out of range")]
    Range,
}

// ---------------------------------------------------------------- parsing

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    LParen,
    RParen,
    Comma,
    Op(&'static str),
    End,
}

struct Lexer {
    chars: Vec<char>,
    pos: usize,
}

fn is_ident_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}

fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

impl Lexer {
    fn err(&self, offset: usize, message: impl Into<String>) -> ExprError {
        ExprError {
            offset,
            message: message.into(),
        }
    }

    fn peek_at(&self, i: usize) -> Option<char> {
        self.chars.get(i).copied()
    }

    /// Next token and its start offset.
    fn next(&mut self) -> Result<(Tok, usize), ExprError> {
        while self.peek_at(self.pos).is_some_and(char::is_whitespace) {
            self.pos += 1;
        }
        let start = self.pos;
        let Some(c) = self.peek_at(start) else {
            return Ok((Tok::End, start));
        };
        let next = self.peek_at(start + 1);
        let two = |s: &'static str| (Tok::Op(s), 2usize);
        let one = |s: &'static str| (Tok::Op(s), 1usize);
        let (tok, len) = match c {
            '(' => (Tok::LParen, 1),
            ')' => (Tok::RParen, 1),
            ',' => (Tok::Comma, 1),
            '+' | '-' | '*' | '/' | '^' => (
                Tok::Op(match c {
                    '+' => "+",
                    '-' => "-",
                    '*' => "*",
                    '/' => "/",
                    _ => "^",
                }),
                1,
            ),
            '<' if next == Some('=') => two("<="),
            '<' => one("<"),
            '>' if next == Some('=') => two(">="),
            '>' => one(">"),
            '=' if next == Some('=') => two("=="),
            '=' => return Err(self.err(start, "`=` alone is not an operator (compare with `==`)")),
            '!' if next == Some('=') => two("!="),
            '!' => one("!"),
            '&' if next == Some('&') => two("&&"),
            '&' => return Err(self.err(start, "expected `&&`")),
            '|' if next == Some('|') => two("||"),
            '|' => return Err(self.err(start, "expected `||`")),
            c if c.is_ascii_digit() || (c == '.' && next.is_some_and(|n| n.is_ascii_digit())) => {
                return self.number(start);
            }
            c if is_ident_start(c) => return Ok((self.name(start), start)),
            c => return Err(self.err(start, format!("unexpected character `{c}`"))),
        };
        self.pos += len;
        Ok((tok, start))
    }

    fn number(&mut self, start: usize) -> Result<(Tok, usize), ExprError> {
        let mut i = start;
        while self.peek_at(i).is_some_and(|c| c.is_ascii_digit()) {
            i += 1;
        }
        if self.peek_at(i) == Some('.') {
            i += 1;
            while self.peek_at(i).is_some_and(|c| c.is_ascii_digit()) {
                i += 1;
            }
        }
        if matches!(self.peek_at(i), Some('e' | 'E')) {
            let mut j = i + 1;
            if matches!(self.peek_at(j), Some('+' | '-')) {
                j += 1;
            }
            if self.peek_at(j).is_some_and(|c| c.is_ascii_digit()) {
                while self.peek_at(j).is_some_and(|c| c.is_ascii_digit()) {
                    j += 1;
                }
                i = j;
            } else {
                return Err(self.err(i, "expected digits in the exponent of a number"));
            }
        }
        let text: String = self.chars[start..i].iter().collect();
        let v: f64 = text
            .parse()
            .map_err(|_| self.err(start, format!("bad number `{text}`")))?;
        if !v.is_finite() {
            return Err(self.err(start, format!("number `{text}` out of range")));
        }
        if self
            .peek_at(i)
            .is_some_and(|c| is_ident_start(c) || c == '.')
        {
            return Err(self.err(
                i,
                "expected an operator after the number (units are not allowed inside expressions; use SI numbers or parameters)",
            ));
        }
        self.pos = i;
        Ok((Tok::Num(v), start))
    }

    fn name(&mut self, start: usize) -> Tok {
        let mut i = start;
        while self.peek_at(i).is_some_and(is_ident_char) {
            i += 1;
        }
        while self.peek_at(i) == Some('.') && self.peek_at(i + 1).is_some_and(is_ident_char) {
            i += 1;
            while self.peek_at(i).is_some_and(is_ident_char) {
                i += 1;
            }
        }
        self.pos = i;
        Tok::Name(self.chars[start..i].iter().collect())
    }
}

struct Parser {
    lex: Lexer,
    tok: Tok,
    at: usize,
    depth: usize,
    /// Operands of the left-associative chains (`a + b + c …`) being read:
    /// they deepen the tree without deepening the parser's recursion.
    chained: usize,
}

const MAX_DEPTH: usize = 200;

/// Bound on the height of a parsed tree. Evaluation, printing, dimension
/// inference and dropping all recurse over the tree, so a flat chain of
/// 20 000 terms overflowed a thread's stack; 1000 levels stay far inside it.
const MAX_HEIGHT: usize = 1000;

fn describe(t: &Tok) -> String {
    match t {
        Tok::Num(v) => format!("number `{v}`"),
        Tok::Name(n) => format!("`{n}`"),
        Tok::LParen => "`(`".into(),
        Tok::RParen => "`)`".into(),
        Tok::Comma => "`,`".into(),
        Tok::Op(o) => format!("`{o}`"),
        Tok::End => "the end".into(),
    }
}

impl Parser {
    fn bump(&mut self) -> Result<(), ExprError> {
        let (t, at) = self.lex.next()?;
        self.tok = t;
        self.at = at;
        Ok(())
    }

    fn err(&self, message: impl Into<String>) -> ExprError {
        ExprError {
            offset: self.at,
            message: message.into(),
        }
    }

    fn is_op(&self, op: &str) -> bool {
        matches!(self.tok, Tok::Op(o) if o == op)
    }

    fn enter(&mut self) -> Result<(), ExprError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            Err(self.err("expression nested too deeply"))
        } else {
            Ok(())
        }
    }

    /// One more operand of a left-associative chain.
    fn chain(&mut self) -> Result<(), ExprError> {
        self.chained += 1;
        if self.depth + self.chained > MAX_HEIGHT {
            Err(self.err(format!(
                "expression too long: more than {MAX_HEIGHT} operators in a row (split it into several parameters)"
            )))
        } else {
            Ok(())
        }
    }

    fn expr(&mut self) -> Result<Expr, ExprError> {
        self.enter()?;
        let r = self.or();
        self.depth -= 1;
        r
    }

    fn or(&mut self) -> Result<Expr, ExprError> {
        let mut l = self.and()?;
        let outer = self.chained;
        while self.is_op("||") {
            self.chain()?;
            self.bump()?;
            let r = self.and()?;
            l = Expr::Bin(BinOp::Or, Box::new(l), Box::new(r));
        }
        self.chained = outer;
        Ok(l)
    }

    fn and(&mut self) -> Result<Expr, ExprError> {
        let mut l = self.cmp()?;
        let outer = self.chained;
        while self.is_op("&&") {
            self.chain()?;
            self.bump()?;
            let r = self.cmp()?;
            l = Expr::Bin(BinOp::And, Box::new(l), Box::new(r));
        }
        self.chained = outer;
        Ok(l)
    }

    fn cmp_op(&self) -> Option<BinOp> {
        match self.tok {
            Tok::Op("<") => Some(BinOp::Lt),
            Tok::Op("<=") => Some(BinOp::Le),
            Tok::Op(">") => Some(BinOp::Gt),
            Tok::Op(">=") => Some(BinOp::Ge),
            Tok::Op("==") => Some(BinOp::Eq),
            Tok::Op("!=") => Some(BinOp::Ne),
            _ => None,
        }
    }

    fn cmp(&mut self) -> Result<Expr, ExprError> {
        let l = self.sum()?;
        let Some(op) = self.cmp_op() else {
            return Ok(l);
        };
        self.bump()?;
        let r = self.sum()?;
        if self.cmp_op().is_some() {
            return Err(self.err("comparisons cannot be chained (write `a < b && b < c`)"));
        }
        Ok(Expr::Bin(op, Box::new(l), Box::new(r)))
    }

    fn sum(&mut self) -> Result<Expr, ExprError> {
        let mut l = self.product()?;
        let outer = self.chained;
        loop {
            let op = match self.tok {
                Tok::Op("+") => BinOp::Add,
                Tok::Op("-") => BinOp::Sub,
                _ => {
                    self.chained = outer;
                    return Ok(l);
                }
            };
            self.chain()?;
            self.bump()?;
            let r = self.product()?;
            l = Expr::Bin(op, Box::new(l), Box::new(r));
        }
    }

    fn product(&mut self) -> Result<Expr, ExprError> {
        let mut l = self.unary()?;
        let outer = self.chained;
        loop {
            let op = match self.tok {
                Tok::Op("*") => BinOp::Mul,
                Tok::Op("/") => BinOp::Div,
                _ => {
                    self.chained = outer;
                    return Ok(l);
                }
            };
            self.chain()?;
            self.bump()?;
            let r = self.unary()?;
            l = Expr::Bin(op, Box::new(l), Box::new(r));
        }
    }

    fn unary(&mut self) -> Result<Expr, ExprError> {
        self.enter()?;
        let r = match self.tok {
            Tok::Op("-") => {
                self.bump()?;
                self.unary().map(|e| Expr::Neg(Box::new(e)))
            }
            Tok::Op("+") => {
                self.bump()?;
                self.unary()
            }
            Tok::Op("!") => {
                self.bump()?;
                self.unary().map(|e| Expr::Not(Box::new(e)))
            }
            _ => self.power(),
        };
        self.depth -= 1;
        r
    }

    fn power(&mut self) -> Result<Expr, ExprError> {
        let base = self.primary()?;
        if self.is_op("^") {
            self.bump()?;
            let exp = self.unary()?;
            return Ok(Expr::Bin(BinOp::Pow, Box::new(base), Box::new(exp)));
        }
        Ok(base)
    }

    fn primary(&mut self) -> Result<Expr, ExprError> {
        match self.tok.clone() {
            Tok::Num(v) => {
                self.bump()?;
                Ok(Expr::Num(v))
            }
            Tok::LParen => {
                self.bump()?;
                let e = self.expr()?;
                if self.tok != Tok::RParen {
                    return Err(self.err(format!("expected `)`, found {}", describe(&self.tok))));
                }
                self.bump()?;
                Ok(e)
            }
            Tok::Name(name) => {
                let name_at = self.at;
                self.bump()?;
                if self.tok == Tok::LParen {
                    let Some(func) = Func::from_name(&name) else {
                        let known: Vec<&str> = Func::ALL.iter().map(|f| f.name()).collect();
                        return Err(ExprError {
                            offset: name_at,
                            message: format!(
                                "unknown function `{name}` (known: {})",
                                known.join(", ")
                            ),
                        });
                    };
                    self.bump()?;
                    let mut args = Vec::new();
                    if self.tok != Tok::RParen {
                        loop {
                            args.push(self.expr()?);
                            match self.tok {
                                Tok::Comma => self.bump()?,
                                Tok::RParen => break,
                                _ => {
                                    return Err(self.err(format!(
                                        "expected `,` or `)`, found {}",
                                        describe(&self.tok)
                                    )))
                                }
                            }
                        }
                    }
                    let (lo, hi) = func.arity();
                    if args.len() < lo || args.len() > hi {
                        return Err(ExprError {
                            offset: name_at,
                            message: format!(
                                "`{}` takes {}, found {}",
                                func.name(),
                                func.arity_text(),
                                args.len()
                            ),
                        });
                    }
                    self.bump()?;
                    return Ok(Expr::Call(func, args));
                }
                if name == "pi" {
                    return Ok(Expr::Num(std::f64::consts::PI));
                }
                if Func::from_name(&name).is_some() {
                    return Err(ExprError {
                        offset: name_at,
                        message: format!("`{name}` is a function: call it as `{name}(...)`"),
                    });
                }
                Ok(Expr::Ident(name))
            }
            Tok::End => Err(self.err("unexpected end of expression")),
            t => Err(self.err(format!("expected a value, found {}", describe(&t)))),
        }
    }
}

/// Parse an expression (the text after the leading `=`).
pub fn parse_expr(src: &str) -> Result<Expr, ExprError> {
    let mut p = Parser {
        lex: Lexer {
            chars: src.chars().collect(),
            pos: 0,
        },
        tok: Tok::End,
        at: 0,
        depth: 0,
        chained: 0,
    };
    p.bump()?;
    if p.tok == Tok::End {
        return Err(p.err("empty expression"));
    }
    let e = p.expr()?;
    if p.tok != Tok::End {
        return Err(p.err(format!(
            "expected an operator or the end, found {}",
            describe(&p.tok)
        )));
    }
    Ok(e)
}

/// True for names reserved by the expression language (`pi`, function names).
pub fn is_reserved_name(name: &str) -> bool {
    name == "pi" || Func::from_name(name).is_some()
}

/// Whether `name` is a valid expression identifier (one segment, no dots).
pub fn is_identifier(name: &str) -> bool {
    let mut cs = name.chars();
    cs.next().is_some_and(is_ident_start) && cs.all(is_ident_char)
}

// ---------------------------------------------------------------- evaluation

fn truth(v: f64) -> bool {
    v != 0.0
}

fn b2f(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

impl Expr {
    /// Evaluate numerically; names are looked up with `lookup`.
    /// `if` evaluates only the chosen branch.
    pub fn eval(&self, lookup: &mut dyn FnMut(&str) -> Option<f64>) -> Result<f64, EvalError> {
        Ok(match self {
            Expr::Num(v) => *v,
            Expr::Ident(n) => lookup(n).ok_or_else(|| EvalError::UnknownName(n.clone()))?,
            Expr::Neg(e) => -e.eval(lookup)?,
            Expr::Not(e) => b2f(!truth(e.eval(lookup)?)),
            Expr::Bin(op, a, b) => {
                let x = a.eval(lookup)?;
                match op {
                    BinOp::And if !truth(x) => return Ok(0.0),
                    BinOp::Or if truth(x) => return Ok(1.0),
                    _ => {}
                }
                let y = b.eval(lookup)?;
                match op {
                    BinOp::Add => x + y,
                    BinOp::Sub => x - y,
                    BinOp::Mul => x * y,
                    BinOp::Div => x / y,
                    BinOp::Pow => x.powf(y),
                    BinOp::Lt => b2f(x < y),
                    BinOp::Le => b2f(x <= y),
                    BinOp::Gt => b2f(x > y),
                    BinOp::Ge => b2f(x >= y),
                    BinOp::Eq => b2f(x == y),
                    BinOp::Ne => b2f(x != y),
                    BinOp::And | BinOp::Or => b2f(truth(y)),
                }
            }
            Expr::Call(f, args) => {
                let (lo, hi) = f.arity();
                if args.len() < lo || args.len() > hi {
                    return Err(EvalError::Arity {
                        func: f.name(),
                        got: args.len(),
                    });
                }
                if *f == Func::Der {
                    return Err(EvalError::Derivative);
                }
                if *f == Func::If {
                    let c = args[0].eval(lookup)?;
                    return if truth(c) {
                        args[1].eval(lookup)
                    } else {
                        args[2].eval(lookup)
                    };
                }
                let mut v = Vec::with_capacity(args.len());
                for a in args {
                    v.push(a.eval(lookup)?);
                }
                let x = v[0];
                match f {
                    Func::Sin => x.sin(),
                    Func::Cos => x.cos(),
                    Func::Tan => x.tan(),
                    Func::Asin => x.asin(),
                    Func::Acos => x.acos(),
                    Func::Atan => x.atan(),
                    Func::Atan2 => x.atan2(v[1]),
                    Func::Exp => x.exp(),
                    Func::Log => x.ln(),
                    Func::Log10 => x.log10(),
                    Func::Sqrt => x.sqrt(),
                    Func::Abs => x.abs(),
                    Func::Sign => {
                        if x > 0.0 {
                            1.0
                        } else if x < 0.0 {
                            -1.0
                        } else {
                            0.0
                        }
                    }
                    // f64::min/max as a reduction, not a fold from ±inf: min(NaN, NaN) is NaN,
                    // as the symbolic core evaluates it, not +inf (found by tests/properties.rs)
                    Func::Min => v.iter().copied().reduce(f64::min).unwrap_or(f64::NAN),
                    Func::Max => v.iter().copied().reduce(f64::max).unwrap_or(f64::NAN),
                    Func::Tanh => x.tanh(),
                    Func::If | Func::Der => f64::NAN, // handled above
                }
            }
        })
    }

    /// Distinct identifiers, in order of first appearance.
    pub fn idents(&self) -> Vec<String> {
        let mut out = Vec::new();
        self.visit_idents(&mut |n| {
            if !out.iter().any(|o: &String| o == n) {
                out.push(n.to_string());
            }
        });
        out
    }

    fn visit_idents(&self, f: &mut dyn FnMut(&str)) {
        match self {
            Expr::Num(_) => {}
            Expr::Ident(n) => f(n),
            Expr::Neg(e) | Expr::Not(e) => e.visit_idents(f),
            Expr::Bin(_, a, b) => {
                a.visit_idents(f);
                b.visit_idents(f);
            }
            Expr::Call(_, args) => args.iter().for_each(|a| a.visit_idents(f)),
        }
    }

    /// Rename identifiers: `f` returns the new name, or `None` to keep one.
    pub fn rename_idents(&mut self, f: &mut dyn FnMut(&str) -> Option<String>) {
        match self {
            Expr::Num(_) => {}
            Expr::Ident(n) => {
                if let Some(new) = f(n) {
                    *n = new;
                }
            }
            Expr::Neg(e) | Expr::Not(e) => e.rename_idents(f),
            Expr::Bin(_, a, b) => {
                a.rename_idents(f);
                b.rename_idents(f);
            }
            Expr::Call(_, args) => args.iter_mut().for_each(|a| a.rename_idents(f)),
        }
    }

    /// Infer the dimension of the expression given the dimensions of the
    /// names in it.
    ///
    /// Numeric literals and [`DimOrAny::Any`] names adopt whatever dimension
    /// a sum, comparison, `min`/`max` or `if` needs. In a product a literal
    /// is a pure number (`2*k` has the dimension of `k`), while an `Any`
    /// name makes the product `Any` (a plain-number parameter may stand for
    /// any SI quantity). `^` needs a dimensionless exponent, constant when
    /// the base has a dimension, and the result must have whole exponents
    /// (`V^(1/3)` of a volume is a length). `sqrt` halves exponents. `sin`,
    /// `exp`, `log` etc. need dimensionless arguments; `atan2` equal ones.
    pub fn infer_dim(
        &self,
        dims: &mut dyn FnMut(&str) -> Option<DimOrAny>,
    ) -> Result<DimOrAny, DimError> {
        Ok(match self.dim(dims)? {
            D::Dim(d) => DimOrAny::Dim(d),
            D::Any | D::Lit => DimOrAny::Any,
        })
    }

    fn is_constant(&self) -> bool {
        self.idents().is_empty()
    }

    fn dim(&self, dims: &mut dyn FnMut(&str) -> Option<DimOrAny>) -> Result<D, DimError> {
        Ok(match self {
            Expr::Num(_) => D::Lit,
            Expr::Ident(n) => match dims(n) {
                Some(DimOrAny::Dim(d)) => D::Dim(d),
                Some(DimOrAny::Any) => D::Any,
                None => return Err(DimError::UnknownName(n.clone())),
            },
            Expr::Neg(e) => e.dim(dims)?,
            Expr::Not(e) => logic(&[e.dim(dims)?]),
            Expr::Bin(op, a, b) => {
                let x = a.dim(dims)?;
                let y = b.dim(dims)?;
                match op {
                    BinOp::Add | BinOp::Sub => unify(op.symbol(), x, y)?,
                    BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::Eq | BinOp::Ne => {
                        unify(op.symbol(), x, y)?;
                        logic(&[x, y])
                    }
                    BinOp::And | BinOp::Or => logic(&[x, y]),
                    BinOp::Mul => match (x, y) {
                        (D::Lit, z) | (z, D::Lit) => z,
                        (D::Any, _) | (_, D::Any) => D::Any,
                        (D::Dim(p), D::Dim(q)) => D::Dim(p.checked_mul(q).ok_or(DimError::Range)?),
                    },
                    BinOp::Div => match (x, y) {
                        (z, D::Lit) => z,
                        (D::Lit, D::Dim(q)) => {
                            D::Dim(Dimension::NONE.checked_div(q).ok_or(DimError::Range)?)
                        }
                        (D::Any, _) | (_, D::Any) => D::Any,
                        (D::Dim(p), D::Dim(q)) => D::Dim(p.checked_div(q).ok_or(DimError::Range)?),
                    },
                    BinOp::Pow => {
                        dimensionless("the exponent of `^`", y)?;
                        match x {
                            D::Lit if y == D::Lit => D::Lit,
                            D::Lit | D::Any => D::Any,
                            D::Dim(d) if d.is_none() => D::Dim(d),
                            D::Dim(d) => {
                                if !b.is_constant() {
                                    return Err(DimError::NonConstantExponent { base: d });
                                }
                                let n = b.eval(&mut |_| None).unwrap_or(f64::NAN);
                                D::Dim(rational_power(d, n)?)
                            }
                        }
                    }
                }
            }
            Expr::Call(f, args) => {
                let mut ds = Vec::with_capacity(args.len());
                // `if`: the condition's dimension does not matter
                for a in args {
                    ds.push(a.dim(dims)?);
                }
                if ds.is_empty() {
                    return Ok(D::Any);
                }
                match f {
                    Func::Sin
                    | Func::Cos
                    | Func::Tan
                    | Func::Asin
                    | Func::Acos
                    | Func::Atan
                    | Func::Exp
                    | Func::Log
                    | Func::Log10
                    | Func::Tanh => {
                        dimensionless(&format!("the argument of `{}`", f.name()), ds[0])?;
                        logic(&ds)
                    }
                    Func::Atan2 => {
                        let second = ds.get(1).copied().unwrap_or(D::Lit);
                        unify("atan2", ds[0], second)?;
                        logic(&ds)
                    }
                    Func::Sqrt => match ds[0] {
                        D::Dim(d) => D::Dim(rational_power(d, 0.5)?),
                        other => other,
                    },
                    Func::Abs => ds[0],
                    Func::Sign => logic(&ds),
                    Func::Min | Func::Max => {
                        let mut acc = ds[0];
                        for d in &ds[1..] {
                            acc = unify(f.name(), acc, *d)?;
                        }
                        acc
                    }
                    Func::Der => match ds[0] {
                        D::Dim(d) => D::Dim(d.checked_div(Dimension::TIME).ok_or(DimError::Range)?),
                        // a literal's derivative is zero, which fits anything
                        other => other,
                    },
                    Func::If => {
                        let a = ds.get(1).copied().unwrap_or(D::Lit);
                        let b = ds.get(2).copied().unwrap_or(D::Lit);
                        unify("if", a, b)?
                    }
                }
            }
        })
    }
}

/// Internal dimension lattice: `Lit` is a constant made of literals only
/// (a pure number in products, adopting in sums), `Any` a plain-number name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum D {
    Lit,
    Any,
    Dim(Dimension),
}

fn unify(op: &str, a: D, b: D) -> Result<D, DimError> {
    Ok(match (a, b) {
        (D::Dim(x), D::Dim(y)) if x != y => {
            return Err(DimError::Mismatch {
                op: op.to_string(),
                left: x,
                right: y,
            })
        }
        (D::Dim(x), _) | (_, D::Dim(x)) => D::Dim(x),
        (D::Any, _) | (_, D::Any) => D::Any,
        (D::Lit, D::Lit) => D::Lit,
    })
}

/// Result of a logical/transcendental function: literal if all inputs are.
fn logic(ds: &[D]) -> D {
    if ds.iter().all(|d| *d == D::Lit) {
        D::Lit
    } else {
        D::Dim(Dimension::NONE)
    }
}

fn dimensionless(what: &str, d: D) -> Result<(), DimError> {
    match d {
        D::Dim(x) if !x.is_none() => Err(DimError::NotDimensionless {
            what: what.to_string(),
            found: x,
        }),
        _ => Ok(()),
    }
}

fn rational_power(d: Dimension, n: f64) -> Result<Dimension, DimError> {
    let mut out = [0i8; 4];
    for (o, e) in out.iter_mut().zip(d.0) {
        let v = f64::from(e) * n;
        let r = v.round();
        if !v.is_finite() || (v - r).abs() > 1e-9 {
            return Err(DimError::FractionalPower {
                base: d,
                exponent: n,
            });
        }
        if r.abs() > 127.0 {
            return Err(DimError::Range);
        }
        *o = r as i8;
    }
    Ok(Dimension(out))
}

// ---------------------------------------------------------------- printing

fn prec(e: &Expr) -> u8 {
    match e {
        Expr::Num(v) if v.is_sign_negative() => P_UNARY,
        Expr::Num(_) | Expr::Ident(_) | Expr::Call(..) => P_ATOM,
        Expr::Neg(_) | Expr::Not(_) => P_UNARY,
        Expr::Bin(op, _, _) => op.prec(),
    }
}

fn fmt_num(v: f64, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    if v == std::f64::consts::PI {
        return f.write_str("pi");
    }
    let a = v.abs();
    if a == 0.0 || (1e-4..1e15).contains(&a) || !v.is_finite() {
        write!(f, "{v}")
    } else {
        write!(f, "{v:e}")
    }
}

struct Child<'a>(&'a Expr, bool);

impl fmt::Display for Child<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.1 {
            write!(f, "({})", self.0)
        } else {
            write!(f, "{}", self.0)
        }
    }
}

impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Expr::Num(v) => fmt_num(*v, f),
            Expr::Ident(n) => f.write_str(n),
            Expr::Neg(e) => write!(f, "-{}", Child(e, prec(e) < P_UNARY)),
            Expr::Not(e) => write!(f, "!{}", Child(e, prec(e) < P_UNARY)),
            Expr::Bin(op, a, b) => {
                let p = op.prec();
                let (pa, pb) = (prec(a), prec(b));
                let (la, lb) = match op {
                    BinOp::Pow => (pa < P_ATOM, pb < P_UNARY),
                    op if op.is_comparison() => (pa <= p, pb <= p),
                    _ => (pa < p, pb <= p),
                };
                let sep = if p <= P_SUM { " " } else { "" };
                write!(
                    f,
                    "{}{sep}{}{sep}{}",
                    Child(a, la),
                    op.symbol(),
                    Child(b, lb)
                )
            }
            Expr::Call(func, args) => {
                write!(f, "{}(", func.name())?;
                for (i, a) in args.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{a}")?;
                }
                f.write_str(")")
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn p(s: &str) -> Expr {
        parse_expr(s).unwrap_or_else(|e| panic!("{s}: {e}"))
    }

    fn ev(s: &str) -> f64 {
        p(s).eval(&mut |n| match n {
            "a" => Some(2.0),
            "b" => Some(3.0),
            "spring.k" => Some(10.0),
            _ => None,
        })
        .unwrap()
    }

    #[test]
    fn precedence_and_values() {
        assert_eq!(ev("-2^2"), -4.0);
        assert_eq!(ev("2^3^2"), 512.0);
        assert_eq!(ev("2^-1"), 0.5);
        assert_eq!(ev("1 + 2*3"), 7.0);
        assert_eq!(ev("(1 + 2)*3"), 9.0);
        assert_eq!(ev("8/2/2"), 2.0);
        assert_eq!(ev("8-2-2"), 4.0);
        assert_eq!(ev("a*b + spring.k"), 16.0);
        assert_eq!(ev("1 + 2 < 4"), 1.0);
        assert_eq!(ev("a < b && b < a || 1"), 1.0);
        assert_eq!(ev("!0 + 1"), 2.0);
        assert_eq!(ev("!(a == 2)"), 0.0);
        assert_eq!(ev("a != b"), 1.0);
        assert_eq!(ev("if(a > 1, 10, unknown)"), 10.0);
        assert_eq!(ev("min(3, a, b)"), 2.0);
        assert_eq!(ev("max(3, a)"), 3.0);
        assert_eq!(ev("sign(-a) + abs(-b)"), 2.0);
        assert!((ev("atan2(1, 1)") - PI / 4.0).abs() < 1e-15);
        assert!((ev("pi*(2/2)^2") - PI).abs() < 1e-15);
        assert!((ev("log(exp(2)) + log10(100) + sqrt(16)") - 8.0).abs() < 1e-12);
        assert_eq!(ev(".5e1 + 1E-1"), 5.1);
        assert_eq!(ev("+a"), 2.0);
    }

    #[test]
    fn print_round_trip() {
        for s in [
            "-2^2",
            "(-2)^2",
            "2^3^2",
            "(2^3)^2",
            "a - (b - c)",
            "(a - b) - c",
            "a/(b*c)",
            "a*b/c",
            "-(a + b)",
            "2^-a",
            "if(t < T, P0*(1 - cos(pi*t/T))/2, P0)",
            "!(a && b) || c",
            "(a < b) == (c < d)",
            "min(a, b, c) + max(1e-9, 1e20)",
            "spring.k*pad.k_nom",
            "--a",
            "a^(b + 1)",
            "(a || b) && c",
        ] {
            let e = p(s);
            let printed = e.to_string();
            assert_eq!(p(&printed), e, "{s} -> {printed}");
        }
        assert_eq!(p("(a - b) - c").to_string(), "a - b - c");
        assert_eq!(p("-(2^2)").to_string(), "-2^2");
        assert_eq!(p("(a*b)*c").to_string(), "a*b*c");
        assert_eq!(p("a*(b*c)").to_string(), "a*(b*c)");
        assert_eq!(p("pi*d^2/4").to_string(), "pi*d^2/4");
        assert_eq!(p("1e-10").to_string(), "1e-10");
        assert_eq!(
            Expr::Bin(
                BinOp::Pow,
                Box::new(Expr::Num(-2.0)),
                Box::new(Expr::Num(2.0))
            )
            .to_string(),
            "(-2)^2"
        );
    }

    #[test]
    fn idents_and_rename() {
        let mut e = p("k*x + k - t*spring.k");
        assert_eq!(e.idents(), vec!["k", "x", "t", "spring.k"]);
        e.rename_idents(&mut |n| (n != "t").then(|| format!("pad.{n}")));
        assert_eq!(e.to_string(), "pad.k*pad.x + pad.k - t*pad.spring.k");
        assert_eq!(p("pi").idents(), Vec::<String>::new());
    }

    #[test]
    fn syntax_errors() {
        let cases = [
            ("(a + b", 6, "expected `)`"),
            ("a +", 3, "unexpected end"),
            ("", 0, "empty"),
            ("a = b", 2, "`==`"),
            ("foo(1)", 0, "unknown function `foo`"),
            ("sin(1, 2)", 0, "takes 1 argument"),
            ("if(a, b)", 0, "takes 3 arguments"),
            ("min(a)", 0, "2 or more"),
            ("sin + 1", 0, "is a function"),
            ("2x", 1, "expected an operator"),
            ("5 mm", 2, "expected an operator or the end"),
            ("a < b < c", 6, "chained"),
            ("a # b", 2, "unexpected character"),
            ("1e+", 1, "exponent"),
            ("a & b", 2, "`&&`"),
        ];
        for (src, off, msg) in cases {
            let e = parse_expr(src).unwrap_err();
            assert_eq!(e.offset, off, "{src}: {e}");
            assert!(e.message.contains(msg), "{src}: {e}");
        }
        assert_eq!(
            parse_expr("(a + b").unwrap_err().to_string(),
            "at column 7: expected `)`, found the end"
        );
        let deep = "(".repeat(1000) + "1" + &")".repeat(1000);
        assert!(parse_expr(&deep).unwrap_err().message.contains("deeply"));
    }

    #[test]
    fn eval_unknown_name() {
        assert_eq!(
            p("a + zz").eval(&mut |_| None),
            Err(EvalError::UnknownName("a".into()))
        );
    }

    fn dim(s: &str) -> Result<DimOrAny, DimError> {
        p(s).infer_dim(&mut |n| {
            Some(match n {
                "x" | "y" => DimOrAny::Dim(Dimension::LENGTH),
                "k" => DimOrAny::Dim(Dimension::STIFFNESS),
                "f" => DimOrAny::Dim(Dimension::FORCE),
                "V" => DimOrAny::Dim(Dimension::VOLUME),
                "t" | "T" => DimOrAny::Dim(Dimension::TIME),
                "r" => DimOrAny::Dim(Dimension::NONE),
                "n" => DimOrAny::Any,
                _ => return None,
            })
        })
    }

    fn d(x: Dimension) -> Result<DimOrAny, DimError> {
        Ok(DimOrAny::Dim(x))
    }

    #[test]
    fn dimension_inference() {
        assert_eq!(dim("k*x"), d(Dimension::FORCE));
        assert_eq!(dim("2*k"), d(Dimension::STIFFNESS));
        assert_eq!(dim("f/x"), d(Dimension::STIFFNESS));
        assert_eq!(dim("1/t"), d(Dimension::FREQUENCY));
        assert_eq!(dim("x + 0.001"), d(Dimension::LENGTH));
        assert_eq!(dim("n*x"), Ok(DimOrAny::Any));
        assert_eq!(dim("n + x"), d(Dimension::LENGTH));
        assert_eq!(dim("2 + 3"), Ok(DimOrAny::Any));
        assert_eq!(dim("x^2"), d(Dimension::AREA));
        assert_eq!(dim("x^(1+1)"), d(Dimension::AREA));
        assert_eq!(dim("V^(1/3)"), d(Dimension::LENGTH));
        assert_eq!(dim("sqrt(x*x)"), d(Dimension::LENGTH));
        assert_eq!(dim("pi*(x/2)^2"), d(Dimension::AREA));
        assert_eq!(dim("sin(2*pi*t/T)"), d(Dimension::NONE));
        assert_eq!(dim("exp(r)"), d(Dimension::NONE));
        assert_eq!(dim("abs(-f)"), d(Dimension::FORCE));
        assert_eq!(dim("sign(f)*f"), d(Dimension::FORCE));
        assert_eq!(dim("if(t < T, f, 0)"), d(Dimension::FORCE));
        assert_eq!(dim("min(x, y, 0)"), d(Dimension::LENGTH));
        assert_eq!(dim("atan2(x, y)"), d(Dimension::NONE));
        assert_eq!(dim("(t > 1)*f"), d(Dimension::FORCE));
        assert_eq!(dim("n^2"), Ok(DimOrAny::Any));
        assert_eq!(dim("r^n"), d(Dimension::NONE));
    }

    #[test]
    fn dimension_errors() {
        assert!(matches!(dim("x + f"), Err(DimError::Mismatch { .. })));
        assert!(matches!(dim("x < t"), Err(DimError::Mismatch { .. })));
        assert!(matches!(dim("if(1, x, t)"), Err(DimError::Mismatch { .. })));
        assert!(matches!(dim("max(x, f)"), Err(DimError::Mismatch { .. })));
        assert!(matches!(
            dim("sin(x)"),
            Err(DimError::NotDimensionless { .. })
        ));
        assert!(matches!(dim("2^x"), Err(DimError::NotDimensionless { .. })));
        assert!(matches!(
            dim("x^n"),
            Err(DimError::NonConstantExponent { .. })
        ));
        assert!(matches!(
            dim("x^0.5"),
            Err(DimError::FractionalPower { .. })
        ));
        assert!(matches!(
            dim("sqrt(V)"),
            Err(DimError::FractionalPower { .. })
        ));
        assert_eq!(dim("zz"), Err(DimError::UnknownName("zz".into())));
        assert_eq!(
            dim("x + f").unwrap_err().to_string(),
            "`+` needs operands of the same dimension, found m and N"
        );
    }
}
