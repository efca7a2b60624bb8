//! Specialisation constants applied to a SPIR-V module before the driver sees
//! it: each constant frozen to its value, the spec-constant expressions
//! folded, every branch on a known condition taken and the blocks no path
//! reaches any more dropped.
//!
//! render.comp holds every feature behind a specialisation constant. A driver
//! that inlines functions before it folds constants (lavapipe does) first
//! copies map() into every branch, taken or not, and then optimises all of
//! them: for `lecture` that is most of a 100 ms pipeline creation, which the
//! specialised module (the branches it keeps) brings to about a third
//! (docs/performance.md). A module this pass does not understand is left as
//! it is, and the driver applies the constants.

use std::borrow::Cow;
use std::collections::{HashMap, HashSet, VecDeque};
use std::hash::{BuildHasherDefault, Hasher};

const OP_NAME: u32 = 5;
const OP_TYPE_BOOL: u32 = 20;
const OP_TYPE_INT: u32 = 21;
const OP_CONSTANT_TRUE: u32 = 41;
const OP_CONSTANT_FALSE: u32 = 42;
const OP_CONSTANT: u32 = 43;
const OP_CONSTANT_COMPOSITE: u32 = 44;
const OP_SPEC_CONSTANT_TRUE: u32 = 48;
const OP_SPEC_CONSTANT_FALSE: u32 = 49;
const OP_SPEC_CONSTANT: u32 = 50;
const OP_SPEC_CONSTANT_COMPOSITE: u32 = 51;
const OP_SPEC_CONSTANT_OP: u32 = 52;
const OP_FUNCTION: u32 = 54;
const OP_FUNCTION_END: u32 = 56;
const OP_DECORATE: u32 = 71;
const OP_VECTOR_SHUFFLE: u32 = 79;
const OP_COMPOSITE_EXTRACT: u32 = 81;
const OP_PHI: u32 = 245;
const OP_LOOP_MERGE: u32 = 246;
const OP_SELECTION_MERGE: u32 = 247;
const OP_LABEL: u32 = 248;
const OP_BRANCH: u32 = 249;
const OP_BRANCH_CONDITIONAL: u32 = 250;
const OP_SWITCH: u32 = 251;
const OP_UNREACHABLE: u32 = 255;
const DECORATION_SPEC_ID: u32 = 1;

/// `words` with the specialisation constant of id `i` set to `values[i]`
/// (ids past the slice keep their defaults), or `None` where the module holds
/// something this pass leaves to the driver. The result means the same as
/// `words` specialised by the driver with `values`.
#[must_use]
pub fn specialize(words: &[u32], values: &[u32]) -> Option<Vec<u32>> {
    let module = Module::parse(words)?;
    let constants = Constants::new(&module, values)?;
    let mut out = words[..5].to_vec();
    let mut functions = Vec::new();
    let mut globals = Vec::new();
    let mut in_function = false;
    for inst in &module.insts {
        match inst.op {
            OP_FUNCTION => {
                in_function = true;
                functions.push(vec![*inst]);
            }
            _ if in_function => {
                functions.last_mut()?.push(*inst);
                in_function = inst.op != OP_FUNCTION_END;
            }
            _ => globals.push(*inst),
        }
    }
    let mut bodies = Vec::new();
    let mut removed = IdSet::default();
    for f in &functions {
        bodies.push(prune(&module, f, &constants, &mut removed)?);
    }
    for inst in globals {
        let words = inst.words(&module);
        let target = words.get(1).copied().unwrap_or(0);
        let target_gone = matches!(inst.op, OP_NAME | OP_DECORATE) && removed.contains(&target);
        let spec_id = inst.op == OP_DECORATE && words.get(2) == Some(&DECORATION_SPEC_ID);
        if target_gone || (spec_id && constants.frozen.contains(&target)) {
            continue;
        }
        if (OP_SPEC_CONSTANT_TRUE..=OP_SPEC_CONSTANT_OP).contains(&inst.op) {
            out.extend(constants.rewrite(inst, words));
        } else {
            out.extend_from_slice(words);
        }
    }
    for body in bodies {
        out.extend(body);
    }
    Some(out)
}

