//! The simulated vehicle's motion (pure: no IPC, no clock): a kinematic vehicle
//! with the turning radius and the acceleration bounds of the vehicle model that
//! follows a route with pure pursuit, one constant-direction run at a time
//! (forward and reverse; it stops at each gear change and at the route's end) at
//! the route's speed profile (docs/design.md "Vehicle progress").

use crate::lattice::Direction;
use crate::planner::Pose;
use crate::progress::{self, ProgressParams};
use crate::route::RouteSample;
use std::f64::consts::PI;

/// Parameters of the tracker, with units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackerParams {
    /// Shortest look-ahead distance of pure pursuit, m.
    pub lookahead_min_m: f64,
    /// Look-ahead growth with speed, s (look-ahead = min + gain·|v|).
    pub lookahead_gain_s: f64,
    /// Longest look-ahead distance, m.
    pub lookahead_max_m: f64,
    /// A run (or the route) counts as done when less than this is left of it, m.
    pub end_tolerance_m: f64,
    /// Least commanded speed while a run is not done (the profile is 0 at a run's
    /// start), m/s.
    pub crawl_mps: f64,
    /// Speed bound, m/s.
    pub v_max_mps: f64,
    /// Acceleration bound, m/s².
    pub a_plus_mps2: f64,
    /// Braking bound, m/s².
    pub a_minus_mps2: f64,
    /// Largest path curvature (1 / the turning radius), 1/m.
    pub max_curvature_1pm: f64,
    /// Longest integration step, s.
    pub max_step_s: f64,
}

impl TrackerParams {
    /// Parameters for a vehicle model: its turning radius, speed and acceleration
    /// bounds; look-ahead 1–3 m.
    pub fn for_vehicle(v: &terrain::VehicleParams) -> Self {
        Self {
            lookahead_min_m: 1.0,
            lookahead_gain_s: 0.6,
            lookahead_max_m: 3.0,
            end_tolerance_m: 0.15,
            crawl_mps: 0.3,
            v_max_mps: v.v_nom_mps,
            a_plus_mps2: v.a_plus_mps2,
            a_minus_mps2: v.a_minus_mps2,
            max_curvature_1pm: 1.0 / v.turning_radius_m.max(1e-3),
            max_step_s: 0.02,
        }
    }
}

impl Default for TrackerParams {
    fn default() -> Self {
        Self::for_vehicle(&terrain::VehicleParams::default())
    }
}

/// The vehicle's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    /// Body pose.
    pub pose: Pose,
    /// Speed magnitude, m/s (≥ 0).
    pub speed_mps: f64,
    /// Gear.
    pub dir: Direction,
    /// Distance driven so far, m.
    pub odometer_m: f64,
}

impl VehicleState {
    /// Standing at `pose`, forward gear.
    pub fn at(pose: Pose) -> Self {
        Self {
            pose,
            speed_mps: 0.0,
            dir: Direction::Forward,
            odometer_m: 0.0,
        }
    }
}

/// What the tracker is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrackerMode {
    /// No route: braking to a stop (or standing).
    Holding,
    /// Following run `run` of the route.
    Following,
    /// At the route's end: standing.
    Done,
}

/// Follows one route at a time.
#[derive(Debug, Clone)]
pub struct Tracker {
    params: TrackerParams,
    samples: Vec<RouteSample>,
    /// Sample index ranges `[a, b)` of the constant-direction runs.
    runs: Vec<(usize, usize)>,
    run: usize,
    s_m: f64,
    mode: TrackerMode,
}

/// Splits samples into maximal runs of one direction (at a gear change the joint
/// appears twice, once per direction).
fn runs_of(samples: &[RouteSample]) -> Vec<(usize, usize)> {
    let mut runs = Vec::new();
    let mut a = 0;
    for k in 1..=samples.len() {
        if k == samples.len() || samples[k].dir != samples[a].dir {
            if k > a {
                runs.push((a, k));
            }
            a = k;
        }
    }
    runs
}

