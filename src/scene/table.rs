//! The scene table (binding 5, `SceneTable` in generated code): for every table
//! union (see [`codegen::TABLE_MIN_CHILDREN`]) a bounding-volume hierarchy over
//! its children's boxes and each child's numbers, rebuilt by the host every
//! frame from the lowered scene, so time-dependent children and the
//! camera-relative origin need no recompile.
//!
//! Layout, in vec4s: one per union (x: its root node's index, y: the index
//! past its last node, as bits); then the nodes in depth-first order, two vec4s
//! each, (min, a) and (max, b): an inner node's a is the index of the node after
//! its subtree (where the walk jumps when the box is far), a leaf's a is
//! 0x80000000 | its shape function and b the index of its first number; then
//! the numbers, each child's padded to whole vec4s.

use glam::DVec3;

use super::codegen::{self, TableUnion};
use super::lower::{Aabb, LNode};

const LEAF: u32 = 0x8000_0000;

/// The scene table for `root`, with `params` the `SceneParams` values this
/// frame (rebased to `origin`, which world-frame boxes move by too). One zero
/// vec4 when the scene has no table union, so the binding is never empty.
///
/// # Errors
/// A table of 2³¹ vec4s or more (its indices would reach the leaf bit).
pub fn build(root: &LNode, params: &[f32], origin: DVec3) -> Result<Vec<[f32; 4]>, String> {
    let unions = codegen::table_unions(root);
    build_from(&unions, params, origin)
}

/// [`build`] for unions already collected.
///
/// # Errors
/// As [`build`].
pub fn build_from(unions: &[TableUnion], params: &[f32], origin: DVec3) -> Result<Vec<[f32; 4]>, String> {
    if unions.is_empty() {
        return Ok(vec![[0.0; 4]]);
    }
    let node_count: usize = unions.iter().map(|u| 2 * u.instances.len() - 1).sum();
    let mut nodes: Vec<[f32; 4]> = vec![[0.0; 4]; unions.len()];
    nodes.reserve(2 * node_count);
    let mut numbers: Vec<[f32; 4]> = Vec::new();
    let numbers_start = unions.len() + 2 * node_count;
    for (u, union) in unions.iter().enumerate() {
        let shift = if union.world { origin } else { DVec3::ZERO };
        let mut leaves = Vec::with_capacity(union.instances.len());
        for inst in &union.instances {
            let base = numbers_start + numbers.len();
            let values: Vec<f32> = inst
                .slots
                .iter()
                .map(|s| s.index.and_then(|i| params.get(i as usize).copied()).unwrap_or(s.value as f32))
                .collect();
            for chunk in values.chunks(4) {
                let mut row = [0.0; 4];
                row[..chunk.len()].copy_from_slice(chunk);
                numbers.push(row);
            }
            let b = Aabb { min: inst.bounds.min - shift, max: inst.bounds.max - shift };
            leaves.push(Leaf { bounds: b, shape: inst.shape, base: index_u32(base)? });
        }
        let mut order: Vec<usize> = (0..leaves.len()).collect();
        let root = subtree(&leaves, &mut order, &mut nodes)?;
        nodes[u][0] = f32::from_bits(root);
        nodes[u][1] = f32::from_bits(index_u32(nodes.len())?);
    }
    debug_assert_eq!(nodes.len(), numbers_start);
    nodes.extend(numbers);
    Ok(nodes)
}

struct Leaf {
    bounds: Aabb,
    shape: u32,
    base: u32,
}

fn index_u32(i: usize) -> Result<u32, String> {
    u32::try_from(i).ok().filter(|i| *i < LEAF).ok_or_else(|| format!("the scene table needs {i} vec4s"))
}

