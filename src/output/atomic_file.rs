//! Files that appear complete or not at all (placed as `granavg_readers::placed_file`
//! places every file granavg writes).

use super::error::OutputError;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;

use granavg_readers::placed_file::{finish as finish_file, place as place_file};

/// [`finish_file`] with the error naming `tmp`.
fn finish(w: BufWriter<File>, tmp: &Path) -> Result<(), OutputError> {
    finish_file(w).map_err(|e| OutputError::io(tmp, e))
}

/// [`place_file`] with the error naming the path it concerns.
fn place(tmp: &Path, path: &Path) -> Result<(), OutputError> {
    place_file(tmp, path).map_err(|(p, e)| OutputError::io(p, e))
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
        // Named by the output it would become: the hidden temporary name is ours, not the
        // user's.
        let file = File::create(&tmp).map_err(|e| OutputError::io(path, e))?;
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

    /// Flushes and closes the file (syncing it where `--sync` asks) and renames it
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
    /// returned [`Closing`] renames it into place. With `--sync`, the sync (2.5–5 ms per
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
/// with `--sync`) under its temporary name. Dropped without [`Closing::commit`], the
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
        granavg_readers::placed_file::set_sync(true);
        let text = "y".repeat(50_000);
        AtomicFile::write_all(&dir.join("a.txt"), text.as_bytes()).unwrap();
        let mut f = AtomicFile::create(&dir.join("b.txt")).unwrap();
        f.writer().write_all(text.as_bytes()).unwrap();
        let done = f.close_in_background().commit();
        granavg_readers::placed_file::set_sync(false);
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