/// Point (x, y) and speed at arc length `s_m` of a run, linear between samples;
/// beyond the run's end the last interval is extended (so pure pursuit aims
/// through the end point).
fn point_at(run: &[RouteSample], s_m: f64) -> Option<(f64, f64, f64)> {
    let last = run.last()?;
    if run.len() == 1 {
        return Some((last.x_m, last.y_m, last.v_mps));
    }
    let k = run.partition_point(|x| x.s_m < s_m).clamp(1, run.len() - 1);
    let (a, b) = (&run[k - 1], &run[k]);
    let ds = b.s_m - a.s_m;
    let t = if ds > 0.0 { (s_m - a.s_m) / ds } else { 1.0 };
    let t = t.max(0.0);
    let v = if t >= 1.0 {
        b.v_mps
    } else {
        a.v_mps + (b.v_mps - a.v_mps) * t
    };
    Some((a.x_m + (b.x_m - a.x_m) * t, a.y_m + (b.y_m - a.y_m) * t, v))
}

impl Tracker {
    /// A tracker without route.
    pub fn new(params: TrackerParams) -> Self {
        Self {
            params,
            samples: Vec::new(),
            runs: Vec::new(),
            run: 0,
            s_m: 0.0,
            mode: TrackerMode::Holding,
        }
    }

    /// What it is doing.
    pub fn mode(&self) -> TrackerMode {
        self.mode
    }

    /// Follows `samples` from where `state` projects onto it (a new route starts
    /// at the vehicle's pose; a retained one continues). An empty route holds.
    pub fn set_route(&mut self, samples: Vec<RouteSample>, state: &VehicleState) {
        let same = samples == self.samples && self.mode != TrackerMode::Holding;
        if same {
            return;
        }
        self.runs = runs_of(&samples);
        self.samples = samples;
        self.run = 0;
        self.s_m = 0.0;
        self.mode = if self.runs.is_empty() {
            TrackerMode::Holding
        } else {
            TrackerMode::Following
        };
        // Start on the run the vehicle is on (the first one whose projection is
        // closest, preferring earlier runs).
        let pp = ProgressParams::default();
        let mut best: Option<(f64, usize, f64)> = None;
        for (r, &(a, b)) in self.runs.iter().enumerate() {
            if let Some(p) = progress::project(&self.samples[a..b], state.pose, 0.0, &pp) {
                let score = p.lateral_m + p.heading_err_rad.abs();
                if best.is_none_or(|(s, _, _)| score + 1e-6 < s) {
                    best = Some((score, r, p.s_m));
                }
            }
        }
        if let Some((_, r, s)) = best {
            self.run = r;
            self.s_m = s;
        }
    }

    /// The route was withdrawn: brake and stand until the next route.
    pub fn hold(&mut self) {
        self.samples.clear();
        self.runs.clear();
        self.mode = TrackerMode::Holding;
    }

    /// Stops for good (the goal was reached).
    pub fn finish(&mut self) {
        self.mode = TrackerMode::Done;
    }

