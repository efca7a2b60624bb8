//! Numeric expressions of the lecture's `time` (and, in a height field's
//! function, of x and z), evaluated on the host.

use std::fmt;

/// A scalar expression: numbers, `time`, `pi`, + − × ÷, and GLSL's scalar
/// functions ([`Func`]).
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
    /// f(a, …), with as many arguments as [`Func::arity`].
    Call(Func, Vec<Expr>),
    /// A scene `param` by name, with its value in use. Where time may appear
    /// it reaches the shader as a frame value, as `time` does, so a new value
    /// compiles nothing; elsewhere the parser bakes it in ([`Expr::baked`]).
    Named(String, f64),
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

/// Functions an expression may call: GLSL's, with its argument order, plus
/// `deg` (degrees to radians) and `atan2(y, x)` (GLSL's two-argument `atan`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Func {
    /// sine
    Sin,
    /// cosine
    Cos,
    /// tangent
    Tan,
    /// arc tangent
    Atan,
    /// absolute value
    Abs,
    /// square root
    Sqrt,
    /// e^x
    Exp,
    /// natural logarithm
    Log,
    /// largest integer ≤ x
    Floor,
    /// smallest integer ≥ x
    Ceil,
    /// x − floor(x)
    Fract,
    /// degrees to radians
    Deg,
    /// the smaller of two
    Min,
    /// the larger of two
    Max,
    /// x^y
    Pow,
    /// x − y·floor(x/y), as GLSL's `mod`
    Mod,
    /// the angle of (x, y) from the x axis, `atan2(y, x)`
    Atan2,
    /// `clamp(x, lo, hi)`
    Clamp,
    /// `mix(a, b, t)`: a + (b − a)·t
    Mix,
    /// `smoothstep(e0, e1, x)`: 0 below e0, 1 above e1, the cubic 3t² − 2t³ between
    Smoothstep,
    /// `step(edge, x)`: 0 where x < edge, else 1 (GLSL's comparison)
    Step,
    /// −1, 0 or 1 as x is negative, zero or positive
    Sign,
}

/// Every function, for names and messages.
const FUNCS: [Func; 22] = [
    Func::Sin,
    Func::Cos,
    Func::Tan,
    Func::Atan,
    Func::Abs,
    Func::Sqrt,
    Func::Exp,
    Func::Log,
    Func::Floor,
    Func::Ceil,
    Func::Fract,
    Func::Deg,
    Func::Min,
    Func::Max,
    Func::Pow,
    Func::Mod,
    Func::Atan2,
    Func::Clamp,
    Func::Mix,
    Func::Smoothstep,
    Func::Step,
    Func::Sign,
];

