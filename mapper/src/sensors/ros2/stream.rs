//! A read bag's clouds streamed again from its storage files, in time order, with
//! bounded memory (docs/reliability.md §5): the first pass ([`super::bag`]) kept
//! only each cloud's stamp, frame and size; a scan pass reads the files again in
//! file order and hands each cloud over as soon as it is the next in time order.
//! A cloud that comes early (the bag is not in stamp order) is held only while the
//! clouds held stay within [`WINDOW_BYTES`] of the next one; a cloud beyond is
//! skipped and read by a further pass over the files. A bag in stamp order (the
//! usual case) is read once per scan pass, holding nothing.

use std::ops::Range;
use std::path::PathBuf;
use std::sync::Arc;

use super::bag::{classify, visit_mcap, Role, Topic, Visitor};
use super::{BagError, BagOptions, CloudMessage};
use terrain::recording::ReadLimits;

/// Most bytes of early clouds held while streaming in time order.
pub const WINDOW_BYTES: u64 = 64 << 20;

/// One MCAP storage input of a bag.
#[derive(Debug, Clone)]
pub enum McapInput {
    /// A file, read again at each pass.
    File(PathBuf),
    /// Bytes in memory ([`super::decode_bag`]).
    Bytes(Arc<[u8]>),
}

/// Where a bag's clouds are read from again.
#[derive(Debug, Clone)]
pub enum CloudSource {
    /// MCAP inputs, in the bag's order.
    Mcap(Vec<McapInput>),
    /// sqlite3 files, in the bag's order.
    Db3(Vec<PathBuf>),
}

impl Default for CloudSource {
    fn default() -> Self {
        Self::Mcap(Vec::new())
    }
}

/// The error for a bag whose files no longer give the clouds of the first pass.
pub(super) fn changed(what: &str) -> BagError {
    BagError::Storage(format!("the bag changed while it was read: {what}"))
}

/// The clouds of the points topic in file order, to `on` (file-order index, CDR
/// bytes) until it says stop.
struct Clouds<'a, F> {
    options: &'a BagOptions,
    next: usize,
    stopped: bool,
    on: F,
}

impl<F: FnMut(usize, &[u8]) -> Result<bool, BagError>> Visitor for Clouds<'_, F> {
    fn limits(&self) -> &ReadLimits {
        &self.options.limits
    }

    fn topic(&mut self, topic: &Topic<'_>) -> Result<Role, BagError> {
        classify(self.options, topic)
    }

    fn wants(&self, role: Role) -> bool {
        role == Role::Points
    }

    fn message(&mut self, role: Role, data: &[u8]) -> Result<bool, BagError> {
        if role != Role::Points || self.stopped {
            return Ok(!self.stopped);
        }
        let index = self.next;
        self.next += 1;
        let go_on = (self.on)(index, data)?;
        self.stopped = !go_on;
        Ok(go_on)
    }
}

/// Every cloud of `source` in file order to `on` until it returns `false`; errors
/// name the file.
fn for_each_cloud(
    source: &CloudSource,
    options: &BagOptions,
    on: impl FnMut(usize, &[u8]) -> Result<bool, BagError>,
) -> Result<(), BagError> {
    let mut clouds = Clouds {
        options,
        next: 0,
        stopped: false,
        on,
    };
    match source {
        CloudSource::Mcap(inputs) => {
            for input in inputs {
                match input {
                    McapInput::File(path) => {
                        visit_mcap(input, &mut clouds).map_err(|e| e.in_file(path))?;
                    }
                    McapInput::Bytes(_) => visit_mcap(input, &mut clouds)?,
                }
                if clouds.stopped {
                    break;
                }
            }
        }
        CloudSource::Db3(files) => {
            for path in files {
                super::db3::read_db3(path, &mut clouds).map_err(|e| e.in_file(path))?;
                if clouds.stopped {
                    break;
                }
            }
        }
    }
    Ok(())
}

/// How the clouds of a bag (time order) map to file order, for [`stream`].
#[derive(Debug, Clone)]
pub(super) struct Order {
    /// Time-order position of each file-order index.
    rank_of: Vec<usize>,
    /// `bytes_before[r]`: bytes of the clouds of positions `0..r`.
    bytes_before: Vec<u64>,
}

impl Order {
    /// The order of `clouds` (time order, each with its file-order index).
    pub(super) fn new(clouds: &[CloudMessage]) -> Self {
        let mut rank_of = vec![usize::MAX; clouds.len()];
        let mut bytes_before = Vec::with_capacity(clouds.len() + 1);
        let mut total = 0u64;
        bytes_before.push(0);
        for (r, c) in clouds.iter().enumerate() {
            if let Some(slot) = rank_of.get_mut(c.index) {
                *slot = r;
            }
            total += c.bytes;
            bytes_before.push(total);
        }
        Self {
            rank_of,
            bytes_before,
        }
    }
}

/// Hands the clouds of time-order positions `wanted` to `on` (position, CDR bytes)
/// in time order (see the module docs). `on`'s error ends the stream.
pub(super) fn stream<E: From<BagError>>(
    source: &CloudSource,
    options: &BagOptions,
    order: &Order,
    wanted: Range<usize>,
    mut on: impl FnMut(usize, &[u8]) -> Result<(), E>,
) -> Result<(), E> {
    let mut next = wanted.start;
    let mut held: std::collections::BTreeMap<usize, Vec<u8>> = Default::default();
    let mut failed: Option<E> = None;
    while next < wanted.end {
        let before = next;
        let pass = for_each_cloud(source, options, |index, data| {
            let Some(&rank) = order.rank_of.get(index) else {
                return Err(changed("more point clouds than at the first pass"));
            };
            if rank < next || rank >= wanted.end {
                return Ok(true);
            }
            if rank > next {
                let window = order.bytes_before[rank + 1] - order.bytes_before[next];
                if window <= WINDOW_BYTES && !held.contains_key(&rank) {
                    held.insert(rank, data.to_vec());
                }
                return Ok(true);
            }
            let mut give = |r: usize, d: &[u8]| match on(r, d) {
                Ok(()) => true,
                Err(e) => {
                    failed = Some(e);
                    false
                }
            };
            if !give(rank, data) {
                return Ok(false);
            }
            next += 1;
            while let Some(d) = held.remove(&next) {
                if !give(next, &d) {
                    return Ok(false);
                }
                next += 1;
            }
            Ok(next < wanted.end)
        });
        if let Some(e) = failed.take() {
            return Err(e);
        }
        pass?;
        if next == before && next < wanted.end {
            return Err(changed("a point cloud of the first pass is missing").into());
        }
    }
    Ok(())
}
