//! The layering rule of `src/lib.rs`, enforced: dependencies point one way,
//! scene description -> systems -> render data -> render -> output, with
//! shared leaves that import no layer. A source scan: every path into the
//! crate (`crate::a::b`, `crate::{a, b}`, `super::super::a`) in each file
//! under `src/` is resolved to the top-level module it names and checked
//! against what that file's module may import.

use std::path::{Path, PathBuf};

/// What a module may not import. Prefixes are top-level module paths; a
/// longer allowed prefix (`render::scene` for systems) overrides a shorter
/// forbidden one.
struct Rule {
    module: &'static str,
    forbidden: &'static [&'static str],
    allowed: &'static [&'static str],
}

const LAYERS: &[&str] = &[
    "scene", "systems", "render", "image_io", "sequence", "sweep", "frame", "budget",
];

const RULES: &[Rule] = &[
    Rule {
        module: "scene",
        forbidden: &[
            "systems", "render", "image_io", "sequence", "sweep", "frame",
        ],
        allowed: &[],
    },
    Rule {
        module: "systems",
        forbidden: &["render", "image_io", "sequence", "sweep", "frame"],
        allowed: &["render::scene"],
    },
    Rule {
        module: "render",
        forbidden: &["scene", "systems", "image_io", "sequence", "sweep", "frame"],
        allowed: &[],
    },
    Rule {
        module: "image_io",
        forbidden: &["scene", "systems", "sequence", "sweep", "frame"],
        allowed: &["render::film"],
    },
];

/// The shared leaves: they import no layer.
const LEAVES: &[&str] = &[
    "alloc", "geom", "material", "light", "color", "settings", "error",
];

/// Module path of a file under `src/`: `render/waves.rs` -> [render, waves].
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
        .iter()
        .map(|c| c.to_string_lossy().into_owned())
        .collect();
    let last = parts.pop().expect("a file name");
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && stem != "lib" {
        parts.push(stem.to_string());
    }
    parts
}

/// Every crate path the text names, as absolute module paths joined by `::`.
fn crate_paths(module: &[String], text: &str) -> Vec<String> {
    let code: String = text
        .lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n");
    let mut out = Vec::new();
    let bytes = code.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let rest = &code[i..];
        let ident_before = i > 0 && (bytes[i - 1].is_ascii_alphanumeric() || bytes[i - 1] == b'_');
        if !ident_before && (rest.starts_with("crate::") || rest.starts_with("super::")) {
            let (base, after) = if rest.starts_with("crate::") {
                (Vec::new(), i + "crate::".len())
            } else {
                // `super::` chains climb from this file's module.
                let mut m = module.to_vec();
                let mut j = i;
                while code[j..].starts_with("super::") {
                    m.pop();
                    j += "super::".len();
                }
                (m, j)
            };
            for tail in path_tails(&code[after..]) {
                let mut full = base.clone();
                full.extend(tail.split("::").map(str::to_string));
                out.push(full.join("::"));
            }
            i = after;
        } else {
            i += 1;
        }
    }
    out
}

/// The paths after `crate::`: `a::b` or each top-level entry of `{a, b::c}`.
fn path_tails(s: &str) -> Vec<String> {
    let s = s.trim_start();
    if let Some(group) = s.strip_prefix('{') {
        let mut depth = 0;
        let mut items = Vec::new();
        let mut cur = String::new();
        for c in group.chars() {
            match c {
                '{' => {
                    depth += 1;
                    cur.push(c);
                }
                '}' if depth == 0 => break,
                '}' => {
                    depth -= 1;
                    cur.push(c);
                }
                ',' if depth == 0 => items.push(std::mem::take(&mut cur)),
                c => cur.push(c),
            }
        }
        items.push(cur);
        return items
            .iter()
            .flat_map(|item| {
                let item = item.trim();
                let head: String = item
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                    .collect();
                let head = head.trim_end_matches(':').to_string();
                match item[head.len()..].trim_start().strip_prefix("::") {
                    Some(rest) if rest.trim_start().starts_with('{') => path_tails(rest)
                        .into_iter()
                        .map(|t| format!("{head}::{t}"))
                        .collect(),
                    _ if head.is_empty() => Vec::new(),
                    _ => vec![head],
                }
            })
            .collect();
    }
    let head: String = s
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
        .collect();
    let head = head.trim_end_matches(':').to_string();
    if let Some(rest) = s[head.len()..].strip_prefix("::")
        && rest.trim_start().starts_with('{')
    {
        return path_tails(rest)
            .into_iter()
            .map(|t| format!("{head}::{t}"))
            .collect();
    }
    if head.is_empty() {
        Vec::new()
    } else {
        vec![head]
    }
}

