//! The receiving child of `vctp bench ipc`: per payload size, the one-way latencies of
//! the measured messages (receive time − the sender's `t0_ns`) and how many messages
//! arrived with the right checksum; printed as one JSON line.

use super::{iceoryx, uds, Transport};
use anyhow::Result;
use serde::{Deserialize, Serialize};

/// What a receiver saw of one size.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub(crate) struct Received {
    /// Payload size, bytes.
    pub bytes: usize,
    /// Messages received (warm-up included).
    pub received: usize,
    /// Messages whose checksum matched (warm-up included).
    pub intact: usize,
    /// One-way latencies of the measured messages, ns, in arrival order.
    pub latency_ns: Vec<u64>,
    /// iceoryx2 only: the same messages' latencies from the header's `sent_ns`,
    /// stamped once the payload is in the loan, ns — what a producer that builds
    /// its payload in the loan pays (costd's cost updates, `publish_with`).
    #[serde(default)]
    pub in_loan_ns: Vec<u64>,
}

/// Word-wise multiply-rotate hash of `bytes` (fast enough for 3 MB per message).
pub(crate) fn checksum(bytes: &[u8]) -> u64 {
    let mut h: u64 = bytes.len() as u64;
    let mut chunks = bytes.chunks_exact(8);
    for c in &mut chunks {
        let mut w = [0u8; 8];
        w.copy_from_slice(c);
        h = (h.rotate_left(5) ^ u64::from_le_bytes(w)).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    for &b in chunks.remainder() {
        h = (h.rotate_left(5) ^ u64::from(b)).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
    h
}

/// Per-size tallies of one receiver.
pub(crate) struct Tally {
    sizes: Vec<Received>,
}

impl Tally {
    fn new(sizes: &[usize]) -> Self {
        Self {
            sizes: sizes
                .iter()
                .map(|&bytes| Received {
                    bytes,
                    ..Default::default()
                })
                .collect(),
        }
    }

    /// Records one message: its payload, the expected checksum, whether it was a
    /// warm-up, its latency and (iceoryx2) its latency once in the loan.
    pub(crate) fn record(
        &mut self,
        bytes: &[u8],
        expected: u64,
        warmup: bool,
        (latency_ns, in_loan_ns): (u64, Option<u64>),
    ) {
        if let Some(r) = self.sizes.iter_mut().find(|r| r.bytes == bytes.len()) {
            r.received += 1;
            if checksum(bytes) == expected {
                r.intact += 1;
            }
            if !warmup {
                r.latency_ns.push(latency_ns);
                r.in_loan_ns.extend(in_loan_ns);
            }
        }
    }

    /// Messages received so far.
    pub(crate) fn total(&self) -> usize {
        self.sizes.iter().map(|r| r.received).sum()
    }
}

/// Runs the receiver of `t` on `endpoint` until `per_size` messages of every size
/// arrived (or the sender said it finished / ten minutes passed), then prints the tallies;
/// `prefault`: the iceoryx2 receiver pre-faults its mappings after warm-up messages.
pub(crate) fn run(
    t: Transport,
    endpoint: &str,
    sizes: &[usize],
    per_size: usize,
    prefault: bool,
) -> Result<()> {
    let mut tally = Tally::new(sizes);
    let expected = per_size * sizes.len();
    match t {
        Transport::Iceoryx2 => iceoryx::receive(endpoint, expected, prefault, &mut tally)?,
        Transport::Uds => uds::receive(endpoint, sizes, expected, &mut tally)?,
    }
    println!("{}", serde_json::to_string(&tally.sizes)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checksum_sees_every_byte_and_the_length() {
        let a = vec![7u8; 1001];
        let mut b = a.clone();
        b[1000] = 8;
        let mut c = a.clone();
        c[3] = 0;
        assert_ne!(checksum(&a), checksum(&b));
        assert_ne!(checksum(&a), checksum(&c));
        assert_ne!(checksum(&a[..1000]), checksum(&a));
        assert_eq!(checksum(&a), checksum(&a.clone()));
    }

    #[test]
    fn tally_counts_intact_and_skips_warmup_latency() {
        let mut t = Tally::new(&[4, 8]);
        let m = [1u8, 2, 3, 4];
        t.record(&m, checksum(&m), true, (5, Some(1)));
        t.record(&m, checksum(&m), false, (6, Some(2)));
        t.record(&m, 0, false, (7, None));
        assert_eq!(t.total(), 3);
        assert_eq!(t.sizes[0].intact, 2);
        assert_eq!(t.sizes[0].latency_ns, vec![6, 7]);
        assert_eq!(t.sizes[0].in_loan_ns, vec![2]);
        assert_eq!(t.sizes[1].received, 0);
    }
}
