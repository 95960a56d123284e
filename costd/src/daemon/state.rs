//! The daemon's state without IPC: the map, the compiler and the field, kept up to
//! date increment by increment (selective updates) or rebuilt from a snapshot.

use std::time::Instant;

use ipc_types::{
    check, cost_flags, increment_flags, CostUpdateHeader, MapCell, MapIncrementHeader,
    PROTOCOL_VERSION,
};
use terrain::{GridGeometry, MapParams, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};

use super::error::StateError;
use crate::{CellRect, Compiler, Method, QueryField, UpdateStats};

/// What applying one increment (or snapshot) did to the field.
#[derive(Debug, Clone, PartialEq)]
pub struct Applied {
    /// The compiler's statistics (recomputed pairs and rectangle).
    pub stats: UpdateStats,
    /// The field was started afresh (new map, new geometry or first field).
    pub reset: bool,
    /// Time spent in `TerrainMap::apply`, ns.
    pub apply_ns: u64,
    /// Time spent updating the field, ns.
    pub update_ns: u64,
}

impl Applied {
    /// Cost-update flags for this result (`FULL` for full rebuilds, `RESET` on reset).
    pub fn flags(&self) -> u32 {
        let mut flags = 0;
        if self.stats.full_rebuild {
            flags |= cost_flags::FULL;
        }
        if self.reset {
            flags |= cost_flags::RESET | cost_flags::FULL;
        }
        flags
    }

    /// The rectangle to publish (empty when nothing was recomputed).
    pub fn rect(&self) -> CellRect {
        self.stats.rect.unwrap_or_default()
    }
}

/// Map + compiler + field of one vehicle, policy and method.
#[derive(Debug)]
pub struct CostState {
    vehicle: VehicleParams,
    policy: Policy,
    method: Method,
    catalogue: SurfaceCatalogue,
    compiler: Option<Compiler>,
    map: Option<TerrainMap>,
    field: Option<QueryField>,
    map_seq: u64,
    stamp_ns: u64,
}

fn elapsed_ns(t: Instant) -> u64 {
    u64::try_from(t.elapsed().as_nanos()).unwrap_or(u64::MAX)
}

fn geometry_of(h: &MapIncrementHeader) -> GridGeometry {
    GridGeometry::of_header(h)
}

impl CostState {
    /// An empty state (no map yet).
    pub fn new(
        vehicle: VehicleParams,
        policy: Policy,
        method: Method,
        catalogue: SurfaceCatalogue,
    ) -> Self {
        Self {
            vehicle,
            policy,
            method,
            catalogue,
            compiler: None,
            map: None,
            field: None,
            map_seq: 0,
            stamp_ns: 0,
        }
    }

    /// The current map, if any.
    pub fn map(&self) -> Option<&TerrainMap> {
        self.map.as_ref()
    }

    /// The current field, if any.
    pub fn field(&self) -> Option<&QueryField> {
        self.field.as_ref()
    }

    /// `seq` of the newest increment reflected (0 = none).
    pub fn map_seq(&self) -> u64 {
        self.map_seq
    }

    /// `stamp_ns` of the newest increment reflected.
    pub fn stamp_ns(&self) -> u64 {
        self.stamp_ns
    }

    fn compiler_for(&mut self, resolution_m: f32) -> Result<&mut Compiler, StateError> {
        let fits = self
            .compiler
            .as_ref()
            .is_some_and(|c| c.resolution_m().to_bits() == resolution_m.to_bits());
        if !fits {
            self.compiler = None;
        }
        let compiler = match self.compiler.take() {
            Some(c) => c,
            None => Compiler::new(
                &self.vehicle,
                &self.policy,
                self.method,
                &self.catalogue,
                resolution_m,
            )?,
        };
        Ok(self.compiler.insert(compiler))
    }

