//! The field an offline plan reads: costd's [`QueryField`] (288 bytes per cell) for
//! maps up to [`FULL_FIELD_MAX_BYTES`], plannerd's [`CompactField`] (56 bytes per
//! cell: K, reason bits, attitude use) compiled in bands of rows for larger ones
//! (issue 21 item 4: a 3.2 M-cell survey tile's full field alone is 936 MB). The
//! planner and the assessment read either through [`CostView`]: the compact field
//! plans the same routes to the bit (docs/design.md §6, plannerd's compact-field
//! test) and rounds F to 1/65535 in the metrics.

use costd::{Compiler, CostError, QueryField};
use plannerd::{AttitudeLimits, CompactField, CostView};
use terrain::{GridGeometry, Heading, TerrainMap};

/// Largest full field an offline plan holds, bytes (256 MiB: about 930 k cells).
pub const FULL_FIELD_MAX_BYTES: usize = 256 << 20;

/// Rows per band when compiling a compact field (each band is held in full form).
const BAND_ROWS: u32 = 64;

/// A compiled field in one of its two stores.
#[derive(Debug, Clone)]
pub enum PlanField {
    /// costd's field, every value of every pair.
    Full(QueryField),
    /// The planner's compact form, for maps whose full field would be too large.
    Compact(CompactField),
}

impl PlanField {
    /// Compiles `map`'s field with `compiler`: in full when it fits in
    /// [`FULL_FIELD_MAX_BYTES`], else compactly for the attitude `limits` (the
    /// policy's) in bands of rows.
    pub fn compile(
        compiler: &Compiler,
        map: &TerrainMap,
        limits: AttitudeLimits,
    ) -> Result<Self, CostError> {
        let g = *map.geometry();
        if g.len().saturating_mul(ipc_types::CellCost::SIZE) <= FULL_FIELD_MAX_BYTES {
            return compiler.full(map).map(Self::Full);
        }
        CompactField::from_bands(g, limits, |sink| {
            compiler.full_in_bands(map, BAND_ROWS, sink)
        })
        .map(Self::Compact)
    }

    /// The full field: the one held, or compiled now for a compact one (a
    /// diagnosis that needs every value of the pairs, e.g. pitch and roll in words).
    pub fn full(
        &self,
        compiler: &Compiler,
        map: &TerrainMap,
    ) -> Result<std::borrow::Cow<'_, QueryField>, CostError> {
        match self {
            Self::Full(f) => Ok(std::borrow::Cow::Borrowed(f)),
            Self::Compact(_) => compiler.full(map).map(std::borrow::Cow::Owned),
        }
    }

    /// Heap bytes of the store.
    pub fn heap_bytes(&self) -> usize {
        match self {
            Self::Full(f) => f.cells().len() * ipc_types::CellCost::SIZE,
            Self::Compact(c) => c.heap_bytes(),
        }
    }

    fn view(&self) -> &dyn CostView {
        match self {
            Self::Full(f) => f,
            Self::Compact(c) => c,
        }
    }
}

impl CostView for PlanField {
    fn geometry(&self) -> &GridGeometry {
        self.view().geometry()
    }

    fn k(&self, cell: usize, h: Heading) -> Option<f32> {
        self.view().k(cell, h)
    }

    fn k_row(&self, cell: usize) -> [f32; 8] {
        self.view().k_row(cell)
    }

    fn k_rows(&self) -> Option<&[[f32; 8]]> {
        self.view().k_rows()
    }

    fn reasons(&self, cell: usize, h: Heading) -> u8 {
        self.view().reasons(cell, h)
    }

    fn support_known(&self, cell: usize, h: Heading) -> bool {
        self.view().support_known(cell, h)
    }

    fn attitude_exceeded(&self, cell: usize, h: Heading, limits: &AttitudeLimits) -> bool {
        self.view().attitude_exceeded(cell, h, limits)
    }

    fn attitude_use(&self, cell: usize, h: Heading, limits: &AttitudeLimits) -> f64 {
        self.view().attitude_use(cell, h, limits)
    }

    fn attitude_limits(&self) -> Option<AttitudeLimits> {
        self.view().attitude_limits()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use costd::Method;
    use terrain::{Policy, SurfaceCatalogue, VehicleParams};

    #[test]
    fn banded_compact_field_equals_the_compact_form_of_the_full_field() {
        let rough = terrain::scenario::rough::generate(&terrain::scenario::rough::RoughParams {
            size_m: 30.0,
            ..Default::default()
        })
        .unwrap();
        let mut map = TerrainMap::new(
            rough.geometry,
            rough.increments[0].header.map_id,
            Default::default(),
        )
        .unwrap();
        for inc in &rough.increments {
            map.apply(&inc.header, &inc.cells).unwrap();
        }
        let policy = Policy::default();
        let c = Compiler::new(
            &VehicleParams::default(),
            &policy,
            Method::Vctp,
            &SurfaceCatalogue::builtin(),
            map.geometry().resolution_m,
        )
        .unwrap();
        let limits = AttitudeLimits::of(&policy);
        let full = c.full(&map).unwrap();
        // Bands of 7 rows: the last band is partial.
        let banded = CompactField::from_bands(*map.geometry(), limits, |sink| {
            c.full_in_bands(&map, 7, sink)
        })
        .unwrap();
        assert_eq!(banded, CompactField::from_query_field(&full, limits));
        assert!(banded.heap_bytes() * 5 < full.cells().len() * ipc_types::CellCost::SIZE);
    }
}
