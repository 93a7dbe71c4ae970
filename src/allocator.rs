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

/// Grows the allocator's heaps in large steps (see [`TOP_PAD`]); call it first thing in
/// `main`, before any thread is started.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub fn grow_heaps_in_large_steps() {
    // SAFETY: mallopt only changes a setting of glibc's allocator, and no other thread
    // exists yet to allocate meanwhile.
    unsafe {
        libc::mallopt(libc::M_TOP_PAD, TOP_PAD);
    }
}

/// Other allocators keep their own ways.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn grow_heaps_in_large_steps() {}

/// Hands the pages of memory freed but kept in the allocator's heaps back to the kernel.
///
/// glibc keeps what a run frees in its heaps, and the kernel frees those pages when the
/// process exits: serially, after the last output is in place, 2–3 ms on the bench
/// snapshot. `average` calls this on a second thread while the outputs sync, when no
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
