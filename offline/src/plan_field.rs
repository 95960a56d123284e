//! The field an offline plan reads: costd's [`QueryField`] (288 bytes per cell) for
//! maps up to [`FULL_FIELD_MAX_BYTES`], plannerd's [`CompactField`] (56 bytes per
//! cell: K, reason bits, attitude use) compiled in bands of rows for larger ones
//! (issue 21 item 4: a 3.2 M-cell survey tile's full field alone is 936 MB). The
//! planner and the assessment read either through [`CostView`]: the compact field
//! plans the same routes to the bit (docs/design.md §6, plannerd's compact-field
//! test) and rounds F to 1/65535 in the metrics. On such maps a plan is tried first
//! in a [`Corridor`] around the start–goal line (the whole map only if that fails).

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

/// The cells within `half_width_m` of the segment from `a_m` to `b_m` (their centres),
/// the window a plan on a large map is tried in first.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corridor {
    /// One end (the start), m.
    pub a_m: (f64, f64),
    /// The other end (the goal), m.
    pub b_m: (f64, f64),
    /// Half width, m.
    pub half_width_m: f64,
}

impl Corridor {
    /// Smallest half width of [`Corridor::around`], m.
    pub const MIN_HALF_WIDTH_M: f64 = 30.0;
    /// Half width of [`Corridor::around`] as a share of the start–goal distance.
    pub const HALF_WIDTH_SHARE: f64 = 0.15;

    /// The corridor from `start` to `goal` of half width max(30 m, 15 % of their
    /// distance).
    pub fn around(start: (f64, f64), goal: (f64, f64)) -> Self {
        let d = (goal.0 - start.0).hypot(goal.1 - start.1);
        Self {
            a_m: start,
            b_m: goal,
            half_width_m: (Self::HALF_WIDTH_SHARE * d).max(Self::MIN_HALF_WIDTH_M),
        }
    }

