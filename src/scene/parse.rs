//! The scene text format: a small grammar of our own.
//!
//! Why our own: every error must point at file:line:col of the offending text,
//! including errors found after parsing (a negative radius points at the number).
//! RON and TOML parsers drop spans once values are deserialised (toml keeps them
//! only through `Spanned<T>` wrappers on every field), KDL would add a dependency
//! to build.rs as well, and the grammar needed is tiny: items with named values
//! and child blocks. A hand-written parser keeps a span on every value, knows each
//! node's fields (so "unknown field" lists the right ones), and costs no crate.
//!
//! ```text
//! # comment
//! camera eye=(0, 3, 9) look_at=(0, 1, 0) fov=45
//! light position=(4, 8, 6) shadow_k=16
//! material name=red color=(0.8, 0.1, 0.1) specular=0.5
//! union {
//!     plane normal=(0, 1, 0)
//!     translate by=(0, 1, 0) { sphere radius=1 material=red }
//!     rotate axis=(0, 0, 1) angle=sin(time) * pi / 4 { box half=(1, 0.5, 0.5) }
//! }
//! ```
//! An item is a name, `key=value` fields and an optional `{ … }` block of child
//! items, ended by a newline or `;`. Values are numbers, expressions of `time`
//! (`+ - * /`, `pi`, `sin cos abs sqrt`), vectors `(x, y, z)` or names.

use super::blends::{BlendKind, BLENDS};
use super::expr::{BinOp, Expr, Func};
use super::fields::{self, Check, Field as TableField};
pub use super::files::beside;
use super::files::read_text;
pub use super::kinds::glsl::MAX_GLSL_BYTES;
use super::kinds::{glsl, height_field, matrix, repeat, Fields, Want};
use super::model::{
    CameraSpec, Fog, Kind, Light, Material, Node, Param, Scene, SceneParam, Shape, Span, Vec3Param,
};
use super::shapes::{ShapeKind, SHAPES};
use super::warps::{WarpKind, WARPS};
use super::SceneError;
use std::path::PathBuf;
use std::rc::Rc;

/// The symbol `..` stands for among the tokens.
const RANGE: char = '…';

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Ident(String),
    Num(f64),
    Str(String),
    Sym(char),
    Newline,
    Eof,
}

#[derive(Clone, Debug)]
struct Token {
    tok: Tok,
    span: Span,
}

struct Lexer<'a> {
    chars: std::iter::Peekable<std::str::CharIndices<'a>>,
    line: u32,
    col: u32,
}

fn lex(text: &str, file: u32, err: &dyn Fn(Span, String) -> SceneError) -> Result<Vec<Token>, SceneError> {
    let mut lx = Lexer { chars: text.char_indices().peekable(), line: 1, col: 1 };
    let mut out = Vec::new();
    loop {
        let span = Span { line: lx.line, col: lx.col, file };
        let Some((start, c)) = lx.chars.next() else {
            out.push(Token { tok: Tok::Eof, span });
            return Ok(out);
        };
        lx.col += 1;
        match c {
            '\n' => {
                lx.line += 1;
                lx.col = 1;
                out.push(Token { tok: Tok::Newline, span });
            }
            c if c.is_whitespace() => {}
            '#' => {
                while let Some(&(_, c)) = lx.chars.peek() {
                    if c == '\n' {
                        break;
                    }
                    lx.chars.next();
                    lx.col += 1;
                }
            }
            '.' if lx.chars.peek().is_some_and(|&(_, c)| c == '.') => {
                // `..`, a loop's range.
                lx.chars.next();
                lx.col += 1;
                out.push(Token { tok: Tok::Sym(RANGE), span });
            }
            c if c.is_ascii_digit() || c == '.' => {
                let mut end = start + c.len_utf8();
                let mut prev = c;
                while let Some(&(i, c)) = lx.chars.peek() {
                    if c == '.' && text[i + 1..].starts_with('.') {
                        break; // `0..15`: the number ends at the range
                    }
                    let exp_sign = (c == '-' || c == '+') && (prev == 'e' || prev == 'E');
                    if c.is_ascii_alphanumeric() || c == '.' || c == '_' || exp_sign {
                        lx.chars.next();
                        lx.col += 1;
                        end = i + c.len_utf8();
                        prev = c;
                    } else {
                        break;
                    }
                }
                let s = &text[start..end];
                let v: f64 = s.parse().map_err(|_| err(span, format!("{s:?} is not a number")))?;
                if !v.is_finite() {
                    return Err(err(span, format!("{s} is not a finite number")));
                }
                out.push(Token { tok: Tok::Num(v), span });
            }
            c if c.is_alphabetic() || c == '_' => {
                let mut end = start + c.len_utf8();
                while let Some(&(i, c)) = lx.chars.peek() {
                    // No `-` in a name: `time-1` is an expression.
                    if c.is_alphanumeric() || c == '_' {
                        lx.chars.next();
                        lx.col += 1;
                        end = i + c.len_utf8();
                    } else {
                        break;
                    }
                }
                out.push(Token { tok: Tok::Ident(text[start..end].to_owned()), span });
            }
            '"' => {
                let mut text = String::new();
                loop {
                    match lx.chars.next() {
                        Some((_, '"')) => {
                            lx.col += 1;
                            break;
                        }
                        Some((_, '\n')) | None => {
                            return Err(err(span, "the string has no closing \"".into()))
                        }
                        Some((_, c)) => {
                            lx.col += 1;
                            text.push(c);
                        }
                    }
                }
                out.push(Token { tok: Tok::Str(text), span });
            }
            '(' | ')' | '{' | '}' | ',' | '=' | ';' | '+' | '-' | '*' | '/' => {
                out.push(Token { tok: Tok::Sym(c), span });
            }
            '\0' => return Err(err(span, "the file holds a NUL byte: it is not a text scene file".into())),
            c => return Err(err(span, format!("unexpected character {c:?}"))),
        }
    }
}

/// A value as written.
#[derive(Clone, Debug)]
enum Value {
    Expr(Expr),
    Vector(Vec<Expr>),
    Name(String),
    Names(Vec<String>),
    Str(String),
}

#[derive(Clone, Debug)]
struct Field {
    key: String,
    key_span: Span,
    value: Value,
    span: Span,
}

/// An item as parsed, before it is given meaning.
#[derive(Clone, Debug)]
struct Item {
    name: String,
    span: Span,
    fields: Vec<Field>,
    block: Option<Vec<Item>>,
}

/// How deep blocks may nest: every pass over a scene (lowering, code
/// generation, the evaluators) recurses through its tree, and a few thousand
/// levels overflow the main thread's stack.
pub const MAX_BLOCK_DEPTH: usize = 256;

/// How deep an expression may nest, counting parentheses, calls, signs and
/// each operator of a chain (`1 + 1 + …` is a tree as deep as it is long).
pub const MAX_EXPR_DEPTH: usize = 1000;

/// The items the `for` loops, `use`s of parts and `include`s of one scene may
/// make, and the passes they may read, nested ones multiplied: a bound on the
/// scene's size and the parser's work before any of it is built.
pub const MAX_LOOP_ITEMS: usize = 100_000;

/// The expression nodes the `let` names of one file may put in place: a name
/// used in its own successor's value doubles with each `let`.
pub const MAX_SUBSTITUTED: usize = 1_000_000;

struct Parser<'a> {
    /// The tokens being read: the file's, an included file's, or those of the
    /// file a part was defined in while it is put in place.
    toks: Rc<Vec<Token>>,
    pos: usize,
    /// The file `toks` come from, for errors.
    file: Rc<str>,
    /// Inside a height field's `function`, where x and z are variables.
    xz: bool,
    /// Blocks open around the current item.
    blocks: usize,
    /// Levels of the expression being parsed (see [`MAX_EXPR_DEPTH`]).
    expr_depth: usize,
    /// The `let` names in scope, innermost block last: each a number, an
    /// expression of time or a vector, put in place where it is used.
    scopes: Vec<Vec<Binding>>,
    /// The items `for` loops have made, and the passes they have read, so far.
    loop_items: usize,
    /// The expression nodes `let` names have put in place so far.
    substituted: usize,
    /// `-D NAME=VALUE`: values that replace those of the `param` items named.
    overrides: &'a [(String, f64)],
    /// The `param` items read so far.
    params: Vec<SceneParam>,
    /// The parts `def` made so far.
    defs: Vec<Def>,
    /// The parts being put in place, outermost first (a part may not use itself).
    using: Vec<String>,
    /// The files being included, outermost first (an include may not close a cycle).
    including: Vec<PathBuf>,
    /// Every file included, once each.
    included: Vec<PathBuf>,
    /// Above 0 while a `def`'s block is read for its check, where `use` puts nothing in place.
    checking: usize,
}

