//! The daemon's copy of the terrain map, for the stamped obstruction layer that the
//! swept-rectangle and fine checks need. Increments are queued as they arrive and
//! applied only up to the `map_seq` of the cost update being processed, so the map
//! and the field the planner sees always describe the same map state.

use super::error::InputError;
use ipc_types::check::check_increment;
use ipc_types::{MapCell, MapIncrementHeader, SeqEvent, SeqTracker};
use std::collections::VecDeque;
use terrain::{GridGeometry, MapParams, TerrainMap};

/// Increments buffered ahead of the field at most; beyond, the mirror resyncs.
pub(super) const MAX_PENDING: usize = 256;

/// The mirrored map, its stream position and the increments not yet applied.
#[derive(Debug, Default)]
pub(super) struct MapMirror {
    map: Option<TerrainMap>,
    map_seq: u64,
    tracker: SeqTracker,
    pending: VecDeque<(MapIncrementHeader, Vec<MapCell>)>,
    needs_resync: bool,
    obstruction_version: u64,
}

impl MapMirror {
    /// An empty mirror.
    pub(super) fn new() -> Self {
        Self::default()
    }

    /// The map, once one exists.
    pub(super) fn map(&self) -> Option<&TerrainMap> {
        self.map.as_ref()
    }

    /// `seq` of the newest increment applied.
    pub(super) fn map_seq(&self) -> u64 {
        self.map_seq
    }

    /// Increases whenever the stamped obstruction layer changes.
    pub(super) fn obstruction_version(&self) -> u64 {
        self.obstruction_version
    }

    /// Whether increments were lost and a snapshot is needed.
    pub(super) fn needs_resync(&self) -> bool {
        self.needs_resync
    }

    /// Queues a received increment; classifies its `seq` first.
    pub(super) fn receive(&mut self, origin: u128, h: &MapIncrementHeader, cells: &[MapCell]) {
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
    pub(super) fn advance_to(&mut self, upto: u64) -> bool {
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
            match self.apply(&h, &cells) {
                // A new map replaces everything: earlier losses no longer matter.
                Ok(()) if h.flags & ipc_types::increment_flags::NEW_MAP != 0 => {
                    self.needs_resync = false;
                }
                Ok(()) => {}
                Err(e) => {
                    tracing::warn!("increment seq {} rejected: {e}", h.seq);
                    self.needs_resync = true;
                }
            }
        }
        self.map_seq >= upto && self.map.is_some()
    }

    fn apply(&mut self, h: &MapIncrementHeader, cells: &[MapCell]) -> Result<(), InputError> {
        check_increment(h, cells.len())?;
        let map = match self.map.take() {
            Some(m) => m,
            None => TerrainMap::new(GridGeometry::of_header(h), h.map_id, MapParams::default())?,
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
    pub(super) fn apply_snapshot(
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
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ipc_types::cell_flags;

    fn inc(seq: u64, flags: u32, i0: u32, z: f32) -> (MapIncrementHeader, Vec<MapCell>) {
        let h = MapIncrementHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            flags,
            seq,
            map_id: 3,
            resolution_m: 0.2,
            width: 4,
            height: 2,
            patch_i0: i0,
            patch_w: if flags != 0 { 4 } else { 1 },
            patch_h: if flags != 0 { 2 } else { 1 },
            ..MapIncrementHeader::default()
        };
        let n = (h.patch_w * h.patch_h) as usize;
        let cell = MapCell {
            z_support_m: z,
            z_upper_m: z,
            confidence: 1.0,
            surface: 3,
            flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
            reserved: 0,
        };
        (h, vec![cell; n])
    }

    #[test]
    fn increments_wait_for_the_field_and_then_apply_in_order() {
        let mut m = MapMirror::new();
        for (h, c) in [
            inc(1, ipc_types::increment_flags::NEW_MAP, 0, 0.0),
            inc(2, 0, 1, 0.5),
            inc(3, 0, 2, 0.0),
        ] {
            m.receive(7, &h, &c);
        }
        assert!(m.advance_to(1));
        assert_eq!(m.map_seq(), 1);
        let v = m.obstruction_version();
        assert!(m.advance_to(2));
        // A 0.5 m step to the neighbours is an obstruction: the layer changed.
        assert!(m.obstruction_version() > v);
        assert!(!m.advance_to(4), "increment 4 has not arrived");
        assert_eq!(m.map_seq(), 3);
        assert!(!m.needs_resync());
    }

    #[test]
    fn a_gap_needs_a_snapshot_which_drops_contained_increments() {
        let mut m = MapMirror::new();
        let (h1, c1) = inc(1, ipc_types::increment_flags::NEW_MAP, 0, 0.0);
        m.receive(7, &h1, &c1);
        let (h3, c3) = inc(3, 0, 2, 0.1);
        m.receive(7, &h3, &c3);
        assert!(m.needs_resync());
        let (h4, c4) = inc(4, 0, 3, 0.1);
        m.receive(7, &h4, &c4);
        let mut snap = inc(3, ipc_types::increment_flags::NEW_MAP, 0, 0.1);
        snap.0.seq = 3;
        assert!(m.apply_snapshot(&snap.0, &snap.1).unwrap());
        assert!(!m.needs_resync());
        assert!(m.advance_to(4));
        assert_eq!(m.map_seq(), 4);
        // A snapshot that does not cover the grid is refused.
        let (bad, c) = inc(5, 0, 0, 0.0);
        assert!(m.apply_snapshot(&bad, &c).is_err());
    }
}