fn is_under(path: &str, prefix: &str) -> bool {
    path == prefix || path.starts_with(&format!("{prefix}::"))
}

/// The forbidden imports of the file at `rel` (relative to `src/`).
fn violations(rel: &Path, text: &str) -> Vec<String> {
    let module = module_of(rel);
    let Some(top) = module.first() else {
        return Vec::new(); // lib.rs ties the layers together
    };
    let (forbidden, allowed): (Vec<&str>, &[&str]) = if LEAVES.contains(&top.as_str()) {
        (LAYERS.to_vec(), &[])
    } else if let Some(rule) = RULES.iter().find(|r| r.module == top) {
        (rule.forbidden.to_vec(), rule.allowed)
    } else {
        return Vec::new();
    };
    crate_paths(&module, text)
        .into_iter()
        .filter(|p| {
            forbidden.iter().any(|f| is_under(p, f)) && !allowed.iter().any(|a| is_under(p, a))
        })
        .map(|p| format!("{}: {top} may not import crate::{p}", rel.display()))
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn the_scanner_sees_forbidden_imports_in_every_spelling() {
    let v = |file: &str, text: &str| violations(Path::new(file), text).len();
    assert_eq!(
        v("render/shade.rs", "use crate::scene::components::Camera;"),
        1
    );
    assert_eq!(
        v(
            "render/shade.rs",
            "use crate::{geom::float, systems::plan::FramePlan};"
        ),
        1
    );
    assert_eq!(
        v(
            "render/shade.rs",
            "use crate::{geom::{float, offset}, scene::Scene};"
        ),
        1
    );
    assert_eq!(
        v("render/shade.rs", "let p: crate::systems::FramePlan = x;"),
        1
    );
    assert_eq!(v("render/waves.rs", "use super::super::scene::Scene;"), 1);
    assert_eq!(
        v("scene/gltf/material.rs", "use crate::image_io::read_image;"),
        1
    );
    assert_eq!(
        v(
            "scene/gltf/material.rs",
            "use super::super::super::render::trace;"
        ),
        1
    );
    assert_eq!(v("geom/optics.rs", "use crate::render::rays::RayBatch;"), 1);
    assert_eq!(v("material/texture.rs", "use crate::scene::Scene;"), 1);
    assert_eq!(
        v("systems/accel.rs", "use crate::render::trace::intersect;"),
        1
    );
    // Allowed: render data from systems, the film from image_io, leaves
    // and a module's own relatives from anywhere, comments.
    assert_eq!(
        v(
            "systems/accel.rs",
            "use crate::render::scene::{Blas, RenderScene};"
        ),
        0
    );
    assert_eq!(v("image_io/mod.rs", "use crate::render::film::Film;"), 0);
    assert_eq!(v("render/waves.rs", "use super::scene::RenderScene;"), 0);
    assert_eq!(
        v(
            "render/shade.rs",
            "use crate::{geom::float, material::Material};"
        ),
        0
    );
    assert_eq!(
        v("scene/gltf/mesh.rs", "use super::super::components::Name;"),
        0
    );
    assert_eq!(v("render/shade.rs", "// no crate::scene here"), 0);
    assert_eq!(v("lib.rs", "use crate::scene::Scene;"), 0);
}

#[test]
fn no_module_imports_against_the_layering() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    files.sort();
    assert!(files.len() > 30, "found only {} source files", files.len());
    let mut found = Vec::new();
    for file in &files {
        let rel = file.strip_prefix(&src).unwrap();
        let text = std::fs::read_to_string(file).unwrap();
        found.extend(violations(rel, &text));
    }
    assert!(found.is_empty(), "forbidden imports:\n{}", found.join("\n"));
}