/// A part: `def NAME(a, b) { … }`, its block read again at each `use`.
struct Def {
    name: String,
    args: Vec<String>,
    span: Span,
    toks: Rc<Vec<Token>>,
    /// The token after the block's `{`.
    body: usize,
    file: Rc<str>,
}

/// The most files a scene may include.
pub const MAX_INCLUDES: usize = 1000;
/// How deep includes and parts may nest.
pub const MAX_NESTING: usize = 64;
/// The largest scene file read: the one named, and each one it includes.
pub const MAX_INCLUDE_BYTES: u64 = 16 << 20;

/// A `let` name: its value, and the deepest and the total of its expressions'
/// trees, which each use adds to the expression it stands in.
struct Binding {
    name: String,
    value: Value,
    depth: usize,
    size: usize,
}

impl Parser<'_> {
    /// The value a `let` in scope gave `name`.
    fn bound(&self, name: &str) -> Option<&Value> {
        self.binding(name).map(|b| &b.value)
    }

    fn binding(&self, name: &str) -> Option<&Binding> {
        self.scopes.iter().rev().flat_map(|scope| scope.iter().rev()).find(|b| b.name == name)
    }

    /// Counts the use of a `let` value `depth` deep and of `size` nodes, refusing
    /// one that would nest the expression it stands in deeper than
    /// [`MAX_EXPR_DEPTH`] or put more than [`MAX_SUBSTITUTED`] nodes in place.
    fn substitute(&mut self, depth: usize, size: usize, span: Span) -> Result<(), SceneError> {
        if self.expr_depth + depth > MAX_EXPR_DEPTH {
            return Err(self.err(span, format!("an expression nests deeper than {MAX_EXPR_DEPTH} levels")));
        }
        self.substituted += size;
        if self.substituted > MAX_SUBSTITUTED {
            return Err(self.err(span, format!("let names put more than {MAX_SUBSTITUTED} terms in place")));
        }
        Ok(())
    }

    /// `for NAME in A..B { … }`: the block's items once for each whole number
    /// from A up to B (not B), with NAME that number in them. A and B are
    /// constant; the items all loops make are held to [`MAX_LOOP_ITEMS`].
    fn for_items(&mut self, at: Span) -> Result<Vec<Item>, SceneError> {
        let t = self.next();
        let Tok::Ident(name) = t.tok else {
            return Err(
                self.err(t.span, format!("expected a name after for, found {}", Self::describe(&t.tok)))
            );
        };
        let t = self.next();
        if t.tok != Tok::Ident("in".into()) {
            return Err(
                self.err(t.span, format!("expected `in` after for {name}, found {}", Self::describe(&t.tok)))
            );
        }
        let limit = |p: &mut Self, what: &str| -> Result<i64, SceneError> {
            let span = p.peek().span;
            let e = p.expr()?;
            let v = e.eval(0.0);
            if e.reads_time() || v.fract() != 0.0 || v.abs() > 1e9 {
                return Err(
                    p.err(span, format!("the loop's {what} must be a constant whole number, found {e}"))
                );
            }
            #[allow(clippy::cast_possible_truncation)]
            Ok(v as i64)
        };
        let from = limit(self, "start")?;
        self.expect_sym(RANGE, &format!("in for {name} in A..B"))?;
        let to = limit(self, "end")?;
        let open = self.expect_sym('{', &format!("to open for {name}'s block"))?;
        if self.blocks == MAX_BLOCK_DEPTH {
            return Err(self.err(open, format!("blocks nest deeper than {MAX_BLOCK_DEPTH} levels")));
        }
        let body = self.pos;
        let mut out = Vec::new();
        self.blocks += 1;
        // An empty range still reads its block once, so its errors show; so
        // does a part's check, whose work stays that of reading its text.
        let last = if self.checking > 0 { from + 1 } else { to.max(from + 1) };
        for i in from..last {
            self.pos = body;
            #[allow(clippy::cast_precision_loss)]
            let value = Value::Expr(Expr::Num(i as f64));
            self.scopes.push(vec![Binding { name: name.clone(), value, depth: 1, size: 1 }]);
            let items = self.items(true);
            self.scopes.pop();
            let items = items?;
            // Each pass counts, so that loops over empty blocks end too.
            let made = if i < to { 1 + items.len() } else { 1 };
            if let Err(e) = self.made(made, at) {
                self.blocks -= 1;
                return Err(e);
            }
            if i < to {
                out.extend(items);
            }
        }
        self.blocks -= 1;
        self.expect_sym('}', &format!("to close for {name}'s block"))?;
        Ok(out)
    }

    /// Counts `n` items (and passes) that loops, parts and includes made;
    /// refuses more than [`MAX_LOOP_ITEMS`] at `at`.
    fn made(&mut self, n: usize, at: Span) -> Result<(), SceneError> {
        self.loop_items += n;
        if self.loop_items > MAX_LOOP_ITEMS {
            return Err(
                self.err(at, format!("loops, parts and includes run past {MAX_LOOP_ITEMS} passes and items"))
            );
        }
        Ok(())
    }

    fn end_of_line(&self, after: &str) -> Result<(), SceneError> {
        let end = self.peek();
        if matches!(end.tok, Tok::Newline | Tok::Sym(';' | '}') | Tok::Eof) {
            return Ok(());
        }
        Err(self.err(
            end.span,
            format!("expected the end of the line after {after}, found {}", Self::describe(&end.tok)),
        ))
    }

    /// `def NAME(a, b) { … }`: a part, its block put in place by each `use`.
    fn def_item(&mut self, at: Span) -> Result<(), SceneError> {
        let t = self.next();
        let Tok::Ident(name) = t.tok else {
            return Err(self
                .err(t.span, format!("expected a part's name after def, found {}", Self::describe(&t.tok))));
        };
        if let Some(d) = self.defs.iter().find(|d| d.name == name) {
            let first = d.span;
            return Err(
                self.err(at, format!("a second part {name} (the first is at {}:{})", first.line, first.col))
            );
        }
        self.expect_sym('(', &format!("after def {name}, for its arguments"))?;
        let mut args: Vec<String> = Vec::new();
        loop {
            let t = self.next();
            match t.tok {
                Tok::Sym(')') if args.is_empty() => break,
                Tok::Ident(a) if !args.contains(&a) => args.push(a),
                Tok::Ident(a) => {
                    return Err(self.err(t.span, format!("def {name} names the argument {a} twice")))
                }
                other => {
                    return Err(self.err(
                        t.span,
                        format!(
                            "expected an argument name in def {name}(…), found {}",
                            Self::describe(&other)
                        ),
                    ));
                }
            }
            let t = self.next();
            match t.tok {
                Tok::Sym(',') => {}
                Tok::Sym(')') => break,
                other => {
                    return Err(self.err(
                        t.span,
                        format!("expected ',' or ')' in def {name}(…), found {}", Self::describe(&other)),
                    ));
                }
            }
        }
        self.skip_newlines();
        let open = self.expect_sym('{', &format!("to open def {name}'s block"))?;
        if self.blocks == MAX_BLOCK_DEPTH {
            return Err(self.err(open, format!("blocks nest deeper than {MAX_BLOCK_DEPTH} levels")));
        }
        let body = self.pos;
        // Read once now with every argument 1, so a mistake in a part shows even
        // if nothing uses it; each use reads it again with its arguments.
        let counts = (self.loop_items, self.substituted);
        let scope = args.iter().map(|a| Binding {
            name: a.clone(),
            value: Value::Expr(Expr::Num(1.0)),
            depth: 1,
            size: 1,
        });
        self.scopes.push(scope.collect());
        self.checking += 1;
        self.blocks += 1;
        let read = self.items_here(true);
        self.blocks -= 1;
        self.checking -= 1;
        self.scopes.pop();
        (self.loop_items, self.substituted) = counts;
        read?;
        self.expect_sym('}', &format!("to close def {name}'s block"))?;
        self.defs.push(Def {
            name,
            args,
            span: at,
            toks: Rc::clone(&self.toks),
            body,
            file: Rc::clone(&self.file),
        });
        Ok(())
    }

    /// `use NAME a=… b=…`: the part's items, its arguments bound like `let`s.
    fn use_item(&mut self, at: Span) -> Result<Vec<Item>, SceneError> {
        if !matches!(self.peek().tok, Tok::Ident(_)) {
            let found = Self::describe(&self.peek().tok);
            return Err(
                self.err(self.peek().span, format!("expected a part's name after use, found {found}"))
            );
        }
        let item = self.item()?;
        if self.checking > 0 {
            // A part's own check: the part used may be defined further on.
            return Ok(Vec::new());
        }
        let Some(d) = self.defs.iter().position(|d| d.name == item.name) else {
            let names: Vec<&str> = self.defs.iter().map(|d| d.name.as_str()).collect();
            let near =
                suggestion(&item.name, &names).map(|k| format!("; did you mean {k:?}?")).unwrap_or_default();
            return Err(self.err(
                item.span,
                format!("no part named {:?}{near} (def NAME(…) {{ … }} makes one)", item.name),
            ));
        };
        if item.block.is_some() {
            return Err(self.err(item.span, format!("use {} takes no block", item.name)));
        }
        if self.using.contains(&item.name) {
            let chain = self.using.join(" → ");
            return Err(
                self.err(item.span, format!("part {} uses itself ({chain} → {})", item.name, item.name))
            );
        }
        if self.using.len() + self.including.len() >= MAX_NESTING || self.blocks >= MAX_BLOCK_DEPTH {
            return Err(
                self.err(item.span, format!("parts and includes nest deeper than {MAX_NESTING} levels"))
            );
        }
        let args: Vec<&str> = self.defs[d].args.iter().map(String::as_str).collect();
        let mut scope = Vec::new();
        for f in &item.fields {
            if !args.contains(&f.key.as_str()) {
                let near =
                    suggestion(&f.key, &args).map(|k| format!("; did you mean {k:?}?")).unwrap_or_default();
                return Err(
                    self.err(f.key_span, format!("part {} has no argument {:?}{near}", item.name, f.key))
                );
            }
            let (depth, size) = match &f.value {
                Value::Expr(e) => e.depth_and_size(),
                Value::Vector(v) => {
                    v.iter().map(Expr::depth_and_size).fold((0, 0), |(d, n), (ed, en)| (d.max(ed), n + en))
                }
                _ => {
                    return Err(
                        self.err(f.span, format!("{} needs a number, an expression or a vector", f.key))
                    )
                }
            };
            scope.push(Binding { name: f.key.clone(), value: f.value.clone(), depth, size });
        }
        if let Some(missing) = args.iter().find(|a| !item.fields.iter().any(|f| f.key == **a)) {
            return Err(self.err(item.span, format!("use {} needs {missing}=", item.name)));
        }
        let def = &self.defs[d];
        let (toks, file) = (Rc::clone(&def.toks), Rc::clone(&def.file));
        let saved = (
            std::mem::replace(&mut self.toks, toks),
            std::mem::replace(&mut self.pos, def.body),
            std::mem::replace(&mut self.file, file),
        );
        self.using.push(item.name.clone());
        self.scopes.push(scope);
        self.blocks += 1;
        let items = self.items_here(true);
        self.blocks -= 1;
        self.scopes.pop();
        self.using.pop();
        (self.toks, self.pos, self.file) = saved;
        let items = items?;
        self.made(items.len() + 1, at)?;
        Ok(items)
    }

    /// `include "file.scene"`: the file's items, its `def`s, `let`s and
    /// `param`s with them; the name is relative to the including file.
    fn include_item(&mut self, at: Span, nested: bool) -> Result<Vec<Item>, SceneError> {
        if nested {
            return Err(self.err(at, "include belongs at the top level of the file, not in a block"));
        }
        let t = self.next();
        let Tok::Str(name) = t.tok else {
            return Err(self.err(
                t.span,
                format!("include needs a file name in quotes, found {}", Self::describe(&t.tok)),
            ));
        };
        self.end_of_line(&format!("include \"{name}\""))?;
        let path = beside(std::path::Path::new(&*self.file), &name);
        let includer = self.file.to_string();
        let read = |e: String| SceneError {
            file: includer.clone(),
            span: t.span,
            message: format!("cannot read the included file {name:?}: {e}"),
        };
        let canonical = std::fs::canonicalize(&path).map_err(|e| read(e.to_string()))?;
        if !canonical.is_file() {
            return Err(read("not a file".into()));
        }
        if self.including.contains(&canonical) {
            let chain: Vec<String> =
                self.including.iter().chain([&canonical]).map(|p| p.display().to_string()).collect();
            return Err(self.err(t.span, format!("include cycle: {}", chain.join(" → "))));
        }
        if self.using.len() + self.including.len() >= MAX_NESTING {
            return Err(self.err(t.span, format!("parts and includes nest deeper than {MAX_NESTING} levels")));
        }
        let id = match self.included.iter().position(|p| *p == canonical) {
            Some(i) => i + 1,
            None if self.included.len() == MAX_INCLUDES => {
                return Err(self.err(t.span, format!("more than {MAX_INCLUDES} included files")));
            }
            None => {
                self.included.push(canonical.clone());
                self.included.len()
            }
        };
        let text = read_text(&canonical, MAX_INCLUDE_BYTES).map_err(read)?;
        let shown: Rc<str> = canonical.display().to_string().into();
        let lex_err = |span, message| SceneError { file: shown.to_string(), span, message };
        #[allow(clippy::cast_possible_truncation)] // at most MAX_INCLUDES
        let toks = Rc::new(lex(&text, id as u32, &lex_err)?);
        let saved = (
            std::mem::replace(&mut self.toks, toks),
            std::mem::replace(&mut self.pos, 0),
            std::mem::replace(&mut self.file, shown),
        );
        self.including.push(canonical);
        // The included file's names stay for the rest of the includer, as if written there.
        let items = self.items_here(false);
        self.including.pop();
        (self.toks, self.pos, self.file) = saved;
        let items = items?;
        self.made(items.len() + 1, at)?;
        Ok(items)
    }

    /// `param name=N value=V [min=A] [max=B]`: a named constant number of the
    /// whole file, which an override (`-D N=…`) may replace within [A, B].
    fn param_item(&mut self, item: &Item, nested: bool) -> Result<(), SceneError> {
        if nested {
            return Err(self.err(item.span, "param belongs at the top level of the file, not in a block"));
        }
        if let Some(block) = &item.block {
            let at = block.first().map_or(item.span, |i| i.span);
            return Err(self.err(at, "param takes no block"));
        }
        let (mut name, mut value, mut min, mut max) = (None, None, f64::NEG_INFINITY, f64::INFINITY);
        for f in &item.fields {
            let number = |p: &Self| match &f.value {
                Value::Expr(e) if e.reads_time() => {
                    Err(p
                        .err(f.span, format!("param's {} must be a constant, not a function of time", f.key)))
                }
                Value::Expr(e) if e.eval(0.0).is_finite() => Ok(e.eval(0.0)),
                _ => Err(p.err(f.span, format!("param's {} needs a finite number", f.key))),
            };
            match (f.key.as_str(), &f.value) {
                ("name", Value::Name(n)) => name = Some(n.clone()),
                ("name", _) => return Err(self.err(f.span, "param's name needs a name, like name=radius")),
                ("value", _) => value = Some((number(self)?, f.span)),
                ("min", _) => min = number(self)?,
                ("max", _) => max = number(self)?,
                (other, _) => {
                    let near = suggestion(other, &["name", "value", "min", "max"]);
                    let near = near.map(|k| format!("; did you mean {k:?}?")).unwrap_or_default();
                    return Err(self.err(f.key_span, format!("param has no field {other:?}{near}")));
                }
            }
        }
        let Some(name) = name else { return Err(self.err(item.span, "param needs a name=")) };
        let Some((file_value, value_span)) = value else {
            return Err(self.err(item.span, format!("param {name} needs a value=")));
        };
        if name == "time" || name == "pi" || Func::from_name(&name).is_some() {
            return Err(self.err(item.span, format!("param cannot rename {name:?}, which expressions use")));
        }
        if let Some(first) = self.params.iter().find(|p| p.name == name) {
            let at = first.span;
            return Err(self
                .err(item.span, format!("a second param {name} (the first is at {}:{})", at.line, at.col)));
        }
        if min > max {
            return Err(self.err(item.span, format!("param {name}'s min {min} is above its max {max}")));
        }
        let range = |v: f64| (min..=max).contains(&v);
        if !range(file_value) {
            return Err(
                self.err(value_span, format!("param {name}'s value {file_value} lies outside {min}..={max}"))
            );
        }
        let value = match self.overrides.iter().find(|(n, _)| *n == name) {
            Some(&(_, v)) if !range(v) => {
                return Err(self
                    .err(item.span, format!("-D {name}={v} lies outside the param's range {min}..={max}")));
            }
            Some(&(_, v)) => v,
            None => file_value,
        };
        self.params.push(SceneParam { name: name.clone(), value, min, max, span: item.span });
        if let Some(scope) = self.scopes.last_mut() {
            scope.push(Binding {
                name: name.clone(),
                value: Value::Expr(Expr::Named(name, value)),
                depth: 1,
                size: 1,
            });
        }
        Ok(())
    }

    /// `let NAME = VALUE`: a number, an expression of time or a vector, for the
    /// rest of the enclosing block.
    fn let_item(&mut self) -> Result<(), SceneError> {
        let t = self.next();
        let Tok::Ident(name) = t.tok else {
            return Err(
                self.err(t.span, format!("expected a name after let, found {}", Self::describe(&t.tok)))
            );
        };
        if name == "time" || name == "pi" || Func::from_name(&name).is_some() {
            return Err(self.err(t.span, format!("let cannot rename {name:?}, which expressions use")));
        }
        self.expect_sym('=', &format!("after let {name}"))?;
        let at = self.peek().span;
        let value = self.value()?;
        if !matches!(value, Value::Expr(_) | Value::Vector(_)) {
            return Err(self.err(at, format!("let {name} needs a number, an expression or a vector")));
        }
        let end = self.peek();
        if !matches!(end.tok, Tok::Newline | Tok::Sym(';' | '}') | Tok::Eof) {
            let found = Self::describe(&end.tok);
            return Err(
                self.err(end.span, format!("expected the end of the line after let {name}, found {found}"))
            );
        }
        let (depth, size) = match &value {
            Value::Expr(e) => e.depth_and_size(),
            Value::Vector(v) => {
                v.iter().map(Expr::depth_and_size).fold((0, 0), |(d, n), (ed, en)| (d.max(ed), n + en))
            }
            _ => (0, 0),
        };
        if let Some(scope) = self.scopes.last_mut() {
            scope.push(Binding { name, value, depth, size });
        }
        Ok(())
    }

    fn err(&self, span: Span, message: impl Into<String>) -> SceneError {
        SceneError { file: self.file.to_string(), span, message: message.into() }
    }

    fn peek(&self) -> &Token {
        &self.toks[self.pos.min(self.toks.len() - 1)]
    }

    fn next(&mut self) -> Token {
        let t = self.peek().clone();
        self.pos += 1;
        t
    }

    fn describe(tok: &Tok) -> String {
        match tok {
            Tok::Ident(s) => format!("{s:?}"),
            Tok::Num(v) => format!("the number {v}"),
            Tok::Str(s) => format!("the string \"{s}\""),
            Tok::Sym(RANGE) => "'..'".into(),
            Tok::Sym(c) => format!("{c:?}"),
            Tok::Newline => "the end of the line".into(),
            Tok::Eof => "the end of the file".into(),
        }
    }

    fn expect_sym(&mut self, c: char, what: &str) -> Result<Span, SceneError> {
        let t = self.next();
        if t.tok == Tok::Sym(c) {
            Ok(t.span)
        } else {
            let want = Self::describe(&Tok::Sym(c));
            Err(self.err(t.span, format!("expected {want} {what}, found {}", Self::describe(&t.tok))))
        }
    }

    fn skip_newlines(&mut self) {
        while matches!(self.peek().tok, Tok::Newline | Tok::Sym(';')) {
            self.pos += 1;
        }
    }

    /// Items until `}` (nested) or end of file (top level).
    fn items(&mut self, nested: bool) -> Result<Vec<Item>, SceneError> {
        self.scopes.push(Vec::new());
        let items = self.items_here(nested);
        self.scopes.pop();
        items
    }

    fn items_here(&mut self, nested: bool) -> Result<Vec<Item>, SceneError> {
        let mut items = Vec::new();
        loop {
            self.skip_newlines();
            let t = self.peek().clone();
            match t.tok {
                Tok::Eof if nested => {
                    return Err(self.err(t.span, "missing '}': the file ends inside a block"))
                }
                Tok::Eof => return Ok(items),
                Tok::Sym('}') if nested => return Ok(items),
                Tok::Ident(name) if name == "let" => {
                    self.pos += 1;
                    self.let_item()?;
                }
                Tok::Ident(name) if name == "param" => {
                    let item = self.item()?;
                    self.param_item(&item, nested)?;
                }
                Tok::Ident(name) if name == "def" => {
                    if nested {
                        return Err(
                            self.err(t.span, "def belongs at the top level of the file, not in a block")
                        );
                    }
                    self.pos += 1;
                    self.def_item(t.span)?;
                }
                Tok::Ident(name) if name == "use" => {
                    self.pos += 1;
                    let expanded = self.use_item(t.span)?;
                    items.extend(expanded);
                }
                Tok::Ident(name) if name == "include" => {
                    self.pos += 1;
                    let expanded = self.include_item(t.span, nested)?;
                    items.extend(expanded);
                }
                Tok::Ident(name) if name == "for" => {
                    self.pos += 1;
                    let expanded = self.for_items(t.span)?;
                    items.extend(expanded);
                }
                Tok::Ident(_) => items.push(self.item()?),
                other => {
                    return Err(
                        self.err(t.span, format!("expected an item name, found {}", Self::describe(&other)))
                    );
                }
            }
        }
    }

    fn item(&mut self) -> Result<Item, SceneError> {
        let t = self.next();
        let Tok::Ident(name) = t.tok else { unreachable!("checked by the caller") };
        let mut item = Item { name, span: t.span, fields: Vec::new(), block: None };
        loop {
            let t = self.peek().clone();
            match t.tok {
                Tok::Ident(key) => {
                    self.pos += 1;
                    self.expect_sym('=', &format!("after the field name {key:?}"))?;
                    if item.fields.iter().any(|f| f.key == key) {
                        return Err(self.err(t.span, format!("{} has {key:?} twice", item.name)));
                    }
                    let span = self.peek().span;
                    self.xz = key == "function";
                    let value = match &self.peek().tok {
                        // A param's own name, even where an earlier param or let bound it.
                        Tok::Ident(n) if item.name == "param" && key == "name" => {
                            let n = n.clone();
                            self.pos += 1;
                            Ok(Value::Name(n))
                        }
                        _ => self.value(),
                    };
                    self.xz = false;
                    let value = value?;
                    item.fields.push(Field { key, key_span: t.span, value, span });
                }
                Tok::Sym('{') => {
                    if self.blocks == MAX_BLOCK_DEPTH {
                        return Err(
                            self.err(t.span, format!("blocks nest deeper than {MAX_BLOCK_DEPTH} levels"))
                        );
                    }
                    self.pos += 1;
                    self.blocks += 1;
                    let block = self.items(true);
                    self.blocks -= 1;
                    item.block = Some(block?);
                    self.expect_sym('}', "to close the block")?;
                    return Ok(item);
                }
                Tok::Newline | Tok::Sym(';' | '}') | Tok::Eof => return Ok(item),
                other => {
                    return Err(self.err(
                        t.span,
                        format!("expected a field `name=value` or '{{', found {}", Self::describe(&other)),
                    ));
                }
            }
        }
    }

    /// Whether the name `name` at token `at` begins an expression rather than
    /// naming something: a variable, a constant, or a call (a name before `(`,
    /// known or not, so a misspelt function is reported as one; a function's
    /// name alone, as in `material=floor`, is a name).
    fn starts_expr(&self, name: &str, at: usize) -> bool {
        let variable = self.xz && (name == "x" || name == "z");
        let call = self.toks.get(at + 1).is_some_and(|t| t.tok == Tok::Sym('('));
        let bound = self.bound(name).is_some();
        variable || name == "time" || name == "pi" || call || bound
    }

    fn value(&mut self) -> Result<Value, SceneError> {
        let t = self.peek().clone();
        if let Tok::Str(text) = &t.tok {
            self.pos += 1;
            return Ok(Value::Str(text.clone()));
        }
        if let Tok::Ident(name) = &t.tok {
            // A vector `let` stands alone; a number's may start an expression.
            if let Some(Binding { value: Value::Vector(v), depth, size, .. }) = self.binding(name) {
                let (v, depth, size) = (v.clone(), *depth, *size);
                self.substitute(depth, size, t.span)?;
                self.pos += 1;
                if let Tok::Sym(op @ ('+' | '-' | '*' | '/')) = self.peek().tok {
                    let at = self.peek().span;
                    return Err(self.err(at, format!("{name} is a vector: {op:?} takes numbers")));
                }
                return Ok(Value::Vector(v));
            }
            if !self.starts_expr(name, self.pos) {
                self.pos += 1;
                return Ok(Value::Name(name.clone()));
            }
        }
        // A list of names: (a, b, …).
        if t.tok == Tok::Sym('(') {
            if let Some(Tok::Ident(first)) = self.toks.get(self.pos + 1).map(|t| &t.tok) {
                if !self.starts_expr(first, self.pos + 1) {
                    self.pos += 1;
                    let mut names = Vec::new();
                    loop {
                        let t = self.peek().clone();
                        let Tok::Ident(name) = &t.tok else {
                            return Err(self.err(t.span, "expected a name in the list"));
                        };
                        names.push(name.clone());
                        self.pos += 1;
                        if self.peek().tok == Tok::Sym(',') {
                            self.pos += 1;
                        } else {
                            break;
                        }
                    }
                    self.expect_sym(')', "to close the list of names")?;
                    return Ok(Value::Names(names));
                }
            }
        }
        if t.tok == Tok::Sym('(') && self.has_top_level_comma() {
            self.pos += 1;
            let mut parts = vec![self.expr()?];
            while self.peek().tok == Tok::Sym(',') {
                self.pos += 1;
                parts.push(self.expr()?);
            }
            self.expect_sym(')', "to close the vector")?;
            return Ok(Value::Vector(parts));
        }
        Ok(Value::Expr(self.expr()?))
    }

    /// Whether the parenthesis at `pos` holds a comma at its own depth.
    fn has_top_level_comma(&self) -> bool {
        let mut depth = 0;
        for t in &self.toks[self.pos..] {
            match t.tok {
                Tok::Sym('(') => depth += 1,
                Tok::Sym(')') => {
                    depth -= 1;
                    if depth == 0 {
                        return false;
                    }
                }
                Tok::Sym(',') if depth == 1 => return true,
                Tok::Newline | Tok::Eof => return false,
                _ => {}
            }
        }
        false
    }

    /// Runs `f` one level deeper into an expression, refusing more than
    /// [`MAX_EXPR_DEPTH`] levels at the token where they are exceeded.
    fn deeper<T>(&mut self, f: impl FnOnce(&mut Self) -> Result<T, SceneError>) -> Result<T, SceneError> {
        if self.expr_depth == MAX_EXPR_DEPTH {
            return Err(self
                .err(self.peek().span, format!("an expression nests deeper than {MAX_EXPR_DEPTH} levels")));
        }
        self.expr_depth += 1;
        let r = f(self);
        self.expr_depth -= 1;
        r
    }

    fn expr(&mut self) -> Result<Expr, SceneError> {
        let lhs = self.term()?;
        self.chain(lhs, Self::term, |t| match t {
            Tok::Sym('+') => Some(BinOp::Add),
            Tok::Sym('-') => Some(BinOp::Sub),
            _ => None,
        })
    }

    fn term(&mut self) -> Result<Expr, SceneError> {
        let lhs = self.factor()?;
        self.chain(lhs, Self::factor, |t| match t {
            Tok::Sym('*') => Some(BinOp::Mul),
            Tok::Sym('/') => Some(BinOp::Div),
            _ => None,
        })
    }

    /// `lhs` followed by operators that `op` accepts, each with its right
    /// `operand`, left to right; each operator is a level deeper.
    fn chain(
        &mut self,
        lhs: Expr,
        operand: fn(&mut Self) -> Result<Expr, SceneError>,
        op: fn(&Tok) -> Option<BinOp>,
    ) -> Result<Expr, SceneError> {
        let Some(o) = op(&self.peek().tok) else { return Ok(lhs) };
        self.pos += 1;
        self.deeper(|p| {
            let rhs = operand(p)?;
            p.chain(Expr::Bin(o, Box::new(lhs), Box::new(rhs)), operand, op)
        })
    }

    fn factor(&mut self) -> Result<Expr, SceneError> {
        self.deeper(Self::factor_here)
    }

    fn factor_here(&mut self) -> Result<Expr, SceneError> {
        let t = self.next();
        match t.tok {
            Tok::Num(v) => Ok(Expr::Num(v)),
            Tok::Sym('-') => {
                let inner = self.factor()?;
                Ok(match inner {
                    Expr::Num(v) => Expr::Num(-v),
                    e => Expr::Neg(Box::new(e)),
                })
            }
            Tok::Sym('(') => {
                let e = self.expr()?;
                self.expect_sym(')', "to close the parenthesis")?;
                Ok(e)
            }
            Tok::Ident(name) if name == "time" => Ok(Expr::Time),
            Tok::Ident(name) if self.xz && name == "x" => Ok(Expr::X),
            Tok::Ident(name) if self.xz && name == "z" => Ok(Expr::Z),
            Tok::Ident(name) if name == "pi" => Ok(Expr::Pi),
            Tok::Ident(name) if self.bound(&name).is_some() => match self.binding(&name) {
                Some(Binding { value: Value::Expr(e), depth, size, .. }) => {
                    let (e, depth, size) = (e.clone(), *depth, *size);
                    self.substitute(depth, size, t.span)?;
                    Ok(e)
                }
                _ => Err(self.err(t.span, format!("{name} is a vector: it cannot stand in an expression"))),
            },
            Tok::Ident(name) => {
                let Some(f) = Func::from_name(&name) else {
                    return Err(
                        self.err(t.span, unknown("name", &name, &expression_names()) + " in an expression")
                    );
                };
                self.expect_sym('(', &format!("after {name}"))?;
                let mut args = vec![self.expr()?];
                while self.peek().tok == Tok::Sym(',') {
                    self.pos += 1;
                    args.push(self.expr()?);
                }
                let close = self.peek().span;
                self.expect_sym(')', &format!("to close {name}("))?;
                if args.len() != f.arity() {
                    let takes = match f.arity() {
                        1 => "one argument".to_owned(),
                        n => format!("{n} arguments"),
                    };
                    return Err(self.err(close, format!("{name} takes {takes}, not {}", args.len())));
                }
                Ok(Expr::Call(f, args))
            }
            other => Err(self
                .err(t.span, format!("expected a number or expression, found {}", Self::describe(&other)))),
        }
    }
}

