//! The layout rules of docs/ARCHITECTURE.md, read off the source: no file imports a file
//! that imports it back (directly or through others), and a module uses only the modules
//! above it in the layer table (`io::atomic` and the leaves `counters`, `threads` may be
//! used everywhere). An import is any `crate::…`, `super::…` or `self::…` path, in a `use`
//! tree or inline; a path into the importer's own parent modules (`mod.rs` files above it)
//! is the module tree itself and not counted.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layer table, bottom (used by all below) first.
const LAYERS: &[&str] = &[
    "lbm",
    "dem",
    "units",
    "coupling",
    "io",
    "scenario",
    "diagnostics",
    "simulation",
    "run",
    "analysis",
    "campaign",
    "bench",
    "cli",
];

/// Used everywhere.
const SHARED: &[&str] = &["counters", "threads", "signals", "io/atomic.rs"];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file: `a/b.rs` under src → [a, b]; `a/mod.rs` → [a]; `lib.rs` → [].
fn module_of(file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src()).unwrap();
    let mut parts: Vec<String> = rel
        .iter()
        .map(|s| s.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The file that defines module path `m` or its longest existing prefix.
fn file_of(m: &[String]) -> Option<PathBuf> {
    for k in (0..=m.len()).rev() {
        let base = m[..k].iter().fold(src(), |p, s| p.join(s));
        let (file, dir) = (base.with_extension("rs"), base.join("mod.rs"));
        if k > 0 && file.is_file() {
            return Some(file);
        }
        if k > 0 && dir.is_file() {
            return Some(dir);
        }
    }
    None
}

/// The source without comments, string literals and the trailing `#[cfg(test)] mod tests`.
fn code_of(text: &str) -> String {
    let text = match text.find("#[cfg(test)]\nmod tests") {
        Some(k) => &text[..k],
        None => text,
    };
    let mut out = String::new();
    for line in text.lines() {
        let line = match line.find("//") {
            Some(k) => &line[..k],
            None => line,
        };
        let mut in_str = false;
        for c in line.chars() {
            if c == '"' {
                in_str = !in_str;
                continue;
            }
            if !in_str {
                out.push(c);
            }
        }
        out.push('\n');
    }
    out
}

/// Expands a `use` tree (`a::{b, c::{d, e}}`) into its paths.
fn expand(tree: &str) -> Vec<String> {
    // Aliases (`x as y`) name the same item.
    let mut plain = String::new();
    let mut rest = tree;
    while let Some(k) = rest.find(" as ") {
        plain.push_str(&rest[..k]);
        let tail = &rest[k + 4..];
        rest = &tail[tail.find([',', '}']).unwrap_or(tail.len())..];
    }
    plain.push_str(rest);
    let tree: String = plain.chars().filter(|c| !c.is_whitespace()).collect();
    fn go(prefix: &str, t: &str, out: &mut Vec<String>) {
        if let Some(open) = t.find('{') {
            let head = &t[..open];
            let Some(close) = t.rfind('}').filter(|&c| c > open) else {
                panic!("unbalanced use tree `{t}`");
            };
            let inner = &t[open + 1..close];
            let mut depth = 0;
            let mut start = 0;
            for (k, c) in inner.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        go(&format!("{prefix}{head}"), &inner[start..k], out);
                        start = k + 1;
                    }
                    _ => {}
                }
            }
            go(&format!("{prefix}{head}"), &inner[start..], out);
        } else if !t.is_empty() {
            out.push(format!("{prefix}{t}"));
        }
    }
    let mut out = Vec::new();
    go("", &tree, &mut out);
    out
}

