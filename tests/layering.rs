//! The architecture, checked rather than remembered: every `crate::` path in `src/` points
//! down the floors (or across one floor to another module of it), and no modules import each
//! other in a circle.
//!
//! Floors, from the top:
//! `cli (and the crate root, lib.rs and prelude.rs) -> figures -> plot -> experiment -> bound, planner, rademacher -> domains, policy_tree
//! -> model -> base (rng, stats, error, kernels, params, io, limits)`.
//!
//! A path is read from code only (comments and `#[cfg(test)]` modules are left out). A
//! module's edge to one of its own ancestors (a child using its parent's items) is not an
//! edge of a circle: the parent is the child's interface. Between any other two modules, A
//! naming B and B naming A is a circle, as is any longer loop.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The floor of a top-level module (0 is the top).
fn floor(top: &str) -> Option<usize> {
    Some(match top {
        "main" | "cli" | "lib" | "prelude" => 0,
        "figures" => 1,
        "plot" => 2,
        "experiment" => 3,
        "bound" | "planner" | "rademacher" => 4,
        "domains" | "policy_tree" => 5,
        "model" => 6,
        "rng" | "stats" | "error" | "kernels" | "params" | "io" | "limits" => 7,
        _ => return None,
    })
}

/// Macros exported at the crate root, by the module that defines them.
const MACROS: [(&str, &str); 1] = [("with_domain", "experiment")];

/// Every `.rs` file under `dir`, as (module path, text).
fn modules(dir: &Path) -> BTreeMap<String, String> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<String, String>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(root).unwrap().with_extension("");
                let mut segs: Vec<String> = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                if segs.last().is_some_and(|s| s == "mod") {
                    segs.pop();
                }
                out.insert(segs.join("::"), std::fs::read_to_string(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

/// The code of a file: line comments removed, and every `#[cfg(test)]` item (a test module)
/// cut out to its matching brace.
fn code(text: &str) -> String {
    let text: String = text
        .lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n");
    let mut out = String::new();
    let mut rest = text.as_str();
    while let Some(i) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..i]);
        let after = &rest[i..];
        let Some(open) = after.find('{') else {
            rest = "";
            break;
        };
        let mut depth = 0usize;
        let mut end = after.len();
        for (k, c) in after[open..].char_indices() {
            match c {
                '{' => depth += 1,
                '}' => {
                    depth -= 1;
                    if depth == 0 {
                        end = open + k + 1;
                        break;
                    }
                }
                _ => {}
            }
        }
        rest = &after[end..];
    }
    out.push_str(rest);
    out
}

fn ident(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// The module paths a piece of code names through `crate::` and `super::`, each as segments
/// (one level of `{...}` expanded).
fn named_paths(code: &str, this: &[&str]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    // `super` is the module's parent (for a `mod.rs` too: its module is the directory).
    let parent: Vec<String> = this[..this.len() - 1]
        .iter()
        .map(|s| s.to_string())
        .collect();
    for (anchor, base) in [("crate::", Vec::new()), ("super::", parent)] {
        let mut rest = code;
        while let Some(i) = rest.find(anchor) {
            let before = rest[..i].chars().last();
            rest = &rest[i + anchor.len()..];
            // `$crate::` is a macro's own path and counts; `foo_crate::` is another name.
            if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') {
                continue;
            }
            let mut segs = base.clone();
            let mut s = rest;
            loop {
                if let Some(group) = s.strip_prefix('{') {
                    let end = group.find('}').unwrap_or(group.len());
                    for item in group[..end].split(',') {
                        let id = ident(item.trim());
                        if !id.is_empty() {
                            let mut p = segs.clone();
                            p.push(id.to_string());
                            out.push(p);
                        }
                    }
                    break;
                }
                let id = ident(s);
                if id.is_empty() {
                    break;
                }
                if id == "super" {
                    segs.pop();
                } else {
                    segs.push(id.to_string());
                }
                s = &s[id.len()..];
                match s.strip_prefix("::") {
                    Some(t) => s = t,
                    None => break,
                }
            }
            out.push(segs);
        }
    }
    out
}

/// The longest prefix of `segs` that is a module.
fn resolve(segs: &[String], mods: &BTreeSet<String>) -> Option<String> {
    if let Some((_, m)) = MACROS
        .iter()
        .find(|(name, _)| segs.first() == Some(&name.to_string()))
    {
        return Some(m.to_string());
    }
    (1..=segs.len())
        .rev()
        .map(|k| segs[..k].join("::"))
        .find(|p| mods.contains(p))
}

fn is_ancestor(a: &str, of: &str) -> bool {
    of.starts_with(&format!("{a}::"))
}

