//! A passive observer of the pipeline's output streams (cost updates and routes),
//! for the launcher's timeline, the stress tool and the cross-process tests.
//! Waits on a WaitSet with a timeout; never busy-polls.

use super::settings::{COST_UPDATES, PLAN_ROUTES};
use super::waiting::{attach_error, create_waitset, wait_once, Wake};
use super::{CostSubscriber, RouteSubscriber, TransportError};
use crate::{monotonic_ns, CostUpdateHeader, RouteHeader, RouteSample};
use core::time::Duration;
use iceoryx2::prelude::*;

/// One cost update as seen by the observer (payload not kept).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CostSeen {
    /// The header.
    pub header: CostUpdateHeader,
    /// Payload cells.
    pub cells: usize,
    /// CLOCK_MONOTONIC when received, ns.
    pub recv_ns: u64,
}

/// One route message as seen by the observer.
#[derive(Debug, Clone, PartialEq)]
pub struct RouteSeen {
    /// The header.
    pub header: RouteHeader,
    /// The samples (the payload length is read from iceoryx2, never trusted from the header).
    pub samples: Vec<RouteSample>,
    /// CLOCK_MONOTONIC when received, ns.
    pub recv_ns: u64,
}

/// What one wait produced, in arrival order per stream.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Observed {
    /// Cost updates.
    pub costs: Vec<CostSeen>,
    /// Route messages.
    pub routes: Vec<RouteSeen>,
    /// A termination signal (SIGINT/SIGTERM) arrived.
    pub terminate: bool,
}

/// Subscribes to `vctp/cost/updates` and `vctp/plan/routes`.
#[derive(Debug)]
pub struct Observer {
    costs: CostSubscriber,
    routes: RouteSubscriber,
}

impl Observer {
    /// Creates both subscribers on `node`.
    pub fn create(node: &Node<ipc::Service>) -> Result<Self, TransportError> {
        Ok(Self {
            costs: CostSubscriber::create(node, &COST_UPDATES)?,
            routes: RouteSubscriber::create(node, &PLAN_ROUTES)?,
        })
    }

    /// Number of cost publishers connected (0 when costd is down).
    pub fn cost_publishers(&self) -> usize {
        self.costs.publisher_count()
    }

    /// Number of route publishers connected (0 when plannerd is down).
    pub fn route_publishers(&self) -> usize {
        self.routes.publisher_count()
    }

    /// Cleans up resources of crashed peers on both services.
    pub fn cleanup_dead(&self) {
        self.costs.try_cleanup_dead_nodes();
        self.routes.try_cleanup_dead_nodes();
    }

    /// Waits up to `timeout` for a notification, then drains both streams.
    pub fn wait(&self, timeout: Duration) -> Result<Observed, TransportError> {
        let ws = create_waitset()?;
        let _a = ws
            .attach_notification(self.costs.listener())
            .map_err(attach_error)?;
        let _b = ws
            .attach_notification(self.routes.listener())
            .map_err(attach_error)?;
        let wake = wait_once(&ws, timeout)?;
        let mut out = self.drain()?;
        out.terminate = wake == Wake::Terminate;
        Ok(out)
    }

    /// Drains both streams without waiting.
    pub fn drain(&self) -> Result<Observed, TransportError> {
        self.costs.drain_events()?;
        self.routes.drain_events()?;
        let mut out = Observed::default();
        while let Some(s) = self.costs.receive()? {
            out.costs.push(CostSeen {
                header: *s.user_header(),
                cells: s.payload().len(),
                recv_ns: monotonic_ns(),
            });
        }
        while let Some(s) = self.routes.receive()? {
            out.routes.push(RouteSeen {
                header: *s.user_header(),
                samples: s.payload().to_vec(),
                recv_ns: monotonic_ns(),
            });
        }
        Ok(out)
    }
}
