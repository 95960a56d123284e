//! The simulated vehicle (`vctp sim-vehicle`, docs/design.md "Vehicle progress"):
//! a stage of its own that follows the newest route on `vctp/plan/routes` with pure
//! pursuit at the route's speed profile, forward and reverse, and publishes its pose
//! on `vctp/vehicle/pose` at 20–50 Hz; it brakes when its route is withdrawn and
//! stops at the goal. A time scale makes simulated time run faster than the wall
//! clock (tests).
//!
//! It lives in plannerd because it drives plannerd's routes with plannerd's
//! progress rules (`plannerd/src/progress.rs`); it is a separate process all the same.
//! The motion is pure ([`Tracker`]); the IPC loop is [`run`].

pub mod cli;
mod run;
mod tracker;

pub use run::{run, SimConfig, SimError, SimStats, MAX_RATE_HZ, MAX_TIME_SCALE, MIN_RATE_HZ};
pub use tracker::{Tracker, TrackerMode, TrackerParams, VehicleState};