/// The names an expression may use but the functions' ([`Func::names`]).
const EXPRESSION_CONSTANTS: &[&str] = &["time", "pi"];

/// Every name an expression may use.
fn expression_names() -> Vec<&'static str> {
    EXPRESSION_CONSTANTS.iter().copied().chain(Func::names()).collect()
}

/// "unknown WHAT "word"": with the nearest known name where it looks like a
/// slip of the keyboard, else with every known name.
fn unknown(what: &str, word: &str, known: &[&str]) -> String {
    match suggestion(word, known) {
        Some(near) => format!("unknown {what} {word:?}; did you mean {near:?}?"),
        None => format!("unknown {what} {word:?} (known: {})", known.join(", ")),
    }
}

/// The known name nearest `word`, where at most a third of its letters (and
/// at least one) must change: a typo, not another word.
fn suggestion<'a>(word: &str, known: &[&'a str]) -> Option<&'a str> {
    let limit = (word.chars().count() / 3).max(1);
    known
        .iter()
        .map(|k| (edit_distance(word, k), *k))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, k)| k)
}

/// Levenshtein distance: the fewest letters inserted, deleted or replaced to
/// turn `a` into `b` (a swap of two neighbours counts two).
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1).min(row[j] + 1).min(diagonal + usize::from(ca != *cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

/// Gives the parsed items their meaning, checking every field.
struct Builder<'a> {
    file: &'a str,
    /// The files the scene included, for the names of errors in them.
    included: &'a super::model::Included,
    /// Where the errors of shapes go when the parse goes on past them
    /// ([`parse_all`]); None stops at the first.
    errors: Option<&'a std::cell::RefCell<Vec<SceneError>>>,
}

/// The error a node returns when the errors below it were collected already.
fn reported() -> SceneError {
    SceneError { file: String::new(), span: Span::default(), message: String::new() }
}

fn is_reported(e: &SceneError) -> bool {
    e.message.is_empty()
}

/// An item with the builder that reads it: what a kind's parser in
/// [`super::kinds`] sees.
struct At<'a, 'b> {
    b: &'a Builder<'b>,
    item: &'a Item,
}

impl Fields for At<'_, '_> {
    type Node = Box<Node>;

    fn span(&self) -> Span {
        self.item.span
    }

    fn name(&self) -> &str {
        &self.item.name
    }

    fn err(&self, span: Span, message: impl Into<String>) -> SceneError {
        self.b.err(span, message)
    }

    fn check(&self, allowed: &[&str], required: &[&str]) -> Result<(), SceneError> {
        self.b.check_fields(self.item, allowed, required)
    }

    fn no_block(&self) -> Result<(), SceneError> {
        self.b.no_block(self.item)
    }

    fn block(&self) -> Option<Vec<(Self, bool)>> {
        let block = self.item.block.as_ref()?;
        Some(block.iter().map(|item| (At { b: self.b, item }, item.block.is_some())).collect())
    }

    fn node(&self) -> Result<Box<Node>, SceneError> {
        self.b.node(self.item).map(Box::new)
    }

    fn one_child(&self) -> Result<Box<Node>, SceneError> {
        self.b.one_child(self.item)
    }

    fn spans(&self, key: &str) -> Option<(Span, Span)> {
        self.b.field(self.item, key).map(|f| (f.key_span, f.span))
    }

    fn text(&self, key: &str) -> Option<Option<&str>> {
        self.b.field(self.item, key).map(|f| match &f.value {
            Value::Str(s) => Some(s.as_str()),
            _ => None,
        })
    }

    fn exprs(&self, key: &str, want: Want) -> Result<Option<(Vec<Expr>, Span)>, SceneError> {
        self.b.exprs(self.item, key, want)
    }

    fn req_param(&self, key: &str, want: Want) -> Result<Param, SceneError> {
        self.b.req_param(self.item, key, want)
    }

    fn vec3(&self, key: &str, want: Want) -> Result<Option<Vec3Param>, SceneError> {
        self.b.vec3(self.item, key, want)
    }

    fn req_vec3(&self, key: &str, want: Want) -> Result<Vec3Param, SceneError> {
        self.b.req_vec3(self.item, key, want)
    }

    fn consts(&self, key: &str, n: usize) -> Result<Option<Vec<f64>>, SceneError> {
        self.b.consts(self.item, key, n)
    }

    fn word(&self, key: &str) -> Result<Option<String>, SceneError> {
        self.b.name(self.item, key)
    }

    fn words(&self, key: &str) -> Result<Option<Vec<String>>, SceneError> {
        self.b.names(self.item, key)
    }

    fn positive(&self, p: &Param, what: &str, allow_zero: bool) -> Result<(), SceneError> {
        self.b.positive(p, what, allow_zero)
    }

    fn nonzero3(&self, v: &Vec3Param, what: &str) -> Result<(), SceneError> {
        self.b.nonzero3(v, what)
    }

    fn file_of(&self, span: Span) -> String {
        self.b.included.name(span, self.b.file)
    }
}

impl<'b> Builder<'b> {
    fn at<'a>(&'a self, item: &'a Item) -> At<'a, 'b> {
        At { b: self, item }
    }
}