impl Func {
    /// The function called `name`, if any.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        FUNCS.into_iter().find(|f| f.name() == name)
    }

    /// Every function's name.
    pub fn names() -> impl Iterator<Item = &'static str> {
        FUNCS.into_iter().map(Self::name)
    }

    /// The name in scene files.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Sin => "sin",
            Self::Cos => "cos",
            Self::Tan => "tan",
            Self::Atan => "atan",
            Self::Abs => "abs",
            Self::Sqrt => "sqrt",
            Self::Exp => "exp",
            Self::Log => "log",
            Self::Floor => "floor",
            Self::Ceil => "ceil",
            Self::Fract => "fract",
            Self::Deg => "deg",
            Self::Min => "min",
            Self::Max => "max",
            Self::Pow => "pow",
            Self::Mod => "mod",
            Self::Atan2 => "atan2",
            Self::Clamp => "clamp",
            Self::Mix => "mix",
            Self::Smoothstep => "smoothstep",
            Self::Step => "step",
            Self::Sign => "sign",
        }
    }

    /// How many arguments it takes.
    #[must_use]
    pub fn arity(self) -> usize {
        match self {
            Self::Min | Self::Max | Self::Pow | Self::Mod | Self::Atan2 | Self::Step => 2,
            Self::Clamp | Self::Mix | Self::Smoothstep => 3,
            _ => 1,
        }
    }

    /// Its value at `args` (of [`Func::arity`] values).
    #[must_use]
    pub fn apply(self, args: &[f64]) -> f64 {
        let at = |i: usize| args.get(i).copied().unwrap_or(f64::NAN);
        let (a, b, c) = (at(0), at(1), at(2));
        match self {
            Self::Sin => a.sin(),
            Self::Cos => a.cos(),
            Self::Tan => a.tan(),
            Self::Atan => a.atan(),
            Self::Abs => a.abs(),
            Self::Sqrt => a.sqrt(),
            Self::Exp => a.exp(),
            Self::Log => a.ln(),
            Self::Floor => a.floor(),
            Self::Ceil => a.ceil(),
            Self::Fract => a - a.floor(),
            Self::Deg => a.to_radians(),
            Self::Min => a.min(b),
            Self::Max => a.max(b),
            Self::Pow => a.powf(b),
            Self::Mod => a - b * (a / b).floor(),
            Self::Atan2 => a.atan2(b),
            Self::Clamp => a.max(b).min(c),
            Self::Mix => a + (b - a) * c,
            Self::Smoothstep => {
                let t = ((c - a) / (b - a)).clamp(0.0, 1.0);
                t * t * (3.0 - 2.0 * t)
            }
            Self::Step => {
                if b < a {
                    0.0
                } else {
                    1.0
                }
            }
            Self::Sign => {
                if a > 0.0 {
                    1.0
                } else if a < 0.0 {
                    -1.0
                } else {
                    a
                }
            }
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
        Self::Call(Func::Sin, vec![self])
    }

    /// cos(self).
    #[must_use]
    pub fn cos(self) -> Self {
        Self::Call(Func::Cos, vec![self])
    }

    /// `f(args…)`, as a scene file writes it.
    ///
    /// # Panics
    /// If `args` are not [`Func::arity`] of them.
    #[must_use]
    pub fn call(f: Func, args: Vec<Self>) -> Self {
        assert_eq!(args.len(), f.arity(), "{} takes {} arguments", f.name(), f.arity());
        Self::Call(f, args)
    }
}

