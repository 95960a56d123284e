//! I/O: the view stage's event loop. It is a passive observer of the pipeline:
//! subscribers on `vctp/map/increments`, `vctp/cost/updates`, `vctp/plan/routes`
//! and `vctp/vehicle/pose` (safe overflow: publishers never wait for it; a loss shows
//! as a `seq` gap and is repaired from the snapshot services), and snapshot
//! requests when it starts late or lost samples (at most one per service per
//! [`RESYNC_INTERVAL`]). Everything it learns goes into [`ViewState`]; what changed
//! is published through the Foxglove sink at the configured rates.

use crate::error::ViewerError;
use crate::footprint::PlanarPose;
use crate::layers::{map_layer_grid, MapLayer, COST_TOPIC};
use crate::msg::Timestamp;
use crate::rate::Throttle;
use crate::scene::VehicleView;
use crate::scene::{
    obstruction_update, route_update, vehicle_update, OBSTRUCTION_TOPIC, ROUTE_TOPIC, VEHICLE_TOPIC,
};
use crate::sink::FoxgloveSink;
use crate::state::{Counters, ViewState};
use iceoryx2::prelude::ZeroCopySend;
use ipc_types::monotonic_ns;
use ipc_types::transport::settings::{
    COST_SNAPSHOT, COST_UPDATES, LIVENESS_INTERVAL, MAP_INCREMENTS, MAP_SNAPSHOT, PLAN_ROUTES,
};
use ipc_types::transport::{
    attach_error, create_node, create_waitset, wait_once, CostSnapshotClient, CostSubscriber,
    IncrementSubscriber, MapSnapshotClient, PoseSubscriber, RouteSubscriber, SnapshotClient, Wake,
};
use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, SystemTime, UNIX_EPOCH};
use terrain::{Heading, VehicleParams};

/// Longest wait between two looks at the streams, the rates and the shutdown flag.
pub const TICK: Duration = Duration::from_millis(100);
/// Least time between two snapshot requests to the same service.
pub const RESYNC_INTERVAL: Duration = Duration::from_millis(1000);
/// How long a snapshot request waits for its answer.
pub const SNAPSHOT_TIMEOUT: Duration = Duration::from_millis(1000);

/// The view stage's configuration.
#[derive(Debug, Clone)]
pub struct ViewerConfig {
    /// iceoryx2 prefix of the pipeline.
    pub prefix: Option<String>,
    /// iceoryx2 node name.
    pub node_name: String,
    /// Where to serve the Foxglove WebSocket (None: no server).
    pub listen: Option<SocketAddr>,
    /// Where to record MCAP (None: no recording).
    pub record: Option<PathBuf>,
    /// The heading bin whose K is shown.
    pub heading: Heading,
    /// The vehicle drawn (footprint, clearance, contacts).
    pub vehicle: VehicleParams,
    /// Grid publishing rate, Hz.
    pub grid_hz: f64,
    /// Route/vehicle scene publishing rate, Hz.
    pub scene_hz: f64,
    /// Period of the full refresh.
    pub refresh: Duration,
}

impl Default for ViewerConfig {
    fn default() -> Self {
        Self {
            prefix: None,
            node_name: "foxglove".into(),
            listen: None,
            record: None,
            heading: Heading::new(0),
            vehicle: VehicleParams::default(),
            grid_hz: crate::rate::GRID_HZ,
            scene_hz: crate::rate::SCENE_HZ,
            refresh: Duration::from_secs_f64(crate::rate::REFRESH_S),
        }
    }
}

fn duration_ns(d: Duration) -> u64 {
    u64::try_from(d.as_nanos()).unwrap_or(u64::MAX)
}

fn wall_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| u64::try_from(d.as_nanos()).unwrap_or(u64::MAX))
}

/// The rate limits of one view.
#[derive(Debug)]
struct Rates {
    map: Throttle,
    cost: Throttle,
    obstruction: Throttle,
    route: Throttle,
    vehicle: Throttle,
    refresh: Throttle,
}

impl Rates {
    fn new(config: &ViewerConfig) -> Self {
        Self {
            map: Throttle::per_second(config.grid_hz),
            cost: Throttle::per_second(config.grid_hz),
            obstruction: Throttle::per_second(config.grid_hz),
            route: Throttle::per_second(config.scene_hz),
            vehicle: Throttle::per_second(config.scene_hz),
            refresh: Throttle::new(duration_ns(config.refresh)),
        }
    }
}