impl Builder<'_> {
    fn err(&self, span: Span, message: impl Into<String>) -> SceneError {
        SceneError { file: self.included.name(span, self.file), span, message: message.into() }
    }

    /// Checks that `item` has only `allowed` fields and every one of `required`.
    fn check_fields(&self, item: &Item, allowed: &[&str], required: &[&str]) -> Result<(), SceneError> {
        for f in &item.fields {
            if !allowed.contains(&f.key.as_str()) {
                let message = match suggestion(&f.key, allowed) {
                    Some(near) => format!("{} has no field {:?}; did you mean {near:?}?", item.name, f.key),
                    None if allowed.is_empty() => {
                        format!("{} has no field {:?} (it takes none)", item.name, f.key)
                    }
                    None => {
                        format!("{} has no field {:?} (fields: {})", item.name, f.key, allowed.join(", "))
                    }
                };
                return Err(self.err(f.key_span, message));
            }
        }
        for r in required {
            if !item.fields.iter().any(|f| f.key == *r) {
                return Err(self.err(item.span, format!("{} needs the field {r:?}", item.name)));
            }
        }
        Ok(())
    }

    fn field<'i>(&self, item: &'i Item, key: &str) -> Option<&'i Field> {
        item.fields.iter().find(|f| f.key == key)
    }

    fn exprs(&self, item: &Item, key: &str, want: Want) -> Result<Option<(Vec<Expr>, Span)>, SceneError> {
        let Some(f) = self.field(item, key) else { return Ok(None) };
        let (parts, n) = match (&f.value, want) {
            (Value::Expr(e), Want::Scalar | Want::Const) => (vec![e.clone()], 1),
            (Value::Vector(v), Want::Vector(n) | Want::ConstVector(n)) if v.len() == n => (v.clone(), n),
            (Value::Vector(v), Want::Vector(n) | Want::ConstVector(n)) => {
                return Err(self.err(f.span, format!("{key} needs {n} components, found {}", v.len())));
            }
            (Value::Expr(_), Want::Vector(n) | Want::ConstVector(n)) => {
                return Err(
                    self.err(f.span, format!("{key} needs a vector of {n} components like (1, 2, 3)"))
                );
            }
            (Value::Vector(_), _) => {
                return Err(self.err(f.span, format!("{key} needs one number, not a vector")))
            }
            (Value::Str(_), _) => {
                return Err(self.err(f.span, format!("{key} needs numbers, not a string")));
            }
            (Value::Names(_), _) => {
                return Err(self.err(f.span, format!("{key} needs numbers, not a list of names")));
            }
            (Value::Name(n), _) => {
                let near = suggestion(n, &expression_names()).map(|k| format!("; did you mean {k:?}?"));
                return Err(self.err(
                    f.span,
                    format!("{key} needs a number, found the name {n:?}{}", near.unwrap_or_default()),
                ));
            }
        };
        let constant = matches!(want, Want::Const | Want::ConstVector(_));
        // A constant's params are baked in: it becomes a literal in the shader.
        let parts: Vec<Expr> = if constant { parts.iter().map(Expr::baked).collect() } else { parts };
        for e in &parts {
            if constant && e.uses_time() {
                return Err(
                    self.err(f.span, format!("{key} must be a constant: only transforms may depend on time"))
                );
            }
            let v = e.eval(0.0);
            if !v.is_finite() {
                return Err(self.err(f.span, format!("{key} is not a finite number ({v})")));
            }
        }
        debug_assert_eq!(parts.len(), n);
        Ok(Some((parts, f.span)))
    }

    fn param(&self, item: &Item, key: &str, want: Want) -> Result<Option<Param>, SceneError> {
        Ok(self.exprs(item, key, want)?.map(|(mut v, span)| Param { expr: v.remove(0), span }))
    }

    fn req_param(&self, item: &Item, key: &str, want: Want) -> Result<Param, SceneError> {
        self.param(item, key, want)?
            .ok_or_else(|| self.err(item.span, format!("{} needs {key:?}", item.name)))
    }

    fn vec3(&self, item: &Item, key: &str, want: Want) -> Result<Option<Vec3Param>, SceneError> {
        Ok(self.exprs(item, key, want)?.map(|(v, span)| {
            let mut it = v.into_iter().map(|expr| Param { expr, span });
            [(); 3].map(|()| it.next().unwrap_or_else(|| Param::num(0.0)))
        }))
    }

    fn req_vec3(&self, item: &Item, key: &str, want: Want) -> Result<Vec3Param, SceneError> {
        self.vec3(item, key, want)?.ok_or_else(|| self.err(item.span, format!("{} needs {key:?}", item.name)))
    }

    fn consts(&self, item: &Item, key: &str, n: usize) -> Result<Option<Vec<f64>>, SceneError> {
        let want = if n == 1 { Want::Const } else { Want::ConstVector(n) };
        Ok(self.exprs(item, key, want)?.map(|(v, _)| v.iter().map(|e| e.eval(0.0)).collect()))
    }

    fn const3(&self, item: &Item, key: &str) -> Result<Option<[f64; 3]>, SceneError> {
        Ok(self.consts(item, key, 3)?.map(|v| [v[0], v[1], v[2]]))
    }

    fn name(&self, item: &Item, key: &str) -> Result<Option<String>, SceneError> {
        match self.field(item, key) {
            None => Ok(None),
            Some(Field { value: Value::Name(n), .. }) => Ok(Some(n.clone())),
            Some(f) => Err(self.err(f.span, format!("{key} needs a name"))),
        }
    }

    /// A list of names `(a, b, …)` (one name alone is a list of one).
    fn names(&self, item: &Item, key: &str) -> Result<Option<Vec<String>>, SceneError> {
        match self.field(item, key) {
            None => Ok(None),
            Some(Field { value: Value::Names(n), .. }) => Ok(Some(n.clone())),
            Some(Field { value: Value::Name(n), .. }) => Ok(Some(vec![n.clone()])),
            Some(f) => Err(self.err(f.span, format!("{key} needs a list of names like (red, blue)"))),
        }
    }

    /// Checks `p > 0` (or ≥ 0) at time 0, pointing at the value.
    fn positive(&self, p: &Param, what: &str, allow_zero: bool) -> Result<(), SceneError> {
        let v = p.at(0.0);
        let ok = if allow_zero { v >= 0.0 } else { v > 0.0 };
        if ok {
            Ok(())
        } else {
            let need = if allow_zero { "≥ 0" } else { "> 0" };
            Err(self.err(p.span, format!("{what} must be {need}, found {v}")))
        }
    }

    fn nonzero3(&self, v: &Vec3Param, what: &str) -> Result<(), SceneError> {
        if v.iter().all(|p| p.at(0.0) == 0.0) {
            return Err(self.err(v[0].span, format!("{what} must not be zero")));
        }
        Ok(())
    }

    fn children(&self, item: &Item) -> Result<Vec<Node>, SceneError> {
        let Some(block) = &item.block else {
            return Err(self.err(item.span, format!("{} needs a block {{ … }} of shapes", item.name)));
        };
        if block.is_empty() {
            return Err(self.err(item.span, format!("{} is empty: it needs at least one shape", item.name)));
        }
        let mut kids = Vec::with_capacity(block.len());
        let mut failed = false;
        for i in block {
            match self.go_on(self.node(i))? {
                Some(n) => kids.push(n),
                None => failed = true,
            }
        }
        // A node missing children would only add errors that follow from the first.
        if failed {
            return Err(reported());
        }
        Ok(kids)
    }

    /// `r`, or where errors are collected, None with its error kept.
    fn go_on<T>(&self, r: Result<T, SceneError>) -> Result<Option<T>, SceneError> {
        match (r, self.errors) {
            (Ok(v), _) => Ok(Some(v)),
            (Err(e), Some(errors)) => {
                if !is_reported(&e) {
                    errors.borrow_mut().push(e);
                }
                Ok(None)
            }
            (Err(e), None) => Err(e),
        }
    }

    fn one_child(&self, item: &Item) -> Result<Box<Node>, SceneError> {
        let mut c = self.children(item)?;
        if c.len() != 1 {
            return Err(
                self.err(item.span, format!("{} takes exactly one shape, found {}", item.name, c.len()))
            );
        }
        Ok(Box::new(c.remove(0)))
    }

    fn no_block(&self, item: &Item) -> Result<(), SceneError> {
        if item.block.is_some() {
            return Err(self.err(item.span, format!("{} takes no block", item.name)));
        }
        Ok(())
    }

    /// The numbers of a table-driven node's `fields`: only those (and
    /// material) allowed, every one without a default required; each number's
    /// rule, then `check` between them.
    fn table_fields(
        &self,
        item: &Item,
        table: &[TableField],
        check: Check,
    ) -> Result<Vec<Param>, SceneError> {
        let mut allowed: Vec<&str> = table.iter().map(|f| f.name).collect();
        allowed.push("material");
        let required: Vec<&str> = table.iter().filter(|f| f.default.is_none()).map(|f| f.name).collect();
        self.check_fields(item, &allowed, &required)?;
        let mut args = Vec::with_capacity(fields::count(table));
        for f in table {
            let want = match (f.len, f.timed) {
                (1, false) => Want::Const,
                (n, false) => Want::ConstVector(n),
                (1, true) => Want::Scalar,
                (n, true) => Want::Vector(n),
            };
            match (self.exprs(item, f.name, want)?, f.default) {
                (Some((v, span)), _) => args.extend(v.into_iter().map(|expr| Param { expr, span })),
                (None, Some(d)) => args.extend(d.iter().map(|x| Param::num(*x))),
                (None, None) => return Err(self.err(item.span, format!("{} needs {:?}", item.name, f.name))),
            }
        }
        let values: Vec<f64> = args.iter().map(|a| a.at(0.0)).collect();
        for (i, v) in values.iter().enumerate() {
            if let Some(message) = fields::rule_broken(fields::field_of(table, i), *v) {
                return Err(self.err(args[i].span, message));
            }
        }
        check(&values).map_err(|(i, message)| self.err(args[i].span, message))?;
        Ok(args)
    }

    fn node(&self, item: &Item) -> Result<Node, SceneError> {
        let m = "material";
        if let Some(kind) = ShapeKind::by_name(&item.name) {
            let def = kind.def();
            let args = self.table_fields(item, def.fields, def.check)?;
            self.no_block(item)?;
            let kind = Kind::Shape(Shape { kind, args });
            return Ok(Node { kind, material: self.name(item, m)?, span: item.span });
        }
        if let Some(kind) = BlendKind::by_name(&item.name) {
            let def = kind.def();
            let args = self.table_fields(item, def.fields, fields::no_check)?;
            let children = self.children(item)?;
            if children.len() < def.min_children {
                return Err(self.err(
                    item.span,
                    format!("{} needs at least two shapes: a, then what to cut", item.name),
                ));
            }
            let kind = Kind::Blend { kind, args, children };
            return Ok(Node { kind, material: self.name(item, m)?, span: item.span });
        }
        let written: Vec<(&str, bool)> = item
            .fields
            .iter()
            .filter(|f| f.key != m)
            .map(|f| (f.key.as_str(), matches!(f.value, Value::Vector(_))))
            .collect();
        if let Some(kind) = WarpKind::by_fields(&item.name, &written) {
            let def = kind.def();
            let args = self.table_fields(item, def.fields, def.check)?;
            let kind = Kind::Warp { kind, args, child: self.one_child(item)? };
            return Ok(Node { kind, material: self.name(item, m)?, span: item.span });
        }
        let kind = match item.name.as_str() {
            "height_field" => Kind::HeightField(height_field::parse(&self.at(item))?),
            "glsl" => Kind::Glsl(glsl::parse(&self.at(item))?),
            "matrix" => {
                let (ops, child) = matrix::parse(&self.at(item))?;
                Kind::Matrix { ops, child }
            }
            "repeat" => {
                let (period, options, child) = repeat::parse(&self.at(item))?;
                Kind::Repeat { period, options, child }
            }
            "camera" | "light" | "material" | "sky" | "ambient" | "fog" | "far" => {
                return Err(
                    self.err(item.span, format!("{} belongs at the top level of the file", item.name))
                );
            }
            other => {
                let shapes = SHAPES.iter().map(|d| d.name);
                let warps = WARPS.iter().map(|d| d.name);
                let blends = BLENDS.iter().map(|d| d.name);
                let known: Vec<&str> = shapes
                    .chain([height_field::NAME, glsl::NAME, matrix::NAME, repeat::NAME])
                    .chain(blends)
                    .chain(warps)
                    .collect();
                return Err(self.err(item.span, unknown("node", other, &known)));
            }
        };
        Ok(Node { kind, material: self.name(item, m)?, span: item.span })
    }

    /// A light: a point (`position`) or a direction, its colour, intensity
    /// and soft-shadow sharpness.
    fn light(&self, item: &Item) -> Result<Light, SceneError> {
        self.check_fields(item, &["position", "direction", "color", "intensity", "shadow_k"], &[])?;
        self.no_block(item)?;
        let d = super::model::default_light();
        let position = self.const3(item, "position")?;
        let direction = self.const3(item, "direction")?;
        let (position, directional) = match (position, direction) {
            (Some(p), None) => (p, false),
            (None, Some(dir)) => {
                let len = dir.iter().map(|v| v * v).sum::<f64>().sqrt();
                if len == 0.0 {
                    let span = self.field(item, "direction").map_or(item.span, |f| f.span);
                    return Err(self.err(span, "the light's direction must not be zero"));
                }
                (dir, true)
            }
            _ => {
                return Err(self.err(
                    item.span,
                    "a light needs either position= (a point light) or direction= (a directional one)",
                ))
            }
        };
        let light = Light {
            position,
            directional,
            color: self.const3(item, "color")?.unwrap_or(d.color),
            intensity: self.consts(item, "intensity", 1)?.map_or(d.intensity, |v| v[0]),
            shadow_k: self.consts(item, "shadow_k", 1)?.map_or(d.shadow_k, |v| v[0]),
            span: item.span,
        };
        for (key, v) in [("intensity", light.intensity), ("shadow_k", light.shadow_k)] {
            if v <= 0.0 {
                let span = self.field(item, key).map_or(item.span, |f| f.span);
                return Err(self.err(span, format!("{key} must be > 0, found {v}")));
            }
        }
        Ok(light)
    }

    fn scene(&self, items: &[Item], end: Span) -> Result<Scene, SceneError> {
        let mut shapes = Vec::new();
        let mut camera = None;
        let mut lights = Vec::new();
        let mut materials: Vec<Material> = Vec::new();
        let mut sky = None;
        let mut ambient = None;
        let mut fog = None;
        let mut far = None;
        for item in items {
            match item.name.as_str() {
                "camera" => {
                    self.check_fields(item, &["eye", "look_at", "up", "fov"], &[])?;
                    self.no_block(item)?;
                    if camera.is_some() {
                        return Err(self.err(item.span, "a second camera"));
                    }
                    let d = CameraSpec::default();
                    let fov = self.consts(item, "fov", 1)?.map_or(d.fov, |v| v[0]);
                    if !(fov > 0.0 && fov < 180.0) {
                        let span = self.field(item, "fov").map_or(item.span, |f| f.span);
                        return Err(self.err(
                            span,
                            format!("fov must lie strictly between 0 and 180 degrees, found {fov}"),
                        ));
                    }
                    camera = Some(CameraSpec {
                        eye: self.const3(item, "eye")?.unwrap_or(d.eye),
                        look_at: self.const3(item, "look_at")?.unwrap_or(d.look_at),
                        up: self.const3(item, "up")?.unwrap_or(d.up),
                        fov,
                        span: item.span,
                    });
                }
                "light" => {
                    if lights.len() == super::model::MAX_LIGHTS {
                        let most = super::model::MAX_LIGHTS;
                        return Err(self.err(item.span, format!("more than {most} lights")));
                    }
                    lights.push(self.light(item)?);
                }
                "material" => {
                    self.check_fields(item, &["name", "color", "specular"], &["name"])?;
                    self.no_block(item)?;
                    let name = self.name(item, "name")?.unwrap_or_default();
                    if materials.iter().any(|x| x.name == name) {
                        return Err(self.err(item.span, format!("a second material called {name:?}")));
                    }
                    let specular = self.consts(item, "specular", 1)?.map_or(0.0, |v| v[0]);
                    if !(0.0..=1.0).contains(&specular) {
                        let span = self.field(item, "specular").map_or(item.span, |f| f.span);
                        return Err(self.err(span, format!("specular must lie in 0..=1, found {specular}")));
                    }
                    let color = self.const3(item, "color")?.unwrap_or([0.6; 3]);
                    materials.push(Material { name, color, specular, span: item.span });
                }
                "fog" => {
                    self.check_fields(item, &["color", "density"], &["density"])?;
                    self.no_block(item)?;
                    let density = self.consts(item, "density", 1)?.map_or(0.0, |v| v[0]);
                    if density <= 0.0 {
                        let span = self.field(item, "density").map_or(item.span, |f| f.span);
                        return Err(self.err(span, format!("fog density must be > 0, found {density}")));
                    }
                    fog =
                        Some(Fog { color: self.const3(item, "color")?.unwrap_or([0.5, 0.6, 0.7]), density });
                }
                "far" => {
                    self.check_fields(item, &["distance"], &["distance"])?;
                    self.no_block(item)?;
                    let d = self.consts(item, "distance", 1)?.map_or(0.0, |v| v[0]);
                    if !(d > 0.0 && d.is_finite()) {
                        let span = self.field(item, "distance").map_or(item.span, |f| f.span);
                        return Err(self.err(span, format!("far distance must be positive, found {d}")));
                    }
                    if far.is_some() {
                        return Err(self.err(item.span, "a second far distance"));
                    }
                    far = Some(d);
                }
                "sky" | "ambient" => {
                    self.check_fields(item, &["color"], &["color"])?;
                    self.no_block(item)?;
                    let c = self.const3(item, "color")?;
                    if item.name == "sky" {
                        sky = c;
                    } else {
                        ambient = c;
                    }
                }
                _ => {
                    if let Some(n) = self.go_on(self.node(item))? {
                        shapes.push(n);
                    }
                }
            }
        }
        if self.errors.is_some_and(|e| !e.borrow().is_empty()) {
            return Err(reported());
        }
        let root = match shapes.len() {
            0 => return Err(self.err(end, "the scene has no shape")),
            1 => shapes.remove(0),
            _ => Node::new(Kind::union(shapes)),
        };
        let mut scene = Scene::new(root);
        if let Some(c) = camera {
            scene.camera = c;
        }
        if !lights.is_empty() {
            scene.lights = lights;
        }
        if !materials.is_empty() {
            scene.materials = materials;
        }
        scene.sky = sky.unwrap_or(scene.sky);
        scene.ambient = ambient.unwrap_or(scene.ambient);
        scene.fog = fog;
        scene.max_dist = far;
        self.check_material_names(&scene, &scene.root)?;
        Ok(scene)
    }

    fn check_material_names(&self, scene: &Scene, node: &Node) -> Result<(), SceneError> {
        if let Some(name) = &node.material {
            if scene.material_index(name).is_none() {
                return Err(self.err(node.span, format!("no material called {name:?}")));
            }
        }
        node.children().into_iter().try_for_each(|c| self.check_material_names(scene, c))
    }
}

