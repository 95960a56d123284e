//! Pre-faulting the shared memory a process has mapped (docs/design.md §10, issue
//! 25): the first touch of each 4 KiB page of an iceoryx2 data segment costs the
//! toucher a page fault (≈ 0.5 µs; ≈ 0.4 ms for a 3 MB sample), which lands in the
//! latency of whichever message first uses that part of the segment. Asking the
//! kernel to populate every page of the `/dev/shm` mappings of a prefix up front
//! (`madvise(MADV_POPULATE_READ)`, Linux ≥ 5.14; pages already mapped cost nothing)
//! moves that cost to start-up. Call it after a port is connected and again when a
//! publisher's data segment grew (PowerOfTwo reallocation: a new mapping).

use super::error::TransportError;

/// What [`populate_shm_mappings`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Prefaulted {
    /// Mappings of `/dev/shm/<prefix>…` found.
    pub mappings: usize,
    /// Their total size, bytes.
    pub bytes: usize,
    /// Mappings the kernel refused to populate (old kernel: the page faults stay).
    pub refused: usize,
}

/// The `(start, end)` address ranges of `maps` (the text of `/proc/self/maps`)
/// that map a file under `/dev/shm/` whose name starts with `prefix`.
pub fn shm_ranges(maps: &str, prefix: &str) -> Vec<(usize, usize)> {
    let wanted = format!("/dev/shm/{prefix}");
    maps.lines()
        .filter_map(|l| {
            let mut f = l.split_whitespace();
            let range = f.next()?;
            let path = f.nth(4)?;
            if !path.starts_with(&wanted) {
                return None;
            }
            let (a, b) = range.split_once('-')?;
            let a = usize::from_str_radix(a, 16).ok()?;
            let b = usize::from_str_radix(b, 16).ok()?;
            (b > a).then_some((a, b))
        })
        .collect()
}

/// Populates the page tables of every `/dev/shm` mapping of this process whose
/// file name starts with `prefix` (the iceoryx2 prefix of the pipeline), without
/// changing their contents. Never blocks on other processes; cheap when repeated.
pub fn populate_shm_mappings(prefix: &str) -> Result<Prefaulted, TransportError> {
    let maps = std::fs::read_to_string("/proc/self/maps")
        .map_err(|e| TransportError::io("/proc/self/maps", "read", e))?;
    let mut out = Prefaulted::default();
    for (start, end) in shm_ranges(&maps, prefix) {
        out.mappings += 1;
        out.bytes += end - start;
        // SAFETY: MADV_POPULATE_READ only faults in the pages of a range this
        // process has mapped (read from /proc/self/maps just now); it neither
        // writes nor unmaps anything, and an unmapped or changed range makes it
        // fail with ENOMEM/EFAULT, which is counted, not acted on.
        #[allow(unsafe_code)]
        let rc = unsafe {
            libc::madvise(
                start as *mut libc::c_void,
                end - start,
                libc::MADV_POPULATE_READ,
            )
        };
        if rc != 0 {
            out.refused += 1;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_only_the_prefix_mappings() {
        let maps = "\
7f0000000000-7f0000400000 rw-s 00000000 00:1a 12 /dev/shm/vtest_1_abc.data
7f0000400000-7f0000401000 r--s 00000000 00:1a 13 /dev/shm/other_1_abc.data
7f0000500000-7f0000600000 r--p 00000000 08:01 14 /usr/lib/libc.so.6
7f0000600000-7f0000601000 rw-p 00000000 00:00 0
";
        assert_eq!(
            shm_ranges(maps, "vtest_"),
            vec![(0x7f00_0000_0000, 0x7f00_0040_0000)]
        );
        assert!(shm_ranges(maps, "none_").is_empty());
    }

    #[test]
    fn populating_nothing_is_fine() {
        let r = populate_shm_mappings("no_such_prefix_for_this_test_").unwrap();
        assert_eq!(r, Prefaulted::default());
    }
}
