//! Files written safely: atomically (a temporary file beside the target,
//! fsync, rename), with the temporaries of killed writes cleaned up, and a
//! check that a path can be written before a command starts its work.

use std::io::Write;
use std::path::Path;

/// The directory and the temporary file name [`write_atomically`] uses for
/// `path`, and the prefix every such name shares (whatever the process).
fn temp_names(path: &Path) -> (&Path, String, String) {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let prefix = format!(".{name}.tmp-");
    let tmp = format!("{prefix}{}", std::process::id());
    (dir, tmp, prefix)
}

/// Removes temporary files that an earlier write of `path` left behind when
/// its process was killed mid-write (their process no longer runs). Only
/// where `/proc` tells which processes run; elsewhere they are left.
fn remove_stale_temporaries(dir: &Path, prefix: &str) {
    let proc = Path::new("/proc");
    if !proc.join("self").exists() {
        return;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(|n| n.strip_prefix(prefix)) else {
            continue;
        };
        if pid.parse::<u32>().is_ok() && !proc.join(pid).exists() {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Checks that [`write_atomically`] could write `path` — its directory
/// exists and takes a new file, and `path` is not a directory — by creating
/// and removing the temporary file it would use. For checking every output
/// of a command before the command does anything.
pub fn check_writable(path: &Path) -> std::io::Result<()> {
    if path.is_dir() {
        return Err(std::io::Error::new(
            std::io::ErrorKind::IsADirectory,
            "is a directory",
        ));
    }
    let (dir, tmp, _) = temp_names(path);
    let tmp = dir.join(tmp);
    std::fs::File::create(&tmp)?;
    std::fs::remove_file(&tmp)
}

/// Writes `bytes` to `path` atomically: a temporary file beside it, fsync,
/// rename. A crash or a full disk never leaves a half-written file, and the
/// temporary files of writes that were killed are cleaned up by the next.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    replace(path, bytes, true)
}

/// As [`write_atomically`], without waiting for the disk: a reader sees the
/// old file or the new one whole, but a power cut may lose the new one. For
/// state that is cheap to lose (a dry run's remembered arm, written at the
/// end of every command), never for a person's files.
pub fn write_atomically_unsynced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    replace(path, bytes, false)
}

fn replace(path: &Path, bytes: &[u8], durable: bool) -> std::io::Result<()> {
    let (dir, tmp, prefix) = temp_names(path);
    remove_stale_temporaries(dir, &prefix);
    let tmp = dir.join(tmp);
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        if durable {
            f.sync_all()?;
        }
        std::fs::rename(&tmp, path)?;
        // The rename itself is durable once the directory is synced.
        if durable {
            if let Ok(d) = std::fs::File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_the_file_whole() {
        let dir = std::env::temp_dir().join(format!("armctl-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{e}"));
        let p = dir.join("a.txt");
        write_atomically(&p, b"one").unwrap_or_else(|e| panic!("{e}"));
        write_atomically(&p, b"two").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(std::fs::read_to_string(&p).unwrap_or_default(), "two");
        write_atomically_unsynced(&p, b"three").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(std::fs::read_to_string(&p).unwrap_or_default(), "three");
        let leftovers = std::fs::read_dir(&dir).map(|d| d.count()).unwrap_or(0);
        assert_eq!(leftovers, 1, "no temporary file left behind");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_killed_writers_temporary_is_removed_by_the_next_write() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        let p = dir.path().join("c.toml");
        // No process has pid 4,194,305 (above Linux's largest, 2^22).
        let stale = dir.path().join(".c.toml.tmp-4194305");
        std::fs::write(&stale, b"half").unwrap_or_else(|e| panic!("{e}"));
        let other = dir.path().join(".d.toml.tmp-4194305");
        std::fs::write(&other, b"not ours").unwrap_or_else(|e| panic!("{e}"));
        write_atomically(&p, b"whole").unwrap_or_else(|e| panic!("{e}"));
        assert!(!stale.exists(), "the dead writer's temporary is gone");
        assert!(other.exists(), "another file's temporary is not touched");
    }

    #[test]
    fn writability_is_checked_without_leaving_anything() {
        let dir = tempfile::tempdir().unwrap_or_else(|e| panic!("{e}"));
        assert!(check_writable(&dir.path().join("x.svg")).is_ok());
        assert_eq!(
            std::fs::read_dir(dir.path())
                .map(|d| d.count())
                .unwrap_or(9),
            0
        );
        assert!(check_writable(&dir.path().join("no/such/dir/x.svg")).is_err());
        assert!(check_writable(dir.path()).is_err());
    }
}
