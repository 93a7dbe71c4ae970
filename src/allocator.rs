//! The process's settings of the system allocator.

/// Extra bytes each growth of an allocator heap takes beyond the request.
///
/// glibc grows a thread's heap by the request plus 128 KiB (`M_TOP_PAD`), one `mprotect` per
/// growth: one run of the bench snapshot made 546 of them, while the parser threads and the
/// engine's workers filled their buffers. Each changes the address space under the lock
/// that the other thread's page faults wait on. Taking 32 MiB at a time made them 23. The
/// pages are only reserved until they are touched, so no more memory is used; only the
/// growths are fewer.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const TOP_PAD: libc::c_int = 32 << 20;

/// Blocks up to this size come from the allocator's heaps, not from a mapping of their own.
///
/// glibc maps every block of 128 KiB or more on its own and unmaps it when it is freed, so
/// a freed block's pages never serve a later request: the resolved contacts (11 MB), freed
/// when `finish` starts, went back to the kernel, and the tables and output buffers
/// allocated after them were all fresh pages (a first touch costs ~1.5 µs here, far more
/// when the memory was freed seconds before: bench/performance-notes.md, session 12). From
/// the heaps, they reuse those pages: 9 350 → 8 450 page faults per bench run, peak RSS
/// 109 → 105 MB. glibc allows at most 32 MiB here; larger blocks are still mapped.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const MMAP_THRESHOLD: libc::c_int = 32 << 20;

/// The free memory at a heap's top that glibc keeps instead of handing it back at each
/// `free`. [`release_free_pages`] hands it back once, at the end of a run.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const TRIM_THRESHOLD: libc::c_int = 1 << 30;

/// Grows the allocator's heaps in large steps (see [`TOP_PAD`]) and serves large blocks
/// from them (see [`MMAP_THRESHOLD`]); call it first thing in `main`, before any thread is
/// started.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub fn configure() {
    // SAFETY: mallopt only changes settings of glibc's allocator, and no other thread
    // exists yet to allocate meanwhile.
    unsafe {
        libc::mallopt(libc::M_TOP_PAD, TOP_PAD);
        libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD);
        libc::mallopt(libc::M_TRIM_THRESHOLD, TRIM_THRESHOLD);
    }
}

/// Other allocators keep their own ways.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn configure() {}

/// Hands the pages of memory freed but kept in the allocator's heaps back to the kernel.
///
/// glibc keeps what a run frees in its heaps, and the kernel frees those pages when the
/// process exits: serially, after the last output is in place, 2–3 ms on the bench
/// snapshot. `average` calls this on a second thread while the outputs close, when no
/// thread has work left, so that the exit finds them gone.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub fn release_free_pages() {
    // SAFETY: malloc_trim only returns free memory of glibc's own heaps to the kernel; it
    // takes each heap's lock, so other threads may allocate and free meanwhile.
    unsafe {
        libc::malloc_trim(0);
    }
}

/// Other allocators keep their own ways.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn release_free_pages() {}
