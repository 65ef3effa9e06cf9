//! The layers of the house, checked: no module of `atoll::method` (pure computation) names the
//! I/O layer, the pipelines, the model runtime, the file system or a process. One crate cannot
//! make the compiler refuse such a `use`, so this test reads the sources; test files
//! (`tests.rs`, `*_tests.rs`) may write what they look at.

mod common;

use common::repo_root;
use std::path::Path;

/// What a method module must not name.
const FORBIDDEN: [&str; 8] = [
    "crate::io",
    "crate::pipeline",
    "crate::infer",
    "crate::cli",
    "std::fs",
    "std::process",
    "ort::",
    "indicatif",
];

/// Named on purpose, with the reason.
const ALLOWED: [(&str, &str, &str); 1] = [(
    "src/method/prompt/family.rs",
    "crate::infer::TensorInfo",
    "a graph's input and output names and shapes, plain data the family is told from",
)];

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The forbidden names on code lines of `text` (comments and doc comments left out), with
/// their line numbers.
fn violations(file: &str, text: &str) -> Vec<String> {
    let mut found = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let code = line.trim_start();
        if code.starts_with("//") {
            continue;
        }
        let code = code.split("//").next().unwrap_or("");
        for name in FORBIDDEN {
            let allowed = ALLOWED
                .iter()
                .any(|(f, what, _)| *f == file && what.starts_with(name) && code.contains(what));
            if names(code, name) && !allowed {
                found.push(format!("{file}:{}: names {name}: {}", i + 1, line.trim()));
            }
        }
    }
    found
}

/// Whether `code` names `name` as a path of its own (not `SmoothReport::` for `ort::`).
fn names(code: &str, name: &str) -> bool {
    code.match_indices(name).any(|(at, _)| {
        !code[..at]
            .chars()
            .next_back()
            .is_some_and(|c| c.is_alphanumeric() || c == '_')
    })
}

#[test]
fn method_modules_do_no_io() {
    let root = repo_root();
    let mut files = Vec::new();
    rust_files(&root.join("src/method"), &mut files);
    assert!(files.len() > 50, "the method layer is where it should be");
    let mut all = Vec::new();
    for path in files {
        let name = path.file_name().unwrap().to_string_lossy();
        if name == "tests.rs" || name.ends_with("_tests.rs") {
            continue;
        }
        let rel = path
            .strip_prefix(&root)
            .unwrap()
            .to_string_lossy()
            .into_owned();
        all.extend(violations(&rel, &std::fs::read_to_string(&path).unwrap()));
    }
    assert!(
        all.is_empty(),
        "pure modules doing I/O:\n{}",
        all.join("\n")
    );
}

#[test]
fn the_check_finds_what_it_looks_for() {
    let text =
        "//! reads [`crate::io::ges`]\nuse crate::io::ges::Tracking;\nlet x = 1; // std::fs\n";
    assert_eq!(violations("src/method/x.rs", text).len(), 1);
    let allowed = "use crate::infer::TensorInfo;\n";
    assert!(violations("src/method/prompt/family.rs", allowed).is_empty());
    assert_eq!(violations("src/method/vote.rs", allowed).len(), 1);
    assert!(violations("src/method/x.rs", "SmoothReport::default();").is_empty());
}
