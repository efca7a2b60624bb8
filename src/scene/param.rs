//! The numbers of a scene: parameters as written (an expression and its place
//! in the file) and as resolved at one time (a literal or a `SceneParams` slot).

use std::fmt;

use glam::DVec3;

use super::expr::{fmt_num, Expr};

/// Where a value stands in a scene file: 1-based line and column (0 for values
/// made in Rust). Spans never affect equality, so a parsed scene equals the one
/// it was written from.
#[derive(Clone, Copy, Debug, Default, Eq)]
pub struct Span {
    /// 1-based line, 0 when not from a file.
    pub line: u32,
    /// 1-based column, 0 when not from a file.
    pub col: u32,
    /// The file: 0 the scene file itself, i the i-th file it included
    /// ([`super::model::Scene::included`]).
    pub file: u32,
}

impl PartialEq for Span {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// A scalar parameter: an expression (perhaps of `time`) and where it was written.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// The value.
    pub expr: Expr,
    /// Where it was written.
    pub span: Span,
}

impl Param {
    /// A constant.
    #[must_use]
    pub fn num(v: f64) -> Self {
        Self { expr: Expr::Num(v), span: Span::default() }
    }

    /// The value at `time`.
    #[must_use]
    pub fn at(&self, time: f64) -> f64 {
        self.expr.eval(time)
    }
}

impl From<f64> for Param {
    fn from(v: f64) -> Self {
        Self::num(v)
    }
}

impl From<f32> for Param {
    fn from(v: f32) -> Self {
        Self::num(f64::from(v))
    }
}

impl From<Expr> for Param {
    fn from(expr: Expr) -> Self {
        Self { expr, span: Span::default() }
    }
}

/// Three parameters (x, y, z).
pub type Vec3Param = [Param; 3];

/// Makes a constant [`Vec3Param`].
#[must_use]
pub fn vec3_param(v: [f64; 3]) -> Vec3Param {
    v.map(Param::num)
}

/// A number that is either a literal in the generated code, or (when it depends
/// on time, or is a world-frame offset that camera-relative evaluation moves) a
/// slot of the `SceneParams` block, refilled every frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slot {
    /// The value at the time lowered.
    pub value: f64,
    /// Index into `scene_params` when it depends on time or is a site.
    pub index: Option<u32>,
    /// A slot only because it is a site (see [`super::lower::Site`]): constant in time, so
    /// where the frame's origin is the world's the generated code takes
    /// `value` as a literal (the `REBASED` specialisation constant).
    pub site: bool,
}

/// A number as a scene file writes it.
pub(super) struct Num(pub(super) f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt_num(f, self.0)
    }
}

/// An expression as a scene file writes it.
#[must_use]
pub fn expr_text(e: &Expr) -> String {
    match e {
        Expr::Num(v) => Num(*v).to_string(),
        e => e.to_string(),
    }
}

/// Parameters as a scene file writes a vector of them: `(a, b, c)`.
#[must_use]
pub fn params_text(v: &[Param]) -> String {
    format!("({})", v.iter().map(|p| expr_text(&p.expr)).collect::<Vec<_>>().join(", "))
}

/// The three parameters' values at `time`.
#[must_use]
pub fn values3(v: &[Param; 3], time: f64) -> DVec3 {
    DVec3::new(v[0].at(time), v[1].at(time), v[2].at(time))
}

/// Whether any of the three depends on time.
#[must_use]
pub fn uses_time3(v: &[Param; 3]) -> bool {
    v.iter().any(|p| p.expr.uses_time())
}

/// A float literal GLSL reads back as the same f32.
#[must_use]
#[allow(clippy::cast_possible_truncation)]
pub fn float_lit(v: f64) -> String {
    let f = v as f32;
    let s = format!("{f:?}");
    if s.contains(['.', 'e']) {
        s
    } else {
        format!("{s}.0")
    }
}

/// A vec3 of float literals.
#[must_use]
pub fn vec3_lit(v: DVec3) -> String {
    format!("vec3({}, {}, {})", float_lit(v.x), float_lit(v.y), float_lit(v.z))
}
