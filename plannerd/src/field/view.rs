//! [`CostView`]: the planner's read access to a query field.

use ipc_types::HeadingCost;
use terrain::QueryField;
use terrain::{GridGeometry, Heading, Policy};

/// The attitude limits a field's attitude questions are asked under (a policy's
/// α_max, β_max), rad.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeLimits {
    /// Pitch limit α_max, rad.
    pub pitch_max_rad: f64,
    /// Roll limit β_max, rad.
    pub roll_max_rad: f64,
}

impl AttitudeLimits {
    /// The limits of `policy`.
    pub fn of(policy: &Policy) -> Self {
        Self {
            pitch_max_rad: policy.pitch_max_rad(),
            roll_max_rad: policy.roll_max_rad(),
        }
    }

    /// Whether a fitted attitude exceeds the limits (|α| > α_max or |β| > β_max),
    /// the fine checker's attitude test.
    #[inline]
    pub fn exceeded(&self, pitch_rad: f32, roll_rad: f32) -> bool {
        f64::from(pitch_rad).abs() > self.pitch_max_rad
            || f64::from(roll_rad).abs() > self.roll_max_rad
    }

    /// F = clip(max(|α|/α_max, |β|/β_max), 0, 1)² (paper Eq. 2).
    #[inline]
    pub fn attitude_use(&self, pitch_rad: f32, roll_rad: f32) -> f64 {
        let use_ = (f64::from(pitch_rad).abs() / self.pitch_max_rad)
            .max(f64::from(roll_rad).abs() / self.roll_max_rad);
        use_.clamp(0.0, 1.0).powi(2)
    }
}

/// Read access to a query field by (cell index, heading bin), everything the
/// planner, its checkers and the route assessment ask of one pair.
///
/// Attitude questions are asked under [`AttitudeLimits`]; a store may answer them
/// only for the limits it was built with ([`CostView::attitude_limits`]).
pub trait CostView {
    /// The field's grid.
    fn geometry(&self) -> &GridGeometry;

    /// K of (cell, heading), `None` when the pair is inadmissible (any reason bit).
    fn k(&self, cell: usize, h: Heading) -> Option<f32>;

    /// The eight K of a cell, +∞ where inadmissible (the D* Lite edge table's row).
    fn k_row(&self, cell: usize) -> [f32; 8] {
        let mut row = [f32::INFINITY; 8];
        for h in Heading::ALL {
            if let Some(k) = self.k(cell, h) {
                row[h.index()] = k;
            }
        }
        row
    }

    /// Every cell's [`CostView::k_row`], when the store keeps them as one table
    /// (the edge table then reads them in place instead of copying).
    fn k_rows(&self) -> Option<&[[f32; 8]]> {
        None
    }

    /// The reasons bitmask of the pair (`ipc_types::reasons`; 0 = admissible).
    fn reasons(&self, cell: usize, h: Heading) -> u8;

    /// Whether support could be fitted for the pair (costd's `unknown == 0`).
    fn support_known(&self, cell: usize, h: Heading) -> bool;

    /// Whether the pair's fitted attitude exceeds `limits` (false without support).
    fn attitude_exceeded(&self, cell: usize, h: Heading, limits: &AttitudeLimits) -> bool;

    /// The attitude use F of the pair under `limits` (Eq. 2; meaningful with support).
    fn attitude_use(&self, cell: usize, h: Heading, limits: &AttitudeLimits) -> f64;

    /// The limits the attitude answers hold for, when the store fixed them when it
    /// was built (`None`: any limits).
    fn attitude_limits(&self) -> Option<AttitudeLimits> {
        None
    }
}

impl CostView for QueryField {
    #[inline]
    fn geometry(&self) -> &GridGeometry {
        QueryField::geometry(self)
    }

    #[inline]
    fn k(&self, cell: usize, h: Heading) -> Option<f32> {
        QueryField::k(self, cell, h)
    }

    #[inline]
    fn reasons(&self, cell: usize, h: Heading) -> u8 {
        self.get(cell, h).reasons
    }

    #[inline]
    fn support_known(&self, cell: usize, h: Heading) -> bool {
        self.get(cell, h).unknown == 0
    }

    #[inline]
    fn attitude_exceeded(&self, cell: usize, h: Heading, limits: &AttitudeLimits) -> bool {
        exceeded(self.get(cell, h), limits)
    }

    #[inline]
    fn attitude_use(&self, cell: usize, h: Heading, limits: &AttitudeLimits) -> f64 {
        let q = self.get(cell, h);
        limits.attitude_use(q.pitch_rad, q.roll_rad)
    }
}

/// The fine checker's attitude test of one pair: support known and |α| or |β|
/// over the limit.
#[inline]
pub(crate) fn exceeded(q: &HeadingCost, limits: &AttitudeLimits) -> bool {
    q.unknown == 0 && limits.exceeded(q.pitch_rad, q.roll_rad)
}