/// Strongly connected components of more than one module (Tarjan, iterative enough for the
/// crate's size).
fn circles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct St<'a> {
        edges: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<String, usize>,
        low: BTreeMap<String, usize>,
        on: BTreeSet<String>,
        stack: Vec<String>,
        next: usize,
        out: Vec<Vec<String>>,
    }
    fn visit(st: &mut St, v: &str) {
        st.index.insert(v.to_string(), st.next);
        st.low.insert(v.to_string(), st.next);
        st.next += 1;
        st.stack.push(v.to_string());
        st.on.insert(v.to_string());
        let succ: Vec<String> = st.edges.get(v).into_iter().flatten().cloned().collect();
        for w in succ {
            if !st.index.contains_key(&w) {
                visit(st, &w);
                let l = st.low[v].min(st.low[&w]);
                st.low.insert(v.to_string(), l);
            } else if st.on.contains(&w) {
                let l = st.low[v].min(st.index[&w]);
                st.low.insert(v.to_string(), l);
            }
        }
        if st.low[v] == st.index[v] {
            let mut comp = Vec::new();
            loop {
                let w = st.stack.pop().unwrap();
                st.on.remove(&w);
                let done = w == v;
                comp.push(w);
                if done {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                st.out.push(comp);
            }
        }
    }
    let mut st = St {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        on: BTreeSet::new(),
        stack: Vec::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in edges.keys() {
        if !st.index.contains_key(v) {
            visit(&mut st, v);
        }
    }
    st.out
}

/// Upward imports and circles among `mods` (module path -> source text).
fn check(mods: &BTreeMap<String, String>) -> (Vec<String>, Vec<Vec<String>>, Vec<String>) {
    let names: BTreeSet<String> = mods.keys().cloned().collect();
    let (mut up, mut unknown) = (Vec::new(), Vec::new());
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut tops: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (m, text) in mods {
        let this: Vec<&str> = m.split("::").collect();
        let top = this[0];
        let Some(f) = floor(top) else {
            unknown.push(m.clone());
            continue;
        };
        edges.entry(m.clone()).or_default();
        for segs in named_paths(&code(text), &this) {
            let Some(target) = resolve(&segs, &names) else {
                continue;
            };
            let ttop = target.split("::").next().unwrap().to_string();
            if target == *m {
                continue;
            }
            if ttop != top {
                let tf = floor(&ttop).unwrap_or(usize::MAX);
                if tf < f {
                    up.push(format!("{m} -> {target} (floor {f} -> {tf})"));
                }
                tops.entry(top.to_string()).or_default().insert(ttop);
            }
            if !is_ancestor(&target, m) {
                edges.entry(m.clone()).or_default().insert(target);
            }
        }
    }
    up.sort();
    up.dedup();
    let mut all = circles(&edges);
    all.extend(circles(&tops));
    (up, all, unknown)
}

#[test]
fn imports_go_down_the_floors_without_circles() {
    let mods = modules(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
    assert!(mods.len() > 50, "{} source files", mods.len());
    let (up, circles, unknown) = check(&mods);
    assert!(
        unknown.is_empty(),
        "modules with no floor (add them to tests/layering.rs): {unknown:?}"
    );
    assert!(
        up.is_empty() && circles.is_empty(),
        "{} upward imports:\n  {}\n{} circles:\n  {}",
        up.len(),
        up.join("\n  "),
        circles.len(),
        circles
            .iter()
            .map(|c| c.join(" <-> "))
            .collect::<Vec<_>>()
            .join("\n  ")
    );
}

/// The checker itself finds a planted upward import, a planted circle between siblings, and
/// passes their clean versions.
#[test]
fn the_checker_finds_planted_faults() {
    let m = |xs: &[(&str, &str)]| -> BTreeMap<String, String> {
        xs.iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect()
    };
    let clean = m(&[
        ("model", "pub mod object;"),
        (
            "model::object",
            "use crate::rng::stream;\nuse super::Pomdp;",
        ),
        ("rng", ""),
        ("planner", "use crate::model::{object::X, Pomdp};"),
    ]);
    let (up, circ, unknown) = check(&clean);
    assert!(
        up.is_empty() && circ.is_empty() && unknown.is_empty(),
        "{up:?} {circ:?}"
    );
    let mut upward = clean.clone();
    upward.insert(
        "model::object".into(),
        "// use crate::planner::X; (a comment)\nfn f() { crate::planner::search(); }".into(),
    );
    let (up, _, _) = check(&upward);
    assert_eq!(
        up,
        vec!["model::object -> planner (floor 6 -> 4)".to_string()]
    );
    let circle = m(&[
        ("experiment", "pub mod a; pub mod b;"),
        ("experiment::a", "use super::b::Y;"),
        ("experiment::b", "use crate::experiment::a::X;"),
    ]);
    let (_, circ, _) = check(&circle);
    assert_eq!(
        circ,
        vec![vec![
            "experiment::a".to_string(),
            "experiment::b".to_string()
        ]]
    );
}

/// Files of one concept: no source file holds more than 600 lines before its test module.
#[test]
fn no_source_file_over_600_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut long = Vec::new();
    for (m, text) in modules(&root) {
        let n = text
            .lines()
            .take_while(|l| !l.starts_with("#[cfg(test)]"))
            .count();
        if n > 600 {
            long.push(format!("{m}: {n} lines"));
        }
    }
    assert!(long.is_empty(), "split these: {long:?}");
}
