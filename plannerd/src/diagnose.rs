//! Why a start pose is inadmissible, in words, and the nearest admissible start
//! poses (for `vctp plan` and any other front end). Pure: reads the query field only.
//!
//! The planner's start test is the pair (cell containing the start, heading bin
//! nearest its heading); the same pair is described here, and candidate start poses
//! are lattice poses (cell centre, heading bin) within a search radius.

use crate::planner::Pose;
use ipc_types::{reasons, HeadingCost};
use terrain::QueryField;
use terrain::{Heading, Policy, VehicleParams};

/// An admissible start pose near a requested one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearbyStart {
    /// The pose: a cell centre at a heading bin.
    pub pose: Pose,
    /// Distance from the requested start position, m.
    pub distance_m: f64,
}

/// The diagnosis of a start pose.
#[derive(Debug, Clone, PartialEq)]
pub struct StartDiagnosis {
    /// Whether the planner accepts the start (its pair is admissible).
    pub admissible: bool,
    /// Why not, one phrase per reason (empty when admissible).
    pub reasons: Vec<String>,
    /// The start pair's support could not be fitted (unknown support).
    pub unknown_support: bool,
    /// The nearest admissible pose at the requested pose's heading bin.
    pub nearest_same_heading: Option<NearbyStart>,
    /// The nearest admissible pose at any heading bin (ties: the closest bin).
    pub nearest_any_heading: Option<NearbyStart>,
}

/// The reasons of a (cell, heading) pair in words, with the values that violate.
pub(crate) fn reason_phrases(
    h: &HeadingCost,
    vehicle: &VehicleParams,
    policy: &Policy,
) -> Vec<String> {
    let mut out = Vec::new();
    let deg = |r: f32| f64::from(r).to_degrees();
    for (bit, name, angle_rad, limit_rad) in [
        (reasons::PITCH, "pitch", h.pitch_rad, policy.pitch_max_rad()),
        (reasons::ROLL, "roll", h.roll_rad, policy.roll_max_rad()),
    ] {
        if h.reasons & bit != 0 {
            out.push(format!(
                "{name} {}",
                beyond(
                    deg(angle_rad).abs(),
                    limit_rad.to_degrees(),
                    "°",
                    1,
                    "the policy limit "
                )
            ));
        }
    }
    if h.reasons & reasons::RESIDUAL != 0 {
        out.push(format!(
            "support residual {} (uneven support)",
            beyond(f64::from(h.rho_m), vehicle.rho_max_m, " m", 2, "ρ_max ")
        ));
    }
    if h.reasons & reasons::DEPARTURE != 0 {
        out.push(format!(
            "height departure under the body {}",
            beyond(f64::from(h.delta_m), vehicle.delta_max_m, " m", 2, "δ_max ")
        ));
    }
    if h.reasons & reasons::CLEARANCE != 0 {
        out.push(format!(
            "an obstruction within d_safe = {:.2} m of the body (clearance)",
            vehicle.d_safe_m
        ));
    }
    if h.reasons & reasons::OUTSIDE != 0 {
        out.push("the vehicle's footprint leaves the map (outside the map)".to_string());
    }
    let unknown = h.reasons & !reasons::ALL;
    if unknown != 0 {
        out.push(format!("reason bits {unknown:#04x} of a newer protocol"));
    }
    out
}

/// How many candidate start poses [`diagnose_start`] puts to its `leads` check
/// before it gives up (each check is a short, budgeted search).
pub const MAX_START_PROBES: usize = 32;

