//! A stage's own counters: every stage → `vctp status` (and any monitor) on
//! `vctp/stage/counters`, once per [`COUNTERS_INTERVAL_NS`] and at exit. A
//! fixed-size, self-describing payload without user header (docs/ipc.md §4.10):
//! named `u64` values, so a monitor shows any stage's counters (ours or a foreign
//! one) without knowing them in advance.

use iceoryx2::prelude::ZeroCopySend;

use crate::check::HeaderError;
use crate::header::wire_header;
use crate::PROTOCOL_VERSION;

/// Bits of [`StageCounters::flags`].
pub mod counters_flags {
    /// The stage is stopping: this is its last sample (sent on a clean exit).
    pub const FINAL: u32 = 1 << 0;
    /// All bits defined by protocol v1.
    pub const ALL: u32 = FINAL;
}

/// Entries a sample holds at most.
pub const MAX_COUNTERS: usize = 32;
/// Bytes of a counter name (ASCII, NUL-padded).
pub const COUNTER_NAME_LEN: usize = 24;
/// Bytes of the stage name (UTF-8, NUL-padded).
pub const STAGE_NAME_LEN: usize = 32;
/// How often a running stage publishes its counters, ns (1 s).
pub const COUNTERS_INTERVAL_NS: u64 = 1_000_000_000;

/// One named value (32 bytes): `name` is 1–24 bytes of `[a-z0-9_]`, NUL-padded;
/// `value` a count since the stage started (or a level, e.g. `last_seq`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
pub struct Counter {
    /// Name, NUL-padded. Offset 0 (of the entry).
    pub name: [u8; COUNTER_NAME_LEN],
    /// Value. Offset 24 (of the entry).
    pub value: u64,
}

wire_header!(
    stamp,
    /// A stage's counters (1096 bytes, little-endian): the stamp prefix
    /// ([`crate::header`]) with `flags` = [`counters_flags`], `seq` per publisher and
    /// `stamp_ns` the CLOCK_MONOTONIC time the stage started (a new value = a
    /// restarted stage, whose counters start again from 0).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
    #[type_name("vctp.StageCounters.v1")]
    pub struct StageCounters {
        /// The publishing stage's iceoryx2 node name (e.g. `costd`), UTF-8,
        /// NUL-padded. Offset 32.
        pub stage: [u8; STAGE_NAME_LEN],
        /// Process id of the stage. Offset 64.
        pub pid: u32,
        /// Entries of `counters` in use (0–32); the rest are zero. Offset 68.
        pub count: u32,
        /// The counters, entry k at offset 72 + 32·k.
        pub counters: [Counter; MAX_COUNTERS],
    }
);

impl Default for StageCounters {
    fn default() -> Self {
        Self {
            schema_version: PROTOCOL_VERSION,
            flags: 0,
            seq: 0,
            stamp_ns: 0,
            sent_ns: 0,
            stage: [0; STAGE_NAME_LEN],
            pid: 0,
            count: 0,
            counters: [Counter::default(); MAX_COUNTERS],
        }
    }
}

/// Why a counter could not be added, or a received sample is not valid.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CountersError {
    /// The name is empty, longer than [`COUNTER_NAME_LEN`] or not `[a-z0-9_]`.
    #[error("counter name {0:?} must be 1-24 bytes of [a-z0-9_]")]
    Name(String),
    /// Already [`MAX_COUNTERS`] entries.
    #[error("counter {0:?} does not fit: a sample holds at most 32")]
    Full(String),
    /// `count` above [`MAX_COUNTERS`].
    #[error("count {0} exceeds 32")]
    Count(u32),
    /// The stage name is not UTF-8 (NUL-padded).
    #[error("stage name is not NUL-padded UTF-8")]
    StageName,
    /// Version or flags.
    #[error(transparent)]
    Header(#[from] HeaderError),
}

fn valid_name(name: &[u8]) -> bool {
    !name.is_empty()
        && name.len() <= COUNTER_NAME_LEN
        && name
            .iter()
            .all(|&b| b.is_ascii_lowercase() || b.is_ascii_digit() || b == b'_')
}

/// The text before the first NUL.
fn until_nul(bytes: &[u8]) -> &[u8] {
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    &bytes[..end]
}

