//! The bounded per-cell accumulator and its finalisation into a map cell.
//!
//! A cell keeps its return count, its highest return, its [`LOWEST_KEPT`] lowest
//! returns (sorted, with their offsets from the cell centre: the ground candidates
//! of the support surface), up to [`LABEL_SLOTS`] surface vote counters plus an
//! overflow counter and an obstruction-evidence counter, and the body-band counts
//! of the support-surface model: 140 bytes, whatever the number of returns. Counters saturate. For returns fed in the same order the
//! state is the same whether they come in one batch or many.

use super::params::{FusionParams, LOWEST_KEPT};
use super::point::PointLabel;
use ipc_types::{cell_flags, MapCell};
use terrain::catalogue::MAX_SURFACE_ID;

/// Distinct surface IDs counted per cell; votes for further IDs go to an overflow
/// counter (they still count in n_labelled, so they lower γ).
pub const LABEL_SLOTS: usize = 4;

/// The accumulated returns of one cell.
#[derive(Debug, Clone, PartialEq)]
pub struct CellAccumulator {
    /// Returns, saturating.
    pub(crate) n: u32,
    /// The batch that last touched the cell (for the touched list).
    pub(crate) epoch: u32,
    /// Highest return, m.
    pub(crate) z_max: f32,
    /// The lowest returns, ascending; `lowest[..min(n, LOWEST_KEPT)]` are valid.
    pub(crate) lowest: [f32; LOWEST_KEPT],
    /// Offsets (dx, dy) of the lowest returns from the cell centre, m (the ground
    /// candidates of the support surface, [`super::surface`]).
    pub(crate) lowest_xy: [[f32; 2]; LOWEST_KEPT],
    /// Of the returns classified against the support surface: the greatest height
    /// above it within the body band, m (NEG_INFINITY: none yet).
    pub(crate) band_top_m: f32,
    /// Returns classified within the body band, saturating.
    pub(crate) in_band: u32,
    /// Returns classified above the body band (overhead), saturating.
    pub(crate) overhead: u32,
    /// Obstruction-evidence returns within the body band, saturating.
    pub(crate) band_obstruction_votes: u16,
    /// Surface IDs of the vote slots (0 = free).
    pub(crate) ids: [u8; LABEL_SLOTS],
    /// Votes per slot, saturating.
    pub(crate) votes: [u16; LABEL_SLOTS],
    /// Surface votes that found no free slot, saturating.
    pub(crate) overflow_votes: u16,
    /// Obstruction-evidence returns, saturating.
    pub(crate) obstruction_votes: u16,
}

impl CellAccumulator {
    /// An empty accumulator.
    pub fn new() -> Self {
        Self {
            n: 0,
            epoch: 0,
            z_max: f32::NEG_INFINITY,
            lowest: [f32::INFINITY; LOWEST_KEPT],
            lowest_xy: [[0.0; 2]; LOWEST_KEPT],
            band_top_m: f32::NEG_INFINITY,
            in_band: 0,
            overhead: 0,
            band_obstruction_votes: 0,
            ids: [0; LABEL_SLOTS],
            votes: [0; LABEL_SLOTS],
            overflow_votes: 0,
            obstruction_votes: 0,
        }
    }

    /// Number of returns (saturating at `u32::MAX`).
    pub fn returns(&self) -> u32 {
        self.n
    }

    /// Adds one finite return at the cell centre.
    #[inline]
    pub fn add(&mut self, z_m: f32, label: PointLabel) {
        self.add_at(0.0, 0.0, z_m, label);
    }

    /// Adds one finite return at offset (dx, dy) m from the cell centre.
    #[inline]
    pub fn add_at(&mut self, dx_m: f32, dy_m: f32, z_m: f32, label: PointLabel) {
        let kept = (self.n as usize).min(LOWEST_KEPT);
        self.n = self.n.saturating_add(1);
        if z_m > self.z_max {
            self.z_max = z_m;
        }
        if kept < LOWEST_KEPT || z_m < self.lowest[LOWEST_KEPT - 1] {
            // Insertion into the sorted prefix; the largest kept value falls off.
            let mut k = kept.min(LOWEST_KEPT - 1);
            while k > 0 && self.lowest[k - 1] > z_m {
                self.lowest[k] = self.lowest[k - 1];
                self.lowest_xy[k] = self.lowest_xy[k - 1];
                k -= 1;
            }
            self.lowest[k] = z_m;
            self.lowest_xy[k] = [dx_m, dy_m];
        }
        match label {
            PointLabel::Unlabelled => {}
            PointLabel::Obstruction => {
                self.obstruction_votes = self.obstruction_votes.saturating_add(1);
            }
            // ID 0 means "none" and IDs above the largest surface ID cannot be
            // stored: such labels count as no label.
            PointLabel::Surface(id) if id == 0 || id > MAX_SURFACE_ID => {}
            PointLabel::Surface(id) => self.vote(id),
        }
    }

