//! The node kinds whose data is not numbers in table fields, one module each:
//! a kind's model data, parsing and writing, label and GLSL functions,
//! lowering (box, Lipschitz factor, reach), generated code and f64 twin stand
//! together there. The other kinds are entries of the shape, warp and blend
//! tables ([`super::shapes`], [`super::warps`], [`super::blends`]).
//!
//! | module | what its data is |
//! |---|---|
//! | [`height_field`] | an image, or a function of x and z sampled at parse time |
//! | [`glsl`] | a function in a file of the author's GLSL |
//! | [`matrix`] | a block of steps (scale, rotate, translate, rows) |
//! | [`repeat`] | periods, counts, cell materials by name and copy sizes |
//!
//! A kind's module sits below the passes that call it: it reaches the
//! parser, lowering and the generator only through the traits here, which
//! those passes implement ([`Fields`], [`Resolve`], [`Emit`]), and its f64 twin
//! takes the child's evaluation as a closure.

use super::aabb::Aabb;
use super::error::SceneError;
use super::expr::Expr;
use super::height_map::HeightMap;
use super::param::{Param, Slot, Span, Vec3Param};

pub mod glsl;
pub mod height_field;
pub mod matrix;
pub mod repeat;

/// How a field is used.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Want {
    /// A scalar that may depend on time.
    Scalar,
    /// A scalar that must be constant.
    Const,
    /// A vector of n components, possibly of time.
    Vector(usize),
    /// A vector of n constant components.
    ConstVector(usize),
}

/// One item of a scene file as a kind's parser reads it: its fields, checked
/// as they are read, and its block. Errors name the place in the file.
pub trait Fields: Sized {
    /// What a shape in the item's block parses to.
    type Node;
    /// Where the item was written.
    fn span(&self) -> Span;
    /// The item's name.
    fn name(&self) -> &str;
    /// An error at `span`, in the file it lies in.
    fn err(&self, span: Span, message: impl Into<String>) -> SceneError;
    /// Only `allowed` fields (and every one of `required`).
    ///
    /// # Errors
    /// The first field not allowed, or the first required one missing.
    fn check(&self, allowed: &[&str], required: &[&str]) -> Result<(), SceneError>;
    /// No block.
    ///
    /// # Errors
    /// Where the item has one.
    fn no_block(&self) -> Result<(), SceneError>;
    /// The items of its block, if it has one, each with whether it has a block of its own.
    fn block(&self) -> Option<Vec<(Self, bool)>>;
    /// The item as a node (a shape).
    ///
    /// # Errors
    /// The node's first problem.
    fn node(&self) -> Result<Self::Node, SceneError>;
    /// The one shape in its block.
    ///
    /// # Errors
    /// No block, or not exactly one shape in it, or that shape's problem.
    fn one_child(&self) -> Result<Self::Node, SceneError>;
    /// Where field `key` was written: its key and its value.
    fn spans(&self, key: &str) -> Option<(Span, Span)>;
    /// Field `key` as a string in quotes: Some(None) where it is something else.
    fn text(&self, key: &str) -> Option<Option<&str>>;
    /// The expressions of field `key` as `want` asks, and where they were written.
    ///
    /// # Errors
    /// A value of the wrong shape, a constant that depends on time, or one not finite.
    fn exprs(&self, key: &str, want: Want) -> Result<Option<(Vec<Expr>, Span)>, SceneError>;
    /// Field `key` as one parameter.
    ///
    /// # Errors
    /// As [`Fields::exprs`]; a required one missing.
    fn req_param(&self, key: &str, want: Want) -> Result<Param, SceneError>;
    /// Field `key` as three parameters.
    ///
    /// # Errors
    /// As [`Fields::exprs`].
    fn vec3(&self, key: &str, want: Want) -> Result<Option<Vec3Param>, SceneError>;
    /// Field `key` as three parameters, required.
    ///
    /// # Errors
    /// As [`Fields::exprs`]; missing.
    fn req_vec3(&self, key: &str, want: Want) -> Result<Vec3Param, SceneError>;
    /// Field `key` as `n` constants.
    ///
    /// # Errors
    /// As [`Fields::exprs`].
    fn consts(&self, key: &str, n: usize) -> Result<Option<Vec<f64>>, SceneError>;
    /// Field `key` as a name.
    ///
    /// # Errors
    /// Something other than a name.
    fn word(&self, key: &str) -> Result<Option<String>, SceneError>;
    /// Field `key` as a list of names (one name alone is a list of one).
    ///
    /// # Errors
    /// Something other than names.
    fn words(&self, key: &str) -> Result<Option<Vec<String>>, SceneError>;
    /// `p > 0` (or ≥ 0) at time 0.
    ///
    /// # Errors
    /// Otherwise, at the value.
    fn positive(&self, p: &Param, what: &str, allow_zero: bool) -> Result<(), SceneError>;
    /// Not all three zero at time 0.
    ///
    /// # Errors
    /// Otherwise, at the first.
    fn nonzero3(&self, v: &Vec3Param, what: &str) -> Result<(), SceneError>;
    /// The file that holds `span`, as the scene names it (files it names lie beside it).
    fn file_of(&self, span: Span) -> String;
}

