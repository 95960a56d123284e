//! Docs that stay true (issue 22): every repository path ARCHITECTURE.md and
//! BENCHMARKS.md name in backticks or links exists. A token counts as a path
//! when it ends in a file extension or a `/`, or starts with a top-level entry of
//! the repository; a bare or partial name (`waiting.rs`, `transport/fixed.rs`)
//! must be the end of some file's path. Service names (`vctp/…`) and flags are
//! not paths.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Every file and directory under the repository (not target/ or .git/), as
/// slash-separated paths relative to the root.
fn tree(dir: &Path, rel: &str, out: &mut Vec<String>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        if rel.is_empty() && (name == "target" || name == ".git") {
            continue;
        }
        let path = if rel.is_empty() {
            name.clone()
        } else {
            format!("{rel}/{name}")
        };
        if e.file_type().unwrap().is_dir() {
            out.push(format!("{path}/"));
            tree(&e.path(), &path, out);
        } else {
            out.push(path);
        }
    }
}

/// The path-like tokens of a Markdown text: backticked words and link targets.
fn tokens(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for (k, part) in text.split('`').enumerate() {
        if k % 2 == 1 {
            if let Some(first) = part.split_whitespace().next() {
                out.push(first.to_string());
            }
        }
    }
    for part in text.split("](").skip(1) {
        if let Some(target) = part.split(')').next() {
            out.push(target.split('#').next().unwrap_or("").to_string());
        }
    }
    out
}

fn looks_like_path(t: &str, top: &[String]) -> bool {
    if t.is_empty() || t.starts_with('-') || t.starts_with("http") || t.starts_with("vctp/") {
        return false;
    }
    if t.contains(['*', '{', '<', ':', '=', '…']) {
        return false;
    }
    let has_ext = Path::new(t.trim_end_matches('/'))
        .extension()
        .is_some_and(|e| {
            ["rs", "md", "toml", "py", "yaml", "json", "png", "csv", "sh"]
                .contains(&e.to_str().unwrap_or(""))
        });
    let first = t.split('/').next().unwrap_or("");
    has_ext
        || top
            .iter()
            .any(|d| d.trim_end_matches('/') == first && t.contains('/'))
}

#[test]
fn every_path_the_architecture_and_benchmark_docs_name_exists() {
    let root = root();
    let mut all = Vec::new();
    tree(&root, "", &mut all);
    let top: Vec<String> = all
        .iter()
        .filter(|p| !p.trim_end_matches('/').contains('/'))
        .cloned()
        .collect();
    let mut missing = Vec::new();
    let mut checked = 0;
    for doc in ["ARCHITECTURE.md", "BENCHMARKS.md"] {
        let text = std::fs::read_to_string(root.join(doc)).unwrap();
        for t in tokens(&text) {
            let t = t.trim_start_matches("./").to_string();
            if !looks_like_path(&t, &top) {
                continue;
            }
            checked += 1;
            let full = all
                .iter()
                .any(|p| *p == t || p.trim_end_matches('/') == t.trim_end_matches('/'));
            let suffix = all.iter().any(|p| {
                p.trim_end_matches('/')
                    .ends_with(&format!("/{}", t.trim_end_matches('/')))
            });
            if !(full || suffix) {
                missing.push(format!("{doc}: {t}"));
            }
        }
    }
    println!("{checked} paths checked");
    assert!(checked > 30, "the path test found only {checked} paths");
    assert!(missing.is_empty(), "named but missing: {missing:#?}");
}
