//! Signals the binary turns into error lines.

/// Turns SIGBUS into one error line and exit status 1, and says whether that worked (only
/// then may inputs be mapped into memory).
///
/// An input mapped with `Source::open_mapped` that another program truncates while it is
/// being read (a simulation started again into the same dump, say) raises SIGBUS where the
/// parser touches a page past the new end. Left alone, that kills the process with "Bus
/// error" and no word of which run or why. Outputs are only ever renamed into place after
/// every input has been read, so exiting here leaves no output that looks complete.
#[cfg(unix)]
pub fn report_truncated_inputs() -> bool {
    extern "C" fn on_sigbus(_: libc::c_int) {
        const MSG: &[u8] = b"an input file was truncated while it was being read \
(did another program rewrite it?): no outputs written\n";
        // SAFETY: write(2) and _exit(2) are async-signal-safe; MSG is static.
        unsafe {
            libc::write(2, MSG.as_ptr().cast(), MSG.len());
            libc::_exit(1);
        }
    }
    // SAFETY: a zeroed sigaction is a valid "no flags, empty mask" value, the handler is an
    // `extern "C" fn(c_int)` as sa_sigaction expects without SA_SIGINFO, and the pointers
    // passed live across the calls.
    unsafe {
        let mut sa: libc::sigaction = std::mem::zeroed();
        sa.sa_sigaction = on_sigbus as extern "C" fn(libc::c_int) as libc::sighandler_t;
        libc::sigemptyset(&mut sa.sa_mask);
        libc::sigaction(libc::SIGBUS, &sa, std::ptr::null_mut()) == 0
    }
}

/// Elsewhere inputs are read, never mapped.
#[cfg(not(unix))]
pub fn report_truncated_inputs() -> bool {
    false
}