/// Parses scene text; `file` names it in error messages.
///
/// # Errors
/// The first problem, with file:line:col.
pub fn parse(text: &str, file: &str) -> Result<Scene, SceneError> {
    parse_with(text, file, &[])
}

/// [`parse`], with `overrides` replacing the values of the `param` items they
/// name (`-D NAME=VALUE`); an override outside its param's range is refused
/// at the param. Overrides that name no param are the caller's to refuse
/// ([`Scene::params`] lists those there are).
///
/// # Errors
/// As [`parse`].
pub fn parse_with(text: &str, file: &str, overrides: &[(String, f64)]) -> Result<Scene, SceneError> {
    parse_collecting(text, file, overrides, None)
}

/// [`parse`], going on past a shape with a problem to report the problems of
/// the others too (each shape's first; a problem in the syntax, or outside
/// the shapes, ends the parse there): all of them, in file order, if any.
///
/// # Errors
/// Every problem found, each with file:line:col.
pub fn parse_all(text: &str, file: &str) -> Result<Scene, Vec<SceneError>> {
    let errors = std::cell::RefCell::new(Vec::new());
    let parsed = parse_collecting(text, file, &[], Some(&errors));
    let mut errors = errors.into_inner();
    match parsed {
        Ok(scene) if errors.is_empty() => Ok(scene),
        Ok(_) => Err(errors),
        Err(e) => {
            if !is_reported(&e) {
                errors.push(e);
            }
            Err(errors)
        }
    }
}

fn parse_collecting(
    text: &str,
    file: &str,
    overrides: &[(String, f64)],
    errors: Option<&std::cell::RefCell<Vec<SceneError>>>,
) -> Result<Scene, SceneError> {
    let err = |span, message| SceneError { file: file.to_owned(), span, message };
    let toks = lex(text, 0, &err)?;
    let end = toks.last().map_or(Span { line: 1, col: 1, file: 0 }, |t| t.span);
    let mut parser = Parser {
        toks: Rc::new(toks),
        pos: 0,
        file: file.into(),
        xz: false,
        blocks: 0,
        expr_depth: 0,
        scopes: Vec::new(),
        loop_items: 0,
        substituted: 0,
        overrides,
        params: Vec::new(),
        defs: Vec::new(),
        using: Vec::new(),
        // The scene file itself, so an include of it is a cycle at once.
        including: std::fs::canonicalize(file).into_iter().collect(),
        included: Vec::new(),
        checking: 0,
    };
    let items = parser.items(false)?;
    let included = super::model::Included(parser.included);
    let mut scene = Builder { file, included: &included, errors }.scene(&items, end)?;
    scene.params = parser.params;
    scene.included = included;
    Ok(scene)
}
