//! The only stage that touches the filesystem: reads specs, writes the
//! generated Rust and audit files when they differ, or (in check mode)
//! reports which are stale and the command that refreshes them.

use crate::codegen::CodeStats;
use crate::mechanics::DeriveError;
use crate::spec::{SpecErrors, MAX_SPEC_BYTES};
use std::path::{Path, PathBuf};

/// Whether to write files or only compare them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Check {
    /// Write every file whose contents differ.
    No,
    /// Write nothing; fail if any file differs.
    Yes,
}

/// Why generation failed.
#[derive(Debug, thiserror::Error)]
pub enum GenerateError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{0}")]
    Spec(SpecErrors),
    #[error("{0}")]
    Derive(DeriveError),
    #[error("two specs define the model \"{name}\": {first} and {second}")]
    DuplicateModel {
        name: String,
        first: String,
        second: String,
    },
    #[error("{} generated file(s) are stale: {}\nrun `{command}` (or `cargo build` outside CI) and commit the result", paths.len(), paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", "))]
    Stale {
        paths: Vec<PathBuf>,
        command: String,
    },
}

/// The result of generating one spec.
#[derive(Debug, Clone)]
pub struct Generated {
    pub name: String,
    pub spec: String,
    pub rust: String,
    pub audit: String,
    pub stats: CodeStats,
}

/// Derives one spec (its text `src`, named `spec` in errors and headers).
pub fn render(spec: &str, src: &str) -> Result<Generated, GenerateError> {
    let model = crate::spec::parse(spec, src).map_err(GenerateError::Spec)?;
    let eq = crate::mechanics::derive(&model).map_err(GenerateError::Derive)?;
    let (rust, stats) = crate::codegen::emit_rust(&eq).map_err(GenerateError::Derive)?;
    let audit = crate::audit::emit_audit(&eq, &stats);
    Ok(Generated {
        name: model.name,
        spec: spec.to_string(),
        rust,
        audit,
        stats,
    })
}

/// [`render`] of a spec's raw bytes: at most [`MAX_SPEC_BYTES`] of UTF-8
/// (an error with the line and column of the first invalid byte otherwise).
pub fn render_bytes(spec: &str, bytes: &[u8]) -> Result<Generated, GenerateError> {
    let src = crate::spec::decode(spec, bytes).map_err(GenerateError::Spec)?;
    render(spec, src)
}

/// Reads and renders the spec file `path`, named `spec` in errors and
/// headers. A file larger than [`MAX_SPEC_BYTES`] is refused without being
/// read whole.
pub fn render_path(spec: &str, path: &Path) -> Result<Generated, GenerateError> {
    use std::io::Read;
    let io = |source| GenerateError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(MAX_SPEC_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() > MAX_SPEC_BYTES {
        let len = std::fs::metadata(path)
            .ok()
            .and_then(|m| usize::try_from(m.len()).ok());
        return Err(GenerateError::Spec(crate::spec::too_large(spec, len)));
    }
    render_bytes(spec, &bytes)
}

/// Display form of a spec path: relative to `root` when it lies below it,
/// with `/` separators, so that headers do not depend on the machine.
fn display(path: &Path, root: &Path) -> String {
    let rel = path.strip_prefix(root).unwrap_or(path);
    rel.components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect::<Vec<_>>()
        .join("/")
}

/// Generates one spec file into `out` (`NAME.rs` and `NAME.md`).
pub fn generate(
    spec: &Path,
    root: &Path,
    out: &Path,
    check: Check,
) -> Result<Generated, GenerateError> {
    let g = render_path(&display(spec, root), spec)?;
    let mut stale = Vec::new();
    write_pair(&g, out, check, &mut stale)?;
    if !stale.is_empty() {
        return Err(GenerateError::Stale {
            paths: stale,
            command: format!(
                "cargo run -p touchdown-derive -- generate {} --out {}",
                g.spec,
                display(out, root)
            ),
        });
    }
    Ok(g)
}

fn write_pair(
    g: &Generated,
    out: &Path,
    check: Check,
    stale: &mut Vec<PathBuf>,
) -> Result<(), GenerateError> {
    for (ext, text) in [("rs", &g.rust), ("md", &g.audit)] {
        let path = out.join(format!("{}.{ext}", g.name));
        if ensure_file_contents(&path, text, check)? && check == Check::Yes {
            stale.push(path);
        }
    }
    Ok(())
}

/// Renders every `*.toml` in `specs` (sorted by file name) without writing.
pub fn render_dir(specs: &Path, root: &Path) -> Result<Vec<Generated>, GenerateError> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(specs)
        .map_err(|source| GenerateError::Io {
            path: specs.to_path_buf(),
            source,
        })?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let mut out: Vec<Generated> = Vec::new();
    for f in files {
        let g = render_path(&display(&f, root), &f)?;
        if let Some(prev) = out.iter().find(|p| p.name == g.name) {
            return Err(GenerateError::DuplicateModel {
                name: g.name,
                first: prev.spec.clone(),
                second: display(&f, root),
            });
        }
        out.push(g);
    }
    Ok(out)
}

