//! [`CompactField`]: the part of costd's field the planner reads, 7 bytes per
//! cell-heading pair instead of the contract's 36.
//!
//! Per pair: K (f32, +∞ where inadmissible, so a cell's eight K are the D* Lite edge
//! table's row and are read in place), one byte of bits (the six reason bits, "no
//! support", "attitude over the limits") and the attitude use F of Eq. 2 as a u16
//! fraction of 1. The attitude answers are fixed for the [`AttitudeLimits`] the
//! field was built with (plannerd's policy). Exact in K, admissibility, support
//! and the fine checker's attitude test; F is rounded to 1/65535 (the route
//! assessment's F̄ moves by at most 7.7e-6).

use super::view::{exceeded, AttitudeLimits, CostView};
use ipc_types::{reasons, CellCost, HeadingCost};
use terrain::{GridGeometry, Heading};

/// Bit of the per-pair byte: support could not be fitted.
const NO_SUPPORT: u8 = 1 << 6;
/// Bit of the per-pair byte: the fitted attitude exceeds the limits.
const OVER: u8 = 1 << 7;
/// Scale of the stored attitude use F ∈ [0, 1].
const F_SCALE: f64 = 65535.0;

/// The planner's mirror of a query field (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct CompactField {
    geometry: GridGeometry,
    limits: AttitudeLimits,
    k: Vec<[f32; 8]>,
    bits: Vec<[u8; 8]>,
    f: Vec<[u16; 8]>,
}

/// One pair in compact form.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Pair {
    k_bits: u32,
    bits: u8,
    f: u16,
}

/// F ∈ [0, 1] (NaN → 0) to the nearest multiple of 1/[`F_SCALE`]. `+ 0.5` and a
/// truncating cast rather than `f64::round`, which is a library call on the
/// baseline x86-64 target (8 % of plannerd's CPU writing 100k-cell updates);
/// equal to it for every F ∈ [0, 1] but the values a half-ulp below a half step.
#[inline]
fn quantise_use(use_: f64) -> u16 {
    (use_ * F_SCALE + 0.5) as u16
}

fn encode(q: &HeadingCost, limits: &AttitudeLimits) -> Pair {
    // Reason bits beyond protocol v1 are refused by `check_cost_update`; should one
    // arrive anyway it still makes the pair inadmissible here.
    let mut r = q.reasons & reasons::ALL;
    if q.reasons & !reasons::ALL != 0 {
        r |= reasons::OUTSIDE;
    }
    let k = if r == 0 { q.k } else { f32::INFINITY };
    let mut bits = r;
    if q.unknown != 0 {
        bits |= NO_SUPPORT;
    }
    if exceeded(q, limits) {
        bits |= OVER;
    }
    let f = quantise_use(limits.attitude_use(q.pitch_rad, q.roll_rad));
    Pair {
        k_bits: k.to_bits(),
        bits,
        f,
    }
}

impl CompactField {
    /// The compact form of a whole field (`cells` row-major, one per grid cell),
    /// attitude answers for `limits`; `None` when the lengths disagree.
    pub fn from_cells(
        geometry: GridGeometry,
        cells: &[CellCost],
        limits: AttitudeLimits,
    ) -> Option<Self> {
        (cells.len() == geometry.len()).then(|| Self::build(geometry, cells, limits))
    }

    /// The compact form of a field produced row by row
    /// (`costd::Compiler::field_in_bands`): `fill` is handed a sink `(j, i0, cells)`
    /// for the cells i0, i0 + 1, … of row j; cells never filled stay inadmissible
    /// (reason `OUTSIDE`). Peak memory: this field and what `fill` holds.
    pub fn from_rows<E>(
        geometry: GridGeometry,
        limits: AttitudeLimits,
        fill: impl FnOnce(&mut dyn FnMut(u32, u32, &[CellCost])) -> Result<(), E>,
    ) -> Result<Self, E> {
        let n = geometry.len();
        let mut out = Self {
            geometry,
            limits,
            k: vec![[f32::INFINITY; 8]; n],
            bits: vec![[reasons::OUTSIDE; 8]; n],
            f: vec![[0; 8]; n],
        };
        let w = geometry.width as usize;
        fill(&mut |j: u32, i0: u32, cells: &[CellCost]| {
            let base = j as usize * w + i0 as usize;
            for (k, c) in cells.iter().enumerate() {
                out.set(base + k, c);
            }
        })?;
        Ok(out)
    }

    /// The compact form of a costd field.
    pub fn from_query_field(field: &terrain::QueryField, limits: AttitudeLimits) -> Self {
        Self::build(*field.geometry(), field.cells(), limits)
    }

    fn build(geometry: GridGeometry, cells: &[CellCost], limits: AttitudeLimits) -> Self {
        let n = cells.len();
        let mut out = Self {
            geometry,
            limits,
            k: vec![[f32::INFINITY; 8]; n],
            bits: vec![[0; 8]; n],
            f: vec![[0; 8]; n],
        };
        for (idx, c) in cells.iter().enumerate() {
            out.set(idx, c);
        }
        out
    }

    /// Writes cell `idx`; whether anything the planner reads changed.
    pub(crate) fn set(&mut self, idx: usize, c: &CellCost) -> bool {
        let (Some(k), Some(bits), Some(f)) = (
            self.k.get_mut(idx),
            self.bits.get_mut(idx),
            self.f.get_mut(idx),
        ) else {
            return false;
        };
        let mut changed = false;
        for (h, q) in c.headings.iter().enumerate() {
            let p = encode(q, &self.limits);
            let old = Pair {
                k_bits: k[h].to_bits(),
                bits: bits[h],
                f: f[h],
            };
            if p != old {
                k[h] = f32::from_bits(p.k_bits);
                bits[h] = p.bits;
                f[h] = p.f;
                changed = true;
            }
        }
        changed
    }