impl StageCounters {
    /// Encoded size in bytes.
    pub const SIZE: usize = 1096;

    /// An empty sample for the stage `stage` (truncated to 32 bytes at a character
    /// boundary), process `pid`, started at `started_ns` (CLOCK_MONOTONIC).
    pub fn new(stage: &str, pid: u32, started_ns: u64) -> Self {
        let mut s = Self {
            pid,
            stamp_ns: started_ns,
            ..Self::default()
        };
        let mut end = stage.len().min(STAGE_NAME_LEN);
        while !stage.is_char_boundary(end) {
            end -= 1;
        }
        s.stage[..end].copy_from_slice(&stage.as_bytes()[..end]);
        s
    }

    /// Appends `name = value`.
    pub fn push(&mut self, name: &str, value: u64) -> Result<(), CountersError> {
        if !valid_name(name.as_bytes()) {
            return Err(CountersError::Name(name.to_string()));
        }
        let k = self.count as usize;
        let Some(entry) = self.counters.get_mut(k) else {
            return Err(CountersError::Full(name.to_string()));
        };
        *entry = Counter::default();
        entry.name[..name.len()].copy_from_slice(name.as_bytes());
        entry.value = value;
        self.count += 1;
        Ok(())
    }

    /// Removes every entry (keeps stage, pid and start time).
    pub fn clear(&mut self) {
        self.counters = [Counter::default(); MAX_COUNTERS];
        self.count = 0;
    }

    /// The stage name (lossy if a received sample holds invalid UTF-8).
    pub fn stage_name(&self) -> String {
        String::from_utf8_lossy(until_nul(&self.stage)).into_owned()
    }

    /// The entries in use, in order (`count` clamped to 32; names lossy).
    pub fn entries(&self) -> impl Iterator<Item = (String, u64)> + '_ {
        self.counters
            .iter()
            .take((self.count as usize).min(MAX_COUNTERS))
            .map(|c| {
                (
                    String::from_utf8_lossy(until_nul(&c.name)).into_owned(),
                    c.value,
                )
            })
    }

    /// Whether it is the stage's last sample ([`counters_flags::FINAL`]).
    pub fn is_final(&self) -> bool {
        self.flags & counters_flags::FINAL != 0
    }

    /// Validates a received sample: version, flags, `count`, the stage name and
    /// every entry name in use.
    pub fn check(&self) -> Result<(), CountersError> {
        if self.schema_version != PROTOCOL_VERSION {
            return Err(HeaderError::SchemaVersion {
                found: self.schema_version,
                expected: PROTOCOL_VERSION,
            }
            .into());
        }
        if self.flags & !counters_flags::ALL != 0 {
            return Err(HeaderError::UnknownFlags {
                flags: self.flags,
                known: counters_flags::ALL,
            }
            .into());
        }
        if self.count as usize > MAX_COUNTERS {
            return Err(CountersError::Count(self.count));
        }
        if std::str::from_utf8(until_nul(&self.stage)).is_err() {
            return Err(CountersError::StageName);
        }
        for c in self.counters.iter().take(self.count as usize) {
            let name = until_nul(&c.name);
            if !valid_name(name) {
                return Err(CountersError::Name(
                    String::from_utf8_lossy(name).into_owned(),
                ));
            }
        }
        Ok(())
    }
}

/// A set of counters a stage publishes (its run summary): writes each as an entry.
/// Implement it with [`crate::counter_source!`].
pub trait CounterSource {
    /// Appends every counter to `out`.
    fn write_counters(&self, out: &mut StageCounters) -> Result<(), CountersError>;
}

/// A value a counter can hold.
pub trait CounterValue {
    /// As `u64` (saturating; `true` = 1).
    fn counter_value(&self) -> u64;
}

impl CounterValue for u64 {
    fn counter_value(&self) -> u64 {
        *self
    }
}

impl CounterValue for u32 {
    fn counter_value(&self) -> u64 {
        u64::from(*self)
    }
}

impl CounterValue for usize {
    fn counter_value(&self) -> u64 {
        u64::try_from(*self).unwrap_or(u64::MAX)
    }
}

impl CounterValue for bool {
    fn counter_value(&self) -> u64 {
        u64::from(*self)
    }
}

