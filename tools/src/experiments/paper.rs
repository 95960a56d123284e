//! The paper's published numbers, quoted exactly (A. Naik, R. S. Sreenivas,
//! D. Nottage, A. Soylemezoglu, "VCTP: Vehicle-Conditioned Terrain Planning for
//! Off-Road Navigation", preprint submitted to ICRA 2027; Sec. IV).

use costd::Method;

/// One row of the paper's table "Simulation policy comparisons".
#[derive(Debug, Clone, Copy)]
pub(super) struct SimRow {
    /// Trials.
    pub n: u32,
    /// Goal attainment, %.
    pub goal_pct: f64,
    /// Mean length, m.
    pub length_m: f64,
    /// Family cost (T̄_known or F̄).
    pub cost: f64,
    /// Q_Θ.
    pub q: f64,
}

const fn row(length_m: f64, cost: f64, q: f64) -> Option<SimRow> {
    Some(SimRow {
        n: 8,
        goal_pct: 100.0,
        length_m,
        cost,
        q,
    })
}

/// The paper's row for `method` in a family (None: the paper prints no row).
pub(super) fn sim_row(family: terrain::scenario::Family, method: Method) -> Option<SimRow> {
    use terrain::scenario::Family as F;
    match (family, method) {
        (F::SurfaceAvoidance, Method::Baseline) => row(31.77, 0.173, 0.1100),
        (F::SurfaceAvoidance, Method::CenterCell | Method::Vctp) => row(32.35, 0.124, 0.0888),
        (F::CrossSlope, Method::Baseline | Method::HeadingAverage) => row(30.00, 0.637, 0.5093),
        (F::CrossSlope, Method::Vctp) => row(44.31, 0.434, 0.4202),
        (F::ContactPlacement, Method::Baseline) => row(30.00, 0.137, 0.0670),
        (F::ContactPlacement, Method::CenterCell) => row(33.08, 0.084, 0.1189),
        (F::ContactPlacement, Method::Vctp) => row(32.20, 0.051, 0.0808),
        _ => None,
    }
}