/// SPIR-V ids are small distinct integers, which one multiply spreads over a
/// table: SipHash's resistance to chosen keys buys nothing here, and it would
/// be the pass's largest cost.
#[derive(Default)]
struct IdHasher(u64);

impl Hasher for IdHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u32(u32::from(b));
        }
    }

    fn write_u32(&mut self, n: u32) {
        self.0 = (self.0.rotate_left(32) ^ u64::from(n)).wrapping_mul(0x9e37_79b9_7f4a_7c15);
    }
}

type IdMap<V> = HashMap<u32, V, BuildHasherDefault<IdHasher>>;
type IdSet = HashSet<u32, BuildHasherDefault<IdHasher>>;

/// One instruction: its opcode and where its words lie in the module.
#[derive(Clone, Copy, Debug)]
struct Inst {
    op: u32,
    at: usize,
    len: usize,
}

impl Inst {
    fn words<'a>(&self, m: &'a Module<'_>) -> &'a [u32] {
        &m.words[self.at..self.at + self.len]
    }
}

struct Module<'a> {
    words: &'a [u32],
    insts: Vec<Inst>,
}

impl<'a> Module<'a> {
    fn parse(words: &'a [u32]) -> Option<Self> {
        if words.len() < 5 || words[0] != 0x0723_0203 {
            return None;
        }
        let mut insts = Vec::new();
        let mut at = 5;
        while at < words.len() {
            let len = (words[at] >> 16) as usize;
            if len == 0 || at + len > words.len() {
                return None;
            }
            insts.push(Inst { op: words[at] & 0xffff, at, len });
            at += len;
        }
        Some(Self { words, insts })
    }
}

/// What the pass knows of the module's constants: each one's components
/// (booleans as 0 or 1), and the spec constants it froze.
struct Constants {
    values: IdMap<Vec<u32>>,
    frozen: IdSet,
    bools: IdSet,
}

impl Constants {
    /// Reads the constants in order, spec constants at `values` (by SpecId)
    /// and their expressions folded.
    fn new(m: &Module<'_>, values: &[u32]) -> Option<Self> {
        let mut spec_ids = IdMap::default();
        let mut c = Self { values: IdMap::default(), frozen: IdSet::default(), bools: IdSet::default() };
        for inst in &m.insts {
            let w = inst.words(m);
            let constant = (OP_CONSTANT_TRUE..=OP_SPEC_CONSTANT_OP).contains(&inst.op);
            if (constant && w.len() < 3) || (inst.op == OP_TYPE_INT && w.len() < 4) {
                return None;
            }
            match inst.op {
                OP_DECORATE if w.len() == 4 && w[2] == DECORATION_SPEC_ID => {
                    spec_ids.insert(w[1], w[3]);
                }
                OP_TYPE_BOOL if w.len() == 2 => {
                    c.bools.insert(w[1]);
                }
                OP_CONSTANT_TRUE | OP_CONSTANT_FALSE => {
                    c.values.insert(w[2], vec![u32::from(inst.op == OP_CONSTANT_TRUE)]);
                }
                OP_CONSTANT if w.len() == 4 => {
                    c.values.insert(w[2], vec![w[3]]);
                }
                OP_CONSTANT_COMPOSITE | OP_SPEC_CONSTANT_COMPOSITE => {
                    let parts: Option<Vec<u32>> = w[3..].iter().map(|id| c.scalar(*id)).collect();
                    if let Some(parts) = parts {
                        c.values.insert(w[2], parts);
                    }
                }
                OP_SPEC_CONSTANT_TRUE | OP_SPEC_CONSTANT_FALSE | OP_SPEC_CONSTANT => {
                    let default = match inst.op {
                        OP_SPEC_CONSTANT if w.len() == 4 => w[3],
                        OP_SPEC_CONSTANT => return None,
                        op => u32::from(op == OP_SPEC_CONSTANT_TRUE),
                    };
                    let given = spec_ids.get(&w[2]).and_then(|&id| values.get(id as usize));
                    let v = given.copied().unwrap_or(default);
                    let v = if c.bools.contains(&w[1]) { u32::from(v != 0) } else { v };
                    c.values.insert(w[2], vec![v]);
                    c.frozen.insert(w[2]);
                }
                OP_SPEC_CONSTANT_OP => {
                    if let Some(v) = c.fold(w) {
                        c.values.insert(w[2], v);
                    }
                }
                // Integer types other than 32-bit would need their own arithmetic.
                OP_TYPE_INT if w[2] != 32 => return None,
                _ => {}
            }
        }
        Some(c)
    }

