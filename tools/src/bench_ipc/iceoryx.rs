//! The iceoryx2 side of `vctp bench ipc`: the pipeline's own `StreamPublisher` /
//! `StreamSubscriber` (as the daemons use them) on a `[u8]` stream whose header is
//! the increments header (`stamp_ns` = the sender's t0, `map_id` = the checksum,
//! `flags` = 1 for a warm-up message). The receiver waits on a WaitSet.

use super::child::Tally;
use super::{Message, Sender, SERVICE};
use anyhow::{bail, Result};
use ipc_types::transport::settings::StreamSettings;
use ipc_types::transport::{
    attach_error, create_node, create_waitset, prefault, wait_once, StreamPublisher,
    StreamSubscriber, Wake,
};
use ipc_types::MapIncrementHeader;
use std::time::{Duration, Instant};

/// The stream's settings: one subscriber, a buffer of 16 (a receiver descheduled for
/// 16 periods loses messages: safe overflow, as in the pipeline).
fn settings(max_bytes: usize) -> StreamSettings {
    StreamSettings {
        name: SERVICE,
        history_size: 0,
        subscriber_max_buffer_size: 16,
        subscriber_buffer_size: 16,
        max_subscribers: 1,
        max_publishers: 1,
        initial_max_slice_len: max_bytes,
    }
}

/// The sending side.
pub(crate) struct IceSender {
    publisher: StreamPublisher<u8, MapIncrementHeader>,
    _node: iceoryx2::node::Node<iceoryx2::prelude::ipc::Service>,
}

impl IceSender {
    /// Creates the publisher under `prefix` (loans up to `max_bytes`), waits for the
    /// child's subscriber and, with `prefault`, touches the data segment's pages.
    pub(crate) fn connect(prefix: &str, max_bytes: usize, prefault_pages: bool) -> Result<Self> {
        let node = create_node("bench_ipc_pub", Some(prefix))?;
        let publisher = StreamPublisher::create(&node, &settings(max_bytes))?;
        let by = Instant::now() + Duration::from_secs(10);
        while publisher.subscriber_count() < 1 {
            if Instant::now() > by {
                bail!("the iceoryx2 receiver never connected");
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        if prefault_pages {
            prefault::populate_shm_mappings(prefix)?;
        }
        Ok(Self {
            publisher,
            _node: node,
        })
    }
}

impl IceSender {
    /// Tells the receiver that nothing more comes (a message with `flags` = 2).
    pub(crate) fn finish(&mut self) -> Result<()> {
        let header = MapIncrementHeader {
            flags: END_FLAG,
            ..Default::default()
        };
        self.publisher.publish_slice(header, &[0u8; 16])?;
        Ok(())
    }
}

/// `flags` of the last message of a run.
const END_FLAG: u32 = 2;

impl Sender for IceSender {
    fn send(&mut self, m: &Message<'_>, t0_ns: u64) -> Result<()> {
        let header = MapIncrementHeader {
            stamp_ns: t0_ns,
            map_id: m.checksum,
            flags: u32::from(m.warmup),
            ..Default::default()
        };
        self.publisher.publish_slice(header, m.bytes)?;
        Ok(())
    }
}

/// Receives `expected` messages on `prefix` into `tally` (WaitSet wake-up, drain,
/// receive all), with `prefault_pages` pre-faulting the mapped segments after the
/// first (warm-up) message.
pub(crate) fn receive(
    prefix: &str,
    expected: usize,
    prefault_pages: bool,
    tally: &mut Tally,
) -> Result<()> {
    let node = create_node("bench_ipc_sub", Some(prefix))?;
    let sub: StreamSubscriber<u8, MapIncrementHeader> =
        StreamSubscriber::create(&node, &settings(16))?;
    let ws = create_waitset()?;
    let _g = ws
        .attach_notification(sub.listener())
        .map_err(attach_error)?;
    println!("READY");
    // Until every message or the end message (after lost ones) arrived.
    let end = Instant::now() + Duration::from_secs(600);
    let mut prefaulted = false;
    while tally.total() < expected && Instant::now() < end {
        if wait_once(&ws, Duration::from_millis(100))? == Wake::Terminate {
            break;
        }
        sub.drain_events()?;
        while let Some(s) = sub.receive()? {
            let now = ipc_types::monotonic_ns();
            let h = *s.user_header();
            if h.flags == END_FLAG {
                return Ok(());
            }
            let warmup = h.flags == 1;
            // `stamp_ns`: before the copy into the loan; `sent_ns`: stamped by
            // the publisher once the payload is in the loan, just before sending.
            tally.record(
                s.payload(),
                h.map_id,
                warmup,
                (
                    now.saturating_sub(h.stamp_ns),
                    Some(now.saturating_sub(h.sent_ns)),
                ),
            );
            drop(s);
            // Once, after the first message (the segment is mapped by then): the
            // call walks every page of the mapping (≈ ms for tens of MB), so a call
            // per message made the receiver fall behind and lose samples.
            if warmup && prefault_pages && !prefaulted {
                prefault::populate_shm_mappings(prefix)?;
                prefaulted = true;
            }
        }
    }
    Ok(())
}
