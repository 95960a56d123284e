//! The mapper process (`mapper --bag BAG.mcap --topic /points`, `vctp mapper`):
//! a ROS 2 bag fused into increments ([`crate::sensors::ros2`]), then played
//! onto `vctp/map/increments` at the scans' stamps with `vctp/map/snapshot`
//! served, by the same loop as the replayer ([`super::play`]).

use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use super::error::SourceError;
use super::play::{check_params, play, PlayParams, PlaySummary};
use crate::sensors::hygiene::SelfBox;
use crate::sensors::ros2::{
    fuse_bag_into, read_bag, BagConfig, BagError, BagFuseError, BagFuseParams, BagOptions,
    BagSummary,
};
use terrain::config_files::{self, load_catalogue, ConfigFileError};
use terrain::{Increment, SurfaceCatalogue};

/// What the mapper process reads and how it publishes.
#[derive(Debug, Clone, PartialEq)]
pub struct MapperConfig {
    /// The ROS 2 MCAP bag.
    pub bag: PathBuf,
    /// Topic of its `sensor_msgs/msg/PointCloud2` scans.
    pub topic: String,
    /// The map frame (default: the root of the bag's tf tree).
    pub frame: Option<String>,
    /// The bag config (`config/bag.toml` format; `None`: geometry only).
    pub bag_config: Option<PathBuf>,
    /// The surface catalogue the config's surface names refer to (`None`: built in).
    pub surfaces: Option<PathBuf>,
    /// The self-box file (`--self-box`; `config/self_box_husky.toml` format),
    /// loaded into `fuse.hygiene.self_box` when the bag is fused.
    pub self_box: Option<PathBuf>,
    /// Grid resolution, the fusion parameters (start fill) and the hygiene flags.
    pub fuse: BagFuseParams,
    /// How far outside a transform's samples a scan may be placed by holding the
    /// nearest sample (`--tf-tolerance`), ns; 0: never.
    pub tf_tolerance_ns: u64,
    /// Publishing: prefix, node name, rate (1 = the scans' own pace), waits.
    pub play: PlayParams,
}

impl Default for MapperConfig {
    fn default() -> Self {
        Self {
            bag: PathBuf::new(),
            topic: "/points".to_string(),
            frame: None,
            bag_config: None,
            surfaces: None,
            self_box: None,
            fuse: BagFuseParams::default(),
            tf_tolerance_ns: 0,
            play: PlayParams {
                node_name: "mapper".to_string(),
                ..PlayParams::default()
            },
        }
    }
}

/// What a run did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MapperSummary {
    /// What the bag gave.
    pub bag: BagSummary,
    /// What was published.
    pub play: PlaySummary,
}

/// Why the mapper refused to start or stopped.
#[derive(Debug, thiserror::Error)]
pub enum MapperError {
    /// A configuration file is unreadable or invalid.
    #[error(transparent)]
    Config(#[from] ConfigFileError),
    /// The bag cannot be read or fused (names the file, topic, message, field).
    #[error("bag {}: {cause}", path.display())]
    Bag {
        /// The bag.
        path: PathBuf,
        /// What went wrong.
        cause: Box<BagFuseError>,
    },
    /// The self-box file is unreadable or invalid.
    #[error("self box {}: {cause}", path.display())]
    SelfBox {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        cause: String,
    },
    /// Publishing or serving failed.
    #[error(transparent)]
    Source(#[from] SourceError),
}

/// Loads a self-box file (`config/self_box_husky.toml` format, [`SelfBox`]).
pub fn load_self_box(path: &Path) -> Result<SelfBox, MapperError> {
    let text = config_files::read("self box", path)?;
    SelfBox::from_toml(&text).map_err(|e| MapperError::SelfBox {
        path: path.to_path_buf(),
        cause: e.0,
    })
}

/// Loads a ROS 2 bag config (`config/bag.toml` format; `None`: geometry only, no
/// label field), resolving surface names against `catalogue`.
fn load_bag_config(
    path: Option<&Path>,
    catalogue: &SurfaceCatalogue,
) -> Result<BagConfig, ConfigFileError> {
    let Some(path) = path else {
        return Ok(BagConfig::default());
    };
    let text = config_files::read("bag config", path)?;
    BagConfig::from_toml(&text, catalogue).map_err(|cause| ConfigFileError::BagConfig {
        path: path.to_path_buf(),
        cause,
    })
}

/// Reads and fuses the bag of `config` (no IPC): the increments in publication
/// order and the summary. Shared by the mapper process and the launcher.
/// `progress` gets (scans done, scans).
pub fn fuse_bag_file(
    config: &MapperConfig,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(Vec<Increment>, BagSummary), MapperError> {
    let mut increments = Vec::new();
    let summary = fuse_bag_file_into(config, progress, &mut |inc| {
        increments.push(inc);
        Ok(())
    })?;
    Ok((increments, summary))
}

/// [`fuse_bag_file`] handing each increment to `sink` as it is made instead of
/// holding them (`vctp map from-bag`: memory does not grow with the bag).
pub fn fuse_bag_file_into(
    config: &MapperConfig,
    progress: &mut dyn FnMut(usize, usize),
    sink: &mut dyn FnMut(Increment) -> Result<(), BagFuseError>,
) -> Result<BagSummary, MapperError> {
    let catalogue = load_catalogue(config.surfaces.as_deref())?;
    let labels = load_bag_config(config.bag_config.as_deref(), &catalogue)?;
    let mut fuse = config.fuse.clone();
    if let Some(path) = &config.self_box {
        fuse.hygiene.self_box = Some(load_self_box(path)?);
    }
    let options = BagOptions {
        topic: config.topic.clone(),
        frame: config.frame.clone(),
        label_field: labels.label_field.clone(),
        tf_tolerance_ns: config.tf_tolerance_ns,
        ..BagOptions::default()
    };
    let bag_error = |path: &Path, cause: BagFuseError| MapperError::Bag {
        path: path.to_path_buf(),
        cause: Box::new(cause),
    };
    // read_bag names the file itself; unwrap that layer so it is named once.
    let mut bag = read_bag(&config.bag, &options).map_err(|e| match e {
        BagError::File { cause, .. } => bag_error(&config.bag, BagFuseError::Bag(*cause)),
        other => bag_error(&config.bag, BagFuseError::Bag(other)),
    })?;
    let (summary, _fusion) =
        fuse_bag_into(&mut bag, labels.classes.as_ref(), &fuse, progress, sink)
            .map_err(|e| bag_error(&config.bag, e))?;
    Ok(summary)
}

/// Fuses the bag, then publishes its increments and serves snapshots until
/// shutdown (or `play.exit_after_done`). Nothing is published if the bag is
/// malformed.
pub fn run(config: MapperConfig, shutdown: &AtomicBool) -> Result<MapperSummary, MapperError> {
    check_params(&config.play)?;
    let (increments, bag) = fuse_bag_file(&config, &mut |_, _| {})?;
    tracing::info!(
        bag = %config.bag.display(),
        scans = bag.scans_read,
        dropped = bag.scans_dropped,
        points_used = bag.points_used,
        points_dropped = %bag.point_drops.describe(),
        increments = increments.len(),
        cells_observed = bag.cells_observed,
        frame = %bag.frame,
        "bag fused"
    );
    let play = play(&config.play, &increments, shutdown)?;
    Ok(MapperSummary { bag, play })
}
