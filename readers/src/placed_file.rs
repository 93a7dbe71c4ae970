//! How every file granavg writes is put in place: the outputs of `average`, `accuracy` and
//! `reproduce` (through `granavg::output::AtomicFile`) and the simulator's dumps, scene and
//! restart (`granavg_sim::liggghts_output`). Here because both the simulator and the
//! averaging depend on this crate; the writers themselves name their temporary files.

use std::fs::File;
use std::io::{self, BufWriter};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// Whether a file is on disk before it is renamed into place (`--sync`). Off by default:
/// the rename alone already makes every file appear whole or not at all to every reader,
/// and a failed run leaves nothing that looks complete. What the sync adds is durability
/// across a crash of the operating system, and it costs a flush of the disk's cache
/// (`fsync`: 15–40 ms per run on the AMD host of session 14, where a whole one-snapshot run
/// takes ~100 ms; more on cluster file systems). Outputs can be made again from their
/// inputs, so granavg does what pandas, VTK and the engines' own writers do, and leaves the
/// sync to those who ask for it.
static SYNC: AtomicBool = AtomicBool::new(false);

/// Makes [`finish`] sync each file and [`place`] its folder (the `--sync` flag of the
/// command line, set once before any output).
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
pub fn finish(w: BufWriter<File>) -> io::Result<()> {
    let file = w.into_inner().map_err(|e| e.into_error())?;
    if sync_wanted() {
        file.sync_all()?;
    }
    close_checked(file)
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
/// on disk too. An error comes with the path it concerns: `path`, or its folder.
pub fn place<'a>(tmp: &Path, path: &'a Path) -> Result<(), (&'a Path, io::Error)> {
    std::fs::rename(tmp, path).map_err(|e| (path, e))?;
    if sync_wanted() {
        let dir = match path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        File::open(dir)
            .and_then(|d| d.sync_all())
            .map_err(|e| (dir, e))?;
    }
    Ok(())
}