    fn vote(&mut self, id: u8) {
        for s in 0..LABEL_SLOTS {
            if self.ids[s] == id {
                self.votes[s] = self.votes[s].saturating_add(1);
                return;
            }
            if self.ids[s] == 0 {
                self.ids[s] = id;
                self.votes[s] = 1;
                return;
            }
        }
        self.overflow_votes = self.overflow_votes.saturating_add(1);
    }

    /// The lower support, m: nearest rank ⌈q·n⌉ (at least 1), capped at
    /// [`LOWEST_KEPT`]; `None` without returns.
    pub fn support_m(&self, quantile: f32) -> Option<f32> {
        if self.n == 0 {
            return None;
        }
        let kept = (self.n as usize).min(LOWEST_KEPT);
        let rank = (f64::from(quantile) * f64::from(self.n)).ceil() as usize;
        Some(self.lowest[rank.clamp(1, kept) - 1])
    }

    /// The ground candidate of the support surface: the return at the support rank
    /// of [`Self::support_m`] as (z, dx, dy), m; `None` without returns.
    pub fn support_point(&self, quantile: f32) -> Option<(f32, f32, f32)> {
        if self.n == 0 {
            return None;
        }
        let kept = (self.n as usize).min(LOWEST_KEPT);
        let rank = (f64::from(quantile) * f64::from(self.n)).ceil() as usize;
        let k = rank.clamp(1, kept) - 1;
        Some((self.lowest[k], self.lowest_xy[k][0], self.lowest_xy[k][1]))
    }

    /// Classifies one return `height_m` above the support surface: within the
    /// body band it may raise the band top and vote for an obstruction; above it,
    /// it is counted as overhead.
    #[inline]
    pub fn classify(&mut self, height_m: f32, body_band_m: f32, label: PointLabel) {
        if height_m <= body_band_m {
            self.in_band = self.in_band.saturating_add(1);
            if height_m > self.band_top_m {
                self.band_top_m = height_m;
            }
            if label == PointLabel::Obstruction {
                self.band_obstruction_votes = self.band_obstruction_votes.saturating_add(1);
            }
        } else {
            self.overhead = self.overhead.saturating_add(1);
        }
    }

    /// Returns classified above the body band.
    pub fn overhead(&self) -> u32 {
        self.overhead
    }

    /// The map cell these returns give on the support surface (`support`: the
    /// surface of this cell, if any; docs/design.md §12.2): observed with the
    /// surface height as `z_support` and the band top above it as `z_upper` when
    /// the cell has `min_points` returns; else inferred from the surface; else
    /// unobserved.
    pub fn finalize_on_surface(
        this: Option<&Self>,
        support: Option<super::surface::CellSupport>,
        p: &FusionParams,
    ) -> MapCell {
        let Some(s) = support else {
            // No support here (a roof or canopy with no ground around): only the
            // source's obstruction evidence counts (design §2: it wins where the
            // geometry is unobserved).
            let evidence = this.is_some_and(|a| obstruction_evidence(a.obstruction_votes, a.n, p));
            return MapCell {
                flags: if evidence { cell_flags::OBSTRUCTION } else { 0 },
                ..MapCell::UNOBSERVED
            };
        };
        let Some(acc) = this.filter(|a| s.own && a.n >= p.min_points) else {
            return MapCell {
                z_support_m: s.z_m,
                z_upper_m: s.z_m,
                confidence: s.confidence,
                flags: cell_flags::GEOMETRY_OBSERVED | cell_flags::INFERRED,
                ..MapCell::UNOBSERVED
            };
        };
        let rise = if acc.in_band > 0 {
            acc.band_top_m.max(0.0)
        } else {
            0.0
        };
        acc.observed_cell(
            (s.z_m, s.z_m + rise),
            (acc.band_obstruction_votes, acc.in_band),
            p,
        )
    }

    /// An observed cell at heights `(z_support, z_upper)`, with this cell's winning
    /// surface, an obstruction when `(votes, of)` returns are obstruction evidence.
    fn observed_cell(
        &self,
        (z_support_m, z_upper_m): (f32, f32),
        (votes, of): (u16, u32),
        p: &FusionParams,
    ) -> MapCell {
        let mut cell = MapCell {
            z_support_m,
            z_upper_m,
            flags: cell_flags::GEOMETRY_OBSERVED,
            ..MapCell::UNOBSERVED
        };
        if let Some((id, gamma)) = self.surface(p.confidence_prior) {
            cell.surface = id;
            cell.confidence = gamma;
            cell.flags |= cell_flags::SURFACE_OBSERVED;
        }
        if obstruction_evidence(votes, of, p) {
            cell.flags |= cell_flags::OBSTRUCTION;
        }
        cell
    }

