//! # The output policy
//!
//! Every file the crate writes (`--json`, `--out`, `--figures`, `--export-samples`, the
//! figures' records and tables) goes through this module, under one policy:
//!
//! | the path names | what happens |
//! | --- | --- |
//! | `-` | standard output, after the same checks as a file |
//! | nothing yet, or a regular file | written to a temporary file in the same folder, synced, then renamed over it: a reader never sees a half-written file and a failure leaves the old file as it was |
//! | a symlink | followed (a chain too, up to 40 links); its final target is written as above, in the target's folder, so the link stays a link |
//! | a character or block device, a FIFO or a socket (`/dev/null`, `/dev/stdout`, a named pipe) | opened and written in place; never renamed over, never created; a run writes it once, its final record, and no snapshots |
//! | a directory, or a path ending in `/` | refused before any work |
//!
//! Every error path removes its temporary file (a guard does it on drop). A temporary file
//! left by a process that was killed (`.NAME.tmpPID...`, where no process `PID` runs) is
//! removed by the next run that writes the same output. A full disk, or a file-size limit
//! (`ulimit -f`: the CLI ignores `SIGXFSZ`, so the write fails with an error instead of
//! killing the process), gives one line and leaves the old output intact.
//!
//! [`check_output`] runs these checks without writing, so a command can refuse a bad output
//! path before it starts hours of work.
//!
//! ## References
//! - POSIX `rename(2)`: atomic replacement of a directory entry within one file system.

use crate::error::{Error, Result};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Where an output goes, once its path is resolved.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Destination {
    /// `-`: standard output.
    Stdout,
    /// A regular file (or a new one) at this path, replaced atomically by rename. For a
    /// symlink, this is the link's final target.
    File(PathBuf),
    /// A device, FIFO or socket, written in place.
    InPlace(PathBuf),
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |cause| Error::Io {
        path: path.display().to_string(),
        cause,
    }
}

/// Resolve `path` under the output policy, without writing anything.
pub fn destination(path: &Path) -> Result<Destination> {
    if path.as_os_str() == "-" {
        return Ok(Destination::Stdout);
    }
    let text = path.to_string_lossy();
    if text.is_empty() {
        return Err(Error::invalid(
            "output path",
            "is empty: allowed a file path or -",
        ));
    }
    if text.ends_with('/') || path.file_name().is_none() {
        return Err(Error::invalid(
            format!("output {}", path.display()),
            "names a directory: allowed a file path (or - for standard output)",
        ));
    }
    let target = follow_links(path)?;
    match std::fs::metadata(&target) {
        Ok(m) if m.is_dir() => Err(Error::invalid(
            format!("output {}", path.display()),
            "is a directory: allowed a file path (or - for standard output)",
        )),
        Ok(m) if m.is_file() => Ok(Destination::File(target)),
        Ok(_) => Ok(Destination::InPlace(target)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(Destination::File(target)),
        Err(e) => Err(io_err(path)(e)),
    }
}

/// The path a chain of symlinks ends at (the path itself when it is no link).
fn follow_links(path: &Path) -> Result<PathBuf> {
    let mut p = path.to_path_buf();
    for _ in 0..40 {
        match std::fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let link = std::fs::read_link(&p).map_err(io_err(&p))?;
                p = if link.is_absolute() {
                    link
                } else {
                    p.parent().unwrap_or(Path::new(".")).join(link)
                };
            }
            _ => return Ok(p),
        }
    }
    Err(Error::invalid(
        format!("output {}", path.display()),
        "is a chain of more than 40 symlinks (a loop?)",
    ))
}

/// The folder a file destination's temporary file goes in.
fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// Check that `path` can take an output: it resolves under the policy, and for a file, the
/// nearest existing folder on its way is a folder this process can create files in. Writes
/// nothing (a probe file is created and removed at once).
pub fn check_output(path: &Path) -> Result<()> {
    if let Destination::File(target) = destination(path)? {
        let mut dir = folder_of(&target);
        while !dir.exists() {
            match dir.parent() {
                Some(p) if !p.as_os_str().is_empty() => dir = p.to_path_buf(),
                _ => {
                    dir = PathBuf::from(".");
                    break;
                }
            }
        }
        if !dir.is_dir() {
            return Err(Error::invalid(
                format!("output {}", path.display()),
                format!("its folder {} is not a directory", dir.display()),
            ));
        }
        let probe = dir.join(format!(".rademacher-probe.tmp{}", std::process::id()));
        File::create(&probe).map_err(io_err(path))?;
        let _ = std::fs::remove_file(&probe);
    }
    Ok(())
}

