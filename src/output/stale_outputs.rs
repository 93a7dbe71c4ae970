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
    /// The plots folder, where earlier plots were moved aside in it.
    plots: Option<PathBuf>,
}

/// The folder `--plots` writes into, inside the output folder.
pub const PLOTS: &str = "plots";

/// The plots in `plots`: its `.svg` files that granavg wrote (they end with its mark,
/// [`super::plots::PLOT_MARK`]; any other file there is the user's and stays). A run's plots
/// are named after its columns, so an earlier
/// run's plots are not all replaced by a later one (a 3D run's `sigma_zz.svg` after a 2D
/// run), and one without `--plots` replaces none: every one of them is an earlier run's.
fn plot_files(plots: &Path) -> Vec<PathBuf> {
    let Ok(entries) = std::fs::read_dir(plots) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.file_type().is_ok_and(|t| t.is_file()))
        .map(|e| e.path())
        .filter(|p| {
            p.extension().is_some_and(|x| x == "svg")
                && !p
                    .file_name()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .starts_with('.')
                && super::plots::is_granavg_plot(p)
        })
        .collect();
    files.sort();
    files
}

/// Renames `path` to a hidden stale name in its folder and notes it in `moved`; where the
/// rename fails, whatever was moved aside before is deleted all the same, and the error
/// names `path`.
fn move_aside(path: PathBuf, moved: &mut Vec<PathBuf>) -> Result<(), (PathBuf, std::io::Error)> {
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let aside = path.with_file_name(format!(".{name}.stale-{}", std::process::id()));
    if let Err(e) = std::fs::rename(&path, &aside) {
        moved.drain(..).for_each(|p| drop(std::fs::remove_file(p)));
        return Err((path, e));
    }
    moved.push(aside);
    Ok(())
}

impl StaleOutputs {
    /// Moves each of `names` that exists in `dir` aside, and every plot in `dir/plots`
    /// (see [`plot_files`]), and starts deleting them; an error names the output that could
    /// not be moved. The plots folder goes too where nothing else is left in it.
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
            move_aside(path, &mut moved)?;
        }
        let plots = dir.join(PLOTS);
        let mut plots_moved = false;
        for path in plot_files(&plots) {
            move_aside(path, &mut moved)?;
            plots_moved = true;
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
        Ok(StaleOutputs {
            deleting,
            plots: plots_moved.then_some(plots),
        })
    }

    /// Deletes the outputs a failed run wrote: each of `names` in `dir`, and the plots.
    pub fn remove_written(dir: &Path, names: &[&str]) {
        for name in names {
            let _ = std::fs::remove_file(dir.join(name));
        }
        let plots = dir.join(PLOTS);
        for path in plot_files(&plots) {
            let _ = std::fs::remove_file(path);
        }
        let _ = std::fs::remove_dir(plots);
    }

    /// Waits until the deletes are done.
    pub fn finish(mut self) {
        self.wait();
    }

    fn wait(&mut self) {
        if let Some(h) = self.deleting.take() {
            let _ = h.join();
        }
        if let Some(plots) = self.plots.take() {
            // Only where it is empty now, after the run: the run's own plots or a file of
            // the user's keep it (before the run's plots were written, this could take the
            // folder away under them).
            let _ = std::fs::remove_dir(plots);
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
