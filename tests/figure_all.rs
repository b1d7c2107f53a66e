//! `figure all` (issue 23, item 6): after the seven short figures it redraws every long figure
//! from the committed point records, runs no sweep, and the summaries and tables it writes are
//! byte for byte the committed ones.

use assert_cmd::Command;
use std::collections::BTreeMap;
use std::path::Path;

/// Every file under `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let key = p.strip_prefix(dir).unwrap().display().to_string();
                out.insert(key, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &dest);
        } else {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

#[test]
fn figure_all_redraws_the_long_figures_from_their_records() {
    let dir = tempfile::tempdir().unwrap();
    let (analysis, figures) = (dir.path().join("analysis"), dir.path().join("figures"));
    copy_dir(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("analysis")
            .as_path(),
        &analysis,
    );
    let before = snapshot(&analysis);
    let out = Command::cargo_bin("rademacher")
        .unwrap()
        .args(["figure", "all", "--quiet", "--analysis"])
        .arg(&analysis)
        .arg("--figures")
        .arg(&figures)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    for name in rademacher::figures::names(|f| f.long()) {
        let line = err
            .lines()
            .find(|l| l.starts_with(&format!("{name}: ")))
            .unwrap_or_else(|| panic!("no line for {name}: {err}"));
        assert!(
            line.contains("redrawn from its records")
                && line.contains(&format!("rademacher figure {name}")),
            "{line}"
        );
        assert!(figures.join(format!("{name}.png")).is_file(), "{name}");
    }
    // Nothing ran, nothing was added, and every summary and table is the committed one.
    let after = snapshot(&analysis);
    assert_eq!(
        before.keys().collect::<Vec<_>>(),
        after.keys().collect::<Vec<_>>()
    );
    for (k, v) in &before {
        assert!(
            after[k] == *v,
            "{k} differs from the committed file after figure all"
        );
    }
}
