//! Parameters of point-cloud fusion (docs/design.md §12), with documented units.

use super::deadband::PublishDeadband;
use super::surface::SurfaceParams;
use super::FusionError;

/// How many of a cell's lowest returns are kept (the bounded per-cell store the
/// support percentile is read from).
pub const LOWEST_KEPT: usize = 8;

/// Parameters of [`super::Fusion`]. Every field is checked by [`FusionParams::validate`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FusionParams {
    /// A cell needs at least this many returns before its geometry counts as
    /// observed (fewer: the cell stays unobserved, never 0-filled). Default 3.
    pub min_points: u32,
    /// Lower-support quantile q ∈ [0, 1]: `z_support` is the return at nearest rank
    /// ⌈q·n⌉ among the cell's n returns (1-based, at least 1), capped at rank
    /// [`LOWEST_KEPT`] (the 8th-lowest return) for dense cells. Default 0.1.
    pub support_quantile: f32,
    /// Shrinkage of the label confidence, pseudo-returns: γ = c_win / (n_labelled + k)
    /// where c_win is the winning surface's vote count and n_labelled counts every
    /// labelled return of the cell (surface and obstruction labels). Default 1.
    pub confidence_prior: f32,
    /// A cell carries the source obstruction flag when at least this many of its
    /// returns are labelled obstruction evidence … Default 2.
    pub obstruction_min_points: u32,
    /// … and they are at least this share of the cell's returns, ∈ [0, 1]. Default 0.25.
    pub obstruction_min_share: f32,
    /// Points with |z| above this are dropped as corrupt, m (the map's elevation
    /// range, `terrain::map::MAX_ELEVATION_M`). Not settable above it.
    pub max_abs_z_m: f64,
    /// Batches with at least this many points are binned on all rayon threads;
    /// smaller ones on the calling thread. Default 32 768.
    pub parallel_min_points: usize,
    /// The gated local-plane fill of a small start patch (paper Sec. III-E); `None`
    /// (the default) disables it.
    pub start_fill: Option<StartFill>,
    /// The support-surface model (docs/design.md §12.2): support from a TIN of
    /// ground candidates read at cell centres, cells between returns inferred,
    /// `z_upper` the top of the returns within the body band above the support.
    /// `None` (the library default): the per-cell model, support the cell's low
    /// quantile and `z_upper` its highest return. The `vctp map` commands and the
    /// mapper stage turn it on.
    pub surface: Option<SurfaceParams>,
    /// How far a cell's fused values may move before it is published again
    /// ([`PublishDeadband`]); the default (0) publishes every change beyond the
    /// map's own tolerance. The live mapper sets [`PublishDeadband::LIVE`].
    pub publish_deadband: PublishDeadband,
}

impl Default for FusionParams {
    fn default() -> Self {
        Self {
            min_points: 3,
            support_quantile: 0.1,
            confidence_prior: 1.0,
            obstruction_min_points: 2,
            obstruction_min_share: 0.25,
            max_abs_z_m: f64::from(terrain::map::MAX_ELEVATION_M),
            parallel_min_points: 32_768,
            start_fill: None,
            surface: None,
            publish_deadband: PublishDeadband::default(),
        }
    }
}

/// The gated local-plane fill: unobserved cells whose centres lie in a square of
/// side `side_m` around (`x_m`, `y_m`) get the height of a least-squares plane
/// through the observed supports within `fit_margin_m` of that square, flagged
/// *inferred* (planned over, excluded from coverage). The gate: at least
/// `min_fit_cells` observed cells, RMS residual ≤ `max_rms_m`, slope ≤
/// `max_slope_deg`; a failed gate fills nothing (and withdraws an earlier fill).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StartFill {
    /// Patch centre x, m (map frame).
    pub x_m: f64,
    /// Patch centre y, m (map frame).
    pub y_m: f64,
    /// Patch side, m (the paper's 3 m starting patch). Default 3.
    pub side_m: f64,
    /// Margin around the patch from which observed supports are fitted, m. Default 1.5.
    pub fit_margin_m: f64,
    /// Fewest observed cells in the fit window. Default 20.
    pub min_fit_cells: usize,
    /// Largest RMS residual of the fit, m. Default 0.05.
    pub max_rms_m: f64,
    /// Steepest fitted plane, degrees. Default 15.
    pub max_slope_deg: f64,
}