    fn scalar(&self, id: u32) -> Option<u32> {
        match self.values.get(&id).map(Vec::as_slice) {
            Some(&[v]) => Some(v),
            _ => None,
        }
    }

    /// The known boolean value of `id`.
    fn known_bool(&self, id: u32) -> Option<bool> {
        self.scalar(id).map(|v| v != 0)
    }

    /// The value of an OpSpecConstantOp over known operands.
    fn fold(&self, w: &[u32]) -> Option<Vec<u32>> {
        evaluate(*w.get(3)?, &w[4..], &|id| self.values.get(&id).map(Vec::as_slice))
    }

    /// A global instruction as it goes out: a frozen or folded scalar spec
    /// constant as a plain constant, a spec composite of constants as a plain
    /// composite; the rest as it is (a folded vector expression stays an
    /// OpSpecConstantOp over constants, which the driver folds).
    fn rewrite(&self, inst: Inst, w: &[u32]) -> Vec<u32> {
        let word = |op: u32, len: usize| ((len as u32) << 16) | op;
        let scalar = matches!(inst.op, OP_SPEC_CONSTANT_TRUE | OP_SPEC_CONSTANT_FALSE | OP_SPEC_CONSTANT)
            || (inst.op == OP_SPEC_CONSTANT_OP && self.scalar(w[2]).is_some());
        match self.scalar(w[2]) {
            Some(v) if scalar && self.bools.contains(&w[1]) => {
                vec![word(if v != 0 { OP_CONSTANT_TRUE } else { OP_CONSTANT_FALSE }, 3), w[1], w[2]]
            }
            Some(v) if scalar => vec![word(OP_CONSTANT, 4), w[1], w[2], v],
            // Only scalar constituents are plain constants once rewritten: a
            // folded vector expression stays an OpSpecConstantOp.
            _ if inst.op == OP_SPEC_CONSTANT_COMPOSITE
                && w[3..].iter().all(|id| self.scalar(*id).is_some()) =>
            {
                let mut out = w.to_vec();
                out[0] = word(OP_CONSTANT_COMPOSITE, w.len());
                out
            }
            _ => w.to_vec(),
        }
    }
}

