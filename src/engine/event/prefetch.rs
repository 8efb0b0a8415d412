//! Software prefetch: a hint that a cache line will be read soon. At large
//! N every event lands on a random grain, so its records are DRAM misses;
//! asking for the records of the next few events while the current one is
//! processed overlaps those misses instead of paying them one after another.
//! A prefetch never faults and never changes a result.

/// Asks for the cache lines holding `r`: its first and its last byte, as
/// a 48-byte record straddles two 64-byte lines half of the time.
#[inline(always)]
pub fn prefetch<T>(r: &T) {
    let first = (r as *const T).cast::<i8>();
    line(first);
    // A record no larger than its alignment (a divisor of the line) sits in
    // one line.
    if std::mem::size_of::<T>() > std::mem::align_of::<T>() {
        line(first.wrapping_add(std::mem::size_of::<T>() - 1));
    }
}

#[inline(always)]
fn line(p: *const i8) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: `_mm_prefetch` only hints the cache: a prefetch of any
    // address neither faults nor writes (`p` is within a live reference).
    unsafe {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        _mm_prefetch::<_MM_HINT_T0>(p);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}
