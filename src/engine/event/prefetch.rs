//! Software prefetch: a hint that a cache line will be read soon. At large
//! N every event lands on a random grain, so its records are DRAM misses;
//! asking for the records of the next few events while the current one is
//! processed overlaps those misses instead of paying them one after another.
//! A prefetch never faults and never changes a result.

/// Asks for the cache line holding `r`.
#[inline(always)]
pub fn prefetch<T>(r: &T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `_mm_prefetch` only hints the cache; `r` is a valid reference,
    // and a prefetch of any address neither faults nor writes.
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T0>((r as *const T).cast::<i8>());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = r;
}