/// The builder's names for the functions scene files call, one method each.
macro_rules! expr_functions {
    ($($(#[$doc:meta])* $name:ident($($arg:ident),*) => $func:ident;)*) => {
        impl Expr {
            $(
                $(#[$doc])*
                #[must_use]
                pub fn $name(self $(, $arg: impl Into<Expr>)*) -> Self {
                    Self::Call(Func::$func, vec![self $(, $arg.into())*])
                }
            )*
        }
    };
}

expr_functions! {
    /// tan(self).
    tan() => Tan;
    /// atan(self).
    atan() => Atan;
    /// |self|.
    abs() => Abs;
    /// √self.
    sqrt() => Sqrt;
    /// e^self.
    exp() => Exp;
    /// log(self), the natural logarithm.
    ln() => Log;
    /// floor(self).
    floor() => Floor;
    /// ceil(self).
    ceil() => Ceil;
    /// fract(self).
    fract() => Fract;
    /// deg(self): self degrees in radians.
    deg() => Deg;
    /// min(self, b).
    min(b) => Min;
    /// max(self, b).
    max(b) => Max;
    /// pow(self, b).
    pow(b) => Pow;
    /// mod(self, b), as GLSL's.
    modulo(b) => Mod;
    /// atan2(self, x): the angle of (x, self).
    atan2(x) => Atan2;
    /// clamp(self, lo, hi).
    clamp(lo, hi) => Clamp;
    /// mix(self, b, t).
    mix(b, t) => Mix;
    /// smoothstep(self, e1, x): self is the lower edge, as GLSL's first argument.
    smoothstep(e1, x) => Smoothstep;
    /// step(self, x): 0 where x < self, else 1.
    step(x) => Step;
    /// sign(self).
    sign() => Sign;
}

impl Expr {
    /// The levels of the tree (a number: 1) and its nodes.
    #[must_use]
    pub fn depth_and_size(&self) -> (usize, usize) {
        let (d, n) = match self {
            Self::Num(_) | Self::Time | Self::X | Self::Z | Self::Pi | Self::Named(..) => (0, 0),
            Self::Neg(a) => a.depth_and_size(),
            Self::Bin(_, a, b) => {
                let (a, b) = (a.depth_and_size(), b.depth_and_size());
                (a.0.max(b.0), a.1 + b.1)
            }
            Self::Call(_, args) => {
                args.iter().map(Self::depth_and_size).fold((0, 0), |(d, n), (ad, an)| (d.max(ad), n + an))
            }
        };
        (d + 1, n + 1)
    }

    /// Whether the value may change from frame to frame without a recompile:
    /// it depends on `time` or on a `param`.
    #[must_use]
    pub fn uses_time(&self) -> bool {
        match self {
            Self::Time | Self::Named(..) => true,
            Self::Num(_) | Self::Pi | Self::X | Self::Z => false,
            Self::Neg(a) => a.uses_time(),
            Self::Call(_, args) => args.iter().any(Self::uses_time),
            Self::Bin(_, a, b) => a.uses_time() || b.uses_time(),
        }
    }

    /// Whether it reads `time` itself (a `param` aside).
    #[must_use]
    pub fn reads_time(&self) -> bool {
        match self {
            Self::Time => true,
            Self::Num(_) | Self::Pi | Self::X | Self::Z | Self::Named(..) => false,
            Self::Neg(a) => a.reads_time(),
            Self::Call(_, args) => args.iter().any(Self::reads_time),
            Self::Bin(_, a, b) => a.reads_time() || b.reads_time(),
        }
    }

    /// The expression with each `param` replaced by its value: for numbers
    /// that become literals in the shader.
    #[must_use]
    pub fn baked(&self) -> Self {
        match self {
            Self::Named(_, v) => Self::Num(*v),
            Self::Neg(a) => Self::Neg(Box::new(a.baked())),
            Self::Bin(op, a, b) => Self::Bin(*op, Box::new(a.baked()), Box::new(b.baked())),
            Self::Call(f, args) => Self::Call(*f, args.iter().map(Self::baked).collect()),
            other => other.clone(),
        }
    }

    /// Whether it reads x or z (a height field's function).
    #[must_use]
    pub fn uses_xz(&self) -> bool {
        match self {
            Self::X | Self::Z => true,
            Self::Num(_) | Self::Pi | Self::Time | Self::Named(..) => false,
            Self::Neg(a) => a.uses_xz(),
            Self::Call(_, args) => args.iter().any(Self::uses_xz),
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
            Self::Num(v) | Self::Named(_, v) => *v,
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
            Self::Call(f, args) => {
                let values: Vec<f64> = args.iter().map(|a| a.eval_at(time, x, z)).collect();
                f.apply(&values)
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
            Self::Named(name, _) => f.write_str(name),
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
            Self::Call(func, args) => {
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
mod builder_tests {
    use super::*;

    #[test]
    fn every_function_has_a_builder_method_that_writes_what_a_file_would() {
        let t = Expr::time;
        let built = [
            t().tan(),
            t().atan(),
            t().abs(),
            t().sqrt(),
            t().exp(),
            t().ln(),
            t().floor(),
            t().ceil(),
            t().fract(),
            t().deg(),
            t().min(2.0),
            t().max(2.0),
            t().pow(2.0),
            t().modulo(2.0),
            t().atan2(2.0),
            t().clamp(0.0, 1.0),
            t().mix(2.0, 0.5),
            t().smoothstep(2.0, 0.5),
            t().step(2.0),
            t().sign(),
        ];
        let mut names: Vec<&str> = built
            .iter()
            .map(|e| match e {
                Expr::Call(f, args) => {
                    assert_eq!(args.len(), f.arity(), "{}", f.name());
                    f.name()
                }
                _ => unreachable!("every method makes a call"),
            })
            .collect();
        names.extend(["sin", "cos"]);
        names.sort_unstable();
        let mut all: Vec<&str> = Func::names().collect();
        all.sort_unstable();
        assert_eq!(names, all, "a function without a builder method, or one twice");
        // The text is GLSL's: arguments in order, self first.
        assert_eq!(t().clamp(0.0, 1.0).to_string(), "clamp(time, 0, 1)");
        assert!((Expr::Num(0.0).smoothstep(1.0, 0.5).eval(0.0) - 0.5).abs() < 1e-12);
        // step is GLSL's comparison: 0 below the edge, 1 from it on.
        assert_eq!((Expr::Num(1.0).step(0.5).eval(0.0), Expr::Num(1.0).step(1.0).eval(0.0)), (0.0, 1.0));
        assert_eq!([-2.0, 0.0, 3.0].map(|x| Expr::Num(x).sign().eval(0.0)), [-1.0, 0.0, 1.0]);
        assert!(
            (Expr::call(Func::Mix, vec![Expr::Num(1.0), Expr::Num(3.0), Expr::Num(0.5)]).eval(0.0) - 2.0)
                .abs()
                < 1e-12
        );
    }
}
