//! The output policy (`src/io/write.rs`) from the command line: a regular file is replaced
//! atomically, a symlink is followed, a device or FIFO is written in place and never renamed
//! over, a directory is refused before any work, a full disk or a file-size limit gives one line
//! and leaves the old output intact, and no temporary file is ever left behind.
//!
//! Every special file is made inside a scratch directory, never on a system path.

use assert_cmd::Command;
use std::os::unix::fs::FileTypeExt;
use std::path::Path;
use std::process::Command as Sh;

/// A small `bound` run (the reproduction).
const BOUND: &[&str] = &[
    "bound",
    "--r-hat",
    "1",
    "--gamma",
    "0.9",
    "--actions",
    "3",
    "--k-states",
    "10",
    "--horizon",
    "4",
];

fn bin() -> Command {
    Command::cargo_bin("rademacher").unwrap()
}

/// Files in `dir` whose name marks them as the writer's temporaries.
fn temporaries(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp"))
        .collect()
}

/// One line on stderr, a failing exit, no panic.
fn one_line_failure(out: &std::process::Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "should fail: {err}");
    assert_ne!(out.status.code(), Some(101), "panicked: {err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    err
}

#[test]
fn a_regular_file_is_replaced_and_a_symlink_stays_a_link() {
    let dir = tempfile::tempdir().unwrap();
    let real = dir.path().join("real.json");
    let link = dir.path().join("link.json");
    std::fs::write(&real, "old").unwrap();
    std::os::unix::fs::symlink("real.json", &link).unwrap();
    bin()
        .args(["instance", "--out"])
        .arg(&link)
        .assert()
        .success();
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    let text = std::fs::read_to_string(&real).unwrap();
    assert!(text.contains("\"objects\": 4"), "{text}");
    // A dangling link: its target is created, the link kept.
    let dangling = dir.path().join("dangling.json");
    std::os::unix::fs::symlink("made.json", &dangling).unwrap();
    bin()
        .args(["instance", "--out"])
        .arg(&dangling)
        .assert()
        .success();
    assert!(dir.path().join("made.json").is_file());
    assert!(std::fs::symlink_metadata(&dangling)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(temporaries(dir.path()).is_empty());
}

#[test]
fn a_fifo_is_written_in_place() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe");
    assert!(Sh::new("mkfifo").arg(&fifo).status().unwrap().success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
    };
    let out = bin()
        .args(["instance", "--out"])
        .arg(&fifo)
        .output()
        .unwrap();
    // Checked before joining the reader: had the writer renamed a file over the FIFO, the
    // reader would wait on the old one for ever.
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    if !out.status.success() {
        // Unblock the reader (a non-blocking open fails harmlessly if it is gone), then fail.
        use std::os::unix::fs::OpenOptionsExt;
        let _ = std::fs::OpenOptions::new()
            .write(true)
            .custom_flags(libc::O_NONBLOCK)
            .open(&fifo);
        panic!("{}", String::from_utf8_lossy(&out.stderr));
    }
    let text = reader.join().unwrap();
    assert!(text.contains("\"locations\": 10"), "{text}");
    assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    assert!(temporaries(dir.path()).is_empty());
}

#[test]
fn a_character_device_stays_a_device() {
    let dir = tempfile::tempdir().unwrap();
    let null = dir.path().join("null");
    let full = dir.path().join("full");
    // The kernel's null (1, 3) and full (1, 7) devices, made in the scratch directory.
    let made = Sh::new("mknod").arg(&null).args(["c", "1", "3"]).status();
    if !made.is_ok_and(|s| s.success()) {
        eprintln!("skipped: mknod is not permitted here (CI runs as root, where it is)");
        return;
    }
    assert!(Sh::new("mknod")
        .arg(&full)
        .args(["c", "1", "7"])
        .status()
        .unwrap()
        .success());
    bin()
        .args(["instance", "--out"])
        .arg(&null)
        .assert()
        .success();
    assert!(std::fs::metadata(&null)
        .unwrap()
        .file_type()
        .is_char_device());
    let out = bin()
        .args(["instance", "--out"])
        .arg(&full)
        .output()
        .unwrap();
    let err = one_line_failure(&out);
    assert!(err.contains("No space left"), "{err}");
    assert!(std::fs::metadata(&full)
        .unwrap()
        .file_type()
        .is_char_device());
    // --json of a run, too.
    bin()
        .args(BOUND)
        .args(["--r-max", "10", "--json"])
        .arg(&null)
        .assert()
        .success();
    assert!(std::fs::metadata(&null)
        .unwrap()
        .file_type()
        .is_char_device());
    assert!(temporaries(dir.path()).is_empty());
}