/// Appends the hierarchy over `leaves[order]`: median split of the centres
/// along their widest axis, depth first. Returns its root's index.
fn subtree(leaves: &[Leaf], order: &mut [usize], nodes: &mut Vec<[f32; 4]>) -> Result<u32, String> {
    let at = nodes.len();
    let index = index_u32(at)?;
    nodes.push([0.0; 4]);
    nodes.push([0.0; 4]);
    // Never empty: the root holds every child and each split halves a run of two or more.
    let bounds = order.iter().fold(leaves[order[0]].bounds, |acc, &i| acc.union(leaves[i].bounds));
    let (a, b) = if let [only] = order {
        let leaf = &leaves[*only];
        (LEAF | leaf.shape, leaf.base)
    } else {
        let centre = |i: usize| (leaves[i].bounds.min + leaves[i].bounds.max) * 0.5;
        let (lo, hi) = order.iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), &i| {
            (lo.min(centre(i)), hi.max(centre(i)))
        });
        let extent = hi - lo;
        let axis = if extent.x >= extent.y && extent.x >= extent.z {
            0
        } else if extent.y >= extent.z {
            1
        } else {
            2
        };
        let mid = order.len() / 2;
        order.select_nth_unstable_by(mid, |&i, &j| centre(i)[axis].total_cmp(&centre(j)[axis]));
        let (left, right) = order.split_at_mut(mid);
        subtree(leaves, left, nodes)?;
        subtree(leaves, right, nodes)?;
        // An inner node's a: the node after its subtree.
        (index_u32(nodes.len())?, 0)
    };
    let (min, max) = bounds.outward_f32();
    nodes[at] = [min[0], min[1], min[2], f32::from_bits(a)];
    nodes[at + 1] = [max[0], max[1], max[2], f32::from_bits(b)];
    Ok(index)
}

/// The shader's walk of table union `u` (generated `table_<u>`) for one lane,
/// on the host: the union of `d` and the children, each leaf evaluated by
/// `leaf(instance)` where `base_to_instance` maps a leaf's first number to its
/// child. Returns the distance, the leaves evaluated and the boxes tested.
#[cfg(test)]
fn walk(
    table: &[[f32; 4]],
    u: usize,
    p: glam::Vec3,
    mut d: f32,
    skip: bool,
    leaf: impl Fn(usize) -> f32,
    base_to_instance: &std::collections::HashMap<u32, usize>,
) -> (f32, usize, usize) {
    let bits = |v: f32| v.to_bits();
    let (mut n, end) = (bits(table[u][0]) as usize, bits(table[u][1]) as usize);
    let (mut leaves, mut tests) = (0, 0);
    while n < end {
        let (lo, hi) = (table[n], table[n + 1]);
        let a = bits(lo[3]);
        let is_leaf = a >= LEAF;
        let next = if is_leaf { n + 2 } else { a as usize };
        tests += 1;
        let q = glam::Vec3::new(lo[0], lo[1], lo[2]) - p;
        let r = p - glam::Vec3::new(hi[0], hi[1], hi[2]);
        if skip && q.max(r).max(glam::Vec3::ZERO).length() >= d {
            n = next;
            continue;
        }
        if is_leaf {
            leaves += 1;
            d = d.min(leaf(base_to_instance[&bits(hi[3])]));
        }
        n += 2;
    }
    (d, leaves, tests)
}

#[cfg(test)]
#[allow(clippy::expect_used, clippy::cast_possible_truncation)]
mod tests {
    use std::collections::HashMap;

    use super::*;
    use crate::scene::{builder::grid_scene, eval, lower};