/// Diagnoses `start` on `field`, searching admissible lattice poses within
/// `radius_m` of the start position, nearest first; a candidate is suggested only
/// if `leads` accepts it (e.g. a short search from it leaves the start, issue 21),
/// trying at most [`MAX_START_PROBES`] candidates for each of the two suggestions.
pub fn diagnose_start(
    field: &QueryField,
    start: Pose,
    vehicle: &VehicleParams,
    policy: &Policy,
    radius_m: f64,
    leads: &mut dyn FnMut(Pose) -> bool,
) -> StartDiagnosis {
    let g = field.geometry();
    let heading = start
        .psi_rad
        .is_finite()
        .then(|| Heading::nearest(start.psi_rad));
    let mut d = StartDiagnosis {
        admissible: false,
        reasons: Vec::new(),
        unknown_support: false,
        nearest_same_heading: None,
        nearest_any_heading: None,
    };
    let cell = g.cell_at(start.x_m, start.y_m).map(|(i, j)| g.index(i, j));
    match (cell, heading) {
        (None, _) => d
            .reasons
            .push("the start position lies outside the map".to_string()),
        (_, None) => d.reasons.push(format!(
            "the start heading {} is not a number",
            start.psi_rad
        )),
        (Some(c), Some(h)) => {
            let hc = field.get(c, h);
            d.admissible = hc.admissible();
            d.unknown_support = hc.unknown != 0;
            d.reasons = reason_phrases(hc, vehicle, policy);
        }
    }
    if d.admissible || !(start.x_m.is_finite() && start.y_m.is_finite()) {
        return d;
    }
    let r = f64::from(g.resolution_m);
    let reach = (radius_m / r).ceil() as i64 + 1;
    let fi = ((start.x_m - g.origin_x_m) / r - 0.5).round() as i64;
    let fj = ((start.y_m - g.origin_y_m) / r - 0.5).round() as i64;
    // Every admissible lattice pose within the radius, keyed (distance, bins away
    // from the requested heading), nearest first.
    let mut cands: Vec<((f64, usize), NearbyStart)> = Vec::new();
    for j in fj - reach..=fj + reach {
        for i in fi - reach..=fi + reach {
            if !g.contains(i, j) {
                continue;
            }
            let (x, y) = g.cell_center(i as u32, j as u32);
            let dist = (x - start.x_m).hypot(y - start.y_m);
            if dist > radius_m {
                continue;
            }
            let c = g.index(i as u32, j as u32);
            for hb in Heading::ALL {
                if field.k(c, hb).is_none() {
                    continue;
                }
                let bins = heading.map_or(0, |h| {
                    let k = (hb.index() + 8 - h.index()) % 8;
                    k.min(8 - k)
                });
                let pose = Pose {
                    x_m: x,
                    y_m: y,
                    psi_rad: hb.psi_rad(),
                };
                cands.push((
                    (dist, bins),
                    NearbyStart {
                        pose,
                        distance_m: dist,
                    },
                ));
            }
        }
    }
    cands.sort_by(|a, b| a.0 .0.total_cmp(&b.0 .0).then(a.0 .1.cmp(&b.0 .1)));
    // The nearest that leads somewhere, at the requested bin and at any bin; each
    // with its own MAX_START_PROBES (a pose already checked is not checked twice).
    let mut checked: Vec<(NearbyStart, bool)> = Vec::new();
    let mut first_leading = |same_only: bool, leads: &mut dyn FnMut(Pose) -> bool| {
        let mut probes = 0;
        for ((_, bins), cand) in &cands {
            if same_only && (*bins != 0 || heading.is_none()) {
                continue;
            }
            if probes >= MAX_START_PROBES {
                return None;
            }
            let ok = match checked.iter().find(|(c, _)| c.pose == cand.pose) {
                Some((_, ok)) => *ok,
                None => {
                    probes += 1;
                    let ok = leads(cand.pose);
                    checked.push((*cand, ok));
                    ok
                }
            };
            if ok {
                return Some(*cand);
            }
        }
        None
    };
    d.nearest_same_heading = first_leading(true, leads);
    d.nearest_any_heading = first_leading(false, leads);
    d
}

/// "`value` beyond `limit`" in words, with `decimals` places or as many more (up to
/// 4) as it takes for the two numbers to differ in print ("0.081 m beyond ρ_max
/// 0.080 m", never "0.08 m beyond 0.08 m").
fn beyond(value: f64, limit: f64, unit: &str, decimals: usize, name: &str) -> String {
    let mut d = decimals;
    while d < decimals + 4 && format!("{value:.d$}") == format!("{limit:.d$}") {
        d += 1;
    }
    format!("{value:.d$}{unit} beyond {name}{limit:.d$}{unit}")
}

#[cfg(test)]
mod tests {
    use super::beyond;

    #[test]
    fn beyond_never_prints_two_equal_numbers() {
        assert_eq!(
            beyond(0.0801, 0.08, " m", 2, "ρ_max "),
            "0.0801 m beyond ρ_max 0.0800 m"
        );
        assert_eq!(
            beyond(0.12, 0.08, " m", 2, "ρ_max "),
            "0.12 m beyond ρ_max 0.08 m"
        );
        assert_eq!(
            beyond(15.04, 15.0, "°", 1, "the policy limit "),
            "15.04° beyond the policy limit 15.00°"
        );
    }
}
