//! Every relative link in the README and in the book (`docs/src/`) resolves to a file of the
//! repository, and every chapter the book's summary names exists.

use std::path::{Path, PathBuf};

/// The relative link targets of a Markdown text, outside code blocks and code spans: the
/// `(...)` after `](`, without any `#anchor`.
fn links(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut in_code = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_code = !in_code;
            continue;
        }
        if in_code {
            continue;
        }
        // Drop inline code spans, whose brackets are not links.
        let mut plain = String::new();
        for (i, part) in line.split('`').enumerate() {
            if i % 2 == 0 {
                plain.push_str(part);
            }
        }
        let mut rest = plain.as_str();
        while let Some(i) = rest.find("](") {
            rest = &rest[i + 2..];
            let end = rest.find(')').unwrap_or(rest.len());
            let target = rest[..end].trim();
            rest = &rest[end..];
            if target.is_empty()
                || target.starts_with('#')
                || target.contains("://")
                || target.starts_with("mailto:")
            {
                continue;
            }
            let path = target.split('#').next().unwrap_or(target);
            out.push(path.to_string());
        }
    }
    out
}

fn markdown_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            markdown_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "md") {
            out.push(p);
        }
    }
}

/// Broken links of the given files: `file: target`.
fn broken(files: &[PathBuf]) -> Vec<String> {
    let mut bad = Vec::new();
    for f in files {
        let text = std::fs::read_to_string(f).unwrap();
        let dir = f.parent().unwrap();
        for target in links(&text) {
            if !dir.join(&target).exists() {
                bad.push(format!("{}: {target}", f.display()));
            }
        }
    }
    bad
}

#[test]
fn every_relative_link_resolves() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("README.md"), root.join("analysis/REPORT.md")];
    markdown_files(&root.join("docs/src"), &mut files);
    assert!(files.len() > 10, "{} Markdown files", files.len());
    let bad = broken(&files);
    assert!(
        bad.is_empty(),
        "{} broken links:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

#[test]
fn the_checker_finds_a_broken_link() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("a.md");
    std::fs::write(
        &f,
        "[ok](a.md) [web](https://example.org) `[x](nope.md)`\n```\n[y](nope.md)\n```\n[bad](missing.md#x)\n",
    )
    .unwrap();
    assert_eq!(
        broken(std::slice::from_ref(&f)),
        vec![format!("{}: missing.md", f.display())]
    );
}

#[test]
fn the_readme_fits_on_a_few_screens() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let n = std::fs::read_to_string(root.join("README.md"))
        .unwrap()
        .lines()
        .count();
    assert!(
        n <= 300,
        "README.md has {n} lines; move detail into the book (docs/)"
    );
}
