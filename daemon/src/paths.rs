//! Server-side path policy: every path a client names must lie under one of
//! the daemon's allowed roots after canonicalisation (symlinks resolved), and
//! artifact paths must stay inside their session's output root.

use std::path::{Component, Path, PathBuf};

/// Why a path was refused. `field` names the request field (or config key).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {message}")]
pub struct PathError {
    pub field: String,
    pub message: String,
}

impl PathError {
    pub fn new(field: &str, message: impl Into<String>) -> Self {
        Self {
            field: field.to_owned(),
            message: message.into(),
        }
    }
}

/// The folders under which the daemon reads configs and data and writes results.
#[derive(Debug, Clone)]
pub struct AllowedRoots {
    roots: Vec<PathBuf>,
}

impl AllowedRoots {
    /// Canonicalises each root; roots that do not exist are an error.
    pub fn new(roots: &[PathBuf]) -> std::io::Result<Self> {
        let mut out = Vec::with_capacity(roots.len());
        for r in roots {
            let c = std::fs::canonicalize(r).map_err(|e| {
                std::io::Error::new(e.kind(), format!("allowed root {}: {e}", r.display()))
            })?;
            out.push(c);
        }
        Ok(Self { roots: out })
    }

    pub fn roots(&self) -> &[PathBuf] {
        &self.roots
    }

    /// Canonicalises `path` (which must be absolute) and checks that it lies
    /// under an allowed root. The path need not exist: the nearest existing
    /// ancestor is canonicalised and the rest appended (it may not contain `..`).
    pub fn check(&self, field: &str, path: &Path) -> Result<PathBuf, PathError> {
        if !path.is_absolute() {
            return Err(PathError::new(
                field,
                format!("{} is not an absolute path", path.display()),
            ));
        }
        let canonical = canonicalize_lenient(path)
            .map_err(|e| PathError::new(field, format!("{}: {e}", path.display())))?;
        if self.roots.iter().any(|r| canonical.starts_with(r)) {
            Ok(canonical)
        } else {
            Err(PathError::new(
                field,
                format!(
                    "{} is outside the daemon's allowed roots ({})",
                    path.display(),
                    self.roots
                        .iter()
                        .map(|r| r.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ))
        }
    }

    /// Like [`check`](Self::check) but the path must exist.
    pub fn check_existing(&self, field: &str, path: &Path) -> Result<PathBuf, PathError> {
        if !path.exists() {
            return Err(PathError::new(
                field,
                format!("{} does not exist", path.display()),
            ));
        }
        self.check(field, path)
    }
}

/// Canonicalises the longest existing prefix of `path` and appends the rest.
/// The non-existing rest may not contain `..`, `.` is dropped.
pub fn canonicalize_lenient(path: &Path) -> std::io::Result<PathBuf> {
    let mut existing = path.to_path_buf();
    let mut rest: Vec<std::ffi::OsString> = Vec::new();
    loop {
        match std::fs::canonicalize(&existing) {
            Ok(mut c) => {
                for part in rest.iter().rev() {
                    c.push(part);
                }
                return Ok(c);
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                let Some(name) = existing.file_name().map(|n| n.to_os_string()) else {
                    return Err(e);
                };
                // `file_name` is None for `..`, so a `..` in the missing part fails above.
                rest.push(name);
                if !existing.pop() {
                    return Err(e);
                }
            }
            Err(e) => return Err(e),
        }
    }
}

/// Checks a client-supplied artifact path: relative, `/`-separated, no `..`,
/// no root or drive prefix. Returns the normalised relative path.
pub fn sanitize_relative(field: &str, path: &str) -> Result<PathBuf, PathError> {
    if path.is_empty() {
        return Err(PathError::new(field, "is empty"));
    }
    if path.contains('\0') {
        return Err(PathError::new(field, "contains a NUL byte"));
    }
    let p = Path::new(path);
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::Normal(n) => out.push(n),
            Component::CurDir => {}
            Component::ParentDir => {
                return Err(PathError::new(
                    field,
                    format!("{path}: '..' is not allowed"),
                ));
            }
            Component::RootDir | Component::Prefix(_) => {
                return Err(PathError::new(
                    field,
                    format!("{path}: must be relative to the session's output directory"),
                ));
            }
        }
    }
    if out.as_os_str().is_empty() {
        return Err(PathError::new(field, format!("{path}: names no file")));
    }
    Ok(out)
}