    /// The winning surface and its confidence γ = c_win / (n_labelled + k); ties go
    /// to the smaller ID. `None` without surface votes.
    pub fn surface(&self, prior: f32) -> Option<(u8, f32)> {
        let mut best: Option<(u8, u16)> = None;
        for s in 0..LABEL_SLOTS {
            let (id, v) = (self.ids[s], self.votes[s]);
            if id == 0 {
                break;
            }
            best = match best {
                Some((bid, bv)) if bv > v || (bv == v && bid < id) => Some((bid, bv)),
                _ => Some((id, v)),
            };
        }
        let (id, c) = best?;
        let labelled: f64 = self.votes.iter().map(|&v| f64::from(v)).sum::<f64>()
            + f64::from(self.overflow_votes)
            + f64::from(self.obstruction_votes);
        let gamma = f64::from(c) / (labelled + f64::from(prior));
        Some((id, gamma.clamp(0.0, 1.0) as f32))
    }

    /// The map cell these returns give under `p` (unobserved below `min_points`).
    pub fn finalize(&self, p: &FusionParams) -> MapCell {
        if self.n < p.min_points {
            return MapCell::UNOBSERVED;
        }
        let Some(z_support) = self.support_m(p.support_quantile) else {
            return MapCell::UNOBSERVED;
        };
        self.observed_cell((z_support, self.z_max), (self.obstruction_votes, self.n), p)
    }
}

/// The source obstruction rule: at least `obstruction_min_points` obstruction-
/// evidence returns, and at least `obstruction_min_share` of the `of` returns
/// considered.
fn obstruction_evidence(votes: u16, of: u32, p: &FusionParams) -> bool {
    let obs = u32::from(votes);
    obs >= p.obstruction_min_points
        && f64::from(obs) >= f64::from(p.obstruction_min_share) * f64::from(of)
}

impl Default for CellAccumulator {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_lowest_sorted_and_the_max() {
        let mut c = CellAccumulator::new();
        for z in [5.0, 1.0, 9.0, 3.0, 2.0, 8.0, 7.0, 4.0, 6.0, 0.5, 10.0] {
            c.add(z, PointLabel::Unlabelled);
        }
        assert_eq!(c.lowest, [0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(c.z_max, 10.0);
        assert_eq!(c.returns(), 11);
        // ⌈0.1·11⌉ = 2 → the second lowest.
        assert_eq!(c.support_m(0.1), Some(1.0));
        assert_eq!(c.support_m(0.0), Some(0.5));
        // q = 1 would be rank 11: capped at the 8th lowest.
        assert_eq!(c.support_m(1.0), Some(7.0));
    }

    #[test]
    fn confidence_is_the_shrunk_winning_share() {
        let mut c = CellAccumulator::new();
        for _ in 0..3 {
            c.add(0.0, PointLabel::Surface(4));
        }
        c.add(0.0, PointLabel::Surface(3));
        c.add(0.0, PointLabel::Unlabelled);
        let (id, g) = c.surface(1.0).unwrap();
        assert_eq!(id, 4);
        assert!((g - 3.0 / 5.0).abs() < 1e-6, "{g}");
        // Ties go to the smaller ID.
        let mut t = CellAccumulator::new();
        t.add(0.0, PointLabel::Surface(6));
        t.add(0.0, PointLabel::Surface(2));
        assert_eq!(t.surface(0.0), Some((2, 0.5)));
        // Fewer than min_points: unobserved.
        assert_eq!(t.finalize(&FusionParams::default()).flags, 0);
        // Unstorable IDs are no label.
        let mut u = CellAccumulator::new();
        for id in [0, 255, 0] {
            u.add(1.0, PointLabel::Surface(id));
        }
        assert_eq!(u.surface(1.0), None);
        assert_eq!(
            u.finalize(&FusionParams::default()).flags,
            cell_flags::GEOMETRY_OBSERVED
        );
    }

    #[test]
    fn obstruction_evidence_needs_count_and_share() {
        let p = FusionParams::default();
        let mut c = CellAccumulator::new();
        for _ in 0..10 {
            c.add(0.0, PointLabel::Surface(3));
        }
        c.add(2.0, PointLabel::Obstruction);
        c.add(2.0, PointLabel::Obstruction);
        assert_eq!(c.finalize(&p).flags & cell_flags::OBSTRUCTION, 0);
        for _ in 0..2 {
            c.add(2.0, PointLabel::Obstruction);
        }
        assert_ne!(c.finalize(&p).flags & cell_flags::OBSTRUCTION, 0);
        let cell = c.finalize(&p);
        assert_eq!(cell.surface, 3);
        assert!((cell.confidence - 10.0 / 15.0).abs() < 1e-6);
        assert_eq!(cell.z_upper_m, 2.0);
        assert_eq!(cell.z_support_m, 0.0);
    }
}
