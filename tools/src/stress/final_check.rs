//! The final-state check of a stress run: after the last increment, costd's field
//! must be bit-identical to `costd::Compiler::full` of the map the stress run
//! published (base map plus every bump, applied in order here), and a fresh plan
//! by plannerd for the same start and goal must equal an offline
//! `plannerd::Planner::plan` on that field, sample for sample. With a slow
//! consumer this shows that nothing was lost: whatever the daemons dropped from
//! their buffers came back through the resync path (docs/ipc.md, snapshots).

use super::session::{Live, Step};
use anyhow::{Context, Result};
use ipc_types::RouteSample;
use offline::pipeline::{self, FieldSetup, PlanInputs};
use plannerd::Obstacles;
use plannerd::{PlannerParams, Pose};
use serde::Serialize;
use stage::ConfigArgs;
use terrain::{ScenarioInfo, TerrainMap};

/// The verdict of the final-state check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub(super) struct FinalCheck {
    /// costd's snapshot reflects the last increment published.
    pub field_at_last_increment: bool,
    /// costd's field is bit-identical to the offline full field.
    pub field_equal: bool,
    /// The fresh plan reflects the last increment.
    pub route_at_last_increment: bool,
    /// The event of plannerd's fresh plan (`planned`; `failed` when it found none).
    pub fresh_event: &'static str,
    /// Offline plan found a route.
    pub offline_route: bool,
    /// plannerd's fresh plan equals the offline plan (both no route counts as equal).
    pub route_equal: bool,
    /// Samples of plannerd's route and of the offline one.
    pub samples: (usize, usize),
}

impl FinalCheck {
    /// Everything equal.
    pub(super) fn passed(&self) -> bool {
        self.field_at_last_increment
            && self.field_equal
            && self.route_at_last_increment
            && self.route_equal
    }

    /// One line of text.
    pub(super) fn text(&self) -> String {
        let yes = |b: bool| if b { "yes" } else { "NO" };
        format!(
            "{}: field at the last increment {}, field == Compiler::full {}, fresh route at the last increment {}, route == offline plan {} ({} / {} samples)",
            if self.passed() { "PASS" } else { "FAIL" },
            yes(self.field_at_last_increment),
            yes(self.field_equal),
            yes(self.route_at_last_increment),
            yes(self.route_equal),
            self.samples.0,
            self.samples.1
        )
    }
}

/// Whether two route sample lists are identical bit for bit.
fn same_samples(a: &[RouteSample], b: &[RouteSample]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| {
            x.x_m.to_bits() == y.x_m.to_bits()
                && x.y_m.to_bits() == y.y_m.to_bits()
                && x.s_m.to_bits() == y.s_m.to_bits()
                && x.psi_rad.to_bits() == y.psi_rad.to_bits()
                && x.v_mps.to_bits() == y.v_mps.to_bits()
                && x.kappa_1pm.to_bits() == y.kappa_1pm.to_bits()
                && x.dir == y.dir
        })
}

/// Compares what the live pipeline ended with against an offline run on `map`.
pub(super) fn compare(
    live: &Live,
    map: &TerrainMap,
    step: &Step,
    info: &ScenarioInfo,
) -> Result<FinalCheck> {
    let files = ConfigArgs {
        policy: step.policy.clone(),
        vehicle: None,
        surfaces: None,
    }
    .load()?;
    let setup = FieldSetup::new(&files.vehicle, &files.policy, &files.catalogue, step.method);
    let field = setup
        .compiler(map)?
        .full(map)
        .context("offline full field")?;
    let obstacles = Obstacles::from_map(map);
    let start = Pose {
        x_m: info.start_x_m,
        y_m: info.start_y_m,
        psi_rad: info.start_psi_deg.to_radians(),
    };
    let plan = pipeline::plan_and_assess(
        PlanInputs {
            map,
            field: &field,
            obstacles: &obstacles,
            catalogue: &files.catalogue,
        },
        (&files.vehicle, &files.policy),
        PlannerParams::default(),
        (start, (info.goal_x_m, info.goal_y_m)),
        None,
    )
    .context("offline plan")?
    .result;
    let offline: Option<Vec<RouteSample>> = plan.route.as_ref().map(plannerd::daemon::wire_samples);
    let route_equal = match (&live.samples, &offline) {
        (Some(a), Some(b)) => same_samples(a, b),
        (None, None) => true,
        _ => false,
    };
    Ok(FinalCheck {
        field_at_last_increment: live.snapshot_map_seq == live.expected_map_seq,
        field_equal: live.field.bit_equal(&field),
        route_at_last_increment: live.route_map_seq == live.expected_map_seq,
        fresh_event: launcher::timeline::event_name(live.route_event),
        offline_route: offline.is_some(),
        route_equal,
        samples: (
            live.samples.as_ref().map_or(0, Vec::len),
            offline.as_ref().map_or(0, Vec::len),
        ),
    })
}
