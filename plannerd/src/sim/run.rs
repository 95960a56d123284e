//! The simulated vehicle's event loop: routes in, poses out (docs/ipc.md §4.9).

use super::tracker::{Tracker, TrackerMode, TrackerParams, VehicleState};
use crate::lattice::Direction as Gear;
use crate::planner::Pose;
use crate::route::RouteSample;
use ipc_types::transport::settings::PLAN_ROUTES;
use ipc_types::transport::{
    attach_error, create_node, create_waitset, wait_once, PosePublisher, RouteSubscriber,
    TransportError, Wake,
};
use ipc_types::{Direction, RouteEvent, RouteHeader, VehiclePose};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Largest accepted publishing rate, Hz.
pub const MAX_RATE_HZ: f64 = 50.0;
/// Smallest accepted publishing rate, Hz.
pub const MIN_RATE_HZ: f64 = 20.0;
/// Largest accepted time scale (simulated seconds per wall second).
pub const MAX_TIME_SCALE: f64 = 50.0;

/// Why the simulated vehicle stopped with an error.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// iceoryx2 failed.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// A configuration value is out of range.
    #[error("sim-vehicle configuration: {0}")]
    Config(String),
}

/// What to simulate.
#[derive(Debug, Clone)]
pub struct SimConfig {
    /// iceoryx2 prefix (`None`: the contract default).
    pub prefix: Option<String>,
    /// Where the vehicle stands at start (`None`: at the first route's first sample,
    /// publishing nothing before).
    pub start: Option<Pose>,
    /// Poses per wall-clock second, Hz ([`MIN_RATE_HZ`]–[`MAX_RATE_HZ`]).
    pub rate_hz: f64,
    /// Simulated seconds per wall-clock second (0 < scale ≤ [`MAX_TIME_SCALE`]).
    pub time_scale: f64,
    /// Tracker parameters (from the vehicle model).
    pub tracker: TrackerParams,
    /// After arriving, keep publishing the standing pose this long, then return
    /// (`None`: until a signal).
    pub exit_after_arrival: Option<Duration>,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            prefix: None,
            start: None,
            rate_hz: 25.0,
            time_scale: 1.0,
            tracker: TrackerParams::default(),
            exit_after_arrival: None,
        }
    }
}

/// What a run did (printed as one JSON line on exit).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct SimStats {
    /// Poses published.
    pub poses: u64,
    /// Route messages with a route that the vehicle followed (planned, retained,
    /// repaired).
    pub routes: u64,
    /// Withdrawals and failures that made it brake.
    pub holds: u64,
    /// Distance driven, m.
    pub distance_m: f64,
    /// Simulated time from the first route to the stop at the goal, s (0 if not
    /// arrived).
    pub time_to_goal_s: f64,
    /// Whether it stopped at the goal (the end of its route, or plannerd's `Arrived`).
    pub arrived: bool,
}

/// Live counters (`vctp/stage/counters`): lengths and times in mm and ms, as
/// counters are integers.
impl ipc_types::CounterSource for SimStats {
    fn write_counters(
        &self,
        out: &mut ipc_types::StageCounters,
    ) -> Result<(), ipc_types::counters::CountersError> {
        let milli = |v: f64| (v * 1e3).round().clamp(0.0, u64::MAX as f64) as u64;
        out.push("poses", self.poses)?;
        out.push("routes", self.routes)?;
        out.push("holds", self.holds)?;
        out.push("distance_mm", milli(self.distance_m))?;
        out.push("time_to_goal_ms", milli(self.time_to_goal_s))?;
        out.push("arrived", u64::from(self.arrived))
    }
}

impl SimStats {
    /// One line of JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).unwrap_or_else(|_| "{}".to_string())
    }
}

fn to_samples(samples: &[ipc_types::RouteSample]) -> Vec<RouteSample> {
    samples
        .iter()
        .map(|s| RouteSample {
            x_m: s.x_m,
            y_m: s.y_m,
            psi_rad: f64::from(s.psi_rad),
            dir: if s.dir < 0 {
                Gear::Reverse
            } else {
                Gear::Forward
            },
            v_mps: f64::from(s.v_mps),
            kappa: f64::from(s.kappa_1pm),
            s_m: s.s_m,
        })
        .collect()
}

fn wire_pose(st: &VehicleState, stamp_ns: u64) -> VehiclePose {
    let direction = match (st.speed_mps > 1e-3, st.dir) {
        (false, _) => Direction::Stopped,
        (true, Gear::Forward) => Direction::Forward,
        (true, Gear::Reverse) => Direction::Reverse,
    };
    VehiclePose {
        stamp_ns,
        sigma_xy_m: 0.0,
        sigma_psi_rad: 0.0,
        ..VehiclePose::new(
            st.pose.x_m,
            st.pose.y_m,
            st.pose.psi_rad,
            st.speed_mps as f32,
            direction,
        )
    }
}

fn check(config: &SimConfig) -> Result<(), SimError> {
    if !(MIN_RATE_HZ..=MAX_RATE_HZ).contains(&config.rate_hz) {
        return Err(SimError::Config(format!(
            "rate_hz {} must be between {MIN_RATE_HZ} and {MAX_RATE_HZ} Hz",
            config.rate_hz
        )));
    }
    if !(config.time_scale > 0.0 && config.time_scale <= MAX_TIME_SCALE) {
        return Err(SimError::Config(format!(
            "time_scale {} must be > 0 and at most {MAX_TIME_SCALE}",
            config.time_scale
        )));
    }
    Ok(())
}

