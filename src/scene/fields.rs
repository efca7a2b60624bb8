//! The fields of table-driven nodes ([`super::shapes`], [`super::warps`]):
//! their names, how many numbers each takes, and the rule each number keeps.
//! Every such field is a constant, checked when the scene is read.

use std::f64::consts::PI;

/// The largest count a [`Rule::Count`] field takes.
pub const MAX_COUNT: u32 = 4096;

/// How a field's numbers are checked when the scene is read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Rule {
    /// Each number > 0.
    Positive,
    /// Each number ≥ 0.
    NonNegative,
    /// Any finite number.
    Any,
    /// A whole number from 2 to [`MAX_COUNT`].
    Count,
    /// A direction: any finite numbers, passed on as the unit vector (the
    /// entry's check refuses the zero vector).
    Direction,
    /// An angle in radians, > 0 and ≤ π (`inclusive`) or < π.
    Angle {
        /// Whether π itself is allowed.
        inclusive: bool,
    },
}

/// One field of a table-driven node.
#[derive(Clone, Copy, Debug)]
pub struct Field {
    /// Its name in scene files.
    pub name: &'static str,
    /// How many numbers: 1 (a scalar) or a vector's components.
    pub len: usize,
    /// What a message calls it ("major radius"; "each half-extent" for a vector's rule).
    pub what: &'static str,
    /// How it is checked.
    pub rule: Rule,
    /// Its value when not written; None makes it required.
    pub default: Option<&'static [f64]>,
    /// Whether it may change with time and params (its rule is checked at
    /// time 0 when parsed and at each time the scene is lowered); otherwise a
    /// constant.
    pub timed: bool,
}

/// A check between a node's fields: Err(index of the value to point at, message).
pub type Check = fn(&[f64]) -> Result<(), (usize, String)>;

pub(crate) const fn field(name: &'static str, len: usize, what: &'static str, rule: Rule) -> Field {
    Field { name, len, what, rule, default: None, timed: false }
}

/// A field that may change with time: see [`Field::timed`].
pub(crate) const fn timed(name: &'static str, len: usize, what: &'static str, rule: Rule) -> Field {
    Field { name, len, what, rule, default: None, timed: true }
}

/// No check between fields.
pub(crate) fn no_check(_: &[f64]) -> Result<(), (usize, String)> {
    Ok(())
}

/// The message for a value that breaks its field's rule, if it does.
#[must_use]
pub fn rule_broken(f: &Field, v: f64) -> Option<String> {
    let what = if f.len > 1 { format!("each {}", f.what) } else { f.what.to_owned() };
    match f.rule {
        Rule::Any | Rule::Direction => None,
        Rule::Positive if v > 0.0 => None,
        Rule::NonNegative if v >= 0.0 => None,
        Rule::Positive => Some(format!("{what} must be > 0, found {v}")),
        Rule::NonNegative => Some(format!("{what} must be ≥ 0, found {v}")),
        Rule::Count if v >= 2.0 && v <= f64::from(MAX_COUNT) && v.fract() == 0.0 => None,
        Rule::Count => Some(format!("{what} must be a whole number from 2 to {MAX_COUNT}, found {v}")),
        Rule::Angle { inclusive } => {
            let ok = v > 0.0 && if inclusive { v <= PI } else { v < PI };
            let op = if inclusive { "≤" } else { "<" };
            (!ok).then(|| format!("angle must be > 0 and {op} π ({PI:.6}) radians, found {v}"))
        }
    }
}

/// How many numbers `fields` take, flattened.
#[must_use]
pub fn count(fields: &[Field]) -> usize {
    fields.iter().map(|f| f.len).sum()
}

/// The field flattened value `value` belongs to.
#[must_use]
pub fn field_of(fields: &[Field], value: usize) -> &Field {
    let mut at = 0;
    for f in fields {
        if value < at + f.len {
            return f;
        }
        at += f.len;
    }
    &fields[fields.len() - 1]
}
