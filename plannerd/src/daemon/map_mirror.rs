//! The daemon's copy of the terrain map, for the stamped obstruction layer that the
//! swept-rectangle and fine checks need. Increments are queued as they arrive and
//! applied only up to the `map_seq` of the cost update being processed, so the map
//! and the field the planner sees always describe the same map state.

use super::error::InputError;
use ipc_types::check::check_increment;
use ipc_types::{MapCell, MapIncrementHeader, SeqEvent, SeqTracker};
use mapper::{GridGeometry, MapParams, TerrainMap};
use std::collections::VecDeque;

/// Increments buffered ahead of the field at most; beyond, the mirror resyncs.
pub const MAX_PENDING: usize = 256;

/// The mirrored map, its stream position and the increments not yet applied.
#[derive(Debug, Default)]
pub struct MapMirror {
    map: Option<TerrainMap>,
    map_seq: u64,
    tracker: SeqTracker,
    pending: VecDeque<(MapIncrementHeader, Vec<MapCell>)>,
    needs_resync: bool,
    resyncs: u64,
    obstruction_version: u64,
}

impl MapMirror {
    /// An empty mirror.
    pub fn new() -> Self {
        Self::default()
    }

    /// The map, once one exists.
    pub fn map(&self) -> Option<&TerrainMap> {
        self.map.as_ref()
    }

    /// `seq` of the newest increment applied.
    pub fn map_seq(&self) -> u64 {
        self.map_seq
    }

    /// Increases whenever the stamped obstruction layer changes.
    pub fn obstruction_version(&self) -> u64 {
        self.obstruction_version
    }

    /// Whether increments were lost and a snapshot is needed.
    pub fn needs_resync(&self) -> bool {
        self.needs_resync
    }

    /// Snapshots applied so far.
    pub fn resyncs(&self) -> u64 {
        self.resyncs
    }

    /// Queues a received increment; classifies its `seq` first.
    pub fn receive(&mut self, origin: u128, h: &MapIncrementHeader, cells: &[MapCell]) {
        let event = self.tracker.observe(origin, h.seq);
        if !event.is_in_order() {
            tracing::debug!("increment stream: {event:?}");
        }
        match event {
            SeqEvent::Stale { .. } => return,
            SeqEvent::InOrder => {}
            SeqEvent::LateJoin { .. } | SeqEvent::Gap { .. } => self.needs_resync = true,
            SeqEvent::Restart { .. } => {
                // A restarted publisher begins a new stream: its first increment
                // (NEW_MAP) rebuilds the map; anything else needs a snapshot.
                self.pending.clear();
                self.map_seq = 0;
                if h.flags & ipc_types::increment_flags::NEW_MAP == 0 {
                    self.needs_resync = true;
                }
            }
        }
        if self.pending.len() >= MAX_PENDING {
            self.pending.clear();
            self.needs_resync = true;
        }
        self.pending.push_back((*h, cells.to_vec()));
    }

    /// Applies queued increments with `seq ≤ upto`. Returns false when the map does
    /// not reach `upto` afterwards (increments missing: a resync is needed).
    pub fn advance_to(&mut self, upto: u64) -> bool {
        while let Some((h, _)) = self.pending.front() {
            if h.seq > upto {
                break;
            }
            let Some((h, cells)) = self.pending.pop_front() else {
                break;
            };
            if h.seq <= self.map_seq && h.flags & ipc_types::increment_flags::NEW_MAP == 0 {
                continue;
            }
            if let Err(e) = self.apply(&h, &cells) {
                tracing::warn!("increment seq {} rejected: {e}", h.seq);
                self.needs_resync = true;
            }
        }
        self.map_seq >= upto && self.map.is_some()
    }

    fn apply(&mut self, h: &MapIncrementHeader, cells: &[MapCell]) -> Result<(), InputError> {
        check_increment(h, cells.len())?;
        let map = match self.map.take() {
            Some(m) => m,
            None => {
                let g = GridGeometry {
                    origin_x_m: h.origin_x_m,
                    origin_y_m: h.origin_y_m,
                    resolution_m: h.resolution_m,
                    width: h.width,
                    height: h.height,
                };
                TerrainMap::new(g, h.map_id, MapParams::default())?
            }
        };
        let mut map = map;
        let result = map.apply(h, cells);
        self.map = Some(map);
        let changes = result?;
        if changes.reset || !changes.obstruction.is_empty() {
            self.obstruction_version += 1;
        }
        self.map_seq = h.seq;
        Ok(())
    }

    /// Replaces the map by a snapshot (`seq` = the `map_seq` it reflects); drops
    /// queued increments it already contains. `Ok(false)` when the server has no map.
    pub fn apply_snapshot(
        &mut self,
        h: &MapIncrementHeader,
        cells: &[MapCell],
    ) -> Result<bool, InputError> {
        if h.seq == 0 && cells.is_empty() {
            return Ok(false);
        }
        check_increment(h, cells.len())?;
        if h.patch_i0 != 0 || h.patch_j0 != 0 || h.patch_w != h.width || h.patch_h != h.height {
            return Err(InputError::Mismatch(
                "map snapshot does not cover the whole grid".into(),
            ));
        }
        let mut full = *h;
        full.flags |= ipc_types::increment_flags::NEW_MAP;
        self.map = None;
        self.apply(&full, cells)?;
        self.pending.retain(|(p, _)| p.seq > h.seq);
        self.tracker.resync_to(h.seq);
        self.needs_resync = false;
        self.resyncs += 1;
        Ok(true)
    }
}