/// The value of operation `op` (an opcode a spec-constant expression may
/// use) over `args`, each an id whose components `known` gives: 32-bit
/// integers and booleans, signed operations on their two's-complement bits.
fn evaluate<'a>(op: u32, args: &[u32], known: &dyn Fn(u32) -> Option<&'a [u32]>) -> Option<Vec<u32>> {
    if op == OP_VECTOR_SHUFFLE {
        let (a, b) = (known(*args.first()?)?, known(*args.get(1)?)?);
        return args[2..].iter().map(|&k| a.iter().chain(b).nth(k as usize).copied()).collect();
    }
    if op == OP_COMPOSITE_EXTRACT {
        let v = known(*args.first()?)?;
        return match args {
            [_, k] => v.get(*k as usize).map(|x| vec![*x]),
            _ => None,
        };
    }
    // At most three scalar operands, gathered without an allocation: most of
    // a module's instructions stop at their first operand, no constant.
    if args.len() > 3 {
        return None;
    }
    let mut operands = [0; 3];
    for (x, id) in operands.iter_mut().zip(args) {
        *x = match known(*id) {
            Some(&[v]) => v,
            _ => return None,
        };
    }
    let x = &operands[..args.len()];
    let signed = |v: u32| i32::from_ne_bytes(v.to_ne_bytes());
    let b = u32::from;
    let r = match (op, x) {
        (126, &[a]) => a.wrapping_neg(),
        (128, &[a, c]) => a.wrapping_add(c),
        (130, &[a, c]) => a.wrapping_sub(c),
        (132, &[a, c]) => a.wrapping_mul(c),
        (134, &[a, c]) if c != 0 => a / c,
        (137, &[a, c]) if c != 0 => a % c,
        (164 | 170, &[a, c]) => b(a == c),
        (165 | 171, &[a, c]) => b(a != c),
        (166, &[a, c]) => b(a != 0 || c != 0),
        (167, &[a, c]) => b(a != 0 && c != 0),
        (168, &[a]) => b(a == 0),
        (169, &[s, a, c]) => {
            if s != 0 {
                a
            } else {
                c
            }
        }
        (172, &[a, c]) => b(a > c),
        (173, &[a, c]) => b(signed(a) > signed(c)),
        (174, &[a, c]) => b(a >= c),
        (175, &[a, c]) => b(signed(a) >= signed(c)),
        (176, &[a, c]) => b(a < c),
        (177, &[a, c]) => b(signed(a) < signed(c)),
        (178, &[a, c]) => b(a <= c),
        (179, &[a, c]) => b(signed(a) <= signed(c)),
        (194, &[a, c]) if c < 32 => a >> c,
        (196, &[a, c]) if c < 32 => a << c,
        (197, &[a, c]) => a | c,
        (198, &[a, c]) => a ^ c,
        (199, &[a, c]) => a & c,
        (200, &[a]) => !a,
        _ => return None,
    };
    Some(vec![r])
}

/// One block of a function: its label, and its instructions after the label
/// (the module's words, or the pass's where it rewrote one).
struct Block<'a> {
    label: u32,
    insts: Vec<Cow<'a, [u32]>>,
}

impl Block<'_> {
    /// Whether the instructions this pass reads have the words it reads.
    fn well_formed(&self) -> bool {
        let t = self.terminator();
        let terminator = match t.first().map(|w| w & 0xffff) {
            None => false,
            Some(OP_BRANCH) => t.len() >= 2,
            Some(OP_BRANCH_CONDITIONAL) => t.len() >= 4,
            Some(OP_SWITCH) => t.len() >= 3 && (t.len() - 3) % 2 == 0,
            Some(_) => true,
        };
        let rest = self.insts.iter().all(|w| match w[0] & 0xffff {
            OP_PHI => w.len() >= 3 && (w.len() - 3) % 2 == 0,
            OP_SELECTION_MERGE => w.len() >= 3,
            OP_LOOP_MERGE => w.len() >= 4,
            _ => true,
        });
        terminator && rest
    }

    fn terminator(&self) -> &[u32] {
        self.insts.last().map_or(&[], |w| w)
    }

    /// The blocks the terminator may branch to.
    fn successors(&self) -> Vec<u32> {
        let t = self.terminator();
        match t.first().map(|w| w & 0xffff) {
            Some(OP_BRANCH) => vec![t[1]],
            Some(OP_BRANCH_CONDITIONAL) => vec![t[2], t[3]],
            // OpSwitch: selector, default, then (literal, label) pairs.
            Some(OP_SWITCH) => {
                std::iter::once(t[2]).chain(t[3..].iter().skip(1).step_by(2).copied()).collect()
            }
            _ => Vec::new(),
        }
    }

    /// The merge instruction before the terminator, if any.
    fn merge(&self) -> Option<&[u32]> {
        let n = self.insts.len();
        (n >= 2)
            .then(|| &*self.insts[n - 2])
            .filter(|w| matches!(w[0] & 0xffff, OP_SELECTION_MERGE | OP_LOOP_MERGE))
    }
}