/// Generates every spec in `specs` into `out`; in write mode also removes
/// generated files whose spec is gone. In check mode fails with the list
/// of stale files and the command that refreshes them.
pub fn generate_dir(
    specs: &Path,
    root: &Path,
    out: &Path,
    check: Check,
) -> Result<Vec<Generated>, GenerateError> {
    let all = render_dir(specs, root)?;
    write_dir(&all, specs, root, out, check)?;
    Ok(all)
}

/// Writes (or checks) rendered models into `out`, removing (or reporting)
/// generated files whose spec is gone. `specs` only names the command in
/// a staleness error.
pub fn write_dir(
    all: &[Generated],
    specs: &Path,
    root: &Path,
    out: &Path,
    check: Check,
) -> Result<(), GenerateError> {
    let mut stale = Vec::new();
    if check == Check::No {
        std::fs::create_dir_all(out).map_err(|source| GenerateError::Io {
            path: out.to_path_buf(),
            source,
        })?;
    }
    for g in all {
        write_pair(g, out, check, &mut stale)?;
    }
    // Generated files without a spec.
    if let Ok(entries) = std::fs::read_dir(out) {
        let mut orphans: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                let stem = p
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                let ext_ok = p.extension().is_some_and(|e| e == "rs" || e == "md");
                ext_ok
                    && !all.iter().any(|g| g.name == stem)
                    && std::fs::read_to_string(p)
                        .is_ok_and(|t| t.contains("@generated by touchdown-derive"))
            })
            .collect();
        orphans.sort();
        for p in orphans {
            if check == Check::No {
                std::fs::remove_file(&p).map_err(|source| GenerateError::Io {
                    path: p.clone(),
                    source,
                })?;
            } else {
                stale.push(p);
            }
        }
    }
    if !stale.is_empty() {
        return Err(GenerateError::Stale {
            paths: stale,
            command: format!(
                "cargo run -p touchdown-derive -- generate-all --specs {} --out {}",
                display(specs, root),
                display(out, root)
            ),
        });
    }
    Ok(())
}

/// Writes `text` to `path` unless it already holds it (newlines
/// normalized). Returns whether the file was, or in check mode would be,
/// changed.
pub fn ensure_file_contents(path: &Path, text: &str, check: Check) -> Result<bool, GenerateError> {
    let normalize = |s: &str| s.replace("\r\n", "\n");
    if let Ok(old) = std::fs::read_to_string(path) {
        if normalize(&old) == normalize(text) {
            return Ok(false);
        }
    }
    if check == Check::No {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|source| GenerateError::Io {
                path: dir.to_path_buf(),
                source,
            })?;
        }
        // Write to a temporary file, then rename: never half-written.
        let tmp = path.with_extension("tmp~");
        std::fs::write(&tmp, text).map_err(|source| GenerateError::Io {
            path: tmp.clone(),
            source,
        })?;
        std::fs::rename(&tmp, path).map_err(|source| GenerateError::Io {
            path: path.to_path_buf(),
            source,
        })?;
    }
    Ok(true)
}
