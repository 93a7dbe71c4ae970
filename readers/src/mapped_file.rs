//! A file mapped into memory, unmapped on all threads of the rayon pool.

use memmap2::{Mmap, UncheckedAdvice};
use rayon::prelude::*;
use std::fs::File;
use std::ops::Deref;

/// Maps at least this long drop their page-table entries in parallel before the unmap.
const PARALLEL_UNMAP_BYTES: usize = 8 << 20;

/// A read-only map of a whole file.
///
/// Unmapping removes one page-table entry per 4 KiB page: the inputs of the bench snapshot
/// (70 MB) took 2.5–6 ms to unmap on one thread, at the end of a one-snapshot run while
/// the other thread waited (docs/performance.md). Dropped, a large map first removes its
/// entries in one piece per thread of the current rayon pool, so that the unmap itself
/// has nothing left to do.
pub struct MappedFile(Mmap);

impl MappedFile {
    /// Maps the whole of `file`.
    ///
    /// # Safety
    /// As [`Mmap::map`]: the caller accepts that another program writing or truncating the
    /// file changes the bytes or raises SIGBUS (see [`crate::source::Source::open_mapped`]).
    pub unsafe fn map(file: &File) -> std::io::Result<MappedFile> {
        // SAFETY: the caller's, above.
        unsafe { Mmap::map(file) }.map(MappedFile)
    }
}

impl Deref for MappedFile {
    type Target = [u8];

    fn deref(&self) -> &[u8] {
        &self.0
    }
}

impl Drop for MappedFile {
    fn drop(&mut self) {
        let len = self.0.len();
        let threads = rayon::current_num_threads();
        if len < PARALLEL_UNMAP_BYTES || threads < 2 {
            return;
        }
        let piece = len.div_ceil(threads);
        (0..threads).into_par_iter().for_each(|k| {
            let from = k * piece;
            let n = piece.min(len - from);
            // SAFETY: the map is shared and read-only, and nothing reads it any more (this is
            // its drop). MADV_DONTNEED only removes page-table entries: a later read would
            // fault the same bytes back in from the page cache. memmap2 calls the advice
            // unchecked because on a private writable map it would discard changes. Should
            // it fail, the unmap removes the entries as before.
            let _ = unsafe {
                self.0
                    .unchecked_advise_range(UncheckedAdvice::DontNeed, from, n)
            };
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    /// A map large enough to be unmapped in pieces reads the file's bytes, and its drop on
    /// a pool of several threads leaves the file as it was (readable with the same bytes,
    /// and mapped again with them).
    #[test]
    fn a_large_map_reads_the_file_and_drops_in_pieces() {
        let path = std::env::temp_dir().join(format!("granavg-mapped-{}", std::process::id()));
        let bytes: Vec<u8> = (0..PARALLEL_UNMAP_BYTES + 12_345)
            .map(|i| (i % 251) as u8)
            .collect();
        File::create(&path).unwrap().write_all(&bytes).unwrap();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(3)
            .build()
            .unwrap();
        for _ in 0..2 {
            let file = File::open(&path).unwrap();
            // SAFETY: nothing else writes the test's own file.
            let map = unsafe { MappedFile::map(&file) }.unwrap();
            assert!(map[..] == bytes[..]);
            pool.install(|| drop(map));
        }
        assert!(std::fs::read(&path).unwrap() == bytes);
        std::fs::remove_file(&path).unwrap();
    }
}