/// A function's words with its branches on known conditions taken and the
/// blocks no path reaches dropped (a merge block a kept construct names stays,
/// as OpUnreachable). A condition is known where it is a constant, or an
/// operation or phi over known values (`a && b` compiles to a phi); taking one
/// branch can make another known, so the pass repeats until nothing changes.
/// The ids the dropped blocks defined go into `removed`.
fn prune(m: &Module<'_>, insts: &[Inst], c: &Constants, removed: &mut IdSet) -> Option<Vec<u32>> {
    let mut head = Vec::new();
    let mut blocks: Vec<Block<'_>> = Vec::new();
    for inst in insts {
        let w = inst.words(m);
        if inst.op == OP_LABEL {
            blocks.push(Block { label: *w.get(1)?, insts: Vec::new() });
        } else if let Some(b) = blocks.last_mut().filter(|_| inst.op != OP_FUNCTION_END) {
            b.insts.push(Cow::Borrowed(w));
        } else {
            head.push(w);
        }
    }
    let end = head.pop().filter(|w| w[0] & 0xffff == OP_FUNCTION_END);
    let Some(end) = end else {
        // A declaration without a body, or a malformed one.
        return if blocks.is_empty() { Some(head.concat()) } else { None };
    };
    if blocks.is_empty() || !blocks.iter().all(Block::well_formed) {
        return None;
    }
    let index: IdMap<usize> = blocks.iter().enumerate().map(|(i, b)| (b.label, i)).collect();
    let mut local: IdMap<Vec<u32>> = IdMap::default();
    let (reached, preds) = loop {
        let mut found = Vec::new();
        {
            let known = |id: u32| c.values.get(&id).or_else(|| local.get(&id)).map(Vec::as_slice);
            for w in blocks.iter().flat_map(|b| &b.insts) {
                if w.len() >= 3 && !local.contains_key(&w[2]) && w[0] & 0xffff != OP_PHI {
                    if let Some(v) = evaluate(w[0] & 0xffff, &w[3..], &known) {
                        found.push((w[2], v));
                    }
                }
            }
        }
        let mut changed = !found.is_empty();
        local.extend(found);
        for b in &mut blocks {
            let t = b.terminator();
            if t.first().map(|w| w & 0xffff) != Some(OP_BRANCH_CONDITIONAL) {
                continue;
            }
            let cond = c.known_bool(t[1]).or_else(|| local.get(&t[1]).map(|v| v.first() != Some(&0)));
            let Some(cond) = cond else { continue };
            let target = if cond { t[2] } else { t[3] };
            let n = b.insts.len();
            b.insts[n - 1] = Cow::Owned(vec![(2 << 16) | OP_BRANCH, target]);
            if n >= 2 && b.insts[n - 2][0] & 0xffff == OP_SELECTION_MERGE {
                b.insts.remove(n - 2);
            }
            changed = true;
        }
        let (reached, preds) = reach(&blocks, &index)?;
        // A phi whose live incoming values are one known value is that value.
        for b in blocks.iter().enumerate().filter(|(i, _)| reached[*i]).map(|(_, b)| b) {
            let from = preds.get(&b.label);
            let mut phis = Vec::new();
            for w in b.insts.iter().filter(|w| w[0] & 0xffff == OP_PHI && !local.contains_key(&w[2])) {
                let live = w[3..].chunks(2).filter(|pair| from.is_some_and(|p| p.contains(&pair[1])));
                let values: Option<Vec<Vec<u32>>> = live
                    .map(|pair| c.values.get(&pair[0]).or_else(|| local.get(&pair[0])).cloned())
                    .collect();
                if let Some(values) = values.filter(|v| !v.is_empty() && v.iter().all(|x| *x == v[0])) {
                    phis.push((w[2], values[0].clone()));
                }
            }
            changed |= !phis.is_empty();
            local.extend(phis);
        }
        if !changed {
            break (reached, preds);
        }
    };
    // Merge and continue targets of kept constructs must exist. An unreached
    // continue target would need its loop header's phis mended: left to the driver.
    let mut stubs = HashSet::new();
    for b in blocks.iter().enumerate().filter(|(i, _)| reached[*i]).map(|(_, b)| b) {
        let Some(merge) = b.merge() else { continue };
        let merge_block = *index.get(&merge[1])?;
        if !reached[merge_block] {
            stubs.insert(merge_block);
        }
        if merge[0] & 0xffff == OP_LOOP_MERGE && !reached[*index.get(&merge[2])?] {
            return None;
        }
    }
    let mut out = head.concat();
    for (i, b) in blocks.iter().enumerate() {
        if !reached[i] {
            removed.extend(b.insts.iter().filter_map(|w| result_id(w)));
            if stubs.contains(&i) {
                out.extend([(2 << 16) | OP_LABEL, b.label, (1 << 16) | OP_UNREACHABLE]);
            } else {
                removed.insert(b.label);
            }
            continue;
        }
        out.extend([(2 << 16) | OP_LABEL, b.label]);
        let from = preds.get(&b.label);
        for w in &b.insts {
            if w[0] & 0xffff == OP_PHI {
                // Result type, result id, then (value, parent) pairs.
                let mut phi = w[..3].to_vec();
                for pair in w[3..].chunks(2).filter(|pair| from.is_some_and(|p| p.contains(&pair[1]))) {
                    phi.extend_from_slice(pair);
                }
                phi[0] = (u32::try_from(phi.len()).ok()? << 16) | OP_PHI;
                out.extend(phi);
            } else {
                out.extend_from_slice(w);
            }
        }
    }
    out.extend(end);
    Some(out)
}