impl StartFill {
    /// A 3 m patch around (x_m, y_m) with the default gate.
    pub fn at(x_m: f64, y_m: f64) -> Self {
        Self {
            x_m,
            y_m,
            side_m: 3.0,
            fit_margin_m: 1.5,
            min_fit_cells: 20,
            max_rms_m: 0.05,
            max_slope_deg: 15.0,
        }
    }
}

impl FusionParams {
    /// Checks every field; the error names the field and value.
    pub fn validate(&self) -> Result<(), FusionError> {
        let bad = |field: &'static str, value: String, expected: &'static str| {
            Err(FusionError::InvalidParam {
                field,
                value,
                expected,
            })
        };
        if self.min_points == 0 || self.min_points > 1_000_000 {
            return bad("min_points", self.min_points.to_string(), "1..=1000000");
        }
        if !(0.0..=1.0).contains(&self.support_quantile) {
            return bad(
                "support_quantile",
                self.support_quantile.to_string(),
                "a quantile in [0, 1]",
            );
        }
        if !(self.confidence_prior.is_finite() && (0.0..=1e6).contains(&self.confidence_prior)) {
            return bad(
                "confidence_prior",
                self.confidence_prior.to_string(),
                "pseudo-returns in [0, 1e6]",
            );
        }
        if self.obstruction_min_points == 0 {
            return bad("obstruction_min_points", "0".into(), "at least 1");
        }
        if !(0.0..=1.0).contains(&self.obstruction_min_share) {
            return bad(
                "obstruction_min_share",
                self.obstruction_min_share.to_string(),
                "a share in [0, 1]",
            );
        }
        let zmax = f64::from(terrain::map::MAX_ELEVATION_M);
        if !(self.max_abs_z_m > 0.0 && self.max_abs_z_m <= zmax) {
            return bad("max_abs_z_m", self.max_abs_z_m.to_string(), "m in (0, 1e5]");
        }
        let d = &self.publish_deadband;
        if !((0.0..=1.0).contains(&d.z_m) && (0.0..=1.0).contains(&d.confidence)) {
            return bad(
                "publish_deadband",
                format!("z {} m, confidence {}", d.z_m, d.confidence),
                "z in [0, 1] m and confidence in [0, 1]",
            );
        }
        if let Some(sp) = &self.surface {
            if !(sp.max_edge_m.is_finite() && sp.max_edge_m >= 0.0 && sp.max_edge_m <= 1000.0) {
                return bad(
                    "surface.max_edge_m",
                    sp.max_edge_m.to_string(),
                    "m in [0, 1000]",
                );
            }
            if !(sp.body_band_m > 0.0 && sp.body_band_m <= 1000.0) {
                return bad(
                    "surface.body_band_m",
                    sp.body_band_m.to_string(),
                    "m in (0, 1000]",
                );
            }
        }
        if let Some(f) = &self.start_fill {
            let max = ipc_types::bounds::MAX_COORD_M;
            if !(f.x_m.is_finite() && f.y_m.is_finite() && f.x_m.abs() <= max && f.y_m.abs() <= max)
            {
                return bad(
                    "start_fill.x_m/y_m",
                    format!("({}, {})", f.x_m, f.y_m),
                    "finite map coordinates within ±1e7 m",
                );
            }
            if !(f.side_m > 0.0 && f.side_m <= 100.0) {
                return bad("start_fill.side_m", f.side_m.to_string(), "m in (0, 100]");
            }
            if !(f.fit_margin_m >= 0.0 && f.fit_margin_m <= 100.0) {
                return bad(
                    "start_fill.fit_margin_m",
                    f.fit_margin_m.to_string(),
                    "m in [0, 100]",
                );
            }
            if f.min_fit_cells < 3 {
                return bad(
                    "start_fill.min_fit_cells",
                    f.min_fit_cells.to_string(),
                    "at least 3 (a plane)",
                );
            }
            if !(f.max_rms_m >= 0.0 && f.max_rms_m.is_finite()) {
                return bad(
                    "start_fill.max_rms_m",
                    f.max_rms_m.to_string(),
                    "a finite m ≥ 0",
                );
            }
            if !(0.0..90.0).contains(&f.max_slope_deg) {
                return bad(
                    "start_fill.max_slope_deg",
                    f.max_slope_deg.to_string(),
                    "degrees in [0, 90)",
                );
            }
        }
        Ok(())
    }
}
