//! The one place the runtime writes a directory: `--out DIR`.
//!
//! The rules (README, "Hardening"): touchdown writes into a new directory
//! or replaces a directory that holds a previous touchdown report and
//! nothing else, recognised by its marker file [`MARKER`], whose first line
//! is [`MARKER_FIRST_LINE`] and whose other lines list the files it wrote.
//! Everything else is refused before anything is written: `.`, `..`, `/`,
//! any path whose last component is not a plain name, the home directory,
//! the current directory and its ancestors (by canonical path), a project
//! directory (one holding `Cargo.toml` or `.git`), a symbolic link, a
//! regular file, a directory without the marker or with a file the marker
//! does not list, and a path whose parent does not exist.
//!
//! The swap never removes the old report before the new one is in place:
//! the new files go into a fresh sibling directory (made with `create_dir`,
//! so it is never one that already existed), the old report is renamed into
//! a second fresh sibling, the new one is renamed to the target, and only
//! then is the old one removed. On any failure the new files are removed
//! and the old report is put back.

use crate::out_path::{
    check_parent, fresh_sibling, parent_of, ParentError, SiblingError, TEMP_TRIES,
};
use std::collections::BTreeSet;
use std::ffi::{OsStr, OsString};
use std::fs;
use std::io::{self, Read};
use std::path::{Component, Path, PathBuf};

/// The marker file of a report directory.
pub const MARKER: &str = ".touchdown-report";

/// The first line of [`MARKER`]; the following lines name the files written.
pub const MARKER_FIRST_LINE: &str =
    "touchdown report directory: written by touchdown paper, replaced by its next run";

/// The largest marker file read (a marker is a few hundred bytes).
const MARKER_CAP: u64 = 64 * 1024;