/// Resolves `rel` (already sanitised) inside `out_root` and checks, after
/// canonicalisation, that the file is inside `out_root` (no symlink escape).
pub fn resolve_inside(field: &str, out_root: &Path, rel: &Path) -> Result<PathBuf, PathError> {
    let root = std::fs::canonicalize(out_root).map_err(|e| {
        PathError::new(
            field,
            format!("output directory {}: {e}", out_root.display()),
        )
    })?;
    let full = std::fs::canonicalize(root.join(rel))
        .map_err(|e| PathError::new(field, format!("{}: {e}", rel.display())))?;
    if !full.starts_with(&root) {
        return Err(PathError::new(
            field,
            format!(
                "{} resolves outside the session's output directory",
                rel.display()
            ),
        ));
    }
    Ok(full)
}

/// Converts a relative path to its `/`-separated form.
pub fn to_slash(p: &Path) -> String {
    let parts: Vec<String> = p
        .components()
        .filter_map(|c| match c {
            Component::Normal(n) => Some(n.to_string_lossy().into_owned()),
            _ => None,
        })
        .collect();
    parts.join("/")
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn setup() -> (tempfile::TempDir, tempfile::TempDir, AllowedRoots) {
        let root = tempfile::tempdir().unwrap();
        let outside = tempfile::tempdir().unwrap();
        std::fs::create_dir_all(root.path().join("a/b")).unwrap();
        std::fs::write(root.path().join("a/b/config.yaml"), "x").unwrap();
        std::fs::write(outside.path().join("secret.yaml"), "x").unwrap();
        let roots = AllowedRoots::new(&[root.path().to_path_buf()]).unwrap();
        (root, outside, roots)
    }

    #[test]
    fn path_inside_root_is_accepted() {
        let (root, _o, roots) = setup();
        let p = roots
            .check_existing("config_path", &root.path().join("a/b/config.yaml"))
            .unwrap();
        assert!(p.ends_with("a/b/config.yaml"));
        // a path that does not exist yet (an output dir) is fine too
        roots
            .check("out_dir", &root.path().join("a/Results/new"))
            .unwrap();
    }

    #[test]
    fn path_outside_root_is_rejected_with_field() {
        let (_r, outside, roots) = setup();
        let e = roots
            .check_existing("config_path", &outside.path().join("secret.yaml"))
            .unwrap_err();
        assert_eq!(e.field, "config_path");
        assert!(e.message.contains("outside"), "{e}");
    }

    #[test]
    fn dotdot_escape_is_rejected() {
        let (root, outside, roots) = setup();
        let name = outside
            .path()
            .file_name()
            .unwrap()
            .to_str()
            .unwrap()
            .to_owned();
        let sneaky = root.path().join("a/../..").join(&name).join("secret.yaml");
        let e = roots.check_existing("config_path", &sneaky).unwrap_err();
        assert!(e.message.contains("outside"), "{e}");
        // `..` in a not-yet-existing tail
        let sneaky2 = root.path().join("nope/../../x");
        assert!(roots.check("out_dir", &sneaky2).is_err());
    }

    #[test]
    fn symlink_escape_is_rejected() {
        let (root, outside, roots) = setup();
        let link = root.path().join("link");
        std::os::unix::fs::symlink(outside.path(), &link).unwrap();
        let e = roots.check_existing("base_dir", &link).unwrap_err();
        assert_eq!(e.field, "base_dir");
        let e = roots
            .check_existing("config_path", &link.join("secret.yaml"))
            .unwrap_err();
        assert!(e.message.contains("outside"));
    }

    #[test]
    fn relative_paths_are_rejected_by_check() {
        let (_r, _o, roots) = setup();
        assert!(
            roots
                .check("config_path", Path::new("a/b/config.yaml"))
                .is_err()
        );
    }

    #[test]
    fn artifact_traversal_is_rejected() {
        assert!(sanitize_relative("path", "../etc/passwd").is_err());
        assert!(sanitize_relative("path", "a/../../b").is_err());
        assert!(sanitize_relative("path", "/etc/passwd").is_err());
        assert!(sanitize_relative("path", "").is_err());
        assert!(sanitize_relative("path", ".").is_err());
        assert_eq!(
            sanitize_relative("path", "./scene1/Basic_Geometry/x.csv").unwrap(),
            PathBuf::from("scene1/Basic_Geometry/x.csv")
        );
    }

    #[test]
    fn artifact_symlink_escape_is_rejected() {
        let (root, outside, _roots) = setup();
        let out = root.path().join("Results");
        std::fs::create_dir_all(&out).unwrap();
        std::fs::write(out.join("ok.csv"), "1").unwrap();
        std::os::unix::fs::symlink(outside.path().join("secret.yaml"), out.join("evil.csv"))
            .unwrap();
        resolve_inside("path", &out, Path::new("ok.csv")).unwrap();
        let e = resolve_inside("path", &out, Path::new("evil.csv")).unwrap_err();
        assert!(e.message.contains("outside"));
    }

    #[test]
    fn to_slash_joins_components() {
        assert_eq!(to_slash(Path::new("a/b/c.csv")), "a/b/c.csv");
    }
}
