//! `vctp/plan/goals`: a fixed-size [`GoalRequest`] payload without user header
//! (docs/ipc.md), any number of client publishers, plannerd subscribes. Each
//! publisher notifies the same-named event service after sending.

use super::fixed::{open_fixed_service, FixedPublisher, FixedService, FixedSubscriber};
use super::TransportError;
use crate::GoalRequest;
use iceoryx2::prelude::*;

/// A goal request for `goal_id` from `start` (x_m, y_m, psi_rad) to `goal` (x_m,
/// y_m), no flags; [`GoalPublisher::send`] fills in the version and stamps.
pub fn goal_request(goal_id: u64, start: (f64, f64, f64), goal: (f64, f64)) -> GoalRequest {
    GoalRequest {
        goal_id,
        start_x_m: start.0,
        start_y_m: start.1,
        start_psi_rad: start.2,
        goal_x_m: goal.0,
        goal_y_m: goal.1,
        ..GoalRequest::default()
    }
}

/// The goal service with its contract settings.
pub type GoalService = FixedService<GoalRequest>;

/// Opens (or creates) `vctp/plan/goals`.
pub fn open_goal_service(node: &Node<ipc::Service>) -> Result<GoalService, TransportError> {
    open_fixed_service::<GoalRequest>(node)
}

/// plannerd's side: subscriber + listener.
pub type GoalSubscriber = FixedSubscriber<GoalRequest>;

/// A client's side: publisher + notifier; stamps `seq` and `sent_ns`.
pub type GoalPublisher = FixedPublisher<GoalRequest>;
