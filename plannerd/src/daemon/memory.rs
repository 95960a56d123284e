//! Memory marks (I/O: reads `/proc/self/status`): plannerd logs its resident
//! anonymous memory at a few points of a run (first field, first plan, resyncs) at
//! `debug` level, so where its memory goes can be read from a run's log
//! (`VCTP_LOG=plannerd=debug`). Not available off Linux (the mark is skipped).

/// Returns the allocator's free pages to the OS (glibc `malloc_trim`), so memory a
/// planning run or a resync freed is not kept resident by the allocator: glibc
/// keeps freed chunks of a thread's arena (the planning worker's) mapped until
/// trimmed. Called after planning runs and field replacements, never on the
/// retained-update path. A no-op off glibc.
pub(crate) fn release_free_pages() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: malloc_trim takes no pointers and has no preconditions; it only
        // returns free memory of the allocator's arenas to the kernel.
        #[allow(unsafe_code)]
        unsafe {
            libc::malloc_trim(0);
        }
    }
}

/// `RssAnon` of this process from `/proc/self/status`, KiB.
pub(crate) fn rss_anon_kib() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("RssAnon:"))
        .and_then(|v| v.trim().trim_end_matches("kB").trim().parse().ok())
}

/// The allocator's view, MiB: (bytes in use, free bytes it keeps), glibc only.
fn allocator_mib() -> Option<(f64, f64)> {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        // SAFETY: mallinfo2 takes no arguments and returns a plain struct by value.
        #[allow(unsafe_code)]
        let m = unsafe { libc::mallinfo2() };
        let mib = |b: usize| b as f64 / (1024.0 * 1024.0);
        Some((mib(m.uordblks + m.hblkhd), mib(m.fordblks)))
    }
    #[cfg(not(all(target_os = "linux", target_env = "gnu")))]
    {
        None
    }
}

fn allocator_note() -> String {
    allocator_mib().map_or_else(String::new, |(used, free)| {
        format!(" (allocator: {used:.1} MiB in use, {free:.1} MiB free)")
    })
}

/// Logs `RssAnon` at the point `what` (only when debug logging is on).
pub(crate) fn mark(what: &str) {
    mark_noting(what, String::new);
}

/// Logs `RssAnon` with the cost updates applied so far and the planner's heap
/// bytes (its own count), so growth can be told apart from the allocator's.
pub(crate) fn mark_with(what: &str, cost_updates: u64, planner_heap_bytes: usize) {
    mark_noting(what, || {
        format!(
            " after {cost_updates} cost updates; planner heap {:.1} MiB",
            planner_heap_bytes as f64 / (1024.0 * 1024.0)
        )
    });
}

/// Logs `RssAnon` at `what` followed by `note()` (only when debug logging is on).
fn mark_noting(what: &str, note: impl FnOnce() -> String) {
    if !tracing::enabled!(tracing::Level::DEBUG) {
        return;
    }
    if let Some(kib) = rss_anon_kib() {
        tracing::debug!(
            "memory mark {what}: RssAnon {:.1} MiB{}{}",
            kib as f64 / 1024.0,
            note(),
            allocator_note()
        );
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn reads_its_own_rss_anon_on_linux() {
        if cfg!(target_os = "linux") {
            assert!(super::rss_anon_kib().is_some_and(|k| k > 0));
        }
    }
}
