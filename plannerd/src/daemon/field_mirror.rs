//! The daemon's copy of costd's query field, kept equal to costd's by applying
//! cost updates in `seq` order and resynchronising from `vctp/cost/snapshot` on a
//! gap, a late join or a publisher restart.

use super::error::InputError;
use crate::field::{CostView, FieldStore, RectWrite};
use ipc_types::check::check_cost_update;
use ipc_types::{cost_flags, CellCost, CostUpdateHeader, SeqEvent, SeqTracker};
use std::borrow::Cow;
use terrain::GridGeometry;
use terrain::QueryField;

/// What applying a cost update (or snapshot) changed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FieldChange {
    /// The field was replaced (first field, new map or geometry): planners restart.
    Reset,
    /// These cells (sorted) now hold different values; possibly empty.
    Cells(Vec<u32>),
}

/// The mirrored field and its stream position. The store is costd's whole
/// [`QueryField`] (the default, for tools and tests that compare fields bit for
/// bit) or plannerd's [`crate::field::CompactField`] (what the planner reads).
#[derive(Debug)]
pub struct FieldMirror<S: FieldStore = QueryField> {
    field: Option<S>,
    config: S::Config,
    map_id: u64,
    tracker: SeqTracker,
    cost_seq: u64,
    map_seq: u64,
    stamp_ns: u64,
    resyncs: u64,
}

fn geometry_of(h: &CostUpdateHeader) -> GridGeometry {
    GridGeometry::of_header(h)
}

impl FieldMirror<QueryField> {
    /// An empty mirror of whole `QueryField`s (no field yet).
    pub fn new() -> Self {
        Self::with_config(())
    }
}

impl Default for FieldMirror<QueryField> {
    fn default() -> Self {
        Self::new()
    }
}

impl<S: FieldStore> FieldMirror<S> {
    /// An empty mirror whose stores are built with `config`.
    pub fn with_config(config: S::Config) -> Self {
        Self {
            field: None,
            config,
            map_id: 0,
            tracker: SeqTracker::default(),
            cost_seq: 0,
            map_seq: 0,
            stamp_ns: 0,
            resyncs: 0,
        }
    }

    /// The field, once one has been received.
    pub fn field(&self) -> Option<&S> {
        self.field.as_ref()
    }

    /// Map identity of the field.
    pub fn map_id(&self) -> u64 {
        self.map_id
    }

    /// `seq` of the newest cost update reflected.
    pub fn cost_seq(&self) -> u64 {
        self.cost_seq
    }

    /// `map_seq` of the newest cost update reflected.
    pub fn map_seq(&self) -> u64 {
        self.map_seq
    }

    /// Map time of the newest increment reflected, ns.
    pub fn stamp_ns(&self) -> u64 {
        self.stamp_ns
    }

    /// Snapshots applied so far.
    pub fn resyncs(&self) -> u64 {
        self.resyncs
    }

    /// Sequence gaps seen so far.
    pub fn gaps(&self) -> u64 {
        self.tracker.gaps()
    }

    /// Classifies a received update's `seq` (see [`SeqTracker::observe`]).
    pub fn observe(&mut self, origin: u128, seq: u64) -> SeqEvent {
        self.tracker.observe(origin, seq)
    }

    /// Forgets the stream position, so the next update is judged as a first one.
    pub fn forget_position(&mut self) {
        self.tracker.reset();
    }

    /// Applies an in-order update (validated here).
    pub fn apply_update(
        &mut self,
        h: &CostUpdateHeader,
        cells: &[CellCost],
    ) -> Result<FieldChange, InputError> {
        check_cost_update(h, cells.len())?;
        let change = self.write(h, Cow::Borrowed(cells))?;
        self.cost_seq = h.seq;
        self.map_seq = h.map_seq;
        self.stamp_ns = h.stamp_ns;
        Ok(change)
    }

    /// Applies a snapshot response (a full field); `Ok(None)` when costd has no
    /// field yet. The stream position moves to the snapshot's `seq`. Takes the
    /// received cells by value: a whole `QueryField` is built from them without a
    /// copy (a field is 288 B per cell: 72 MB at 250k cells).
    pub fn apply_snapshot(
        &mut self,
        h: &CostUpdateHeader,
        cells: Vec<CellCost>,
    ) -> Result<Option<FieldChange>, InputError> {
        self.snapshot(h, Cow::Owned(cells))
    }