/// Implements [`CounterSource`] for a struct: each listed field becomes an entry
/// named after it (`u64`, `u32`, `usize` or `bool`).
///
/// ```
/// struct Summary { increments: u64, stopped_early: bool }
/// ipc_types::counter_source!(Summary { increments, stopped_early });
/// let mut out = ipc_types::StageCounters::new("replayer", 7, 0);
/// use ipc_types::CounterSource;
/// Summary { increments: 3, stopped_early: true }.write_counters(&mut out).unwrap();
/// assert_eq!(out.entries().collect::<Vec<_>>(),
///            [("increments".to_string(), 3), ("stopped_early".to_string(), 1)]);
/// ```
#[macro_export]
macro_rules! counter_source {
    ($t:ty { $($field:ident),* $(,)? }) => {
        impl $crate::CounterSource for $t {
            fn write_counters(
                &self,
                out: &mut $crate::StageCounters,
            ) -> Result<(), $crate::counters::CountersError> {
                $( out.push(stringify!($field), $crate::counters::CounterValue::counter_value(&self.$field))?; )*
                Ok(())
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn push_read_and_check() {
        let mut s = StageCounters::new("costd", 42, 9);
        s.push("increments", 5).unwrap();
        s.push("gaps", 0).unwrap();
        assert_eq!(s.stage_name(), "costd");
        assert_eq!(s.pid, 42);
        assert_eq!(s.stamp_ns, 9);
        assert_eq!(
            s.entries().collect::<Vec<_>>(),
            [("increments".into(), 5), ("gaps".into(), 0)]
        );
        s.check().unwrap();
        s.clear();
        assert_eq!(s.entries().count(), 0);
    }

    #[test]
    fn bad_names_and_overflow_are_refused() {
        let mut s = StageCounters::new("x", 1, 0);
        assert!(matches!(s.push("", 1), Err(CountersError::Name(_))));
        assert!(matches!(s.push("Upper", 1), Err(CountersError::Name(_))));
        assert!(matches!(
            s.push("a_name_longer_than_24_bytes", 1),
            Err(CountersError::Name(_))
        ));
        s.push("exactly_twenty_four_byte", 1).unwrap();
        for k in 1..MAX_COUNTERS {
            s.push(&format!("c{k}"), k as u64).unwrap();
        }
        assert!(matches!(s.push("more", 1), Err(CountersError::Full(_))));
    }

    #[test]
    fn stage_name_is_truncated_at_a_character_boundary() {
        let s = StageCounters::new(&"é".repeat(20), 1, 0);
        assert_eq!(s.stage_name(), "é".repeat(16));
    }

    #[test]
    fn received_garbage_is_refused() {
        let mut s = StageCounters::new("costd", 1, 0);
        s.push("ok", 1).unwrap();
        let mut bad = s;
        bad.count = 33;
        assert!(matches!(bad.check(), Err(CountersError::Count(33))));
        let mut bad = s;
        bad.counters[0].name[0] = b'!';
        assert!(matches!(bad.check(), Err(CountersError::Name(_))));
        let mut bad = s;
        bad.stage[0] = 0xff;
        assert!(matches!(bad.check(), Err(CountersError::StageName)));
        let mut bad = s;
        bad.flags = 2;
        assert!(matches!(bad.check(), Err(CountersError::Header(_))));
        let mut bad = s;
        bad.schema_version = 2;
        assert!(matches!(bad.check(), Err(CountersError::Header(_))));
        // A count of 33 is clamped when read.
        let mut big = s;
        big.count = u32::MAX;
        assert_eq!(big.entries().count(), MAX_COUNTERS);
    }

    #[test]
    fn the_macro_writes_every_field() {
        struct S {
            a: u64,
            b: u32,
            c: usize,
            d: bool,
        }
        counter_source!(S { a, b, c, d });
        let mut out = StageCounters::new("t", 1, 0);
        S {
            a: 1,
            b: 2,
            c: 3,
            d: true,
        }
        .write_counters(&mut out)
        .unwrap();
        let v: Vec<_> = out.entries().map(|(_, v)| v).collect();
        assert_eq!(v, [1, 2, 3, 1]);
    }
}
