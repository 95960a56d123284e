//! The input of every conformance run: the hidden-object scenario (variant 0: a
//! base map and the increments that reveal a parked vehicle) written to a
//! temporary recording for the reference replayer, its final map, and the
//! reference field of the method asked for.

use super::{Args, ConformError};
use launcher::locate::Stages;
use launcher::supervisor::{StageEvent, Supervisor};
use launcher::swap::StageOverride;
use std::time::{Duration, Instant};
use terrain::increment::ScenarioInfo;
use terrain::recording::{write_recording, Recording};
use terrain::scenario::{self, Family};
use terrain::{QueryField, SurfaceCatalogue, TerrainMap, VehicleParams};

/// Removes the recording on drop.
struct TempFile(std::path::PathBuf);

impl Drop for TempFile {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

/// What every check starts from: the scene, the harness's own node under the
/// run's prefix with an observer of the output streams, and the timeout.
pub(super) struct Harness {
    /// Bound of each wait, from `--timeout-s`.
    pub timeout: Duration,
    /// The scenario.
    pub scene: Scene,
    /// The harness's node.
    pub node: iceoryx2::node::Node<iceoryx2::prelude::ipc::Service>,
    /// Observer of cost updates and routes.
    pub observer: ipc_types::transport::Observer,
    /// Removes the prefix's files when the harness goes, after its node and
    /// observer (declared last, dropped last): stages the checks killed leave
    /// theirs, and iceoryx2's `*.global_mgmt` is removed by no node.
    _ipc: ipc_types::transport::IpcCleanup,
}

impl Harness {
    /// Builds the scene and opens the harness's node and observer.
    pub(super) fn open(args: &Args) -> Result<Self, ConformError> {
        let scene = Scene::new(args)?;
        let node = ipc_types::transport::create_node("vctp-conform", Some(&scene.prefix))?;
        let observer = ipc_types::transport::Observer::create(&node)?;
        Ok(Self {
            timeout: Duration::from_secs_f64(args.timeout_s),
            _ipc: ipc_types::transport::IpcCleanup::new(&scene.prefix),
            scene,
            node,
            observer,
        })
    }
}

/// The scenario of a run.
pub(super) struct Scene {
    file: TempFile,
    /// The run's iceoryx2 prefix.
    pub prefix: String,
    /// Start, goal and the rest of the scenario's metadata.
    pub info: ScenarioInfo,
    /// Increments in the recording.
    pub increments: u64,
    /// The map after the last increment.
    pub map: TerrainMap,
    /// The reference compiler's field of `map` for the run's policy and method.
    pub field: QueryField,
    /// The vehicle the reference field is for (the built-in one).
    pub vehicle: VehicleParams,
}

impl Scene {
    /// Generates and writes the scenario and compiles its reference field.
    pub(super) fn new(args: &Args) -> Result<Self, ConformError> {
        let bad = |e: &dyn std::fmt::Display| ConformError::Scenario(e.to_string());
        let s = scenario::generate(Family::HiddenObject, 0).map_err(|e| bad(&e))?;
        let prefix = launcher::run_prefix();
        let file = TempFile(std::env::temp_dir().join(format!("{prefix}conform.mcap")));
        let info = s.info.clone();
        let rec = Recording {
            increments: s.increments,
            scenario: Some(s.info),
        };
        write_recording(&file.0, &rec).map_err(|source| ConformError::Write {
            path: file.0.clone(),
            source,
        })?;
        let map = terrain::recording::validate(&rec).map_err(|e| bad(&e))?;
        let policy = terrain::config_files::load_policy(&args.policy).map_err(|e| bad(&e))?;
        let vehicle = VehicleParams::default();
        let field = ::costd::Compiler::new(
            &vehicle,
            &policy,
            args.method,
            &SurfaceCatalogue::builtin(),
            map.geometry().resolution_m,
        )?
        .full(&map)?;
        Ok(Self {
            file,
            prefix,
            info,
            increments: rec.increments.len() as u64,
            map,
            field,
            vehicle,
        })
    }

    /// The recording the reference replayer plays.
    pub(super) fn recording(&self) -> &std::path::Path {
        &self.file.0
    }
}

impl Scene {
    /// The stages under the run's prefix, with the candidate's command in place of
    /// the stage `name`.
    pub(super) fn stages(&self, name: &str, args: &Args) -> Result<Stages, ConformError> {
        let overrides = [StageOverride {
            name: name.into(),
            argv: args.command.clone(),
        }];
        Ok(Stages::new(&self.prefix)?.with_overrides(&overrides))
    }
}

/// Waits up to `timeout` until `connected()` holds, or a stage has failed for
/// good; collects the supervisor's events. Returns `connected()`.
pub(super) fn wait_connected(
    sup: &mut Supervisor,
    events: &mut Vec<StageEvent>,
    timeout: Duration,
    connected: impl Fn() -> bool,
) -> bool {
    let end = Instant::now() + timeout;
    while !connected() && Instant::now() < end {
        events.extend(sup.poll());
        if events
            .iter()
            .any(|e| matches!(e, StageEvent::Crashed { gave_up: true, .. }))
        {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    connected()
}
