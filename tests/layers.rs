//! The module layering holds: no `use` path in the library's non-test code
//! makes a cycle between files, and each layer imports only those below it
//! (util, contract, glsl ← scene, vk ← error ← view ← reference; the GPU
//! renderer, the output and the binary above). Read from the source text: every
//! `crate::` and `super::` path outside comments and `#[cfg(test)]` code,
//! resolved through `pub use` re-exports to the file that defines the item.

#![allow(clippy::expect_used)] // tests may panic on setup failure

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type Module = Vec<String>;

/// Every library file (not the binary) as its module path and its code, less
/// comments and everything from its first `#[cfg(test)]` on.
fn modules() -> BTreeMap<Module, String> {
    fn walk(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).expect("src").flatten() {
            let path = entry.path();
            if path.is_dir() {
                if path.file_name().is_some_and(|n| n != "bin") {
                    walk(&path, out);
                }
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    walk(&src, &mut files);
    files
        .into_iter()
        .map(|path| {
            let rel = path.strip_prefix(&src).expect("under src").with_extension("");
            let mut module: Module = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
            if matches!(module.last().map(String::as_str), Some("mod" | "lib")) {
                module.pop();
            }
            let text = std::fs::read_to_string(&path).expect("source");
            let code = text.split("#[cfg(test)]").next().unwrap_or_default();
            let code: String =
                code.lines().map(|l| l.split("//").next().unwrap_or_default()).collect::<Vec<_>>().join("\n");
            (module, code)
        })
        .collect()
}

/// The paths a file names, as module-path segments from the crate root.
fn paths(me: &Module, code: &str) -> Vec<Module> {
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let word_at = |i: usize, w: &str| {
        bytes[i..].starts_with(w.as_bytes())
            && (i == 0 || !(bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_'))
    };
    let mut i = 0;
    while i < bytes.len() {
        let base: Option<Module> = if word_at(i, "crate::") {
            i += "crate::".len();
            Some(Vec::new())
        } else if word_at(i, "super::") {
            let mut base = me[..me.len().saturating_sub(1)].to_vec();
            i += "super::".len();
            while word_at(i, "super::") {
                base.pop();
                i += "super::".len();
            }
            Some(base)
        } else {
            None
        };
        let Some(base) = base else {
            i += 1;
            continue;
        };
        // The rest: `a::b::{c, d::e}` or `a::b`, one level of braces.
        let start = i;
        let mut depth = 0;
        while i < bytes.len() {
            match bytes[i] {
                b'{' => depth += 1,
                b'}' if depth > 0 => depth -= 1,
                c if depth == 0 && !(c.is_ascii_alphanumeric() || c == b'_' || c == b':') => break,
                _ => {}
            }
            i += 1;
        }
        let rest = String::from_utf8_lossy(&bytes[start..i]).into_owned();
        let (head, group) = rest.split_once('{').map_or((rest.as_str(), ""), |(h, g)| (h, g));
        let head: Module = head.split("::").filter(|s| !s.is_empty()).map(str::to_owned).collect();
        let mut prefix = base.clone();
        prefix.extend(head);
        if group.is_empty() {
            out.push(prefix);
        } else {
            for item in group.trim_end_matches('}').split(',') {
                let mut p = prefix.clone();
                p.extend(
                    item.trim().split("::").filter(|s| !s.is_empty() && *s != "self").map(str::to_owned),
                );
                out.push(p);
            }
        }
    }
    out
}

/// The import graph: each file's module and the files it names.
fn graph() -> BTreeMap<Module, BTreeSet<Module>> {
    let modules = modules();
    // `pub use child::{A, B}` in module m: m::A is child's.
    let mut reexports: BTreeMap<(Module, String), Module> = BTreeMap::new();
    for (m, code) in &modules {
        for line in code.split("pub use ").skip(1) {
            let stmt = line.split(';').next().unwrap_or_default();
            let Some((child, names)) = stmt.split_once("::") else { continue };
            let mut c = m.clone();
            c.push(child.trim().to_owned());
            if modules.contains_key(&c) {
                for n in
                    names.split(|ch: char| !(ch.is_alphanumeric() || ch == '_')).filter(|n| !n.is_empty())
                {
                    reexports.insert((m.clone(), n.to_owned()), c.clone());
                }
            }
        }
    }
    let resolve = |path: &Module| -> Option<Module> {
        let mut path = path.clone();
        loop {
            let k = (0..=path.len()).rev().find(|&k| modules.contains_key(&path[..k]))?;
            let m = path[..k].to_vec();
            match path.get(k).and_then(|name| reexports.get(&(m.clone(), name.clone()))) {
                Some(child) => {
                    let mut next = child.clone();
                    next.extend(path[k + 1..].iter().cloned());
                    path = next;
                }
                None => return Some(m),
            }
        }
    };
    modules
        .iter()
        .map(|(m, code)| {
            let deps =
                paths(m, code).iter().filter_map(&resolve).filter(|d| d != m && !d.is_empty()).collect();
            (m.clone(), deps)
        })
        .collect()
}

fn name(m: &Module) -> String {
    if m.is_empty() {
        "lib".into()
    } else {
        m.join("::")
    }
}

#[test]
fn no_file_imports_make_a_cycle() {
    let g = graph();
    assert!(g.len() > 30, "{} files read", g.len());
    assert!(
        g[&vec!["render".to_owned(), "renderer".to_owned()]]
            .contains(&vec!["vk".to_owned(), "device".to_owned()]),
        "the renderer's imports resolve to the vk files: {:?}",
        g[&vec!["render".to_owned(), "renderer".to_owned()]]
    );
    // Depth-first search for a back edge; report the cycle it closes.
    fn visit(
        v: &Module,
        g: &BTreeMap<Module, BTreeSet<Module>>,
        state: &mut BTreeMap<Module, u8>,
        stack: &mut Vec<Module>,
    ) -> Option<Vec<Module>> {
        state.insert(v.clone(), 1);
        stack.push(v.clone());
        for w in g.get(v).into_iter().flatten() {
            match state.get(w) {
                Some(1) => {
                    let at = stack.iter().position(|s| s == w).unwrap_or(0);
                    return Some(stack[at..].to_vec());
                }
                Some(_) => {}
                None => {
                    if let Some(c) = visit(w, g, state, stack) {
                        return Some(c);
                    }
                }
            }
        }
        stack.pop();
        state.insert(v.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for v in g.keys() {
        if !state.contains_key(v) {
            if let Some(cycle) = visit(v, &g, &mut state, &mut Vec::new()) {
                panic!("import cycle: {}", cycle.iter().map(name).collect::<Vec<_>>().join(" → "));
            }
        }
    }
}

#[test]
fn each_layer_imports_only_the_layers_below_it() {
    let g = graph();
    let top = |m: &Module| m.first().cloned().unwrap_or_default();
    // What each layer may import besides itself. The CPU reference stays
    // independent of the GPU path: it shares only the scene and the view types.
    for (layer, allowed) in [
        ("util", &[][..]),
        ("contract", &[][..]),
        ("glsl", &[][..]),
        ("scene", &["util", "contract"][..]),
        ("vk", &["util"][..]),
        ("error", &["scene", "vk"][..]),
        ("view", &["util", "contract", "scene", "error"][..]),
        ("reference", &["util", "contract", "scene", "error", "view"][..]),
    ] {
        for (m, deps) in g.iter().filter(|(m, _)| top(m) == layer) {
            for d in deps {
                let t = top(d);
                assert!(t == layer || allowed.contains(&t.as_str()), "{} imports {}", name(m), name(d));
            }
        }
    }
}
