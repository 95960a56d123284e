//! Building `vctp/plan/routes` messages from the engine's emissions.

use super::engine::Emission;
use crate::assess::Assessment;
use crate::field::CostView;
use ipc_types::{RouteHeader, RouteSample, PROTOCOL_VERSION};

/// Where the message stands in the streams it reflects.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct StreamPosition {
    /// Map identity.
    pub map_id: u64,
    /// Newest increment `seq` reflected.
    pub map_seq: u64,
    /// Newest cost update `seq` reflected.
    pub cost_seq: u64,
    /// Map time of the newest increment reflected, ns.
    pub stamp_ns: u64,
    /// `sent_ns` of the increment behind this message (0 if none).
    pub source_sent_ns: u64,
}

/// Writes an assessment's metrics into a route header (docs/design.md §7): NaN where
/// a metric is unavailable (e.g. F̄ without observed support), and the violations the
/// independent checker found.
pub(super) fn write_metrics(a: &Assessment, h: &mut RouteHeader) {
    let m = &a.metrics;
    h.t_known = m.t_known.unwrap_or(f64::NAN);
    h.f_bar = m.f_bar.unwrap_or(f64::NAN);
    h.c_s = m.c_s;
    h.c_z = m.c_z;
    h.u_bar = m.u_bar;
    h.g_bar = m.g_bar;
    h.q = m.q.unwrap_or(f64::NAN);
    h.violations = a.violations.count();
}

/// The header of one route message (`seq` and `sent_ns` are set when sending).
pub(super) fn route_header<F: CostView + ?Sized>(
    e: &Emission,
    field: &F,
    pos: &StreamPosition,
    goal_id: u64,
) -> RouteHeader {
    let g = field.geometry();
    let mut h = RouteHeader {
        schema_version: PROTOCOL_VERSION,
        stamp_ns: pos.stamp_ns,
        map_id: pos.map_id,
        origin_x_m: g.origin_x_m,
        origin_y_m: g.origin_y_m,
        resolution_m: g.resolution_m,
        width: g.width,
        height: g.height,
        event: e.event.code(),
        outcome: e.outcome.code(),
        goal_id,
        map_seq: pos.map_seq,
        cost_seq: pos.cost_seq,
        source_sent_ns: pos.source_sent_ns,
        plan_ns: e.plan_ns,
        expansions_grid: e.expansions_grid,
        expansions_lattice: e.expansions_lattice,
        flags: e.explanation.as_ref().map_or(0, |x| x.route_flags()),
        ..RouteHeader::default()
    };
    if let Some(r) = &e.route {
        h.gear_changes = r.gear_changes;
        h.length_m = r.length_m;
        h.j = r.cost_j;
        h.sample_count = u32::try_from(r.samples.len()).unwrap_or(u32::MAX);
        let n = g.len();
        let unknown = r
            .steps
            .iter()
            .any(|st| (st.cell as usize) < n && !field.support_known(st.cell as usize, st.start));
        if unknown {
            h.flags |= ipc_types::route_flags::UNKNOWN_SUPPORT;
        }
    }
    h
}

/// The wire samples of an emission's route (empty without route).
pub(super) fn route_samples(e: &Emission) -> Vec<RouteSample> {
    e.route.as_ref().map(wire_samples).unwrap_or_default()
}

/// A route's samples as they go on the wire (what an offline plan is compared
/// with, e.g. by `vctp stress`'s final check).
pub fn wire_samples(r: &crate::Route) -> Vec<RouteSample> {
    r.samples
        .iter()
        .take(u32::MAX as usize)
        .map(|s| RouteSample {
            x_m: s.x_m,
            y_m: s.y_m,
            s_m: s.s_m,
            psi_rad: s.psi_rad as f32,
            v_mps: s.v_mps as f32,
            kappa_1pm: s.kappa as f32,
            dir: s.dir.sign(),
            reserved: [0; 3],
        })
        .collect()
}
