//! The vehicle's progress along a route (docs/design.md "Vehicle progress", ours):
//! the projection of a pose onto the route (arc length reached, lateral and heading
//! error), the part of the route still ahead, and the rules plannerd applies to a
//! pose (off the route, arrived). Pure: no IPC, no clock.

use crate::lattice::PrimitiveSet;
use crate::planner::Pose;
use crate::route::{Route, RouteSample};

/// Thresholds of the progress rules, with their units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ProgressParams {
    /// A pose farther than this from the route (lateral error) is off the route, m.
    pub off_route_m: f64,
    /// A pose whose heading differs from the route's there by more than this is off
    /// the route, rad.
    pub off_heading_rad: f64,
    /// How far behind the previous projection the next may lie (the vehicle may
    /// roll back a little), m. Keeps the projection from jumping to an earlier pass
    /// of a route that crosses itself.
    pub back_window_m: f64,
}

impl Default for ProgressParams {
    fn default() -> Self {
        Self {
            off_route_m: 2.0,
            off_heading_rad: 60f64.to_radians(),
            back_window_m: 1.0,
        }
    }
}

/// Where a pose lies relative to a route.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Projection {
    /// Arc length of the nearest route point, m (route's `s_m`).
    pub s_m: f64,
    /// Distance from the pose to that point, m (≥ 0).
    pub lateral_m: f64,
    /// Signed heading error, pose − route, wrapped to (−π, π], rad.
    pub heading_err_rad: f64,
    /// Index of the route sample that begins the nearest interval.
    pub index: usize,
}

/// Wraps an angle to (−π, π].
pub(crate) fn wrap_rad(a: f64) -> f64 {
    a.sin().atan2(a.cos())
}

