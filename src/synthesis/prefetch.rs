//! Asking the processor for memory before it is read. The per-frame path visits each
//! character's state once, one character after another, each apart from the last in memory:
//! its first reads of a character's foot state and of its clip's contact row were cache misses,
//! the largest single costs of the foot placement, and its first writes of the joint outputs
//! the largest of the sampling's (`perf annotate` on the stress example). Asked for before the
//! pose is sampled, they arrive while the sampling runs.

/// Prefetches every cache line of `value` (x86-64; elsewhere nothing).
pub(crate) fn prefetch<T>(value: &T) {
    prefetch_bytes((value as *const T).cast(), std::mem::size_of::<T>());
}

/// Prefetches every cache line of `values` (x86-64; elsewhere nothing).
pub(crate) fn prefetch_slice<T>(values: &[T]) {
    prefetch_bytes(values.as_ptr().cast(), std::mem::size_of_val(values));
}

/// Prefetches the cache lines of the `len` bytes from `start` (x86-64; elsewhere nothing).
fn prefetch_bytes(start: *const u8, len: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        // A 64-byte line holds the start of each step; the last line may start past `len`'s
        // last full step.
        for offset in (0..len.max(1))
            .step_by(64)
            .chain(std::iter::once(len.saturating_sub(1)))
        {
            // SAFETY: SSE is part of x86-64's baseline, and a prefetch reads nothing into a
            // register: it cannot fault, whatever the address.
            unsafe { _mm_prefetch::<_MM_HINT_T0>(start.wrapping_add(offset).cast()) };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (start, len);
}