/// Publishes what is dirty and due. Counts what a sink took.
fn publish_due(
    state: &mut ViewState,
    sink: &FoxgloveSink,
    rates: &mut Rates,
    vehicle: &VehicleParams,
) -> Result<(), ViewerError> {
    let now = monotonic_ns();
    if sink.take_resend() || rates.refresh.ready(now) {
        state.mark_all();
    }
    let log_ns = wall_ns();
    let stamp = Timestamp::from_ns(log_ns);
    let mut grids = 0;
    let mut scenes = 0;
    if state.dirty.map && rates.map.ready(now) {
        let _span = tracing::debug_span!("publish map layers").entered();
        if let Some(map) = state.map() {
            for layer in MapLayer::ALL {
                grids += u64::from(sink.publish(
                    layer.topic(),
                    &map_layer_grid(map, layer, stamp),
                    log_ns,
                )?);
            }
        }
        state.dirty.map = false;
    }
    if state.dirty.cost && rates.cost.ready(now) {
        let _span = tracing::debug_span!("publish cost grid").entered();
        if let Some(cost) = state.cost() {
            grids += u64::from(sink.publish(COST_TOPIC, &cost.grid(stamp), log_ns)?);
        }
        state.dirty.cost = false;
    }
    if state.dirty.obstruction && rates.obstruction.ready(now) {
        let u = obstruction_update(state.map(), state.initial_obstruction(), stamp);
        scenes += u64::from(sink.publish(OBSTRUCTION_TOPIC, &u, log_ns)?);
        state.dirty.obstruction = false;
    }
    if state.dirty.route && rates.route.ready(now) {
        let u = route_update(state.route(), state.map(), stamp);
        scenes += u64::from(sink.publish(ROUTE_TOPIC, &u, log_ns)?);
        state.dirty.route = false;
    }
    if state.dirty.vehicle && rates.vehicle.ready(now) {
        let u = vehicle_update(vehicle, state.vehicle().as_ref(), state.map(), stamp);
        scenes += u64::from(sink.publish(VEHICLE_TOPIC, &u, log_ns)?);
        state.dirty.vehicle = false;
    }
    state.counters.grids_published += grids;
    state.counters.scenes_published += scenes;
    Ok(())
}

/// The subscribers.
struct Streams {
    increments: IncrementSubscriber,
    costs: CostSubscriber,
    routes: RouteSubscriber,
    poses: PoseSubscriber,
}

/// The two snapshot clients and their request intervals.
struct Resync {
    map_snapshot: MapSnapshotClient,
    cost_snapshot: CostSnapshotClient,
    map_resync: Throttle,
    cost_resync: Throttle,
}

impl Streams {
    /// Applies every pending sample of the three streams.
    fn drain(&self, state: &mut ViewState) -> Result<(), ViewerError> {
        for (name, events) in [
            ("increments", self.increments.drain_events()?),
            ("cost updates", self.costs.drain_events()?),
            ("routes", self.routes.drain_events()?),
        ] {
            if events.dead > 0 {
                tracing::info!("a publisher of {name} died");
            }
        }
        while let Some(s) = self.increments.receive()? {
            state.on_increment(s.origin().value(), s.user_header(), s.payload());
        }
        while let Some(s) = self.costs.receive()? {
            state.on_cost(s.origin().value(), s.user_header(), s.payload());
        }
        while let Some(s) = self.routes.receive()? {
            state.on_route(s.user_header(), s.payload());
        }
        // Only the newest valid pose matters for the picture.
        let batch = self.poses.take_newest()?;
        state.counters.invalid += batch.refused;
        if let Some(p) = batch.newest.filter(|p| p.is_usable()) {
            state.on_pose(VehicleView {
                pose: PlanarPose {
                    x_m: p.x_m,
                    y_m: p.y_m,
                    psi_rad: p.psi_rad,
                },
                speed_mps: f64::from(p.speed_mps),
                source: "pose",
            });
        }
        Ok(())
    }

    fn cleanup_dead(&self) {
        self.increments.try_cleanup_dead_nodes();
        self.costs.try_cleanup_dead_nodes();
        self.routes.try_cleanup_dead_nodes();
    }
}