/// Projects `pose` onto the polyline of `samples`, considering only points with
/// `s_m ≥ from_s_m − back_window_m` (the projection is monotone along the route up
/// to that window). Distances are weighed with the heading error (1 m per rad) so
/// that where a route passes the same place twice (a gear change, a loop) the pass
/// the vehicle is driving wins. `None` for an empty route or a non-finite pose.
pub(crate) fn project(
    samples: &[RouteSample],
    pose: Pose,
    from_s_m: f64,
    params: &ProgressParams,
) -> Option<Projection> {
    if !(pose.x_m.is_finite() && pose.y_m.is_finite() && pose.psi_rad.is_finite()) {
        return None;
    }
    let lo = from_s_m - params.back_window_m;
    let mut best: Option<(f64, Projection)> = None;
    let mut consider = |index: usize, x: f64, y: f64, psi: f64, s_m: f64| {
        let lateral_m = (pose.x_m - x).hypot(pose.y_m - y);
        let heading_err_rad = wrap_rad(pose.psi_rad - psi);
        let score = lateral_m + heading_err_rad.abs();
        if best.as_ref().is_none_or(|(b, _)| score < *b) {
            best = Some((
                score,
                Projection {
                    s_m,
                    lateral_m,
                    heading_err_rad,
                    index,
                },
            ));
        }
    };
    if let [only] = samples {
        consider(0, only.x_m, only.y_m, only.psi_rad, only.s_m);
    }
    for (k, w) in samples.windows(2).enumerate() {
        let (a, b) = (&w[0], &w[1]);
        if b.s_m < lo {
            continue;
        }
        let (dx, dy) = (b.x_m - a.x_m, b.y_m - a.y_m);
        let len2 = dx * dx + dy * dy;
        let t = if len2 > 0.0 {
            (((pose.x_m - a.x_m) * dx + (pose.y_m - a.y_m) * dy) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let psi = a.psi_rad + wrap_rad(b.psi_rad - a.psi_rad) * t;
        let s = a.s_m + (b.s_m - a.s_m) * t;
        if s < lo {
            continue;
        }
        consider(k, a.x_m + dx * t, a.y_m + dy * t, psi, s);
    }
    best.map(|(_, p)| p)
}

/// Whether a projection puts the pose off the route.
pub(crate) fn is_off_route(p: &Projection, params: &ProgressParams) -> bool {
    p.lateral_m > params.off_route_m || p.heading_err_rad.abs() > params.off_heading_rad
}

/// Whether `pose` lies within `tolerance_m` of the goal position.
pub(crate) fn has_arrived(pose: Pose, goal_xy_m: (f64, f64), tolerance_m: f64) -> bool {
    (pose.x_m - goal_xy_m.0).hypot(pose.y_m - goal_xy_m.1) <= tolerance_m
}

/// Arc length at which each segment of `route` (start connection, primitive steps,
/// final connection, in that order) begins and ends, m, as the route's samples count
/// it. A step naming no primitive has zero length.
pub(crate) fn segment_spans(route: &Route, prims: &PrimitiveSet) -> Vec<(f64, f64)> {
    let mut spans = Vec::with_capacity(route.steps.len() + 2);
    let mut s = 0.0;
    let mut push = |len: f64| {
        spans.push((s, s + len));
        s += len;
    };
    if let Some(c) = &route.head {
        push(c.length_m());
    }
    for st in &route.steps {
        let len = prims
            .from_heading(st.start)
            .get(usize::from(st.prim))
            .map_or(0.0, |p| p.length_m);
        push(len);
    }
    if let Some(c) = &route.tail {
        push(c.length_m());
    }
    spans
}

/// The part of `route` still ahead of arc length `s_m`: every segment that ends
/// after `s_m` (the one the vehicle is on included, whole), with the samples from
/// that segment's start on, arc lengths counted from it. It is checked exactly like
/// a whole route ([`crate::Planner::route_feasible`]); its requested start is not
/// checked (the vehicle is somewhere on its first segment). `s_m ≤ 0` gives the
/// whole route (without the requested start).
pub(crate) fn remaining(route: &Route, prims: &PrimitiveSet, s_m: f64) -> Route {
    let spans = segment_spans(route, prims);
    let n_head = usize::from(route.head.is_some());
    let n_steps = route.steps.len();
    // First segment that ends after s (the last one if the vehicle is past them all).
    let first = spans
        .iter()
        .position(|&(_, end)| end > s_m)
        .unwrap_or(spans.len().saturating_sub(1));
    let s0 = spans.get(first).map_or(0.0, |&(begin, _)| begin);
    // On a connection (a start or final connection, or a shortcut: up to the
    // whole route long) the part behind the vehicle is cut off.
    let on_head = first == 0 && route.head.is_some();
    let on_tail = first + 1 == spans.len() && first >= n_head + n_steps && route.tail.is_some();
    if (on_head || on_tail) && s_m > s0 {
        return cut_connection(route, s_m, on_head);
    }
    let head = if first == 0 { route.head.clone() } else { None };
    let steps_from = first.saturating_sub(n_head).min(n_steps);
    let steps = route.steps.get(steps_from..).unwrap_or_default().to_vec();
    let tail = route.tail.clone();
    let eps = 1e-9;
    let samples: Vec<RouteSample> = route
        .samples
        .iter()
        .filter(|x| x.s_m >= s0 - eps)
        .map(|x| RouteSample {
            s_m: (x.s_m - s0).max(0.0),
            ..*x
        })
        .collect();
    let length_m = (route.length_m - s0).max(0.0);
    part_of(route, head, steps, tail, samples, length_m)
}

/// [`remaining`] for a vehicle at arc length `s_m` on the route's start connection
/// (`on_head`) or final connection: that connection from `s_m` on, then the rest.
/// Its samples are the route's own from `s_m` on behind one at the cut (the
/// speed interpolated there), so it reads the same reference speeds at every arc
/// length as the whole route does: a cut route passes the fine check's turning test
/// wherever the whole route did (speeds taken from other arc lengths would not).
fn cut_connection(route: &Route, s_m: f64, on_head: bool) -> Route {
    let Some(c) = (if on_head { &route.head } else { &route.tail }) else {
        return route.clone();
    };
    let begin = if on_head {
        0.0
    } else {
        route.length_m - c.length_m()
    };
    let cut = c.after(s_m - begin);
    let k = route.samples.partition_point(|x| x.s_m <= s_m + 1e-9);
    let v_mps = match (
        k.checked_sub(1).and_then(|i| route.samples.get(i)),
        route.samples.get(k),
    ) {
        (Some(a), Some(b)) if b.s_m > a.s_m => {
            let t = ((s_m - a.s_m) / (b.s_m - a.s_m)).clamp(0.0, 1.0);
            a.v_mps + (b.v_mps - a.v_mps) * t
        }
        (Some(x), _) | (None, Some(x)) => x.v_mps,
        (None, None) => 0.0,
    };
    let first = cut.pose_at(0.0);
    let samples: Vec<RouteSample> = std::iter::once(RouteSample {
        x_m: first.x_m,
        y_m: first.y_m,
        psi_rad: first.psi_rad,
        dir: cut.dir,
        v_mps,
        kappa: 0.0,
        s_m: 0.0,
    })
    .chain(
        route
            .samples
            .get(k..)
            .unwrap_or_default()
            .iter()
            .map(|x| RouteSample {
                s_m: x.s_m - s_m,
                ..*x
            }),
    )
    .collect();
    let length_m = (route.length_m - s_m).max(0.0);
    let (head, steps, tail) = if on_head {
        (Some(cut), route.steps.clone(), route.tail.clone())
    } else {
        (None, Vec::new(), Some(cut))
    };
    part_of(route, head, steps, tail, samples, length_m)
}

/// A part of `route` (these segments and re-based samples, `length_m` long) as a
/// route of its own, without a requested start.
pub(crate) fn part_of(
    route: &Route,
    head: Option<crate::lattice::Connector>,
    steps: Vec<crate::route::RouteStep>,
    tail: Option<crate::lattice::Connector>,
    samples: Vec<RouteSample>,
    length_m: f64,
) -> Route {
    Route {
        head,
        steps,
        tail,
        samples,
        cost_j: route.cost_j,
        gear_changes: route.gear_changes,
        length_m,
        requested_start: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Direction;
    use proptest::prelude::*;

    fn straight(n: usize, step_m: f64) -> Vec<RouteSample> {
        (0..n)
            .map(|k| RouteSample {
                x_m: k as f64 * step_m,
                y_m: 0.0,
                psi_rad: 0.0,
                dir: Direction::Forward,
                v_mps: 1.0,
                kappa: 0.0,
                s_m: k as f64 * step_m,
            })
            .collect()
    }

    fn pose(x_m: f64, y_m: f64, psi_rad: f64) -> Pose {
        Pose { x_m, y_m, psi_rad }
    }

    #[test]
    fn projection_on_a_straight_route() {
        let s = straight(101, 0.1);
        let p = project(&s, pose(3.33, 0.5, 0.2), 0.0, &ProgressParams::default()).unwrap();
        assert!((p.s_m - 3.33).abs() < 1e-9);
        assert!((p.lateral_m - 0.5).abs() < 1e-9);
        assert!((p.heading_err_rad - 0.2).abs() < 1e-9);
        assert!(!is_off_route(&p, &ProgressParams::default()));
        let far = project(&s, pose(5.0, 2.5, 0.0), 0.0, &ProgressParams::default()).unwrap();
        assert!(is_off_route(&far, &ProgressParams::default()));
        let turned = project(&s, pose(5.0, 0.0, 2.0), 0.0, &ProgressParams::default()).unwrap();
        assert!(is_off_route(&turned, &ProgressParams::default()));
        assert!(project(&[], pose(0.0, 0.0, 0.0), 0.0, &ProgressParams::default()).is_none());
        assert!(project(
            &s,
            pose(f64::NAN, 0.0, 0.0),
            0.0,
            &ProgressParams::default()
        )
        .is_none());
    }

    #[test]
    fn a_route_over_the_same_ground_twice_projects_onto_the_pass_being_driven() {
        // Out along +x (forward, ψ = 0) to x = 5, then back in reverse over the same
        // line (the body keeps ψ = 0 in reverse) … and then forward again at ψ = π.
        let mut s = straight(51, 0.1);
        for k in 1..=50 {
            s.push(RouteSample {
                x_m: 5.0 - k as f64 * 0.1,
                y_m: 0.0,
                psi_rad: std::f64::consts::PI,
                dir: Direction::Forward,
                v_mps: 1.0,
                kappa: 0.0,
                s_m: 5.0 + k as f64 * 0.1,
            });
        }
        let params = ProgressParams::default();
        let out = project(&s, pose(2.0, 0.0, 0.0), 0.0, &params).unwrap();
        assert!((out.s_m - 2.0).abs() < 1e-9);
        let back = project(&s, pose(2.0, 0.0, std::f64::consts::PI), 0.0, &params).unwrap();
        assert!((back.s_m - 8.0).abs() < 1e-9);
        // Having reached s = 8, the first pass (s = 2) is behind the window.
        let later = project(&s, pose(2.0, 0.0, 0.0), 8.0, &params).unwrap();
        assert!(later.s_m >= 7.0 - 1e-9);
    }

    #[test]
    fn arrival_is_a_distance_to_the_goal() {
        assert!(has_arrived(pose(9.5, 0.0, 0.0), (10.0, 0.0), 1.0));
        assert!(!has_arrived(pose(8.9, 0.0, 0.0), (10.0, 0.0), 1.0));
    }

    proptest! {
        /// The projection's point lies on the route and no sample is closer to the
        /// pose than the lateral error (up to the heading weighting, which is 0
        /// here: every sample and the pose have ψ = 0).
        #[test]
        fn projection_is_the_nearest_point(x in -2.0f64..12.0, y in -3.0f64..3.0) {
            let s = straight(101, 0.1);
            let p = project(&s, pose(x, y, 0.0), 0.0, &ProgressParams::default()).unwrap();
            prop_assert!(p.s_m >= 0.0 && p.s_m <= 10.0 + 1e-9);
            for q in &s {
                prop_assert!(p.lateral_m <= (x - q.x_m).hypot(y - q.y_m) + 1e-9);
            }
            prop_assert!(p.heading_err_rad.abs() < 1e-12);
        }

        /// Projections never go back by more than the window.
        #[test]
        fn projection_respects_the_back_window(x in -2.0f64..12.0, from in 0.0f64..10.0) {
            let s = straight(101, 0.1);
            let params = ProgressParams::default();
            let p = project(&s, pose(x, 0.0, 0.0), from, &params).unwrap();
            prop_assert!(p.s_m >= from - params.back_window_m - 1e-9);
        }
    }
}