#[test]
fn a_directory_or_trailing_slash_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    for target in [sub.display().to_string(), format!("{}/new/", sub.display())] {
        let out = bin()
            .args([
                "plan",
                "--domain",
                "tiger",
                "--planner",
                "pomcp",
                "--trials",
                "2",
                "--sims",
                "50",
                "--json",
            ])
            .arg(&target)
            .output()
            .unwrap();
        let err = one_line_failure(&out);
        assert!(err.contains("directory"), "{err}");
    }
    assert!(temporaries(&sub).is_empty());
    assert!(temporaries(dir.path()).is_empty());
    assert!(!sub.join("new").exists());
}

#[test]
fn a_read_only_folder_fails_in_one_line_or_succeeds() {
    let dir = tempfile::tempdir().unwrap();
    let ro = dir.path().join("ro");
    std::fs::create_dir(&ro).unwrap();
    Sh::new("chmod").arg("555").arg(&ro).status().unwrap();
    let out = bin()
        .args(["instance", "--out"])
        .arg(ro.join("x.json"))
        .output()
        .unwrap();
    // Root writes a mode-555 folder anyway; any other user gets one line.
    if !out.status.success() {
        let err = one_line_failure(&out);
        assert!(err.contains("ermission"), "{err}");
    }
    Sh::new("chmod").arg("755").arg(&ro).status().unwrap();
    assert!(temporaries(&ro).is_empty());
}

#[test]
fn a_file_size_limit_gives_one_line_and_keeps_the_old_output() {
    let dir = tempfile::tempdir().unwrap();
    let keep = dir.path().join("keep.json");
    std::fs::write(&keep, "good\n").unwrap();
    let bin = assert_cmd::cargo::cargo_bin("rademacher");
    let out = Sh::new("bash")
        .arg("-c")
        .arg(format!(
            "ulimit -f 1; exec '{}' instance --out '{}'",
            bin.display(),
            keep.display()
        ))
        .output()
        .unwrap();
    let err = one_line_failure(&out);
    assert_eq!(out.status.code(), Some(1), "killed by SIGXFSZ? {err}");
    assert!(err.contains("too large"), "{err}");
    assert!(err.contains("keep.json"), "{err}");
    assert_eq!(std::fs::read_to_string(&keep).unwrap(), "good\n");
    assert!(temporaries(dir.path()).is_empty());
}

#[test]
fn a_full_disk_gives_one_line_and_keeps_the_old_output() {
    let dir = tempfile::tempdir().unwrap();
    let mnt = dir.path().join("mnt");
    std::fs::create_dir(&mnt).unwrap();
    let mounted = Sh::new("mount")
        .args(["-t", "tmpfs", "-o", "size=8k", "tmpfs"])
        .arg(&mnt)
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("skipped: cannot mount a tiny tmpfs here (CI runs as root, where it can)");
        return;
    }
    let keep = mnt.join("keep.json");
    std::fs::write(&keep, "good\n").unwrap();
    // Fill what is left.
    let _ = std::fs::write(mnt.join("fill"), vec![0u8; 8192]);
    let out = bin()
        .args(["instance", "--out"])
        .arg(&keep)
        .output()
        .unwrap();
    let result = std::panic::catch_unwind(|| {
        let err = one_line_failure(&out);
        assert!(err.contains("No space left"), "{err}");
        assert_eq!(std::fs::read_to_string(&keep).unwrap(), "good\n");
        assert!(temporaries(&mnt).is_empty());
    });
    Sh::new("umount").arg(&mnt).status().unwrap();
    result.unwrap();
}

#[test]
fn a_leftover_temporary_of_a_killed_run_is_removed_by_the_next_write() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r.json");
    // No process has PID 4194304: it is above Linux's pid_max ceiling.
    std::fs::write(dir.path().join(".r.json.tmp4194304"), "torn").unwrap();
    bin()
        .args(["instance", "--out"])
        .arg(&out)
        .assert()
        .success();
    assert!(temporaries(dir.path()).is_empty());
}

#[test]
fn stdout_carries_the_same_finiteness_check_as_a_file() {
    for target in ["-", "FILE"] {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("b.json");
        let t = if target == "-" {
            "-".to_string()
        } else {
            file.display().to_string()
        };
        let out = bin()
            .args(BOUND)
            .args(["--r-max", "1e308", "--json", &t])
            .output()
            .unwrap();
        let err = one_line_failure(&out);
        assert!(err.contains("non-finite"), "{err}");
        assert!(!String::from_utf8_lossy(&out.stdout).contains("null"));
        assert!(!file.exists());
    }
}
