//! Output files, planned and checked before any work, written at the end.
//!
//! Every path a run will write is named up front, beside every file it reads:
//! an output that is an input (or the same file under another name: a symlink,
//! a hard link, `./x`) or two outputs on one file are refused before anything
//! runs. Writes are staged and land only when the whole run succeeded, each
//! through a temporary file renamed into place, so a failed run leaves every
//! file as it was. A symlink is written through to its target and a device or
//! pipe is written to directly: never replaced.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// The run's inputs and outputs, and what it has staged to write.
#[derive(Default)]
pub struct Outputs {
    inputs: Vec<(String, PathBuf)>,
    outputs: Vec<(String, PathBuf)>,
    staged: Vec<(PathBuf, Vec<u8>)>,
    directories: Vec<PathBuf>,
}

/// What a path names, for comparing files.
#[derive(PartialEq, Eq)]
enum Identity {
    /// An existing file: device and inode (the same under any name or link).
    File(u64, u64),
    /// A path with no file yet: its canonical parent and name.
    Planned(PathBuf),
}

/// An existing file's identity (none for a path with no file).
fn file_identity(path: &Path) -> Option<Identity> {
    use std::os::unix::fs::MetadataExt;
    fs::metadata(path)
        .ok()
        .map(|m| Identity::File(m.dev(), m.ino()))
}

fn identity(path: &Path) -> Option<Identity> {
    match file_identity(path) {
        Some(id) => Some(id),
        None => {
            let target = resolve_links(path);
            let parent = match target.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            };
            let name = target.file_name()?;
            Some(Identity::Planned(fs::canonicalize(parent).ok()?.join(name)))
        }
    }
}

/// `path` with symlinks followed to the final target (which may not exist yet).
fn resolve_links(path: &Path) -> PathBuf {
    let mut current = path.to_path_buf();
    for _ in 0..40 {
        match fs::read_link(&current) {
            Ok(target) => {
                current = match current.parent() {
                    Some(parent) if target.is_relative() => parent.join(target),
                    _ => target,
                };
            }
            Err(_) => break,
        }
    }
    current
}

impl Outputs {
    pub fn new() -> Outputs {
        Outputs::default()
    }

    /// A file the run reads (`what` names it in errors, e.g. `--data`).
    pub fn input(&mut self, what: &str, path: &Path) -> &mut Self {
        self.inputs.push((what.to_string(), path.to_path_buf()));
        self
    }

    /// Inputs that may be absent.
    pub fn input_opt(&mut self, what: &str, path: Option<&Path>) -> &mut Self {
        if let Some(path) = path {
            self.input(what, path);
        }
        self
    }

    /// A file the run will write; refused at once if it is an input or another output.
    pub fn output(&mut self, what: &str, path: &Path) -> Result<&mut Self> {
        if let Ok(m) = fs::metadata(path)
            && m.is_dir()
        {
            bail!("{what} {}: is a directory", path.display());
        }
        if let Some(id) = identity(path) {
            for (other, input) in &self.inputs {
                // Inputs that do not exist are refused when read; here only files count.
                let existing = fs::metadata(input)
                    .is_ok()
                    .then(|| identity(input))
                    .flatten();
                if existing.as_ref() == Some(&id) {
                    bail!(
                        "{what} {} is the same file as {other} {}: refusing to overwrite an input",
                        path.display(),
                        input.display()
                    );
                }
            }
            for (other, planned) in &self.outputs {
                if identity(planned).as_ref() == Some(&id) {
                    bail!(
                        "{what} {} and {other} {} are the same file",
                        path.display(),
                        planned.display()
                    );
                }
            }
        }
        self.outputs.push((what.to_string(), path.to_path_buf()));
        Ok(self)
    }

    /// Outputs that may be absent.
    pub fn output_opt(&mut self, what: &str, path: Option<&Path>) -> Result<&mut Self> {
        if let Some(path) = path {
            self.output(what, path)?;
        }
        Ok(self)
    }

    /// Stage `bytes` for `path`, written by [`Outputs::commit`].
    pub fn stage(&mut self, path: &Path, bytes: impl Into<Vec<u8>>) {
        self.staged.push((path.to_path_buf(), bytes.into()));
    }

    /// A directory staged files go into, created (with its parents) on commit.
    pub fn directory(&mut self, dir: &Path) {
        self.directories.push(dir.to_path_buf());
    }

    /// Write everything staged: all temporary files first, then the renames,
    /// so a write error (a full disk) leaves no output changed.
    pub fn commit(&mut self) -> Result<()> {
        for dir in std::mem::take(&mut self.directories) {
            fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
        }
        let staged = std::mem::take(&mut self.staged);
        let mut prepared = Vec::with_capacity(staged.len());
        for (path, bytes) in &staged {
            match prepare(path, bytes) {
                Ok(p) => prepared.push(p),
                Err(e) => {
                    for p in &prepared {
                        p.abandon();
                    }
                    return Err(e);
                }
            }
        }
        for p in prepared {
            p.finish()?;
        }
        Ok(())
    }
}

/// A staged write, ready to land.
enum Prepared {
    /// A temporary file to rename onto `target`.
    Rename { temporary: PathBuf, target: PathBuf },
    /// Written already (devices and pipes take bytes as they come).
    Done,
}

impl Prepared {
    fn abandon(&self) {
        if let Prepared::Rename { temporary, .. } = self {
            let _ = fs::remove_file(temporary);
        }
    }

    fn finish(self) -> Result<()> {
        match self {
            Prepared::Rename { temporary, target } => fs::rename(&temporary, &target)
                .inspect_err(|_| {
                    let _ = fs::remove_file(&temporary);
                })
                .with_context(|| format!("cannot write {}", target.display())),
            Prepared::Done => Ok(()),
        }
    }
}

fn prepare(path: &Path, bytes: &[u8]) -> Result<Prepared> {
    let target = resolve_links(path);
    let existing = fs::metadata(&target).ok();
    if let Some(m) = &existing
        && !m.is_file()
    {
        if m.is_dir() {
            bail!("cannot write {}: is a directory", path.display());
        }
        // A device or a pipe: write into it, never replace it.
        let mut file = fs::OpenOptions::new()
            .write(true)
            .open(&target)
            .with_context(|| format!("cannot write {}", path.display()))?;
        file.write_all(bytes)
            .with_context(|| format!("cannot write {}", path.display()))?;
        return Ok(Prepared::Done);
    }
    let temporary = temporary_name(&target);
    let result = (|| -> std::io::Result<()> {
        let mut file = fs::File::create(&temporary)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        if let Some(m) = &existing {
            fs::set_permissions(&temporary, m.permissions())?;
        }
        Ok(())
    })();
    match result {
        Ok(()) => Ok(Prepared::Rename { temporary, target }),
        Err(e) => {
            let _ = fs::remove_file(&temporary);
            Err(e).with_context(|| format!("cannot write {}", path.display()))
        }
    }
}

fn temporary_name(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Write `bytes` to `path` now (checkpoints, written while the run goes on), by the same rules.
pub fn write_now(path: &Path, bytes: &[u8]) -> Result<()> {
    prepare(path, bytes)?.finish()
}

/// Write to a staged `path`, or straight to standard output when there is none.
pub fn stage_or_print(outputs: &mut Outputs, path: Option<&Path>, text: String) -> Result<()> {
    match path {
        Some(path) => {
            outputs.stage(path, text);
            Ok(())
        }
        None => super::print(&text),
    }
}