    /// Applies an in-order increment (validated here too) and updates the field
    /// selectively. On error nothing changes; the caller resyncs.
    pub fn apply_increment(
        &mut self,
        header: &MapIncrementHeader,
        cells: &[MapCell],
    ) -> Result<Applied, StateError> {
        check::check_increment(header, cells.len())?;
        let new_map = header.flags & increment_flags::NEW_MAP != 0;
        let geometry = geometry_of(header);
        if !new_map {
            let fits = self
                .map
                .as_ref()
                .is_some_and(|m| m.map_id() == header.map_id && *m.geometry() == geometry);
            if !fits {
                return Err(StateError::Unrelated {
                    map_id: header.map_id,
                    current: self.map.as_ref().map_or_else(
                        || "none".to_string(),
                        |m| format!("map {} {}", m.map_id(), m.geometry().describe()),
                    ),
                });
            }
        }
        self.compiler_for(header.resolution_m)?;
        let t_apply = Instant::now();
        let changes = match self.map.as_mut() {
            Some(map) => map.apply(header, cells)?,
            None => {
                let mut fresh = TerrainMap::new(geometry, header.map_id, MapParams::default())?;
                let changes = fresh.apply(header, cells)?;
                self.map = Some(fresh);
                changes
            }
        };
        let apply_ns = elapsed_ns(t_apply);
        self.finish(header, &changes, apply_ns)
    }

    fn finish(
        &mut self,
        header: &MapIncrementHeader,
        changes: &terrain::ChangeSet,
        apply_ns: u64,
    ) -> Result<Applied, StateError> {
        let t_update = Instant::now();
        let geometry = match self.map.as_ref() {
            Some(map) => *map.geometry(),
            None => {
                return Err(StateError::Unrelated {
                    map_id: header.map_id,
                    current: "none".into(),
                })
            }
        };
        let reset = changes.reset
            || self
                .field
                .as_ref()
                .is_none_or(|f| *f.geometry() != geometry);
        let mut field = self
            .field
            .take()
            .unwrap_or_else(|| QueryField::new(geometry));
        self.compiler_for(geometry.resolution_m)?;
        let (Some(compiler), Some(map)) = (self.compiler.as_mut(), self.map.as_ref()) else {
            return Err(StateError::Unrelated {
                map_id: header.map_id,
                current: "none".into(),
            });
        };
        // On error the field stays unset: the next increment or resync rebuilds it.
        let stats = if reset {
            compiler.rebuild(map, &mut field)?
        } else {
            compiler.update(map, changes, &mut field)?
        };
        self.field = Some(field);
        self.map_seq = header.seq;
        self.stamp_ns = header.stamp_ns;
        Ok(Applied {
            stats,
            reset,
            apply_ns,
            update_ns: elapsed_ns(t_update),
        })
    }

    /// Replaces the map with a map snapshot (a `NEW_MAP` whole-grid patch whose `seq`
    /// is the `map_seq` it reflects) and rebuilds the whole field.
    pub fn load_snapshot(
        &mut self,
        header: &MapIncrementHeader,
        cells: &[MapCell],
    ) -> Result<Applied, StateError> {
        check::check_increment(header, cells.len())?;
        let whole = header.patch_i0 == 0
            && header.patch_j0 == 0
            && header.patch_w == header.width
            && header.patch_h == header.height;
        if header.flags & increment_flags::NEW_MAP == 0 || !whole {
            return Err(StateError::Header(ipc_types::HeaderError::Geometry(
                "a map snapshot must be a NEW_MAP patch covering the whole grid".into(),
            )));
        }
        // `seq` 0 means "no map yet" (docs/ipc.md §4.8), which has no cells: a map
        // with cells and `seq` 0 would leave the stream position undefined.
        if header.seq == 0 {
            return Err(StateError::Header(ipc_types::HeaderError::Geometry(
                "a map snapshot with cells must have seq >= 1 (seq 0 is \"no map yet\")".into(),
            )));
        }
        self.compiler_for(header.resolution_m)?;
        let t_apply = Instant::now();
        let mut map = TerrainMap::new(geometry_of(header), header.map_id, MapParams::default())?;
        let changes = map.apply(header, cells)?;
        let apply_ns = elapsed_ns(t_apply);
        self.map = Some(map);
        self.field = None;
        let mut applied = self.finish(header, &changes, apply_ns)?;
        applied.reset = true;
        Ok(applied)
    }

