//! The outputs of an earlier run in the output folder, put out of the way before a run.

use std::path::{Path, PathBuf};
use std::thread::JoinHandle;

/// Outputs of an earlier run, moved aside under hidden names at once and deleted on a thread
/// of their own.
///
/// A run must not leave an earlier run's outputs looking like its own, so they go before any
/// work starts. Deleting them there cost 2–4 ms per file (ext4 frees the blocks of a file
/// just written and synced), 8 ms for the bench's three outputs, all of it before the first
/// byte was read. A rename is a metadata update, and fails where the delete would (a folder
/// not writable), so the error still comes first; the deletes then overlap the reading.
pub struct StaleOutputs {
    deleting: Option<JoinHandle<()>>,
}

impl StaleOutputs {
    /// Moves each of `names` that exists in `dir` aside and starts deleting them; an error
    /// names the output that could not be moved.
    pub fn clear(dir: &Path, names: &[&str]) -> Result<StaleOutputs, (PathBuf, std::io::Error)> {
        let mut moved = Vec::new();
        for name in names {
            let path = dir.join(name);
            match std::fs::symlink_metadata(&path) {
                Err(_) => continue,
                Ok(m) if m.is_dir() => {
                    moved
                        .into_iter()
                        .for_each(|p| drop(std::fs::remove_file(p)));
                    let e = std::io::Error::other("a folder is in the way of the output");
                    return Err((path, e));
                }
                Ok(_) => {}
            }
            let aside = dir.join(format!(".{name}.stale-{}", std::process::id()));
            if let Err(e) = std::fs::rename(&path, &aside) {
                // Whatever was moved aside is deleted all the same.
                moved
                    .into_iter()
                    .for_each(|p| drop(std::fs::remove_file(p)));
                return Err((path, e));
            }
            moved.push(aside);
        }
        let deleting = (!moved.is_empty()).then(|| {
            std::thread::spawn(move || {
                for p in moved {
                    // Hidden and named as stale: one left behind (a full disk, say) is
                    // never mistaken for an output.
                    let _ = std::fs::remove_file(p);
                }
            })
        });
        Ok(StaleOutputs { deleting })
    }

    /// Waits until the deletes are done.
    pub fn finish(mut self) {
        self.wait();
    }

    fn wait(&mut self) {
        if let Some(h) = self.deleting.take() {
            let _ = h.join();
        }
    }
}

impl Drop for StaleOutputs {
    /// A run that ends early (an error) still leaves no stale file behind.
    fn drop(&mut self) {
        self.wait();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn earlier_outputs_are_gone_and_others_kept() {
        let dir = std::env::temp_dir().join(format!("granavg-stale-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for name in ["fields.csv", "fields.json", "notes.txt"] {
            std::fs::write(dir.join(name), name).unwrap();
        }
        let stale = StaleOutputs::clear(&dir, &["fields.csv", "fields.json", "fields.vtr"]);
        stale.map_err(|e| e.1).unwrap().finish();
        let mut left: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        left.sort();
        assert_eq!(left, ["notes.txt"]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
