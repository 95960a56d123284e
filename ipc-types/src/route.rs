//! Routes and route events: plannerd → any client on `vctp/plan/routes`.
//! A 216-byte user header [`RouteHeader`] followed by `sample_count`
//! [`RouteSample`]s (40 bytes each) ordered along the route from the start.

use iceoryx2::prelude::ZeroCopySend;

use crate::codes::wire_enum;
use crate::header::wire_header;

/// Bits of [`RouteHeader::flags`].
pub mod route_flags {
    /// The route enters cell-heading pairs with unknown support (provisional).
    pub const UNKNOWN_SUPPORT: u32 = 1 << 0;
    /// Failure explanation (outcomes `Partial`, `NoRoute`, `BudgetExhausted`):
    /// start and goal are disconnected on the guidance grid and the start's region
    /// is the smaller side.
    pub const START_ENCLOSED: u32 = 1 << 1;
    /// Failure explanation: disconnected, and the goal's region is the smaller side.
    pub const GOAL_ENCLOSED: u32 = 1 << 2;
    /// Failure explanation: the grid connects start and goal; the vehicle's
    /// manoeuvres (turning radius, swept body) do not.
    pub const MANOEUVRE: u32 = 1 << 3;
    /// Bits 8–15: the `reasons` bits (cost.rs) of the pairs blocking the enclosed
    /// side's frontier, shifted left by this.
    pub const BLOCKED_REASONS_SHIFT: u32 = 8;
    /// The `reasons` bits field, in place.
    pub const BLOCKED_REASONS: u32 = 0xff << BLOCKED_REASONS_SHIFT;
    /// Unknown-support pairs block part of the enclosed side's frontier.
    pub const BLOCKED_UNKNOWN: u32 = 1 << 16;
    /// The enclosed side's frontier includes the map's edge.
    pub const BLOCKED_MAP_EDGE: u32 = 1 << 17;
    /// All bits defined by protocol v1.
    pub const ALL: u32 = UNKNOWN_SUPPORT
        | START_ENCLOSED
        | GOAL_ENCLOSED
        | MANOEUVRE
        | ((crate::cost::reasons::ALL as u32) << BLOCKED_REASONS_SHIFT)
        | BLOCKED_UNKNOWN
        | BLOCKED_MAP_EDGE;
}

wire_enum! {
    /// What happened to the route ([`RouteHeader::event`]). Codes are stable (u32).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub enum RouteEvent: u32 {
        /// A fresh plan for a new goal; payload = the route.
        Planned = 1 => "planned",
        /// After a cost update the current route is still feasible; payload = the route.
        Retained = 2 => "retained",
        /// The current route now crosses an inadmissible pair or obstruction; empty payload.
        Withdrawn = 3 => "withdrawn",
        /// A replan from the current pose after a withdrawal; payload = the new route.
        Repaired = 4 => "repaired",
        /// A repair failed: there is no continuation; empty payload.
        NoContinuation = 5 => "no_continuation",
        /// Planning for a new goal failed (see the outcome); empty payload.
        Failed = 6 => "failed",
        /// The vehicle's pose (`vctp/vehicle/pose`) came within the goal tolerance;
        /// published once per goal; empty payload.
        Arrived = 7 => "arrived",
    }
}

wire_enum! {
    /// Outcome of the planning run behind a route message ([`RouteHeader::outcome`]),
    /// the closed set of docs/design.md §6. Codes are stable (u32).
    #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
    pub enum RouteOutcome: u32 {
        /// The goal tolerance was reached.
        Reached = 1 => "reached",
        /// Best state found, outside the goal tolerance.
        Partial = 2 => "partial",
        /// The search space was exhausted without reaching the goal.
        NoRoute = 3 => "no_route",
        /// The start pose is inadmissible.
        StartInadmissible = 4 => "start_inadmissible",
        /// The goal lies outside the map.
        GoalOutsideMap = 5 => "goal_outside_map",
        /// An expansion or wall-time budget ran out.
        BudgetExhausted = 6 => "budget_exhausted",
        /// The goal was cancelled or superseded.
        Cancelled = 7 => "cancelled",
    }
}