    /// The header of a cost update for `applied` (`seq`/`sent_ns` are set by the
    /// publisher). `None` without a map.
    pub fn update_header(
        &self,
        flags: u32,
        rect: CellRect,
        recomputed_pairs: u64,
        source_sent_ns: u64,
        compute_ns: u64,
    ) -> Option<CostUpdateHeader> {
        let map = self.map.as_ref()?;
        let g = map.geometry();
        Some(CostUpdateHeader {
            schema_version: PROTOCOL_VERSION,
            flags,
            seq: 0,
            stamp_ns: self.stamp_ns,
            sent_ns: 0,
            map_id: map.map_id(),
            origin_x_m: g.origin_x_m,
            origin_y_m: g.origin_y_m,
            resolution_m: g.resolution_m,
            width: g.width,
            height: g.height,
            rect_i0: rect.i0,
            rect_j0: rect.j0,
            rect_w: rect.w,
            rect_h: rect.h,
            reserved: 0,
            map_seq: self.map_seq,
            recomputed_pairs,
            source_sent_ns,
            compute_ns,
        })
    }

    /// Whether the field equals a full rebuild of the map, bit for bit (`None`
    /// without a map or if the compiler fails).
    pub fn verify(&mut self) -> Option<bool> {
        let resolution = self.map.as_ref()?.geometry().resolution_m;
        self.compiler_for(resolution).ok()?;
        let compiler = self.compiler.as_ref()?;
        let full = compiler.full(self.map.as_ref()?).ok()?;
        Some(self.field.as_ref()?.bit_equal(&full))
    }
}

