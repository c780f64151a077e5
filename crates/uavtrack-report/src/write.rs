//! Crash-safe file output: every file is written to a temporary file in the
//! same directory and renamed over the target, so an interrupted run leaves
//! either the previous file or the complete new one, never a truncated one.

use crate::ReportError;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The temporary name used while `path` is being written:
/// `.<name>.<pid>.tmp.<ext>` in the same directory (keeping the extension,
/// which the bitmap encoder uses to pick the format).
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_else(|| "tmp".into());
    path.with_file_name(format!(".{name}.{}.tmp.{ext}", std::process::id()))
}

/// Renames a finished temporary file over `path` (after syncing it).
pub fn commit(tmp: &Path, path: &Path) -> Result<(), ReportError> {
    if let Ok(f) = std::fs::File::open(tmp) {
        let _ = f.sync_all();
    }
    std::fs::rename(tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(tmp);
        ReportError::io(path, e)
    })
}

/// Writes `bytes` to `path` atomically (temporary file + rename), creating
/// the parent directory if needed.
pub fn atomic_write(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    ensure_parent(path)?;
    let tmp = temp_path(path);
    let res = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()
    })();
    if let Err(e) = res {
        let _ = std::fs::remove_file(&tmp);
        return Err(ReportError::io(path, e));
    }
    commit(&tmp, path)
}

/// Creates the parent directory of `path`.
pub fn ensure_parent(path: &Path) -> Result<(), ReportError> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| ReportError::io(dir, e))?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("uavtrack-write-{}", std::process::id()));
        let path = dir.join("sub").join("a.csv");
        atomic_write(&path, b"one\n").unwrap();
        atomic_write(&path, b"two\n").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "two\n");
        let names: Vec<_> = std::fs::read_dir(path.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec!["a.csv".to_string()]);
        assert!(temp_path(&path).to_string_lossy().ends_with(".tmp.csv"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
