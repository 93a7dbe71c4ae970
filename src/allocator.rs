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
