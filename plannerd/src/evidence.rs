//! Support evidence of a route (docs/design.md §7): a route that reaches the goal
//! is only *verified* when its attitude was checked — the support under the
//! vehicle fitted, on observed or inferred cells — over enough of its length.
//! Otherwise the planner's `reached` is reported as unverified, with the shares
//! that explain it, never as a silent reach.
//!
//! ```
//! use plannerd::{judge_support, EvidencePolicy, SupportEvidence};
//! let policy = EvidencePolicy::default();
//! // Support fitted over 40 % of the route: unverified.
//! let e = judge_support(0.4, 0.1, 0.3, &policy);
//! assert!(matches!(e, SupportEvidence::Insufficient { .. }));
//! assert!(e.explain().contains("40.0 %"));
//! ```

use serde::Serialize;

/// The evidence policy. Units in the names; shares ∈ [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct EvidencePolicy {
    /// Smallest route share with fitted support (observed or inferred) for a
    /// reached route to count as verified. Default 0.9: at most a tenth of the
    /// route may be judged without a support fit (unknown support is entered
    /// provisionally, paper Sec. III-B).
    pub min_support_checked: f64,
}

impl Default for EvidencePolicy {
    fn default() -> Self {
        Self {
            min_support_checked: 0.9,
        }
    }
}

/// The verdict on a route's support evidence.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "verdict", rename_all = "snake_case")]
pub enum SupportEvidence {
    /// The attitude was checked over at least the policy's share of the route.
    Sufficient {
        /// Route share with fitted support.
        support_checked: f64,
        /// Of the route, the share whose fit used inferred (interpolated) cells.
        inferred_share: f64,
        /// C_Z: route share on observed body and support heights.
        c_z: f64,
    },
    /// Too little of the route was checked: its `reached` is unverified.
    Insufficient {
        /// Route share with fitted support.
        support_checked: f64,
        /// Of the route, the share whose fit used inferred (interpolated) cells.
        inferred_share: f64,
        /// C_Z: route share on observed body and support heights.
        c_z: f64,
        /// The policy's threshold.
        min_support_checked: f64,
    },
}

/// Judges a route from its shares (each ∈ [0, 1]; NaN counts as 0).
pub fn judge(
    support_checked: f64,
    inferred_share: f64,
    c_z: f64,
    policy: &EvidencePolicy,
) -> SupportEvidence {
    let clean = |x: f64| if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    let (support_checked, inferred_share, c_z) =
        (clean(support_checked), clean(inferred_share), clean(c_z));
    if support_checked >= policy.min_support_checked {
        SupportEvidence::Sufficient {
            support_checked,
            inferred_share,
            c_z,
        }
    } else {
        SupportEvidence::Insufficient {
            support_checked,
            inferred_share,
            c_z,
            min_support_checked: policy.min_support_checked,
        }
    }
}

impl SupportEvidence {
    /// Whether the route's attitude was checked over enough of it.
    pub fn is_sufficient(&self) -> bool {
        matches!(self, SupportEvidence::Sufficient { .. })
    }

    /// One line for people.
    pub fn explain(&self) -> String {
        let pct = |x: f64| format!("{:.1} %", 100.0 * x);
        match *self {
            SupportEvidence::Sufficient {
                support_checked,
                inferred_share,
                c_z,
            } => format!(
                "attitude checked on {} of the route ({} on inferred support), C_Z {c_z:.3}",
                pct(support_checked),
                pct(inferred_share)
            ),
            SupportEvidence::Insufficient {
                support_checked,
                inferred_share,
                c_z,
                min_support_checked,
            } => format!(
                "unverified: the support under the vehicle was fitted on only {} of the route \
                 ({} on inferred support, C_Z {c_z:.3}), below the policy's {}; the rest has \
                 no support: unobserved cells, or returns too sparse to interpolate (a coarser \
                 --resolution or a longer --fill-edge may give a fit)",
                pct(support_checked),
                pct(inferred_share),
                pct(min_support_checked)
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_threshold_splits_the_verdicts() {
        let p = EvidencePolicy::default();
        assert!(judge(0.9, 0.0, 0.9, &p).is_sufficient());
        assert!(!judge(0.899, 0.0, 0.9, &p).is_sufficient());
        assert!(!judge(f64::NAN, 0.0, 0.0, &p).is_sufficient());
        let e = judge(0.0, 0.0, 0.0, &p);
        assert!(e.explain().starts_with("unverified"), "{}", e.explain());
        assert!(e.explain().contains("90.0 %"), "{}", e.explain());
    }
}