/// Why a path is not accepted as `--out` (nothing was written or removed).
#[derive(Debug, thiserror::Error)]
pub enum Refusal {
    #[error("is empty; give a new directory, e.g. target/touchdown-report")]
    Empty,
    #[error("ends in `{0}`, which names a directory touchdown did not create; give a new directory, e.g. target/touchdown-report")]
    NotAName(String),
    #[error("is {what} ({canonical}); touchdown replaces only a directory holding a previous touchdown report")]
    Protected {
        what: &'static str,
        canonical: String,
    },
    #[error("is a symbolic link (to {target}); touchdown writes only a real directory, never through a link")]
    Symlink { target: String },
    #[error("exists and is not a directory; touchdown never replaces a file")]
    NotADirectory,
    #[error("is a project directory (it holds {0}); touchdown replaces only a directory holding a previous touchdown report")]
    Project(&'static str),
    #[error("exists and is not a touchdown report (it has no {MARKER} marker); give a new directory, or move this one away yourself (a report written before touchdown wrote markers is not recognised)")]
    NotAReport,
    #[error("holds a {MARKER} file whose first line is not touchdown's; it is not replaced")]
    BadMarker,
    #[error("is a touchdown report but also holds {0:?}, which touchdown did not write; move it out first, nothing was replaced")]
    Foreign(OsString),
    #[error("its parent directory {0} does not exist; touchdown creates only the report directory itself")]
    NoParent(String),
    #[error("its parent {0} is not a directory")]
    ParentNotDirectory(String),
    #[error("changed while the report was computed; nothing was written")]
    Changed,
    #[error("cannot be inspected: {0}")]
    Inspect(#[source] io::Error),
}

/// A failure of `--out`: a refusal (bad input, exit code 2) or a failure
/// to write (exit code 1); in both cases nothing of the new report is left
/// and the old report, if any, is in place (or, if it could not be put
/// back, the message says where it is).
#[derive(Debug, thiserror::Error)]
pub enum OutError {
    #[error(transparent)]
    Refused(#[from] Refusal),
    #[error("{step} {path}: {source}")]
    Io {
        step: &'static str,
        path: String,
        #[source]
        source: io::Error,
    },
    #[error("the new report could not be moved into place ({source}) and the previous report could not be put back ({restore}); it is kept in {backup}")]
    Stranded {
        source: io::Error,
        restore: io::Error,
        backup: String,
    },
}

impl OutError {
    /// 2 for a refused path, 1 for a failure to write.
    pub fn exit_code(&self) -> u8 {
        match self {
            OutError::Refused(_) => 2,
            _ => 1,
        }
    }
}

/// An accepted `--out` path.
#[derive(Debug, Clone)]
pub struct OutDir {
    target: PathBuf,
    parent: PathBuf,
    name: OsString,
    /// Whether the target exists (and is a previous report).
    replaces: bool,
}

/// What [`OutDir::write`] did.
#[derive(Debug)]
pub struct Written {
    /// Whether a previous report was replaced.
    pub replaced: bool,
    /// The old report if it could not be removed after the swap.
    pub leftover: Option<(PathBuf, io::Error)>,
}

fn io_err<'a>(step: &'static str, path: &'a Path) -> impl FnOnce(io::Error) -> OutError + 'a {
    move |source| OutError::Io {
        step,
        path: path.display().to_string(),
        source,
    }
}

/// Checks `path` against the rules above; touches nothing.
pub fn check(path: &Path) -> Result<OutDir, Refusal> {
    if path.as_os_str().is_empty() {
        return Err(Refusal::Empty);
    }
    let name = match path.components().next_back() {
        Some(Component::Normal(n)) => n.to_os_string(),
        Some(Component::CurDir) | None => return Err(Refusal::NotAName(".".into())),
        Some(Component::ParentDir) => return Err(Refusal::NotAName("..".into())),
        Some(Component::RootDir) | Some(Component::Prefix(_)) => {
            return Err(Refusal::NotAName(path.display().to_string()))
        }
    };
    let parent = parent_of(path);
    check_parent(&parent).map_err(|e| match e {
        ParentError::Missing(p) => Refusal::NoParent(p),
        ParentError::NotDirectory(p) => Refusal::ParentNotDirectory(p),
        ParentError::Inspect(e) => Refusal::Inspect(e),
    })?;
    let target = parent.join(&name);
    let meta = match fs::symlink_metadata(&target) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Ok(OutDir {
                target,
                parent,
                name,
                replaces: false,
            })
        }
        Err(e) => return Err(Refusal::Inspect(e)),
    };
    if meta.file_type().is_symlink() {
        let to = fs::read_link(&target).map_err(Refusal::Inspect)?;
        return Err(Refusal::Symlink {
            target: to.display().to_string(),
        });
    }
    if !meta.is_dir() {
        return Err(Refusal::NotADirectory);
    }
    let canonical = fs::canonicalize(&target).map_err(Refusal::Inspect)?;
    protected(&canonical)?;
    for project in ["Cargo.toml", ".git"] {
        match fs::symlink_metadata(canonical.join(project)) {
            Ok(_) => return Err(Refusal::Project(project)),
            Err(e) if e.kind() == io::ErrorKind::NotFound => {}
            Err(e) => return Err(Refusal::Inspect(e)),
        }
    }
    is_report(&target)?;
    Ok(OutDir {
        target,
        parent,
        name,
        replaces: true,
    })
}

/// Refuses the file-system root, the home directory, and the current
/// directory and its ancestors.
fn protected(canonical: &Path) -> Result<(), Refusal> {
    let refuse = |what| {
        Err(Refusal::Protected {
            what,
            canonical: canonical.display().to_string(),
        })
    };
    if canonical.parent().is_none() {
        return refuse("the root of the file system");
    }
    if let Some(home) = std::env::var_os("HOME").filter(|h| !h.is_empty()) {
        if fs::canonicalize(&home).is_ok_and(|h| h == canonical) {
            return refuse("the home directory");
        }
    }
    if let Ok(cwd) = std::env::current_dir().and_then(fs::canonicalize) {
        if cwd == canonical {
            return refuse("the current directory");
        }
        if cwd.starts_with(canonical) {
            return refuse("an ancestor of the current directory");
        }
    }
    Ok(())
}

/// Whether `dir` holds a previous report and nothing else: a marker with
/// touchdown's first line, and only regular files the marker lists.
fn is_report(dir: &Path) -> Result<(), Refusal> {
    let marker = dir.join(MARKER);
    match fs::symlink_metadata(&marker) {
        Ok(m) if m.is_file() => {}
        Ok(_) => return Err(Refusal::BadMarker),
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Err(Refusal::NotAReport),
        Err(e) => return Err(Refusal::Inspect(e)),
    }
    let mut bytes = Vec::new();
    fs::File::open(&marker)
        .and_then(|f| f.take(MARKER_CAP).read_to_end(&mut bytes))
        .map_err(Refusal::Inspect)?;
    let text = String::from_utf8(bytes).map_err(|_| Refusal::BadMarker)?;
    let mut lines = text.lines();
    if lines.next() != Some(MARKER_FIRST_LINE) {
        return Err(Refusal::BadMarker);
    }
    let listed: BTreeSet<&OsStr> = lines.map(OsStr::new).collect();
    for entry in fs::read_dir(dir).map_err(Refusal::Inspect)? {
        let entry = entry.map_err(Refusal::Inspect)?;
        let name = entry.file_name();
        let regular = entry.file_type().map_err(Refusal::Inspect)?.is_file();
        if !regular || (name != MARKER && !listed.contains(name.as_os_str())) {
            return Err(Refusal::Foreign(name));
        }
    }
    Ok(())
}

impl OutDir {
    /// The target directory.
    pub fn path(&self) -> &Path {
        &self.target
    }