/// The module paths a file refers to (absolute, from the crate root).
fn imports(file: &Path) -> Vec<Vec<String>> {
    let code = code_of(&std::fs::read_to_string(file).unwrap());
    let here = module_of(file);
    let mut paths = Vec::new();
    // `use` trees: statements that start a line, up to their `;`.
    let mut tree: Option<String> = None;
    for line in code.lines() {
        let t = line.trim_start();
        if tree.is_none() {
            let t = t
                .strip_prefix("pub(crate) ")
                .or_else(|| t.strip_prefix("pub(super) "))
                .or_else(|| t.strip_prefix("pub "))
                .unwrap_or(t);
            if let Some(u) = t.strip_prefix("use ") {
                tree = Some(String::from(u));
            }
        } else if let Some(u) = tree.as_mut() {
            u.push_str(t);
        }
        if let Some(u) = tree.take_if(|u| u.contains(';')) {
            paths.extend(expand(&u[..u.find(';').unwrap()]));
        }
    }
    // Inline paths.
    for root in ["crate::", "super::"] {
        let mut rest = code.as_str();
        while let Some(k) = rest.find(root) {
            let boundary = k == 0 || !rest.as_bytes()[k - 1].is_ascii_alphanumeric();
            let tail = &rest[k..];
            let end = tail
                .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(tail.len());
            if boundary {
                paths.push(tail[..end].to_string());
            }
            rest = &tail[end..];
        }
    }
    let mut out = Vec::new();
    for p in paths {
        let segs: Vec<&str> = p.split("::").filter(|s| !s.is_empty()).collect();
        let (mut m, mut i) = match segs.first() {
            Some(&"crate") => (Vec::new(), 1),
            Some(&"super") | Some(&"self") => (here.clone(), 0),
            _ => continue,
        };
        while i < segs.len() && (segs[i] == "super" || segs[i] == "self") {
            if segs[i] == "super" {
                m.pop();
            }
            i += 1;
        }
        m.extend(segs[i..].iter().map(|s| s.to_string()));
        out.push(m);
    }
    out
}

/// Every file's imported files, parent `mod.rs` files left out.
fn graph() -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let mut files = Vec::new();
    rust_files(&src(), &mut files);
    let mut g = BTreeMap::new();
    for f in &files {
        let here = module_of(f);
        let mut to = BTreeSet::new();
        for m in imports(f) {
            let Some(target) = file_of(&m) else { continue };
            let tm = module_of(&target);
            let is_parent = tm.len() < here.len() && here.starts_with(&tm);
            if target != *f && !is_parent {
                to.insert(target);
            }
        }
        g.insert(f.clone(), to);
    }
    g
}

fn rel(p: &Path) -> String {
    p.strip_prefix(src()).unwrap().display().to_string()
}

#[test]
fn no_file_imports_a_file_that_imports_it_back() {
    let g = graph();
    let mut cycles = BTreeSet::new();
    // Every file reachable from a file's imports that reaches it back is in a circle.
    for start in g.keys() {
        let mut seen = BTreeSet::new();
        let mut stack: Vec<(PathBuf, Vec<PathBuf>)> = vec![(start.clone(), vec![start.clone()])];
        while let Some((f, path)) = stack.pop() {
            for t in &g[&f] {
                if t == start {
                    let mut c: Vec<String> = path.iter().map(|p| rel(p)).collect();
                    let k = (0..c.len()).min_by_key(|&k| c[k].clone()).unwrap();
                    c.rotate_left(k);
                    cycles.insert(c.join(" → "));
                } else if seen.insert(t.clone()) {
                    let mut p = path.clone();
                    p.push(t.clone());
                    stack.push((t.clone(), p));
                }
            }
        }
    }
    assert!(
        cycles.is_empty(),
        "import circles:\n{}",
        cycles.into_iter().collect::<Vec<_>>().join("\n")
    );
}

#[test]
fn modules_use_only_the_layers_above_them() {
    let layer = |p: &Path| -> Option<usize> {
        let r = rel(p);
        if SHARED
            .iter()
            .any(|s| r == *s || r.starts_with(&format!("{s}/")) || r == format!("{s}.rs"))
        {
            return None;
        }
        let top = r.split('/').next().unwrap().trim_end_matches(".rs");
        LAYERS.iter().position(|l| *l == top)
    };
    let mut wrong = Vec::new();
    for (f, to) in graph() {
        let Some(lf) = layer(&f) else { continue };
        for t in to {
            if let Some(lt) = layer(&t) {
                if lt > lf {
                    wrong.push(format!("{} uses {}", rel(&f), rel(&t)));
                }
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "imports against the layer table:\n{}",
        wrong.join("\n")
    );
}

/// The checker itself: a use tree expands to each of its paths.
#[test]
fn use_trees_expand_to_their_paths() {
    assert_eq!(
        expand("crate::a::{b, c::{d, e as f}, g}"),
        [
            "crate::a::b",
            "crate::a::c::d",
            "crate::a::c::e",
            "crate::a::g"
        ]
    );
}
