//! Files that appear complete or not at all.

use super::error::OutputError;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::thread::JoinHandle;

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

    /// Flushes, syncs and renames the file into place.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let w = self.writer.take().expect("not committed");
        let file = w
            .into_inner()
            .map_err(|e| OutputError::io(&self.tmp, e.into_error()))?;
        file.sync_all().map_err(|e| OutputError::io(&self.tmp, e))?;
        drop(file);
        std::fs::rename(&self.tmp, &self.path).map_err(|e| OutputError::io(&self.path, e))
    }

    /// Flushes and syncs the file on a thread of its own, so that the caller (a thread of
    /// the pool that formats the other outputs) does not wait for the disk; the returned
    /// [`Closing`] renames it into place. `sync_all` took 2.5–5 ms per output file here,
    /// time in which a worker could format instead.
    pub fn close_in_background(mut self) -> Closing {
        let w = self.writer.take().expect("not committed");
        let tmp = self.tmp.clone();
        let sync = std::thread::spawn(move || {
            let file = w
                .into_inner()
                .map_err(|e| OutputError::io(&tmp, e.into_error()))?;
            file.sync_all().map_err(|e| OutputError::io(&tmp, e))
        });
        Closing {
            path: std::mem::take(&mut self.path),
            tmp: std::mem::take(&mut self.tmp),
            sync: Some(sync),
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

/// A file of [`AtomicFile::close_in_background`]: being flushed and synced under its
/// temporary name. Dropped without [`Closing::commit`], the temporary file is removed.
pub struct Closing {
    path: PathBuf,
    tmp: PathBuf,
    sync: Option<JoinHandle<Result<(), OutputError>>>,
}

impl Closing {
    /// Waits for the sync, then renames the file into place; on a failed sync the
    /// temporary file is removed.
    pub fn commit(mut self) -> Result<(), OutputError> {
        self.wait()?;
        std::fs::rename(&self.tmp, &self.path).map_err(|e| OutputError::io(&self.path, e))
    }

    fn wait(&mut self) -> Result<(), OutputError> {
        let sync = self.sync.take().expect("not committed");
        let done = sync.join().unwrap_or_else(|_| {
            Err(OutputError::format(
                &self.tmp,
                "the thread syncing it panicked",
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
        if self.sync.is_some() {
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