/// Each block's predecessors, by label.
type Preds = IdMap<IdSet>;

/// Which blocks a path from the first reaches, and each reached block's
/// reached predecessors.
fn reach(blocks: &[Block<'_>], index: &IdMap<usize>) -> Option<(Vec<bool>, Preds)> {
    let mut reached = vec![false; blocks.len()];
    let mut queue = VecDeque::from([0]);
    reached[0] = true;
    let mut preds = Preds::default();
    while let Some(i) = queue.pop_front() {
        for s in blocks[i].successors() {
            preds.entry(s).or_default().insert(blocks[i].label);
            let j = *index.get(&s)?;
            if !reached[j] {
                reached[j] = true;
                queue.push_back(j);
            }
        }
    }
    Some((reached, preds))
}

/// The id an instruction in a function body defines, where it defines one.
fn result_id(w: &[u32]) -> Option<u32> {
    let op = w[0] & 0xffff;
    // The opcodes a function body holds that have a result type and result id
    // are the value-producing ones; those without either (nop, line, stores,
    // copies, image writes, vertex emits, barriers, atomic stores, merges,
    // branches, returns, kills) define nothing. OpLabel is the caller's.
    let no_result = matches!(
        op,
        0 | 8 | 62 | 63 | 64 | 99 | 218 | 219 | 224 | 225 | 228 | 246 | 247 | 249..=255 | 317 | 4416 | 5380
    );
    (!no_result && w.len() >= 3).then(|| w[2])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ops(words: &[u32]) -> Vec<(u32, Vec<u32>)> {
        let m = Module::parse(words).expect("a module");
        m.insts.iter().map(|i| (i.op, i.words(&m).to_vec())).collect()
    }

    /// render.comp of `lecture` with the default frame's constants: every
    /// spec constant it was given is a plain constant, its SpecId gone, and the
    /// branches of the features that are off are gone with their blocks.
    #[test]
    fn the_render_shader_loses_its_spec_constants_and_dead_branches() {
        let words = crate::shaders::spirv("render.comp", "lecture").expect("embedded");
        let spec = [8, 8, 0, 2, 2, 0, 0, 1, 8, 1, 1, 1, 0, 0, 0, 3, 1, 4];
        let out = specialize(&words, &spec).expect("specialised");
        let before = ops(&words);
        let after = ops(&out);
        let count = |v: &[(u32, Vec<u32>)], op: u32| v.iter().filter(|(o, _)| *o == op).count();
        let spec_ids = |v: &[(u32, Vec<u32>)]| {
            v.iter().filter(|(o, w)| *o == OP_DECORATE && w.get(2) == Some(&DECORATION_SPEC_ID)).count()
        };
        assert!(spec_ids(&before) >= spec.len() && spec_ids(&after) == 0);
        assert!(count(&before, OP_SPEC_CONSTANT) > 0 && count(&after, OP_SPEC_CONSTANT) == 0);
        // The dropped branches hold calls, each a copy of its callee once inlined.
        let calls = (count(&before, 57), count(&after, 57));
        println!(
            "OpFunctionCall {calls:?}, OpLabel {:?}",
            (count(&before, OP_LABEL), count(&after, OP_LABEL))
        );
        assert!(calls.1 * 10 < calls.0 * 9, "calls {calls:?}: fewer than a tenth dropped");
        assert!(count(&after, OP_BRANCH_CONDITIONAL) < count(&before, OP_BRANCH_CONDITIONAL));
        // Deterministic: the same module and constants give the same words.
        assert_eq!(specialize(&words, &spec), Some(out));
    }

    #[test]
    fn a_module_it_cannot_read_is_left_to_the_driver() {
        let words = crate::shaders::spirv("render.comp", "lecture").expect("embedded");
        assert_eq!(specialize(&[], &[]), None);
        assert_eq!(specialize(&words[..4], &[]), None, "no header");
        assert_eq!(specialize(&words[..words.len() - 1], &[]), None, "cut off mid-instruction");
        let mut bad_magic = words.clone();
        bad_magic[0] = 0;
        assert_eq!(specialize(&bad_magic, &[]), None);
    }

    #[test]
    fn spec_constant_expressions_fold() {
        let values: HashMap<u32, Vec<u32>> =
            [(1, vec![3]), (2, vec![5]), (3, vec![u32::MAX]), (4, vec![7, 8, 9]), (5, vec![0])].into();
        let known = |id: u32| values.get(&id).map(Vec::as_slice);
        let eval = |op, args: &[u32]| evaluate(op, args, &known);
        assert_eq!(eval(128, &[1, 2]), Some(vec![8]), "IAdd");
        assert_eq!(eval(176, &[3, 1]), Some(vec![0]), "ULessThan: u32::MAX is not below 3");
        assert_eq!(eval(177, &[3, 1]), Some(vec![1]), "SLessThan: -1 is below 3");
        assert_eq!(eval(167, &[1, 5]), Some(vec![0]), "LogicalAnd");
        assert_eq!(eval(169, &[5, 1, 2]), Some(vec![5]), "Select on false");
        assert_eq!(eval(OP_VECTOR_SHUFFLE, &[4, 4, 2, 3]), Some(vec![9, 7]));
        assert_eq!(eval(OP_COMPOSITE_EXTRACT, &[4, 1]), Some(vec![8]));
        assert_eq!(eval(134, &[1, 5]), None, "UDiv by zero is left alone");
        assert_eq!(eval(128, &[1, 99]), None, "an unknown operand");
        assert_eq!(eval(129, &[1, 2]), None, "an opcode it does not fold");
    }
}