    fn contains(&self, x: f64, y: f64) -> bool {
        let (dx, dy) = (self.b_m.0 - self.a_m.0, self.b_m.1 - self.a_m.1);
        let len2 = dx * dx + dy * dy;
        let t = if len2 > 0.0 {
            (((x - self.a_m.0) * dx + (y - self.a_m.1) * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (px, py) = (self.a_m.0 + t * dx, self.a_m.1 + t * dy);
        (x - px).hypot(y - py) <= self.half_width_m
    }

    /// The x extent of the corridor on the line y = `y_m` (`None`: it misses the
    /// line): the hull of the line's chords through the two end discs and through
    /// the band along the segment (the corridor is convex), m.
    fn x_extent(&self, y_m: f64) -> Option<(f64, f64)> {
        let r = self.half_width_m;
        let ((ax, ay), (bx, by)) = (self.a_m, self.b_m);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (px, py) in [self.a_m, self.b_m] {
            let e = r * r - (y_m - py) * (y_m - py);
            if e >= 0.0 {
                lo = lo.min(px - e.sqrt());
                hi = hi.max(px + e.sqrt());
            }
        }
        let (dx, dy) = (bx - ax, by - ay);
        let len = dx.hypot(dy);
        if len > 0.0 {
            // Within r of the segment's line: |(x − ax)·dy − (y − ay)·dx| ≤ r·len.
            let band = if dy == 0.0 {
                ((y_m - ay).abs() <= r).then_some((f64::NEG_INFINITY, f64::INFINITY))
            } else {
                let u = ax + ((y_m - ay) * dx - r * len) / dy;
                let v = ax + ((y_m - ay) * dx + r * len) / dy;
                Some((u.min(v), u.max(v)))
            };
            // Projecting inside the segment: 0 ≤ (x − ax)·dx + (y − ay)·dy ≤ len².
            let along = if dx == 0.0 {
                let t = (y_m - ay) * dy;
                (0.0..=len * len)
                    .contains(&t)
                    .then_some((f64::NEG_INFINITY, f64::INFINITY))
            } else {
                let u = ax - (y_m - ay) * dy / dx;
                let v = ax + (len * len - (y_m - ay) * dy) / dx;
                Some((u.min(v), u.max(v)))
            };
            if let (Some(b), Some(t)) = (band, along) {
                let (l, h) = (b.0.max(t.0), b.1.min(t.1));
                if l <= h {
                    lo = lo.min(l);
                    hi = hi.max(h);
                }
            }
        }
        (lo <= hi).then_some((lo, hi))
    }

    /// The cells `[i0, i1)` of row `j` inside (the corridor is convex: one run),
    /// found from [`Corridor::x_extent`] and settled with the cell-centre test at
    /// its two ends.
    pub fn row_span(&self, g: &GridGeometry, j: u32) -> Option<(u32, u32)> {
        let inside = |i: u32| {
            let (x, y) = g.cell_center(i, j);
            self.contains(x, y)
        };
        let (_, y) = g.cell_center(0, j);
        let (lo, hi) = self.x_extent(y)?;
        let r = f64::from(g.resolution_m);
        let col = |x: f64| ((x - g.origin_x_m) / r - 0.5).clamp(0.0, f64::from(g.width - 1));
        let (mut i0, mut i1) = (col(lo).floor() as u32, col(hi).ceil() as u32);
        while i0 > 0 && inside(i0 - 1) {
            i0 -= 1;
        }
        while i0 < i1 && !inside(i0) {
            i0 += 1;
        }
        while i1 + 1 < g.width && inside(i1 + 1) {
            i1 += 1;
        }
        while i1 > i0 && !inside(i1) {
            i1 -= 1;
        }
        inside(i0).then_some((i0, i1 + 1))
    }

    /// Cells of `g` inside.
    pub fn cells(&self, g: &GridGeometry) -> usize {
        (0..g.height)
            .filter_map(|j| self.row_span(g, j))
            .map(|(i0, i1)| (i1 - i0) as usize)
            .sum()
    }
}

impl PlanField {
    /// Whether `map`'s full field exceeds [`FULL_FIELD_MAX_BYTES`].
    pub fn too_large_for_full(map: &TerrainMap) -> bool {
        map.geometry()
            .len()
            .saturating_mul(ipc_types::CellCost::SIZE)
            > FULL_FIELD_MAX_BYTES
    }

    /// Compiles `map`'s field with `compiler`: in full when it fits in
    /// [`FULL_FIELD_MAX_BYTES`] and no `corridor` is given, else compactly for the
    /// attitude `limits` (the policy's) in bands of rows — only the cells inside
    /// `corridor` when one is given (every other pair inadmissible, reason `OUTSIDE`).
    pub fn compile(
        compiler: &Compiler,
        map: &TerrainMap,
        limits: AttitudeLimits,
        corridor: Option<Corridor>,
    ) -> Result<Self, CostError> {
        let g = *map.geometry();
        if corridor.is_none() && !Self::too_large_for_full(map) {
            return compiler.full(map).map(Self::Full);
        }
        let span = |j: u32| match &corridor {
            Some(c) => c.row_span(&g, j),
            None => Some((0, g.width)),
        };
        CompactField::from_rows(g, limits, |sink| {
            compiler.field_in_bands(map, BAND_ROWS, &span, sink)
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

    /// The analytic row spans are the cell-centre test's, on corridors of every
    /// direction (axis-parallel and degenerate ones included) and grids they cross,
    /// touch or miss.
    #[test]
    fn row_spans_are_those_of_the_cell_centre_test() {
        let g = GridGeometry::new(-3.0, 2.0, 0.5, 61, 47).unwrap();
        let ends = [
            ((0.0, 10.0), (25.0, 20.0)),
            ((5.0, 5.0), (5.0, 20.0)),
            ((2.0, 12.0), (30.0, 12.0)),
            ((10.0, 10.0), (10.0, 10.0)),
            ((-20.0, -5.0), (40.0, 40.0)),
            ((24.0, 3.0), (1.0, 24.0)),
            ((100.0, 100.0), (120.0, 90.0)),
        ];
        for (a_m, b_m) in ends {
            for half_width_m in [0.2, 1.0, 3.7, 12.0] {
                let c = Corridor {
                    a_m,
                    b_m,
                    half_width_m,
                };
                for j in 0..g.height {
                    let scan = (0..g.width).filter(|&i| {
                        let (x, y) = g.cell_center(i, j);
                        c.contains(x, y)
                    });
                    let cells: Vec<u32> = scan.collect();
                    let want = cells.first().map(|&i0| (i0, cells[cells.len() - 1] + 1));
                    assert_eq!(c.row_span(&g, j), want, "{c:?} row {j}");
                    if let Some((i0, i1)) = want {
                        assert_eq!(cells.len() as u32, i1 - i0, "{c:?} row {j}");
                    }
                }
            }
        }
    }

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
        let all = |_: u32| Some((0, map.geometry().width));
        let banded = CompactField::from_rows(*map.geometry(), limits, |sink| {
            c.field_in_bands(&map, 7, &all, sink)
        })
        .unwrap();
        assert_eq!(banded, CompactField::from_query_field(&full, limits));
        assert!(banded.heap_bytes() * 5 < full.cells().len() * ipc_types::CellCost::SIZE);
        // A corridor: the pairs inside equal the full field's, the others are
        // inadmissible (outside).
        let corridor = Corridor {
            a_m: (5.0, 5.0),
            b_m: (25.0, 20.0),
            half_width_m: 4.0,
        };
        let g = *map.geometry();
        let part = match PlanField::compile(&c, &map, limits, Some(corridor)).unwrap() {
            PlanField::Compact(f) => f,
            PlanField::Full(_) => panic!("a corridor is compiled compactly"),
        };
        let whole = CompactField::from_query_field(&full, limits);
        let mut inside = 0;
        for k in 0..g.len() {
            let (i, j) = g.cell_of(k);
            let (x, y) = g.cell_center(i, j);
            for h in Heading::ALL {
                if corridor.contains(x, y) {
                    assert_eq!(
                        part.k(k, h).map(f32::to_bits),
                        whole.k(k, h).map(f32::to_bits)
                    );
                    assert_eq!(part.reasons(k, h), whole.reasons(k, h));
                    inside += 1;
                } else {
                    assert_eq!(part.k(k, h), None);
                }
            }
        }
        assert_eq!(inside, corridor.cells(&g) * 8);
        assert!(inside > 0 && inside < g.len() * 8);
    }
}