    /// [`FieldMirror::apply_snapshot`] from cells borrowed in place (the snapshot
    /// response in shared memory): a compact store is built without a whole copy.
    pub fn apply_snapshot_slice(
        &mut self,
        h: &CostUpdateHeader,
        cells: &[CellCost],
    ) -> Result<Option<FieldChange>, InputError> {
        self.snapshot(h, Cow::Borrowed(cells))
    }

    fn snapshot(
        &mut self,
        h: &CostUpdateHeader,
        cells: Cow<'_, [CellCost]>,
    ) -> Result<Option<FieldChange>, InputError> {
        if h.map_seq == 0 && cells.is_empty() {
            return Ok(None);
        }
        check_cost_update(h, cells.len())?;
        if h.flags & cost_flags::FULL == 0 {
            return Err(InputError::Mismatch(
                "cost snapshot response is not a FULL field".into(),
            ));
        }
        let change = self.write(h, cells)?;
        self.cost_seq = h.seq;
        self.map_seq = h.map_seq;
        self.stamp_ns = h.stamp_ns;
        self.tracker.resync_to(h.seq);
        self.resyncs += 1;
        Ok(Some(change))
    }

    fn write(
        &mut self,
        h: &CostUpdateHeader,
        cells: Cow<'_, [CellCost]>,
    ) -> Result<FieldChange, InputError> {
        let geometry = geometry_of(h);
        let full = h.flags & cost_flags::FULL != 0;
        let same_map = self
            .field
            .as_ref()
            .is_some_and(|f| *CostView::geometry(f) == geometry && self.map_id == h.map_id);
        if h.flags & cost_flags::RESET != 0 || !same_map {
            if !full {
                return Err(InputError::Mismatch(format!(
                    "partial cost update for map {} {}×{} while the mirror holds {}",
                    h.map_id,
                    h.width,
                    h.height,
                    match &self.field {
                        Some(f) =>
                            format!("map {} {}", self.map_id, CostView::geometry(f).describe()),
                        None => "no field".into(),
                    }
                )));
            }
            if cells.len() != geometry.len() {
                return Err(InputError::Mismatch(format!(
                    "full field of {} cells for a {} grid",
                    cells.len(),
                    geometry.describe()
                )));
            }
            // The old field goes first, so two whole fields never coexist here.
            self.field = None;
            self.field = match cells {
                Cow::Owned(v) => S::from_full(geometry, v, &self.config),
                Cow::Borrowed(v) => S::from_full_slice(geometry, v, &self.config),
            };
            self.map_id = h.map_id;
            return Ok(FieldChange::Reset);
        }
        let Some(field) = self.field.as_mut() else {
            return Err(InputError::Mismatch("no field to update".into()));
        };
        let rect = RectWrite {
            i0: h.rect_i0,
            j0: h.rect_j0,
            w: h.rect_w,
        };
        let mut changed = Vec::new();
        field.write_rect(rect, &cells, &mut changed);
        changed.sort_unstable();
        Ok(FieldChange::Cells(changed))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ipc_types::HeadingCost;

    fn header(seq: u64, flags: u32, rect: (u32, u32, u32, u32)) -> CostUpdateHeader {
        CostUpdateHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            flags,
            seq,
            map_id: 9,
            resolution_m: 0.2,
            width: 4,
            height: 3,
            rect_i0: rect.0,
            rect_j0: rect.1,
            rect_w: rect.2,
            rect_h: rect.3,
            map_seq: seq,
            ..CostUpdateHeader::default()
        }
    }

    fn cell(k: f32) -> CellCost {
        CellCost {
            headings: [HeadingCost {
                k,
                ..HeadingCost::default()
            }; 8],
        }
    }

