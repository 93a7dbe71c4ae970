//! Files that appear complete or not at all.

use super::error::OutputError;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;

/// Whether a file is on disk before it is renamed into place (`--sync`). Off by default:
/// the rename alone already makes every file appear whole or not at all to every reader,
/// and a failed run leaves nothing that looks complete. What the sync adds is durability
/// across a crash of the operating system, and it costs a flush of the disk's cache
/// (`fsync`: 15–40 ms per run on the AMD host of session 14, where a whole one-snapshot run
/// takes ~100 ms; more on cluster file systems). Outputs can be made again from their
/// inputs, so granavg does what pandas, VTK and the engines' own writers do, and leaves the
/// sync to those who ask for it.
static SYNC: AtomicBool = AtomicBool::new(false);

/// Makes every [`AtomicFile`] of the process sync its data before its rename, and its folder
/// after it (the `--sync` flag of the command line, set once before any output).
pub fn set_sync(on: bool) {
    SYNC.store(on, Ordering::Relaxed);
}

fn sync_wanted() -> bool {
    SYNC.load(Ordering::Relaxed)
}

/// Ends a written file: its buffer flushed (a write error there is the run's), synced if
/// [`set_sync`] asked for it, then closed with the result of `close` checked. Rust's `File`
/// drops that result, but a network file system (NFS, CIFS, FUSE) reports the errors of its
/// deferred writes (quota, space) there, and such a file must not be renamed into place as
/// complete. Local file systems report those errors at `write`.
fn finish(w: BufWriter<File>, tmp: &Path) -> Result<(), OutputError> {
    let file = w
        .into_inner()
        .map_err(|e| OutputError::io(tmp, e.into_error()))?;
    if sync_wanted() {
        file.sync_all().map_err(|e| OutputError::io(tmp, e))?;
    }
    close_checked(file).map_err(|e| OutputError::io(tmp, e))
}

fn close_checked(file: File) -> io::Result<()> {
    use std::os::fd::IntoRawFd;
    let fd = file.into_raw_fd();
    // SAFETY: `into_raw_fd` gave up the only owner of `fd`: nothing else closes it.
    if unsafe { libc::close(fd) } == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

/// Renames `tmp` to `path`; with [`set_sync`], then syncs the folder, so that the new name is
/// on disk too.
fn place(tmp: &Path, path: &Path) -> Result<(), OutputError> {
    std::fs::rename(tmp, path).map_err(|e| OutputError::io(path, e))?;
    if sync_wanted() {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        File::open(dir)
            .and_then(|d| d.sync_all())
            .map_err(|e| OutputError::io(dir, e))?;
    }
    Ok(())
}

/// A file written under a temporary name in the same folder and renamed into place by
/// [`AtomicFile::commit`]. Dropped without commit, the temporary file is removed.
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `path`.
    pub fn create(path: &Path) -> Result<AtomicFile, OutputError> {
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
        let file = File::create(&tmp).map_err(|e| OutputError::io(&tmp, e))?;
        Ok(AtomicFile {
            path: path.to_path_buf(),
            tmp,
            writer: Some(BufWriter::new(file)),
        })
    }

    /// The writer of the temporary file.
    pub fn writer(&mut self) -> &mut BufWriter<File> {
        self.writer.as_mut().expect("not committed")
    }

    /// Flushes and closes the file (syncing it where [`set_sync`] asks) and renames it
    /// into place.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let w = self.writer.take().expect("not committed");
        let done = finish(w, &self.tmp).and_then(|()| place(&self.tmp, &self.path));
        if done.is_err() {
            // Gone already where only the folder's sync failed.
            let _ = std::fs::remove_file(&self.tmp);
        }
        done
    }

    /// Flushes and closes the file on a thread of its own, so that the caller (a thread of
    /// the pool that formats the other outputs) does not wait for the file system; the
    /// returned [`Closing`] renames it into place. With [`set_sync`], the sync (2.5–5 ms per
    /// output file on the Intel host, 15–40 on the AMD one) overlaps the other outputs'
    /// formatting; without it, a close on a network file system waits for its writes.
    pub fn close_in_background(mut self) -> Closing {
        let w = self.writer.take().expect("not committed");
        let tmp = self.tmp.clone();
        let closed = std::thread::spawn(move || finish(w, &tmp));
        Closing {
            path: std::mem::take(&mut self.path),
            tmp: std::mem::take(&mut self.tmp),
            closed: Some(closed),
        }
    }

    /// Writes all of `bytes` to `path` atomically.
    pub fn write_all(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
        let mut f = AtomicFile::create(path)?;
        f.writer()
            .write_all(bytes)
            .map_err(|e| OutputError::io(path, e))?;
        f.commit()
    }
}

/// A file of [`AtomicFile::close_in_background`]: being flushed and closed (and synced,
/// with [`set_sync`]) under its temporary name. Dropped without [`Closing::commit`], the
/// temporary file is removed.
pub struct Closing {
    path: PathBuf,
    tmp: PathBuf,
    closed: Option<JoinHandle<Result<(), OutputError>>>,
}

impl Closing {
    /// Waits for the close (and sync), then renames the file into place; where they
    /// failed the temporary file is removed.
    pub fn commit(mut self) -> Result<(), OutputError> {
        self.wait()?;
        let done = place(&self.tmp, &self.path);
        if done.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        done
    }

    fn wait(&mut self) -> Result<(), OutputError> {
        let closed = self.closed.take().expect("not committed");
        let done = closed.join().unwrap_or_else(|_| {
            Err(OutputError::format(
                &self.tmp,
                "the thread closing it panicked",
            ))
        });
        if done.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        done
    }
}

impl Drop for Closing {
    fn drop(&mut self) {
        if self.closed.is_some() {
            let _ = self.wait();
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn folder(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("granavg-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    /// Synced in the background, a file appears with all its bytes only on commit, and
    /// no temporary file is left.
    #[test]
    fn a_file_closed_in_the_background_appears_on_commit() {
        let dir = folder("commit");
        let path = dir.join("out.txt");
        let mut f = AtomicFile::create(&path).unwrap();
        let text = "x".repeat(100_000);
        f.writer().write_all(text.as_bytes()).unwrap();
        let closing = f.close_in_background();
        assert!(!path.exists());
        closing.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
        assert_eq!(names(&dir), ["out.txt"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// With `--sync` (the file synced, then the folder), both ways of committing still
    /// place each file whole under its name and leave no temporary name. Other tests of
    /// this binary that write meanwhile only sync too.
    #[test]
    fn synced_files_appear_whole_on_commit() {
        let dir = folder("synced");
        set_sync(true);
        let text = "y".repeat(50_000);
        AtomicFile::write_all(&dir.join("a.txt"), text.as_bytes()).unwrap();
        let mut f = AtomicFile::create(&dir.join("b.txt")).unwrap();
        f.writer().write_all(text.as_bytes()).unwrap();
        let done = f.close_in_background().commit();
        set_sync(false);
        done.unwrap();
        for name in ["a.txt", "b.txt"] {
            assert_eq!(std::fs::read_to_string(dir.join(name)).unwrap(), text);
        }
        assert_eq!(names(&dir), ["a.txt", "b.txt"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// Dropped before its commit (another output failed), neither the file nor its
    /// temporary name is left.
    #[test]
    fn a_file_closed_in_the_background_and_dropped_leaves_nothing() {
        let dir = folder("drop");
        let path = dir.join("out.txt");
        let mut f = AtomicFile::create(&path).unwrap();
        f.writer().write_all(b"partial").unwrap();
        drop(f.close_in_background());
        assert_eq!(names(&dir), Vec::<String>::new());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
