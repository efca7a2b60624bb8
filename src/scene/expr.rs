//! Numeric expressions of the lecture's `time` (and, in a height field's
//! function, of x and z), evaluated on the host.

use std::fmt;

/// A scalar expression: numbers, `time`, `pi`, + − × ÷, and a few functions.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A literal number.
    Num(f64),
    /// The lecture's `time`, in seconds.
    Time,
    /// x across a height field's block (only in its `function`).
    X,
    /// z across a height field's block (only in its `function`).
    Z,
    /// π.
    Pi,
    /// −a.
    Neg(Box<Expr>),
    /// a ∘ b.
    Bin(BinOp, Box<Expr>, Box<Expr>),
    /// f(a).
    Call(Func, Box<Expr>),
}

/// Binary operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BinOp {
    /// +
    Add,
    /// −
    Sub,
    /// ×
    Mul,
    /// ÷
    Div,
}

/// Functions an expression may call.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    /// sine
    Sin,
    /// cosine
    Cos,
    /// absolute value
    Abs,
    /// square root
    Sqrt,
}

impl Func {
    /// The function called `name`, if any.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "sin" => Self::Sin,
            "cos" => Self::Cos,
            "abs" => Self::Abs,
            "sqrt" => Self::Sqrt,
            _ => return None,
        })
    }

    /// The name in scene files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Sin => "sin",
            Self::Cos => "cos",
            Self::Abs => "abs",
            Self::Sqrt => "sqrt",
        }
    }
}

impl Expr {
    /// The expression `time`.
    #[must_use]
    pub fn time() -> Self {
        Self::Time
    }

    /// sin(self).
    #[must_use]
    pub fn sin(self) -> Self {
        Self::Call(Func::Sin, Box::new(self))
    }

    /// cos(self).
    #[must_use]
    pub fn cos(self) -> Self {
        Self::Call(Func::Cos, Box::new(self))
    }

    /// Whether the value depends on `time`.
    #[must_use]
    pub fn uses_time(&self) -> bool {
        match self {
            Self::Time => true,
            Self::Num(_) | Self::Pi | Self::X | Self::Z => false,
            Self::Neg(a) | Self::Call(_, a) => a.uses_time(),
            Self::Bin(_, a, b) => a.uses_time() || b.uses_time(),
        }
    }

    /// Whether it reads x or z (a height field's function).
    #[must_use]
    pub fn uses_xz(&self) -> bool {
        match self {
            Self::X | Self::Z => true,
            Self::Num(_) | Self::Pi | Self::Time => false,
            Self::Neg(a) | Self::Call(_, a) => a.uses_xz(),
            Self::Bin(_, a, b) => a.uses_xz() || b.uses_xz(),
        }
    }

    /// The value at `time` (x and z read as 0).
    #[must_use]
    pub fn eval(&self, time: f64) -> f64 {
        self.eval_at(time, 0.0, 0.0)
    }

    /// The value at `time` and the point (x, z).
    #[must_use]
    pub fn eval_at(&self, time: f64, x: f64, z: f64) -> f64 {
        match self {
            Self::Num(v) => *v,
            Self::Time => time,
            Self::X => x,
            Self::Z => z,
            Self::Pi => std::f64::consts::PI,
            Self::Neg(a) => -a.eval_at(time, x, z),
            Self::Bin(op, a, b) => {
                let (a, b) = (a.eval_at(time, x, z), b.eval_at(time, x, z));
                match op {
                    BinOp::Add => a + b,
                    BinOp::Sub => a - b,
                    BinOp::Mul => a * b,
                    BinOp::Div => a / b,
                }
            }
            Self::Call(f, a) => {
                let a = a.eval_at(time, x, z);
                match f {
                    Func::Sin => a.sin(),
                    Func::Cos => a.cos(),
                    Func::Abs => a.abs(),
                    Func::Sqrt => a.sqrt(),
                }
            }
        }
    }

    fn precedence(&self) -> u8 {
        match self {
            Self::Bin(BinOp::Add | BinOp::Sub, ..) => 1,
            Self::Bin(BinOp::Mul | BinOp::Div, ..) => 2,
            Self::Neg(_) => 3,
            _ => 4,
        }
    }
}

impl From<f64> for Expr {
    fn from(v: f64) -> Self {
        Self::Num(v)
    }
}

macro_rules! bin_op {
    ($trait:ident, $method:ident, $op:ident) => {
        impl std::ops::$trait for Expr {
            type Output = Expr;
            fn $method(self, rhs: Expr) -> Expr {
                Expr::Bin(BinOp::$op, Box::new(self), Box::new(rhs))
            }
        }
        impl std::ops::$trait<f64> for Expr {
            type Output = Expr;
            fn $method(self, rhs: f64) -> Expr {
                Expr::Bin(BinOp::$op, Box::new(self), Box::new(Expr::Num(rhs)))
            }
        }
    };
}
bin_op!(Add, add, Add);
bin_op!(Sub, sub, Sub);
bin_op!(Mul, mul, Mul);
bin_op!(Div, div, Div);

impl std::ops::Neg for Expr {
    type Output = Expr;
    fn neg(self) -> Expr {
        Expr::Neg(Box::new(self))
    }
}

/// Writes a number so that parsing it gives the same f64 back.
pub(crate) fn fmt_num(f: &mut fmt::Formatter<'_>, v: f64) -> fmt::Result {
    if v.fract() == 0.0 && v.abs() < 1e15 {
        write!(f, "{v:.0}")
    } else {
        write!(f, "{v:?}")
    }
}

impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let wrap = |f: &mut fmt::Formatter<'_>, e: &Expr, min: u8| {
            if e.precedence() < min {
                write!(f, "({e})")
            } else {
                write!(f, "{e}")
            }
        };
        match self {
            Self::Num(v) if *v < 0.0 => {
                f.write_str("(")?;
                fmt_num(f, *v)?;
                f.write_str(")")
            }
            Self::Num(v) => fmt_num(f, *v),
            Self::Time => f.write_str("time"),
            Self::X => f.write_str("x"),
            Self::Z => f.write_str("z"),
            Self::Pi => f.write_str("pi"),
            Self::Neg(a) => {
                f.write_str("-")?;
                wrap(f, a, 3)
            }
            Self::Bin(op, a, b) => {
                let (sym, p) = match op {
                    BinOp::Add => ("+", 1),
                    BinOp::Sub => ("-", 1),
                    BinOp::Mul => ("*", 2),
                    BinOp::Div => ("/", 2),
                };
                wrap(f, a, p)?;
                write!(f, " {sym} ")?;
                // Right operands of − and ÷ need parentheses at equal precedence.
                wrap(f, b, p + 1)
            }
            Self::Call(func, a) => write!(f, "{}({a})", func.name()),
        }
    }
}
