//! The `vctp` binary's global allocator: the system allocator wrapped by [`cap::Cap`],
//! which keeps one atomic count of the live heap bytes (one atomic add per allocation
//! and per free; no limit is set). Benchmarks read [`live_bytes`] before and after
//! building something to measure what it holds (`vctp bench scale`).

use cap::Cap;
use std::alloc::System;

#[global_allocator]
static ALLOCATOR: Cap<System> = Cap::new(System, usize::MAX);

/// Heap bytes currently allocated by this process (all threads), as requested from
/// the allocator (without the allocator's own per-block overhead).
pub fn live_bytes() -> usize {
    ALLOCATOR.allocated()
}

#[cfg(test)]
mod tests {
    #[test]
    fn counts_a_live_vector() {
        // Other test threads allocate and free concurrently, so test a bound that holds
        // whatever they do: while the 64 MiB vector lives, the count includes it.
        let v = vec![1u8; 64 << 20];
        assert!(super::live_bytes() >= v.len());
        drop(v);
    }
}