wire_header!(
    grid,
    /// User header of `vctp/plan/routes` (216 bytes, little-endian): the grid prefix
    /// ([`crate::header`]) with `flags` = [`route_flags`], `stamp_ns` the map time of the
    /// newest increment reflected and `map_id` the map planned on; metrics follow
    /// docs/design.md §7.
    #[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
    #[type_name("vctp.RouteHeader.v1")]
    pub struct RouteHeader {
        /// [`RouteEvent`] code. Offset 68.
        pub event: u32,
        /// [`RouteOutcome`] code. Offset 72.
        pub outcome: u32,
        /// Number of gear changes along the route. Offset 76.
        pub gear_changes: u32,
        /// The goal this message answers ([`crate::GoalRequest::goal_id`]). Offset 80.
        pub goal_id: u64,
        /// `seq` of the newest map increment reflected. Offset 88.
        pub map_seq: u64,
        /// `seq` of the newest cost update reflected. Offset 96.
        pub cost_seq: u64,
        /// `sent_ns` of the increment that triggered this message (0 if none). Offset 104.
        pub source_sent_ns: u64,
        /// Planning (or check/repair) wall time, ns. Offset 112.
        pub plan_ns: u64,
        /// Grid-guidance (D* Lite) expansions. Offset 120.
        pub expansions_grid: u64,
        /// Vehicle-state lattice expansions. Offset 128.
        pub expansions_lattice: u64,
        /// Route length L, m. Offset 136.
        pub length_m: f64,
        /// T̄_known: mean sinkage term over identified contacts. Offset 144.
        pub t_known: f64,
        /// F̄: mean attitude term over observed support. Offset 152.
        pub f_bar: f64,
        /// C_S: load-weighted fraction of tire travel on accepted surface IDs ∈ [0, 1]. Offset 160.
        pub c_s: f64,
        /// C_Z: route fraction with observed body and support heights ∈ [0, 1]. Offset 168.
        pub c_z: f64,
        /// Ū: mean unknown-evidence term. Offset 176.
        pub u_bar: f64,
        /// Ḡ: mean turning-demand term. Offset 184.
        pub g_bar: f64,
        /// Q_Θ (paper Eq. 6). Offset 192.
        pub q: f64,
        /// J: the route's search cost (paper Eq. 4). Offset 200.
        pub j: f64,
        /// Violations reported by the independent checker. Offset 208.
        pub violations: u32,
        /// Number of [`RouteSample`]s in the payload. Offset 212.
        pub sample_count: u32,
    }
);

impl RouteHeader {
    /// Encoded size in bytes.
    pub const SIZE: usize = 216;
}

/// One sample of a route (40 bytes, little-endian).
#[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
#[type_name("vctp.RouteSample.v1")]
#[repr(C)]
pub struct RouteSample {
    /// x, m (map frame, east). Offset 0.
    pub x_m: f64,
    /// y, m (map frame, north). Offset 8.
    pub y_m: f64,
    /// Arc length from the route start, m. Offset 16.
    pub s_m: f64,
    /// Body heading ψ, rad (0 = +x, counter-clockwise). Offset 24.
    pub psi_rad: f32,
    /// Planned speed, m/s (≥ 0). Offset 28.
    pub v_mps: f32,
    /// Signed path curvature κ, 1/m (left positive). Offset 32.
    pub kappa_1pm: f32,
    /// Direction of travel: +1 forward, −1 reverse. Offset 36.
    pub dir: i8,
    /// Reserved, 0. Offset 37.
    pub reserved: [u8; 3],
}

impl RouteSample {
    /// Encoded size in bytes.
    pub const SIZE: usize = 40;
}