    #[test]
    fn full_then_partial_updates_report_exactly_the_changed_cells() {
        let mut m = FieldMirror::new();
        let full = header(1, cost_flags::FULL | cost_flags::RESET, (0, 0, 4, 3));
        assert_eq!(
            m.apply_update(&full, &[cell(1.0); 12]).unwrap(),
            FieldChange::Reset
        );
        // A 2×2 rectangle at (1, 1) where only its upper-right cell changes.
        let part = header(2, 0, (1, 1, 2, 2));
        let cells = [cell(1.0), cell(1.0), cell(1.0), cell(5.0)];
        assert_eq!(
            m.apply_update(&part, &cells).unwrap(),
            FieldChange::Cells(vec![2 * 4 + 2])
        );
        assert_eq!(m.field().unwrap().cells()[10].headings[0].k, 5.0);
        assert_eq!((m.cost_seq(), m.map_seq()), (2, 2));
    }

    #[test]
    fn bad_updates_are_rejected_without_changing_the_field() {
        let mut m = FieldMirror::new();
        // Partial update without a field.
        assert!(m
            .apply_update(&header(1, 0, (0, 0, 1, 1)), &[cell(1.0)])
            .is_err());
        let full = header(1, cost_flags::FULL | cost_flags::RESET, (0, 0, 4, 3));
        m.apply_update(&full, &[cell(1.0); 12]).unwrap();
        // Rectangle outside the grid, wrong payload length, another map.
        assert!(m
            .apply_update(&header(2, 0, (3, 2, 2, 2)), &[cell(2.0); 4])
            .is_err());
        assert!(m
            .apply_update(&header(2, 0, (0, 0, 2, 2)), &[cell(2.0); 3])
            .is_err());
        let mut other = header(2, 0, (0, 0, 1, 1));
        other.map_id = 10;
        assert!(m.apply_update(&other, &[cell(2.0)]).is_err());
        assert!(m
            .field()
            .unwrap()
            .cells()
            .iter()
            .all(|c| c.headings[0].k == 1.0));
    }

    #[test]
    fn a_snapshot_makes_older_queued_updates_stale() {
        let mut m = FieldMirror::new();
        let mut snap = header(7, cost_flags::FULL | cost_flags::SNAPSHOT, (0, 0, 4, 3));
        snap.map_seq = 7;
        assert_eq!(
            m.apply_snapshot(&snap, vec![cell(1.0); 12]).unwrap(),
            Some(FieldChange::Reset)
        );
        assert!(matches!(m.observe(1, 6), SeqEvent::Stale { .. }));
        assert_eq!(m.observe(1, 8), SeqEvent::InOrder);
        // "No field yet".
        let mut empty = FieldMirror::new();
        let none = CostUpdateHeader {
            schema_version: ipc_types::PROTOCOL_VERSION,
            flags: cost_flags::FULL | cost_flags::SNAPSHOT,
            ..CostUpdateHeader::default()
        };
        assert_eq!(empty.apply_snapshot(&none, Vec::new()).unwrap(), None);
        assert!(empty.field().is_none());
    }

    #[test]
    fn a_compact_mirror_takes_snapshots_in_place_and_reports_only_what_it_reads() {
        use crate::field::{AttitudeLimits, CompactField, CostView};
        use terrain::Heading;
        let limits = AttitudeLimits {
            pitch_max_rad: 0.3,
            roll_max_rad: 0.3,
        };
        let mut m: FieldMirror<CompactField> = FieldMirror::with_config(limits);
        let snap = header(5, cost_flags::FULL | cost_flags::RESET, (0, 0, 4, 3));
        let change = m.apply_snapshot_slice(&snap, &[cell(1.0); 12]).unwrap();
        assert_eq!(change, Some(FieldChange::Reset));
        assert_eq!((m.cost_seq(), m.resyncs()), (5, 1));
        assert_eq!(m.field().unwrap().k(7, Heading::new(3)), Some(1.0));
        // A change the planner does not read (ρ) is no change; K is.
        let mut quiet = cell(1.0);
        quiet.headings[2].rho_m = 0.5;
        let part = header(6, 0, (0, 0, 2, 1));
        assert_eq!(
            m.apply_update(&part, &[quiet, cell(2.0)]).unwrap(),
            FieldChange::Cells(vec![1])
        );
        // The whole-field mirror sees both.
        let mut whole = FieldMirror::new();
        whole.apply_snapshot_slice(&snap, &[cell(1.0); 12]).unwrap();
        assert_eq!(
            whole.apply_update(&part, &[quiet, cell(2.0)]).unwrap(),
            FieldChange::Cells(vec![0, 1])
        );
    }
}