/// A temporary file that becomes the output on [`Staged::commit`], and is removed if it never
/// does (on any error, or a panic, the guard's drop removes it).
#[derive(Debug)]
pub struct Staged {
    /// The path the user named, for error messages.
    named: PathBuf,
    tmp: PathBuf,
    dest: Destination,
    committed: bool,
}

static COUNTER: AtomicU64 = AtomicU64::new(0);

impl Staged {
    /// Stage an output for `path`. The temporary file keeps `path`'s extension, so a writer
    /// that picks its format by extension (plotters' PNG encoder) works on it.
    pub fn new(path: &Path) -> Result<Self> {
        let dest = destination(path)?;
        let (dir, name) = match &dest {
            Destination::File(p) => {
                let dir = folder_of(p);
                std::fs::create_dir_all(&dir).map_err(io_err(&dir))?;
                let name = p
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "out".into());
                remove_stale(&dir, &name);
                (dir, name)
            }
            Destination::InPlace(_) | Destination::Stdout => {
                (std::env::temp_dir(), "rademacher-out".to_string())
            }
        };
        let ext = path
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default();
        let tmp = dir.join(format!(
            ".{name}.tmp{}-{}{ext}",
            std::process::id(),
            COUNTER.fetch_add(1, Ordering::Relaxed)
        ));
        Ok(Self {
            named: path.to_path_buf(),
            tmp,
            dest,
            committed: false,
        })
    }

    /// The temporary file to write into.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Write `bytes` into the temporary file (creating it), synced to disk when `durable`.
    pub fn write(&self, bytes: &[u8], durable: bool) -> Result<()> {
        let named = self.named.as_path();
        let mut f = File::create(&self.tmp).map_err(io_err(named))?;
        write_through(&mut f, bytes, named)?;
        if durable {
            f.sync_all().map_err(io_err(named))?;
        }
        Ok(())
    }

    /// Put the temporary file's content in place: rename it over a file destination, or copy it
    /// into a device, FIFO or standard output.
    pub fn commit(mut self) -> Result<()> {
        match &self.dest {
            Destination::File(p) => std::fs::rename(&self.tmp, p).map_err(io_err(p))?,
            Destination::InPlace(p) => {
                let bytes = std::fs::read(&self.tmp).map_err(io_err(&self.tmp))?;
                let mut f = OpenOptions::new().write(true).open(p).map_err(io_err(p))?;
                write_through(&mut f, &bytes, p)?;
            }
            Destination::Stdout => {
                let bytes = std::fs::read(&self.tmp).map_err(io_err(&self.tmp))?;
                let mut out = std::io::stdout().lock();
                write_through(&mut out, &bytes, Path::new("standard output"))?;
                out.flush().map_err(io_err(Path::new("standard output")))?;
            }
        }
        let _ = std::fs::remove_file(&self.tmp);
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// `write_all`, naming the path in its error.
fn write_through<W: Write + ?Sized>(w: &mut W, bytes: &[u8], path: &Path) -> Result<()> {
    w.write_all(bytes).map_err(io_err(path))
}

thread_local! {
    /// Where [`captured`] collects what this thread writes to standard output.
    static CAPTURE: std::cell::RefCell<Option<Vec<u8>>> = const { std::cell::RefCell::new(None) };
}

/// Whether standard output is being captured on this thread; if so, `bytes` are kept.
fn capturing(bytes: &[u8]) -> bool {
    CAPTURE.with(|c| match c.borrow_mut().as_mut() {
        Some(buf) => {
            buf.extend_from_slice(bytes);
            true
        }
        None => false,
    })
}

/// Run `f` with what it writes to standard output through [`write_bytes`] (a record with
/// `--json -`) kept in memory instead, and return it with `f`'s result: how the Python
/// package gets the CLI's records without a file.
pub fn captured<T>(f: impl FnOnce() -> T) -> (T, Vec<u8>) {
    let before = CAPTURE.with(|c| c.borrow_mut().replace(Vec::new()));
    let out = f();
    let got = CAPTURE.with(|c| std::mem::replace(&mut *c.borrow_mut(), before));
    (out, got.unwrap_or_default())
}

/// Write `bytes` to `path` under the output policy. A device or standard output takes the
/// bytes directly, with no temporary file.
pub fn write_bytes(path: &Path, bytes: &[u8], durable: bool) -> Result<()> {
    match destination(path)? {
        Destination::Stdout if capturing(bytes) => Ok(()),
        Destination::Stdout => {
            let mut out = std::io::stdout().lock();
            write_through(&mut out, bytes, Path::new("standard output"))?;
            out.flush().map_err(io_err(Path::new("standard output")))
        }
        Destination::InPlace(p) => {
            let mut f = OpenOptions::new()
                .write(true)
                .open(&p)
                .map_err(io_err(&p))?;
            write_through(&mut f, bytes, &p)
        }
        Destination::File(_) => {
            let staged = Staged::new(path)?;
            staged.write(bytes, durable)?;
            staged.commit()
        }
    }
}

/// Stage several outputs, let `fill` write each temporary file, and commit them only when all
/// were written: a failure anywhere leaves every old output as it was (the figures' PNG and
/// SVG are replaced together or not at all).
pub fn write_together(paths: &[PathBuf], fill: impl FnOnce(&[&Path]) -> Result<()>) -> Result<()> {
    let staged: Vec<Staged> = paths
        .iter()
        .map(|p| Staged::new(p))
        .collect::<Result<_>>()?;
    let tmps: Vec<&Path> = staged.iter().map(Staged::path).collect();
    fill(&tmps)?;
    for s in &staged {
        if let Ok(f) = File::open(s.path()) {
            f.sync_all().map_err(io_err(&s.named))?;
        }
    }
    for s in staged {
        s.commit()?;
    }
    Ok(())
}

/// Remove `.NAME.tmpPID...` files in `dir` whose process `PID` no longer runs: the leftovers of
/// a killed writer. A live process's temporary file (a second writer of the same output) is
/// kept. Only where `/proc` shows the running processes (Linux); elsewhere nothing is removed.
fn remove_stale(dir: &Path, name: &str) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let prefix = format!(".{name}.tmp");
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let file = entry.file_name();
        let file = file.to_string_lossy();
        let Some(rest) = file.strip_prefix(&prefix) else {
            continue;
        };
        let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
        let Ok(pid) = digits.parse::<u32>() else {
            continue;
        };
        if pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failing_fill_keeps_the_old_files_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let a = dir.path().join("f.png");
        let b = dir.path().join("f.svg");
        std::fs::write(&a, b"old a").unwrap();
        std::fs::write(&b, b"old b").unwrap();
        let err = write_together(&[a.clone(), b.clone()], |tmps| {
            std::fs::write(tmps[0], b"new a").unwrap();
            Err(Error::invalid("figure", "drawing failed"))
        })
        .unwrap_err();
        assert!(err.to_string().contains("drawing failed"));
        assert_eq!(std::fs::read(&a).unwrap(), b"old a");
        assert_eq!(std::fs::read(&b).unwrap(), b"old b");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn a_stale_temporary_of_a_dead_process_is_removed_and_a_live_one_kept() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("r.json");
        // PID 4194304 is above Linux's pid_max ceiling, so no process has it.
        let dead = dir.path().join(".r.json.tmp4194304");
        let live = dir
            .path()
            .join(format!(".r.json.tmp{}-99", std::process::id()));
        std::fs::write(&dead, b"x").unwrap();
        std::fs::write(&live, b"x").unwrap();
        write_bytes(&out, b"{}", true).unwrap();
        if Path::new("/proc/self").exists() {
            assert!(!dead.exists());
        }
        assert!(live.exists());
        assert_eq!(std::fs::read(&out).unwrap(), b"{}");
    }

    #[test]
    fn directories_and_trailing_slashes_are_refused_up_front() {
        let dir = tempfile::tempdir().unwrap();
        for p in [dir.path().to_path_buf(), dir.path().join("sub/")] {
            let e = check_output(&p).unwrap_err().to_string();
            assert!(e.contains("directory"), "{e}");
        }
        assert!(check_output(&dir.path().join("a/b/c.json")).is_ok());
        assert!(
            !dir.path().join("a").exists(),
            "the check creates no folder"
        );
    }
}