/// The vehicle, its tracker and what it has done.
struct Sim {
    state: Option<VehicleState>,
    tracker: Tracker,
    stats: SimStats,
    /// Simulated time, s.
    sim_s: f64,
    first_route_s: Option<f64>,
    arrived_at: Option<Instant>,
}

impl Sim {
    /// Takes one route message.
    fn on_route(&mut self, h: &RouteHeader, samples: &[ipc_types::RouteSample]) {
        match RouteEvent::from_code(h.event) {
            Some(RouteEvent::Planned | RouteEvent::Retained | RouteEvent::Repaired)
                if !samples.is_empty() =>
            {
                let route = to_samples(samples);
                let state = *self.state.get_or_insert_with(|| {
                    VehicleState::at(Pose {
                        x_m: route[0].x_m,
                        y_m: route[0].y_m,
                        psi_rad: route[0].psi_rad,
                    })
                });
                if self.tracker.mode() == TrackerMode::Done && self.arrived_at.is_some() {
                    return;
                }
                self.first_route_s.get_or_insert(self.sim_s);
                self.stats.routes += 1;
                self.tracker.set_route(route, &state);
            }
            Some(RouteEvent::Withdrawn | RouteEvent::NoContinuation | RouteEvent::Failed) => {
                self.stats.holds += 1;
                tracing::info!("route event {:?}: braking", RouteEvent::from_code(h.event));
                self.tracker.hold();
            }
            Some(RouteEvent::Arrived) => {
                tracing::info!("plannerd reports the goal reached: stopping");
                self.tracker.finish();
            }
            _ => {}
        }
    }

    fn advance(&mut self, dt_s: f64) {
        let Some(state) = self.state.as_mut() else {
            return;
        };
        self.tracker.step(state, dt_s);
        self.sim_s += dt_s;
        self.stats.distance_m = state.odometer_m;
        let stopped = state.speed_mps < 1e-6;
        if self.tracker.mode() == TrackerMode::Done && stopped && self.arrived_at.is_none() {
            self.arrived_at = Some(Instant::now());
            self.stats.arrived = true;
            self.stats.time_to_goal_s = self.sim_s - self.first_route_s.unwrap_or(0.0);
            tracing::info!(
                distance_m = self.stats.distance_m,
                time_to_goal_s = self.stats.time_to_goal_s,
                "stopped at the goal"
            );
        }
    }
}

/// Runs the simulated vehicle until SIGINT/SIGTERM, `shutdown`, or
/// `exit_after_arrival` after stopping at the goal.
pub fn run(config: &SimConfig, shutdown: &AtomicBool) -> Result<SimStats, SimError> {
    check(config)?;
    let node = create_node("sim-vehicle", config.prefix.as_deref())?;
    let routes = RouteSubscriber::create(&node, &PLAN_ROUTES)?;
    let mut poses = PosePublisher::create(&node)?;
    let mut counters = ipc_types::transport::CountersPublisher::create(&node, "sim-vehicle")?;
    let waitset = create_waitset()?;
    let _g_routes = waitset
        .attach_notification(routes.listener())
        .map_err(attach_error)?;
    let period = Duration::from_secs_f64(1.0 / config.rate_hz);
    let mut sim = Sim {
        state: config.start.map(VehicleState::at),
        tracker: Tracker::new(config.tracker),
        stats: SimStats::default(),
        sim_s: 0.0,
        first_route_s: None,
        arrived_at: None,
    };
    tracing::info!(
        rate_hz = config.rate_hz,
        time_scale = config.time_scale,
        "sim-vehicle running"
    );
    let mut last_tick = Instant::now();
    let mut next_tick = last_tick;
    let mut next_liveness = last_tick;
    loop {
        let now = Instant::now();
        if now >= next_tick {
            let dt = now.duration_since(last_tick).as_secs_f64() * config.time_scale;
            last_tick = now;
            next_tick = now + period;
            sim.advance(dt);
            if let Some(st) = &sim.state {
                let stamp_ns = (sim.sim_s * 1e9) as u64;
                match poses.send(wire_pose(st, stamp_ns)) {
                    Ok(_) => sim.stats.poses += 1,
                    Err(e) => tracing::warn!("{e}"),
                }
            }
        }
        if now >= next_liveness {
            next_liveness = now + ipc_types::transport::settings::LIVENESS_INTERVAL;
            routes.try_cleanup_dead_nodes();
            if let Err(e) = poses.update_connections() {
                tracing::debug!("{e}");
            }
            counters.publish_due(&sim.stats);
        }
        if let (Some(t), Some(after)) = (sim.arrived_at, config.exit_after_arrival) {
            if t.elapsed() >= after {
                break;
            }
        }
        if shutdown.load(Ordering::Relaxed) {
            break;
        }
        let timeout = next_tick.saturating_duration_since(Instant::now());
        if wait_once(&waitset, timeout)? == Wake::Terminate {
            break;
        }
        routes.drain_events()?;
        while let Some(s) = routes.receive()? {
            let h = *s.user_header();
            if let Err(e) = ipc_types::check::check_route(&h, s.payload().len()) {
                tracing::warn!("route message refused: {e}");
                continue;
            }
            sim.on_route(&h, s.payload());
        }
    }
    counters.publish_final(&sim.stats);
    tracing::info!(counters = %sim.stats.to_json(), "sim-vehicle stopped");
    Ok(sim.stats)
}
