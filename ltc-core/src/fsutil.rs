//! Atomic file writes: write to a temporary sibling, flush, then rename over the final path, so a crash never leaves
//! a half-written checkpoint or CSV behind.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{CoreError, CoreResult};

/// `dir/.name.<pid>.tmp.<ext>`: hidden, unique per process, and with the final extension kept, for writers that
/// pick their format from it (image encoders).
fn tmp_sibling(path: &Path) -> PathBuf {
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(format!(".{}.tmp", std::process::id()));
    if let Some(ext) = path.extension() {
        name.push(".");
        name.push(ext);
    }
    path.with_file_name(name)
}

/// Writes `bytes` to `path` atomically (temporary file + rename). Creates the parent folder if needed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> CoreResult<()> {
    write_atomic_with(path, |tmp| {
        let mut f = fs::File::create(tmp).map_err(|e| CoreError::io(tmp, e))?;
        f.write_all(bytes).map_err(|e| CoreError::io(tmp, e))?;
        f.sync_all().map_err(|e| CoreError::io(tmp, e))
    })
}

/// Calls `write` with a temporary path next to `path`, then renames the result over `path`. Use this for writers
/// that insist on creating the file themselves (for example a tensor store). The temporary file is removed if
/// `write` fails.
pub fn write_atomic_with<E>(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), E>,
) -> Result<(), E>
where
    E: From<CoreError>,
{
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        fs::create_dir_all(parent).map_err(|e| CoreError::io(parent, e))?;
    }
    let tmp = tmp_sibling(path);
    if tmp.exists() {
        fs::remove_file(&tmp).map_err(|e| CoreError::io(&tmp, e))?;
    }
    if let Err(e) = write(&tmp) {
        let _ = fs::remove_file(&tmp);
        return Err(e);
    }
    fs::rename(&tmp, path).map_err(|e| CoreError::io(path, e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_content_and_leaves_no_temp() {
        let dir = std::env::temp_dir().join(format!("ltc-fsutil-{}", std::process::id()));
        let p = dir.join("a").join("x.txt");
        write_atomic(&p, b"one").expect("first write");
        write_atomic(&p, b"two").expect("second write");
        assert_eq!(fs::read(&p).expect("read"), b"two");
        let names: Vec<_> = fs::read_dir(p.parent().expect("parent"))
            .expect("ls")
            .collect();
        assert_eq!(names.len(), 1);
        let _ = fs::remove_dir_all(dir);
    }

    #[test]
    fn temporary_name_keeps_the_extension_and_is_hidden() {
        let t = tmp_sibling(Path::new("out/curve.png"));
        assert_eq!(t.extension().and_then(|e| e.to_str()), Some("png"));
        let name = t.file_name().and_then(|n| n.to_str()).expect("utf-8 name");
        assert!(
            name.starts_with(".curve.png.") && name.contains(".tmp."),
            "{name}"
        );
        assert_eq!(t.parent(), Some(Path::new("out")));
        let bare = tmp_sibling(Path::new("LOCK"));
        assert_eq!(bare.extension().and_then(|e| e.to_str()), Some("tmp"));
    }

    #[test]
    fn failed_writer_keeps_old_file() {
        let dir = std::env::temp_dir().join(format!("ltc-fsutil-fail-{}", std::process::id()));
        let p = dir.join("y.txt");
        write_atomic(&p, b"keep").expect("write");
        let r: Result<(), CoreError> = write_atomic_with(&p, |tmp| {
            fs::write(tmp, b"partial").map_err(|e| CoreError::io(tmp, e))?;
            Err(CoreError::Shape("boom".into()))
        });
        assert!(r.is_err());
        assert_eq!(fs::read(&p).expect("read"), b"keep");
        let _ = fs::remove_dir_all(dir);
    }
}