    /// Whether the target is a previous report that will be replaced.
    pub fn replaces(&self) -> bool {
        self.replaces
    }

    /// A new sibling directory `.NAME.touchdown-KIND-PID-N`, created with
    /// `create_dir`: never one that existed before.
    fn fresh_sibling(&self, kind: &str) -> Result<PathBuf, OutError> {
        match fresh_sibling(&self.parent, &self.name, kind, |p| fs::create_dir(p)) {
            Ok((p, ())) => Ok(p),
            Err(SiblingError::Create(p, e)) => Err(io_err("creating", &p)(e)),
            Err(SiblingError::Exhausted) => Err(OutError::Io {
                step: "creating a temporary directory beside",
                path: self.target.display().to_string(),
                source: io::Error::new(
                    io::ErrorKind::AlreadyExists,
                    format!("{TEMP_TRIES} names taken"),
                ),
            }),
        }
    }

    /// Writes `files` (plain names, no separators) and the marker as the
    /// target directory, swapping out a previous report atomically.
    pub fn write(&self, files: &[(&str, &[u8])]) -> Result<Written, OutError> {
        // The target may have changed since `check`: check again, and
        // insist on the same answer.
        let again = check(&self.target)?;
        if again.replaces != self.replaces {
            return Err(OutError::Refused(Refusal::Changed));
        }
        for (name, _) in files {
            let plain = matches!(Path::new(name).components().collect::<Vec<_>>()[..], [Component::Normal(n)] if n == OsStr::new(name));
            if !plain || *name == MARKER {
                return Err(OutError::Io {
                    step: "writing",
                    path: self.target.join(name).display().to_string(),
                    source: io::Error::new(io::ErrorKind::InvalidInput, "not a plain file name"),
                });
            }
        }
        let stage = self.fresh_sibling("new")?;
        let staged = (|| {
            let mut marker = String::from(MARKER_FIRST_LINE);
            for (name, bytes) in files {
                let p = stage.join(name);
                write_new(&p, bytes).map_err(io_err("writing", &p))?;
                marker.push('\n');
                marker.push_str(name);
            }
            marker.push('\n');
            let p = stage.join(MARKER);
            write_new(&p, marker.as_bytes()).map_err(io_err("writing", &p))
        })();
        if let Err(e) = staged {
            let _ = fs::remove_dir_all(&stage);
            return Err(e);
        }
        if !self.replaces {
            return match fs::rename(&stage, &self.target) {
                Ok(()) => Ok(Written {
                    replaced: false,
                    leftover: None,
                }),
                Err(e) => {
                    let _ = fs::remove_dir_all(&stage);
                    Err(io_err("moving the new report to", &self.target)(e))
                }
            };
        }
        let holder = match self.fresh_sibling("old") {
            Ok(h) => h,
            Err(e) => {
                let _ = fs::remove_dir_all(&stage);
                return Err(e);
            }
        };
        let backup = holder.join("report");
        if let Err(e) = fs::rename(&self.target, &backup) {
            let _ = fs::remove_dir_all(&stage);
            let _ = fs::remove_dir(&holder);
            return Err(io_err(
                "moving the previous report aside from",
                &self.target,
            )(e));
        }
        if let Err(source) = fs::rename(&stage, &self.target) {
            let _ = fs::remove_dir_all(&stage);
            return match fs::rename(&backup, &self.target) {
                Ok(()) => {
                    let _ = fs::remove_dir(&holder);
                    Err(io_err("moving the new report to", &self.target)(source))
                }
                Err(restore) => Err(OutError::Stranded {
                    source,
                    restore,
                    backup: backup.display().to_string(),
                }),
            };
        }
        let leftover = fs::remove_dir_all(&holder).err().map(|e| (holder, e));
        Ok(Written {
            replaced: true,
            leftover,
        })
    }
}

/// Writes a file that must not exist yet.
fn write_new(path: &Path, bytes: &[u8]) -> io::Result<()> {
    use std::io::Write;
    let mut f = fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)?;
    f.write_all(bytes)
}