    /// Heap bytes held (7 per cell-heading pair).
    pub fn heap_bytes(&self) -> usize {
        self.k.capacity() * std::mem::size_of::<[f32; 8]>()
            + self.bits.capacity() * std::mem::size_of::<[u8; 8]>()
            + self.f.capacity() * std::mem::size_of::<[u16; 8]>()
    }

    #[inline]
    fn bits_of(&self, cell: usize, h: Heading) -> u8 {
        self.bits[cell][h.index()]
    }
}

impl CostView for CompactField {
    #[inline]
    fn geometry(&self) -> &GridGeometry {
        &self.geometry
    }

    #[inline]
    fn k(&self, cell: usize, h: Heading) -> Option<f32> {
        (self.bits_of(cell, h) & reasons::ALL == 0).then(|| self.k[cell][h.index()])
    }

    #[inline]
    fn k_row(&self, cell: usize) -> [f32; 8] {
        self.k[cell]
    }

    fn k_rows(&self) -> Option<&[[f32; 8]]> {
        Some(&self.k)
    }

    #[inline]
    fn reasons(&self, cell: usize, h: Heading) -> u8 {
        self.bits_of(cell, h) & reasons::ALL
    }

    #[inline]
    fn support_known(&self, cell: usize, h: Heading) -> bool {
        self.bits_of(cell, h) & NO_SUPPORT == 0
    }

    #[inline]
    fn attitude_exceeded(&self, cell: usize, h: Heading, limits: &AttitudeLimits) -> bool {
        debug_assert_eq!(
            *limits, self.limits,
            "CompactField asked under other limits"
        );
        self.bits_of(cell, h) & OVER != 0
    }

    #[inline]
    fn attitude_use(&self, cell: usize, h: Heading, limits: &AttitudeLimits) -> f64 {
        debug_assert_eq!(
            *limits, self.limits,
            "CompactField asked under other limits"
        );
        f64::from(self.f[cell][h.index()]) / F_SCALE
    }

    fn attitude_limits(&self) -> Option<AttitudeLimits> {
        Some(self.limits)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::field::{FieldStore, RectWrite};

    #[test]
    fn attitude_use_is_quantised_as_round_does() {
        // Every step, both sides of every half step, the ends and out-of-range input.
        let mut checked = 0;
        for n in 0..=65_535u32 {
            let step = f64::from(n) / F_SCALE;
            for u in [
                step,
                step + 0.49 / F_SCALE,
                step + 0.51 / F_SCALE,
                step - 0.3 / F_SCALE,
            ] {
                if (0.0..=1.0).contains(&u) {
                    assert_eq!(quantise_use(u), (u * F_SCALE).round() as u16, "F = {u}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 250_000);
        assert_eq!(quantise_use(f64::NAN), 0);
        assert_eq!(quantise_use(1.0), u16::MAX);
    }

    fn geometry() -> GridGeometry {
        GridGeometry {
            origin_x_m: 0.0,
            origin_y_m: 0.0,
            resolution_m: 0.2,
            width: 3,
            height: 2,
        }
    }

    fn limits() -> AttitudeLimits {
        AttitudeLimits {
            pitch_max_rad: 0.3,
            roll_max_rad: 0.2,
        }
    }

    fn cell(k: f32, pitch: f32) -> CellCost {
        CellCost {
            headings: [HeadingCost {
                k,
                pitch_rad: pitch,
                ..HeadingCost::default()
            }; 8],
        }
    }

    #[test]
    fn only_what_the_planner_reads_counts_as_a_change() {
        let g = geometry();
        let mut f = CompactField::from_cells(g, &[cell(1.5, 0.1); 6], limits()).unwrap();
        let rect = RectWrite { i0: 1, j0: 0, w: 2 };
        let mut changed = Vec::new();
        // ρ and δ are not read by the planner: no change.
        let mut quiet = cell(1.5, 0.1);
        quiet.headings[3].rho_m = 0.04;
        quiet.headings[3].delta_m = 0.02;
        f.write_rect(rect, &[quiet; 4], &mut changed);
        assert!(changed.is_empty());
        // K, a reason bit and the attitude are.
        let mut blocked = cell(1.5, 0.1);
        blocked.headings[0].reasons = reasons::CLEARANCE;
        f.write_rect(
            rect,
            &[cell(1.6, 0.1), blocked, cell(1.5, 0.1), cell(1.5, 0.31)],
            &mut changed,
        );
        assert_eq!(changed, vec![1, 2, 5]);
        assert_eq!(f.k(1, Heading::new(0)), Some(1.6));
        assert_eq!(f.k(2, Heading::new(0)), None);
        assert_eq!(f.k_row(2)[0], f32::INFINITY);
        assert_eq!(f.k(2, Heading::new(1)), Some(1.5));
        assert!(f.attitude_exceeded(5, Heading::new(4), &limits()));
        assert!(!f.attitude_exceeded(4, Heading::new(4), &limits()));
        assert_eq!(f.attitude_use(5, Heading::new(4), &limits()), 1.0);
    }

    #[test]
    fn unsupported_pairs_are_never_over_the_limits_and_length_is_checked() {
        let g = geometry();
        let mut c = cell(2.0, 0.5);
        c.headings[2].unknown = 1;
        let f = CompactField::from_cells(g, &[c; 6], limits()).unwrap();
        assert!(!f.support_known(0, Heading::new(2)));
        assert!(!f.attitude_exceeded(0, Heading::new(2), &limits()));
        assert!(f.attitude_exceeded(0, Heading::new(3), &limits()));
        assert!(CompactField::from_cells(g, &[c; 5], limits()).is_none());
    }
}