    /// Advances `state` by `dt_s` seconds of simulated time.
    pub fn step(&mut self, state: &mut VehicleState, dt_s: f64) {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return;
        }
        let n = (dt_s / self.params.max_step_s).ceil().clamp(1.0, 100_000.0) as usize;
        let h = dt_s / n as f64;
        for _ in 0..n {
            self.substep(state, h);
        }
    }

    fn substep(&mut self, state: &mut VehicleState, h: f64) {
        let p = self.params;
        let (target, v_cmd) = match self.mode {
            TrackerMode::Following => self.command(state),
            TrackerMode::Holding | TrackerMode::Done => (None, 0.0),
        };
        let v = if v_cmd > state.speed_mps {
            (state.speed_mps + p.a_plus_mps2 * h).min(v_cmd)
        } else {
            (state.speed_mps - p.a_minus_mps2 * h).max(v_cmd)
        };
        state.speed_mps = v.max(0.0);
        // Motion heading: the body heading forward, opposite in reverse.
        let flip = if state.dir == Direction::Reverse {
            PI
        } else {
            0.0
        };
        let theta = state.pose.psi_rad + flip;
        let kappa = target.map_or(0.0, |(tx, ty)| {
            let (dx, dy) = (tx - state.pose.x_m, ty - state.pose.y_m);
            let ld = dx.hypot(dy);
            if ld < 1e-6 {
                return 0.0;
            }
            let alpha = progress::wrap_rad(dy.atan2(dx) - theta);
            (2.0 * alpha.sin() / ld).clamp(-p.max_curvature_1pm, p.max_curvature_1pm)
        });
        let ds = state.speed_mps * h;
        let theta_mid = theta + 0.5 * kappa * ds;
        state.pose.x_m += ds * theta_mid.cos();
        state.pose.y_m += ds * theta_mid.sin();
        state.pose.psi_rad = progress::wrap_rad(theta + kappa * ds - flip);
        state.odometer_m += ds;
    }

    /// The pursuit point and the commanded speed on the current run; switches runs
    /// (and gear) at a run's end, finishes at the route's end.
    fn command(&mut self, state: &mut VehicleState) -> (Option<(f64, f64)>, f64) {
        let p = self.params;
        let Some(&(a, b)) = self.runs.get(self.run) else {
            self.mode = TrackerMode::Done;
            return (None, 0.0);
        };
        let run = &self.samples[a..b];
        let dir = run[0].dir;
        if state.dir != dir {
            // A gear change happens standing.
            if state.speed_mps > 1e-3 {
                return (None, 0.0);
            }
            state.dir = dir;
        }
        let pp = ProgressParams::default();
        if let Some(proj) = progress::project(run, state.pose, self.s_m, &pp) {
            self.s_m = self.s_m.max(proj.s_m);
        }
        let end_s = run[run.len() - 1].s_m;
        let left = end_s - self.s_m;
        if left < p.end_tolerance_m {
            if self.run + 1 < self.runs.len() {
                self.run += 1;
            } else {
                self.mode = TrackerMode::Done;
            }
            return (None, 0.0);
        }
        let ld = (p.lookahead_min_m + p.lookahead_gain_s * state.speed_mps)
            .clamp(p.lookahead_min_m, p.lookahead_max_m);
        let target = point_at(run, self.s_m + ld).map(|(x, y, _)| (x, y));
        let profile = point_at(run, self.s_m + p.end_tolerance_m).map_or(0.0, |(_, _, v)| v);
        let stop_cap = (2.0 * p.a_minus_mps2 * (left - 0.5 * p.end_tolerance_m).max(0.0)).sqrt();
        let v_cmd = profile
            .max(p.crawl_mps)
            .min(p.v_max_mps)
            .min(stop_cap.max(p.crawl_mps));
        (target, v_cmd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight piece of a test route: from (x, y), to (x, y), direction.
    type Piece = ((f64, f64), (f64, f64), Direction);

    /// A route sampled every 0.1 m along the pieces, speed 2 m/s (0 at their ends).
    fn route(segments: &[Piece]) -> Vec<RouteSample> {
        let mut out = Vec::new();
        let mut s = 0.0;
        for &((x0, y0), (x1, y1), dir) in segments {
            let len = (x1 - x0).hypot(y1 - y0);
            let n = (len / 0.1).ceil() as usize;
            let heading =
                (y1 - y0).atan2(x1 - x0) + if dir == Direction::Reverse { PI } else { 0.0 };
            for k in 0..=n {
                let t = k as f64 / n as f64;
                out.push(RouteSample {
                    x_m: x0 + (x1 - x0) * t,
                    y_m: y0 + (y1 - y0) * t,
                    psi_rad: progress::wrap_rad(heading),
                    dir,
                    v_mps: if k == 0 || k == n { 0.0 } else { 2.0 },
                    kappa: 0.0,
                    s_m: s + len * t,
                });
            }
            s += len;
        }
        out
    }

    /// A tracker following `r` from the origin, facing +x.
    fn following(r: Vec<RouteSample>) -> (Tracker, VehicleState) {
        let st = VehicleState::at(Pose {
            x_m: 0.0,
            y_m: 0.0,
            psi_rad: 0.0,
        });
        let mut tr = Tracker::new(TrackerParams::default());
        tr.set_route(r, &st);
        (tr, st)
    }

    fn drive(tr: &mut Tracker, st: &mut VehicleState, seconds: f64) {
        let mut t = 0.0;
        while t < seconds && tr.mode() != TrackerMode::Done {
            tr.step(st, 0.05);
            t += 0.05;
        }
    }

    #[test]
    fn follows_a_straight_route_to_its_end_and_stops() {
        let r = route(&[((0.0, 0.0), (20.0, 0.0), Direction::Forward)]);
        let mut st = VehicleState::at(Pose {
            x_m: 0.0,
            y_m: 0.3,
            psi_rad: 0.1,
        });
        let mut tr = Tracker::new(TrackerParams::default());
        tr.set_route(r, &st);
        drive(&mut tr, &mut st, 60.0);
        assert_eq!(tr.mode(), TrackerMode::Done);
        assert!((st.pose.x_m - 20.0).abs() < 0.3, "{st:?}");
        assert!(st.pose.y_m.abs() < 0.2, "{st:?}");
        tr.step(&mut st, 5.0);
        assert!(st.speed_mps < 1e-9);
        assert!(st.odometer_m > 19.0 && st.odometer_m < 21.5);
    }

    #[test]
    fn drives_forward_then_reverses() {
        // Forward 6 m along +x, then back 4 m in reverse (the body keeps ψ = 0).
        let r = route(&[
            ((0.0, 0.0), (6.0, 0.0), Direction::Forward),
            ((6.0, 0.0), (2.0, 0.0), Direction::Reverse),
        ]);
        let (mut tr, mut st) = following(r);
        let mut max_x = 0.0f64;
        let mut t = 0.0;
        while t < 60.0 && tr.mode() != TrackerMode::Done {
            tr.step(&mut st, 0.05);
            max_x = max_x.max(st.pose.x_m);
            t += 0.05;
        }
        assert_eq!(tr.mode(), TrackerMode::Done);
        assert!(max_x > 5.7, "went forward to {max_x}");
        assert!((st.pose.x_m - 2.0).abs() < 0.3, "{st:?}");
        assert!(
            st.pose.psi_rad.abs() < 0.1,
            "body heading kept in reverse: {st:?}"
        );
        assert_eq!(st.dir, Direction::Reverse);
    }

    #[test]
    fn holding_brakes_to_a_stop() {
        let r = route(&[((0.0, 0.0), (30.0, 0.0), Direction::Forward)]);
        let (mut tr, mut st) = following(r);
        drive(&mut tr, &mut st, 4.0);
        assert!(st.speed_mps > 1.0);
        let (x, v) = (st.pose.x_m, st.speed_mps);
        tr.hold();
        tr.step(&mut st, 10.0);
        assert!(st.speed_mps < 1e-9);
        // Braking distance v² / (2 a−), within the integration error.
        let braking = v * v / (2.0 * TrackerParams::default().a_minus_mps2);
        assert!((st.pose.x_m - x - braking).abs() < 0.1, "{st:?} {braking}");
    }

    #[test]
    fn a_retained_route_continues_where_the_vehicle_is() {
        let r = route(&[((0.0, 0.0), (30.0, 0.0), Direction::Forward)]);
        let (mut tr, mut st) = following(r.clone());
        drive(&mut tr, &mut st, 5.0);
        let x = st.pose.x_m;
        tr.set_route(r, &st);
        tr.step(&mut st, 0.05);
        assert!(st.pose.x_m >= x);
        assert_eq!(tr.mode(), TrackerMode::Following);
    }
}