/// What lowering a child tells its parent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ChildBox {
    /// Its box.
    pub bounds: Aabb,
    /// Its (α, β) reach.
    pub reach: [f64; 2],
    /// Whether it changes with time.
    pub dynamic: bool,
}

/// A node being lowered, as a kind's lowering reads it: the time, numbers
/// made into slots, its child lowered.
pub trait Resolve {
    /// The time being lowered.
    fn time(&self) -> f64;
    /// Where the node was written.
    fn span(&self) -> Span;
    /// An error at `span`, in the file it lies in.
    fn err(&self, span: Span, message: impl Into<String>) -> SceneError;
    /// A slot for `value`, a `SceneParams` entry where `dynamic`.
    ///
    /// # Errors
    /// A value not finite, or beyond f32.
    fn slot(&mut self, value: f64, dynamic: bool, span: Span, what: &str) -> Result<Slot, SceneError>;
    /// A slot for `p` at the time.
    ///
    /// # Errors
    /// As [`Resolve::slot`].
    fn param(&mut self, p: &Param, what: &str) -> Result<Slot, SceneError>;
    /// Lowers the node's child, under `material` (None: the node's own).
    ///
    /// # Errors
    /// The child's first problem.
    fn child(&mut self, material: Option<u32>) -> Result<ChildBox, SceneError>;
    /// The index of the material called `name`.
    fn material_index(&self, name: &str) -> Option<u32>;
    /// The row a height map starts at in the height-map texture (added to it if new).
    fn map_row(&mut self, map: &std::sync::Arc<HeightMap>) -> u32;
    /// The file that holds `span`, as the scene names it.
    fn file_of(&self, span: Span) -> String;
}

/// What a kind's lowering gives: the numbers of its operation and what every
/// node has.
#[derive(Debug)]
pub struct Resolved<T> {
    /// The kind's own numbers.
    pub op: T,
    /// The node's box.
    pub bounds: Aabb,
    /// Its Lipschitz factor before its divisor (1 where it has none).
    pub lipschitz: f64,
    /// Its (α, β) reach.
    pub reach: [f64; 2],
}

/// The generated code of a node, as a kind writes it: lines of `map()`'s body,
/// numbers as literals or slots, the node's child.
pub trait Emit {
    /// Whether the code tracks materials (`material_id()`), not only distance.
    fn ids(&self) -> bool;
    /// A library function the code calls, marked as used.
    fn call(&mut self, f: &'static str) -> &'static str;
    /// A line of code.
    fn line(&mut self, s: &str);
    /// A number.
    fn slot(&mut self, s: &Slot) -> String;
    /// Numbers, comma-separated.
    fn slots(&mut self, s: &[Slot]) -> String;
    /// The node's child at point variable `p`; its variables' id.
    fn child(&mut self, p: &str) -> u32;
    /// `float d<k> = value`, a primitive's distance, with the node's material.
    fn leaf(&mut self, k: u32, value: &str) -> u32;
    /// `int m<k> = m<c>` where materials are tracked.
    fn pass_material(&mut self, k: u32, c: u32);
    /// `d<k> = d<c> / div` where the divisor may exceed 1; the id of the result.
    fn divide(&mut self, k: u32, c: u32, div: &Slot) -> u32;
}