/// The cell of `field` at element `k` of `rect` (row-major within the rectangle);
/// a default cell if out of range (cannot happen for rectangles from the compiler).
pub fn rect_cell(field: &QueryField, rect: &CellRect, k: usize) -> ipc_types::CellCost {
    let w = rect.w.max(1) as usize;
    let i = rect.i0 as usize + k % w;
    let j = rect.j0 as usize + k / w;
    let width = field.geometry().width as usize;
    field
        .cells()
        .get(j * width + i)
        .copied()
        .unwrap_or_default()
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use ipc_types::cell_flags;
    use terrain::scenario::{generate, Family};

    fn state() -> CostState {
        CostState::new(
            VehicleParams::default(),
            Policy::default(),
            Method::Vctp,
            SurfaceCatalogue::builtin(),
        )
    }

    fn full_of(map: &TerrainMap) -> QueryField {
        Compiler::new(
            &VehicleParams::default(),
            &Policy::default(),
            Method::Vctp,
            &SurfaceCatalogue::builtin(),
            map.geometry().resolution_m,
        )
        .unwrap()
        .full(map)
        .unwrap()
    }

    fn bump(
        template: &MapIncrementHeader,
        seq: u64,
        i0: u32,
        j0: u32,
    ) -> (MapIncrementHeader, Vec<MapCell>) {
        let mut h = *template;
        h.flags = 0;
        h.seq = seq;
        h.patch_i0 = i0;
        h.patch_j0 = j0;
        h.patch_w = 5;
        h.patch_h = 4;
        let cells = (0..20)
            .map(|k| MapCell {
                z_support_m: 0.05 * k as f32,
                z_upper_m: 0.05 * k as f32,
                confidence: 1.0,
                surface: 5,
                flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::SURFACE_OBSERVED,
                reserved: 0,
            })
            .collect();
        (h, cells)
    }

    #[test]
    fn increments_keep_the_field_equal_to_a_full_rebuild() {
        let s = generate(Family::CrossSlope, 1).unwrap();
        let mut st = state();
        for (k, inc) in s.increments.iter().enumerate() {
            let mut h = inc.header;
            h.seq = k as u64 + 1;
            let applied = st.apply_increment(&h, &inc.cells).unwrap();
            if k == 0 {
                assert!(applied.reset);
                assert_ne!(applied.flags() & cost_flags::FULL, 0);
            }
        }
        let template = s.increments[0].header;
        let (h, cells) = bump(&template, 100, 40, 30);
        let applied = st.apply_increment(&h, &cells).unwrap();
        assert!(!applied.reset);
        assert_eq!(applied.flags() & cost_flags::RESET, 0);
        let rect = applied.rect();
        assert!(rect.contains(40, 30) && rect.contains(44, 33));
        assert!(rect.w < template.width);
        assert_eq!(st.map_seq(), 100);
        let full = full_of(st.map().unwrap());
        assert!(st.field().unwrap().bit_equal(&full));
        assert_eq!(st.verify(), Some(true));
        let header = st
            .update_header(applied.flags(), rect, applied.stats.recomputed_pairs, 7, 9)
            .unwrap();
        assert_eq!(check::check_cost_update(&header, rect.len()), Ok(()));
        assert_eq!(
            (header.map_seq, header.source_sent_ns, header.compute_ns),
            (100, 7, 9)
        );
        // Copying the rectangle reproduces the field's cells.
        let k = rect.len() - 1;
        let c = rect_cell(st.field().unwrap(), &rect, k);
        let idx = ((rect.j0 + rect.h - 1) * template.width + rect.i0 + rect.w - 1) as usize;
        assert_eq!(c, st.field().unwrap().cells()[idx]);
    }

    #[test]
    fn snapshot_rebuilds_the_same_field() {
        let s = generate(Family::HiddenObject, 2).unwrap();
        let rec = terrain::recording::Recording {
            increments: s.increments.clone(),
            scenario: None,
        };
        let map = terrain::recording::validate(&rec).unwrap();
        let mut h = map.header_template();
        h.flags = increment_flags::NEW_MAP;
        h.seq = 42;
        h.patch_w = h.width;
        h.patch_h = h.height;
        let cells: Vec<MapCell> = (0..map.geometry().len()).map(|k| map.cell(k)).collect();
        let mut st = state();
        let applied = st.load_snapshot(&h, &cells).unwrap();
        assert!(applied.reset);
        assert_eq!(st.map_seq(), 42);
        assert!(st.field().unwrap().bit_equal(&full_of(&map)));
        // Cells with seq 0 are neither a map nor "no map yet" (docs/ipc.md §4.8).
        h.seq = 0;
        assert!(st.load_snapshot(&h, &cells).is_err());
        assert_eq!(st.map_seq(), 42, "a refused snapshot changes nothing");
        h.seq = 42;
        // A partial patch is not a snapshot.
        h.patch_w -= 1;
        assert!(st
            .load_snapshot(&h, &cells[..cells.len() - h.height as usize])
            .is_err());
    }

    #[test]
    fn unrelated_and_invalid_increments_are_refused_without_change() {
        let s = generate(Family::JointBank, 0).unwrap();
        let mut st = state();
        let first = &s.increments[0];
        let (h, cells) = bump(&first.header, 1, 0, 0);
        // No map yet and no NEW_MAP.
        assert!(matches!(
            st.apply_increment(&h, &cells),
            Err(StateError::Unrelated { .. })
        ));
        st.apply_increment(&first.header, &first.cells).unwrap();
        let before = st.field().unwrap().clone();
        let mut other = h;
        other.map_id ^= 1;
        assert!(matches!(
            st.apply_increment(&other, &cells),
            Err(StateError::Unrelated { .. })
        ));
        let mut short = h;
        short.patch_w = 6;
        assert!(matches!(
            st.apply_increment(&short, &cells),
            Err(StateError::Header(_))
        ));
        let mut nan = cells.clone();
        nan[3].confidence = f32::NAN;
        assert!(st.apply_increment(&h, &nan).is_err());
        assert!(st.field().unwrap().bit_equal(&before));
    }
}