    #[test]
    fn the_walk_finds_the_union_and_skips_most_children() {
        let n = 300;
        let lowered = lower(&grid_scene(n), 0.0, "grid").expect("lowers");
        let unions = codegen::table_unions(&lowered.root);
        assert_eq!(unions.len(), 1);
        assert_eq!(unions[0].instances.len(), n, "every primitive but the floor is in the table");
        let table = build_from(&unions, &lowered.params, DVec3::ZERO).expect("builds");
        // Each child's first number, in order, names it.
        let mut base_to_instance = HashMap::new();
        let mut base = 1 + 2 * (2 * n - 1);
        for (i, inst) in unions[0].instances.iter().enumerate() {
            base_to_instance.insert(base as u32, i);
            base += inst.slots.len().div_ceil(4);
        }
        assert_eq!(base, table.len());
        let children: Vec<&LNode> =
            lowered.root.children.iter().filter(|c| c.bounds.min.is_finite()).collect();
        let mut rng = 12345_u64;
        let mut next = || {
            rng = rng.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            (rng >> 11) as f64 / (1_u64 << 53) as f64
        };
        let (mut leaves_total, mut tests_total) = (0, 0);
        for _ in 0..2000 {
            let p = DVec3::new(next() * 36.0 - 18.0, next() * 4.0 - 0.5, next() * 36.0 - 18.0);
            let pf = p.as_vec3();
            let floor = p.y as f32;
            let exact = children.iter().map(|c| eval::distance(c, p)).fold(f64::from(floor), f64::min) as f32;
            let at = |i: usize| eval::distance(children[i], p) as f32;
            let (skipped, leaves, tests) = walk(&table, 0, pf, floor, true, at, &base_to_instance);
            let (all, all_leaves, _) = walk(&table, 0, pf, floor, false, at, &base_to_instance);
            assert_eq!(all_leaves, n);
            // Exact children: a skipped child's distance is at least its box's, so
            // the minimum cannot change (up to the boxes' float32 rounding).
            assert!((skipped - exact).abs() <= 1e-5 * (1.0 + exact.abs()), "{p}: {skipped} != {exact}");
            assert!((all - exact).abs() <= 1e-5 * (1.0 + exact.abs()), "{p}: {all} != {exact}");
            leaves_total += leaves;
            tests_total += tests;
        }
        let (leaves_mean, tests_mean) = (leaves_total as f64 / 2000.0, tests_total as f64 / 2000.0);
        println!("300 children: {leaves_mean:.2} evaluated and {tests_mean:.1} boxes tested per point");
        assert!(leaves_mean < 0.05 * n as f64, "{leaves_mean} children evaluated per point");
    }

    #[test]
    fn every_child_is_one_leaf_inside_every_box_above_it() {
        for n in [8, 9, 100, 1000] {
            let lowered = lower(&grid_scene(n), 0.0, "grid").expect("lowers");
            let unions = codegen::table_unions(&lowered.root);
            let table = build_from(&unions, &lowered.params, DVec3::ZERO).expect("builds");
            let (root, end) = (table[0][0].to_bits() as usize, table[0][1].to_bits() as usize);
            assert_eq!((root, end), (1, 1 + 2 * (2 * n - 1)));
            // Depth-first: a node's subtree runs from it to its escape index.
            let mut leaves = 0;
            let mut depth_max = 0;
            let mut stack: Vec<(usize, [f32; 4], [f32; 4])> = Vec::new();
            for at in (root..end).step_by(2) {
                while stack.last().is_some_and(|&(escape, ..)| at >= escape) {
                    stack.pop();
                }
                let (lo, hi) = (table[at], table[at + 1]);
                for (_, plo, phi) in &stack {
                    assert!(
                        (0..3).all(|i| plo[i] <= lo[i] && hi[i] <= phi[i]),
                        "node {at} sticks out of a box above it"
                    );
                }
                let a = lo[3].to_bits();
                if a >= LEAF {
                    leaves += 1;
                } else {
                    assert!(a as usize > at + 2 && a as usize <= end, "escape {a} of node {at}");
                    stack.push((a as usize, lo, hi));
                    depth_max = depth_max.max(stack.len());
                }
                assert!((0..3).all(|i| lo[i] <= hi[i]), "node {at} box is empty");
            }
            assert_eq!(leaves, n);
            let bound = (n as f64).log2().ceil() as usize;
            assert!(depth_max <= bound, "{n} children: depth {depth_max} > {bound}");
        }
    }
}
