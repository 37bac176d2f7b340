//! Outputs never destroy inputs (DESIGN 5): the files a run will write (the `.rrd` recording,
//! the CSV snapshots, a fallback recording) are checked before anything runs. An output that is
//! a scene file of the run, another output of the same run, or a directory is refused, and so is
//! one that cannot be written; nothing is created or truncated by the check.
//!
//! "The same file" is decided on the file itself where it exists (same device and inode on Unix,
//! so a symlink or a hard link to the scene file is caught), and on the canonical path of its
//! directory plus its name where it does not yet exist.

use std::fs::{File, OpenOptions};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// One file a run will write: the flag that asked for it (for messages) and its path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Output {
    /// How the user named it: `--snapshot`, `--save`, or a sentence for an implicit file.
    pub flag: String,
    /// The path.
    pub path: PathBuf,
}

impl Output {
    /// The output `path` asked for by `flag`.
    pub fn new(flag: impl Into<String>, path: impl Into<PathBuf>) -> Self {
        Output { flag: flag.into(), path: path.into() }
    }
}

/// The identity of a file for comparisons: device and inode where it exists, else its resolved path.
#[derive(Debug, PartialEq, Eq)]
enum Identity {
    #[cfg(unix)]
    Inode(u64, u64),
    Path(PathBuf),
}

fn identity(path: &Path) -> Identity {
    #[cfg(unix)]
    if let Ok(m) = std::fs::metadata(path) {
        use std::os::unix::fs::MetadataExt as _;
        return Identity::Inode(m.dev(), m.ino());
    }
    Identity::Path(resolved(path))
}

/// `path` with symlinks and `..` resolved as far as it exists: the canonical file if it exists,
/// else the canonical directory joined with the name, else the path made absolute.
pub fn resolved(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    let dir = parent(path);
    match (dir.canonicalize(), path.file_name()) {
        (Ok(d), Some(name)) => d.join(name),
        _ => std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()),
    }
}

/// The directory a file `path` is in ("." for a bare name).
fn parent(path: &Path) -> &Path {
    path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// Whether `a` and `b` name the same file (through symlinks and hard links).
pub fn same_file(a: &Path, b: &Path) -> bool {
    identity(a) == identity(b)
}

/// Checks that `path` could be written without writing it: an existing file is opened for
/// appending (never truncated), a new one is tried as a probe file beside it that is removed at
/// once. The error is the operating system's reason.
pub fn probe_writable(path: &Path) -> std::io::Result<()> {
    if path.exists() {
        return OpenOptions::new().append(true).open(path).map(drop);
    }
    let dir = parent(path);
    let probe = dir.join(format!(".blastwave-probe-{}", std::process::id()));
    File::create(&probe)?;
    std::fs::remove_file(&probe)
}

/// Refuses (with [`Error::Input`], exit 2) any of `outputs` that is a directory, is one of the
/// `inputs` (the scene files the run reads), is the same file as an earlier output, or cannot be
/// written. Creates and truncates nothing.
pub fn check(inputs: &[PathBuf], outputs: &[Output]) -> Result<()> {
    for (k, out) in outputs.iter().enumerate() {
        let bad = |why: String| Error::input(format!("{} {}: {why}", out.flag, out.path.display()));
        if out.path.is_dir() {
            return Err(bad("is a directory (give a file name)".into()));
        }
        if let Some(input) = inputs.iter().find(|i| same_file(i, &out.path)) {
            return Err(bad(format!("is the scene file {}; refusing to overwrite an input", input.display())));
        }
        if let Some(other) = outputs[..k].iter().find(|o| same_file(&o.path, &out.path)) {
            return Err(bad(format!(
                "is also the file of {} {}; give each output its own file",
                other.flag,
                other.path.display()
            )));
        }
        probe_writable(&out.path).map_err(|e| bad(format!("cannot write: {e}")))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("bw-outputs-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("scratch");
        dir
    }

    fn refused(inputs: &[PathBuf], outputs: &[Output], needle: &str) {
        match check(inputs, outputs) {
            Err(Error::Input(msg)) => assert!(msg.contains(needle), "{msg}"),
            other => panic!("expected a refusal naming {needle:?}, got {other:?}"),
        }
    }

    #[test]
    fn an_input_another_output_or_a_directory_is_refused() {
        let dir = scratch("refuse");
        let scene = dir.join("mine.toml");
        std::fs::write(&scene, "name = 'x'\n").expect("write");
        // the scene file itself, by another spelling of its path
        let other_spelling = dir.join(".").join("mine.toml");
        refused(std::slice::from_ref(&scene), &[Output::new("--snapshot", other_spelling)], "is the scene file");
        // the same output twice, one not yet existing
        let out = dir.join("same.out");
        refused(&[], &[Output::new("--save", &out), Output::new("--snapshot", &out)], "--save");
        refused(&[], &[Output::new("--snapshot", &dir)], "is a directory");
        // distinct outputs are fine, and the check created nothing
        check(
            std::slice::from_ref(&scene),
            &[Output::new("--save", dir.join("a.rrd")), Output::new("--snapshot", &out)],
        )
        .expect("distinct outputs");
        assert!(!out.exists() && !dir.join("a.rrd").exists());
        assert_eq!(std::fs::read_to_string(&scene).expect("read"), "name = 'x'\n");
        std::fs::remove_dir_all(dir).ok();
    }

    #[cfg(unix)]
    #[test]
    fn a_symlink_or_hard_link_to_the_scene_is_the_scene() {
        let dir = scratch("links");
        let scene = dir.join("mine.toml");
        std::fs::write(&scene, "x").expect("write");
        let soft = dir.join("soft.csv");
        let hard = dir.join("hard.csv");
        std::os::unix::fs::symlink(&scene, &soft).expect("symlink");
        std::fs::hard_link(&scene, &hard).expect("hard link");
        refused(std::slice::from_ref(&scene), &[Output::new("--snapshot", &soft)], "is the scene file");
        refused(std::slice::from_ref(&scene), &[Output::new("--save", &hard)], "is the scene file");
        // the scene given through the link, the output by its real name
        refused(std::slice::from_ref(&soft), &[Output::new("--save", &scene)], "is the scene file");
        std::fs::remove_dir_all(dir).ok();
    }

    #[test]
    fn an_unwritable_place_is_refused_with_the_reason() {
        refused(&[], &[Output::new("--snapshot", "/nonexistent-dir/x.csv")], "cannot write");
    }
}
