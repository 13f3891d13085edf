//! Writing a file so that no reader ever sees it half written.
//!
//! Why: ParaView (or a test, or a post-processing script, or `sweep --resume`
//! reading a case's run.json) may open a file while the solver is still
//! writing it, and a solver killed half way through a write must not leave a
//! truncated file under the final name. Every output file of the crate (VTK,
//! history.csv, run.json, checkpoints, the batch tables and figures)
//! therefore goes through [`write_atomically`].

use std::fs::{self, OpenOptions};
use std::io::{self, Write as _};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// Writes `contents` to `path` atomically: a temporary file in the same folder, flushed
/// (sync_all), then renamed over `path`, so a reader never sees a half-written file.
///
/// The temporary file is in the same folder because a rename is only atomic within one file
/// system. Its name (`.NAME.PID.N.tmp`) is unique per process and call, so concurrent writers
/// never share one. On failure the temporary file is removed and `path` is left as it was.
pub fn write_atomically(path: &Path, contents: &[u8]) -> io::Result<()> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let context =
        |e: io::Error| io::Error::new(e.kind(), format!("writing {}: {e}", path.display()));
    let file_name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, format!("{} does not name a file", path.display())))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut tmp_name = std::ffi::OsString::from(".");
    tmp_name.push(file_name);
    tmp_name.push(format!(
        ".{}.{}.tmp",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let tmp = dir.join(tmp_name);
    let result = (|| {
        let mut file = OpenOptions::new().write(true).create_new(true).open(&tmp)?;
        file.write_all(contents)?;
        file.sync_all()?;
        drop(file);
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(context(e));
    }
    // Make the rename itself durable across a power loss. Best effort: not every platform or
    // file system lets a folder be opened and synced, and the file is complete either way.
    #[cfg(unix)]
    if let Ok(d) = fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch_dir(test: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("atomic_rs_{}_{test}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp_file() {
        let dir = scratch_dir("atomic");
        let path = dir.join("out.vtu");
        write_atomically(&path, b"first").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"first");
        write_atomically(&path, b"second, longer").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"second, longer");
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names, ["out.vtu"]);

        // A failed write (the target is a folder) reports the path and cleans up after itself.
        let sub = dir.join("sub");
        fs::create_dir(&sub).unwrap();
        let e = write_atomically(&sub, b"x").unwrap_err();
        assert!(
            e.to_string()
                .starts_with(&format!("writing {}: ", sub.display())),
            "{e}"
        );
        let mut names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        assert_eq!(names, ["out.vtu", "sub"]);
        assert_eq!(fs::read_dir(&sub).unwrap().count(), 0);

        // A missing folder is an error, not a panic.
        assert!(write_atomically(&dir.join("no/such/dir.vtu"), b"x").is_err());
        let e = write_atomically(Path::new("/"), b"x").unwrap_err();
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        fs::remove_dir_all(&dir).unwrap();
    }
}
