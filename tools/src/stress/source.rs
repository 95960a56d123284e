//! `vctp stress --chaos --source replayer`: the increments come from a real
//! replayer stage (a chaos victim like the others) instead of the stress process.
//! The stress run writes them all to a recording first (the base map, then the
//! random bumps 1/rate apart), the supervisor runs `vctp replayer --map REC --rate 1
//! --resume PROGRESS` (a restarted replayer resumes after the last increment it
//! published: `mapper::daemon::resume`), and at the end the replayer's own map
//! snapshot must be bit-equal to the final map of the recording (every increment
//! reflected at the source) before costd's field and a fresh route are compared
//! with the offline run (docs/reliability.md §4).

use anyhow::{Context, Result};
use ipc_types::transport::MapSnapshotClient;
use ipc_types::MapCell;
use launcher::bumps::BumpSource;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use terrain::recording::{write_recording, Recording};
use terrain::{Increment, TerrainMap};

/// Where the increments come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum SourceKind {
    /// The stress process publishes them itself.
    #[default]
    Stress,
    /// A replayer stage plays them from a recording (restartable, killable).
    Replayer,
}

/// The recording a replayer stage plays and its progress file.
#[derive(Debug, Clone)]
pub(super) struct Recorded {
    /// The recording.
    pub recording: PathBuf,
    /// The replayer's `--resume` file.
    pub progress: PathBuf,
    /// Increments in the recording (the base map first).
    pub count: usize,
}

impl Recorded {
    /// Writes the base map and `total` bumps, `period` apart, to `dir`; applies
    /// them to `final_map` (the base map).
    pub(super) fn write(
        dir: &Path,
        bumps: &mut BumpSource,
        total: u64,
        period: Duration,
        final_map: &mut TerrainMap,
    ) -> Result<Self> {
        let (header, cells) = bumps.base_increment();
        let t0_ns = header.stamp_ns;
        let mut increments = vec![Increment { header, cells }];
        for k in 1..=total {
            let stamp_ns = t0_ns + (period.as_nanos() as u64) * k;
            let (header, cells) = bumps.next_bump(stamp_ns);
            final_map.apply(&header, &cells)?;
            increments.push(Increment { header, cells });
        }
        let recording = dir.join("chaos.mcap");
        let count = increments.len();
        write_recording(
            &recording,
            &Recording {
                increments,
                scenario: None,
            },
        )?;
        Ok(Self {
            recording,
            progress: dir.join("replayer.progress"),
            count,
        })
    }

    /// Increments published so far by the replayer's incarnations (0: none).
    pub(super) fn published(&self) -> usize {
        mapper::daemon::resume::read_progress(&self.progress).map_or(0, |k| k + 1)
    }

    /// Whether every increment has been published.
    pub(super) fn done(&self) -> bool {
        self.published() >= self.count
    }
}

fn same_cell(a: &MapCell, b: &MapCell) -> bool {
    let bits = |c: &MapCell| {
        (
            c.z_support_m.to_bits(),
            c.z_upper_m.to_bits(),
            c.confidence.to_bits(),
            c.surface,
            c.flags,
        )
    };
    bits(a) == bits(b)
}

/// The replayer's map snapshot once it serves one (`seq > 0`, within
/// `timeout`): its `seq`, and whether its cells are bit-equal to `expected`.
pub(super) fn source_final(
    client: &mut MapSnapshotClient,
    expected: &TerrainMap,
    timeout: Duration,
) -> Result<(u64, bool)> {
    let deadline = Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let answer = client.request_with(left.max(Duration::from_millis(100)), |h, cells| {
            let equal = cells.len() == expected.geometry().len()
                && cells
                    .iter()
                    .enumerate()
                    .all(|(k, c)| same_cell(c, &expected.cell(k)));
            (h.seq, equal)
        });
        match answer {
            Ok((seq, equal)) if seq > 0 => return Ok((seq, equal)),
            _ if Instant::now() >= deadline => {
                return answer.context("the replayer's map snapshot")
            }
            _ => std::thread::sleep(Duration::from_millis(100)),
        }
    }
}
