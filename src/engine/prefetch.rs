//! A hint that memory will be read soon.
//!
//! The engine reads particles and resolved contacts in orders the hardware prefetcher cannot
//! guess (a contact's partner anywhere in the snapshot). Asking for those lines a few items
//! ahead lets the core go on meanwhile; a plain load in their place (into `black_box`) made
//! the loop wait for each line at the load itself.

/// Bytes of a cache line on the machines this is tuned for.
const LINE: usize = 64;

/// Asks for every cache line that `x` lies in. No effect but on the cache, on any target.
#[inline(always)]
pub fn prefetch<T>(x: &T) {
    let start = std::ptr::from_ref(x) as usize;
    let end = start + std::mem::size_of::<T>().max(1);
    let mut line = start & !(LINE - 1);
    while line < end {
        prefetch_address(line);
        line += LINE;
    }
}

#[inline(always)]
fn prefetch_address(address: usize) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing into the program and never faults, whatever the
    // address.
    unsafe {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        _mm_prefetch::<_MM_HINT_T0>(address as *const i8);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = address;
}