impl Resync {
    /// Requests the snapshots the state needs (no map/field yet, or samples lost),
    /// when a server exists and the request interval allows. A failed request is
    /// logged and retried later.
    fn run(&mut self, streams: &Streams, state: &mut ViewState) {
        let now = monotonic_ns();
        let want_map = state.map().is_none() || state.needs_map_resync();
        let publishers = streams.increments.publisher_count();
        if want_map && publishers > 0 && self.map_resync.ready(now) {
            request_snapshot(&mut self.map_snapshot, "map snapshot", |h, cells| {
                state.on_map_snapshot(h, cells);
            });
        }
        let want_cost = state.cost().is_none() || state.needs_cost_resync();
        let publishers = streams.costs.publisher_count();
        if want_cost && publishers > 0 && self.cost_resync.ready(now) {
            request_snapshot(&mut self.cost_snapshot, "cost snapshot", |h, cells| {
                state.on_cost_snapshot(h, cells);
            });
        }
    }
}

/// Requests one snapshot and hands it to `apply`; a failure is logged only (the
/// next resync retries).
fn request_snapshot<T, H>(
    client: &mut SnapshotClient<T, H>,
    what: &'static str,
    apply: impl FnOnce(&H, &[T]),
) where
    T: std::fmt::Debug + ZeroCopySend + Copy + 'static,
    H: std::fmt::Debug + ZeroCopySend + Copy + Default + 'static,
{
    let _span = tracing::debug_span!("snapshot", what).entered();
    match client.request(SNAPSHOT_TIMEOUT) {
        Ok((h, cells)) => apply(&h, &cells),
        Err(e) => tracing::debug!("{what}: {e}"),
    }
}

/// Runs the view until SIGINT/SIGTERM or `shutdown`; returns its counters.
pub fn run(config: &ViewerConfig, shutdown: &AtomicBool) -> Result<Counters, ViewerError> {
    let node = create_node(&config.node_name, config.prefix.as_deref())?;
    let inputs = Streams {
        increments: IncrementSubscriber::create(&node, &MAP_INCREMENTS)?,
        costs: CostSubscriber::create(&node, &COST_UPDATES)?,
        routes: RouteSubscriber::create(&node, &PLAN_ROUTES)?,
        poses: PoseSubscriber::create(&node)?,
    };
    let mut resync = Resync {
        map_snapshot: MapSnapshotClient::create(&node, &MAP_SNAPSHOT)?,
        cost_snapshot: CostSnapshotClient::create(&node, &COST_SNAPSHOT)?,
        map_resync: Throttle::new(duration_ns(RESYNC_INTERVAL)),
        cost_resync: Throttle::new(duration_ns(RESYNC_INTERVAL)),
    };
    let metadata = BTreeMap::from([
        (
            "vctp.heading_bin".to_string(),
            config.heading.bin().to_string(),
        ),
        (
            "vctp.heading_deg".to_string(),
            format!("{:.1}", config.heading.psi_rad().to_degrees()),
        ),
    ]);
    let sink = FoxgloveSink::open(config.listen, config.record.as_deref(), &metadata)?;
    if let Some(addr) = sink.address() {
        tracing::info!("serving the Foxglove WebSocket on ws://{addr}");
    }
    if let Some(path) = &config.record {
        tracing::info!("recording the view to {}", path.display());
    }
    let mut state = ViewState::new(config.heading);
    let mut rates = Rates::new(config);
    let waitset = create_waitset()?;
    let _guards = [
        inputs.increments.listener(),
        inputs.costs.listener(),
        inputs.routes.listener(),
        inputs.poses.listener(),
    ]
    .into_iter()
    .map(|l| waitset.attach_notification(l).map_err(attach_error))
    .collect::<Result<Vec<_>, _>>()?;
    let mut liveness = Throttle::new(duration_ns(LIVENESS_INTERVAL));
    let mut counters = ipc_types::transport::CountersPublisher::create(&node, &config.node_name)?;
    let result = (|| -> Result<(), ViewerError> {
        while !shutdown.load(Ordering::Relaxed) {
            let wake = wait_once(&waitset, TICK)?;
            let _span = tracing::debug_span!("view update").entered();
            inputs.drain(&mut state)?;
            resync.run(&inputs, &mut state);
            publish_due(&mut state, &sink, &mut rates, &config.vehicle)?;
            if liveness.ready(monotonic_ns()) {
                inputs.cleanup_dead();
            }
            counters.publish_due(&state.counters);
            if wake == Wake::Terminate {
                break;
            }
        }
        Ok(())
    })();
    counters.publish_final(&state.counters);
    // Finish the recording whatever ended the loop.
    let closed = sink.close();
    result?;
    closed?;
    Ok(state.counters)
}
