//! A hint to the CPU to start loading memory a tick will soon need.
//!
//! A component's own state lies wherever its `build` allocated it, so a tick loop that walks
//! thousands of them waits on memory at every step; the engine's own arrays are read in order and the
//! hardware prefetches those by itself. Asking for a component's first cache lines a few nodes ahead
//! overlaps those waits.

/// The cache lines asked for at each component: its struct and what usually follows it on the heap.
const LINES: usize = 2;

/// Starts loading the first [`LINES`] cache lines at `p`. It never faults and changes nothing a
/// program can observe but its speed.
#[inline(always)]
pub(crate) fn prefetch<T: ?Sized>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        let p = p as *const u8 as *const i8;
        for line in 0..LINES {
            // SAFETY: a prefetch is a hint: it reads nothing into the program and never faults,
            // whatever the address (`wrapping_add` keeps the pointer arithmetic defined).
            unsafe { _mm_prefetch::<_MM_HINT_T0>(p.wrapping_add(64 * line)) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}
