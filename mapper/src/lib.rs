//! The mapper of VCTP: sensor and survey inputs turned into map increments of the
//! terrain model (the `terrain` crate, docs/design.md §2, §3, §9), and the map-source
//! stage.
//!
//! Point-cloud fusion ([`fusion`]) turns registered range data into increments;
//! [`survey`] reads LAS/LAZ survey files into it, [`sensors::ros2`] ROS 2 bags and
//! [`sensors::live`] live point samples; [`dem`] resamples gridded elevation models
//! (GeoTIFF, ESRI ASCII) onto a map. [`daemon`] is the map source on the
//! pipeline's IPC (replayer, mapper process), [`cli`] the mapper process's flags.
//! Everything except `survey::read`, `dem::file`, [`sensors::ros2::bag`] and
//! [`daemon`] is pure: no IPC, no file I/O.
//!
//! It may depend on the terrain model, the contract (`ipc-types`), `stage` (only
//! [`cli`]) and the sensor-format crates (las, cdr-encoding, rusqlite, tiff, mcap);
//! not on costd, plannerd or the launcher. `replayer`, `offline` and the tools use it.

pub mod cli;
pub mod crop;
pub mod daemon;
pub mod dem;
pub mod fusion;
pub mod sensors;
pub mod survey;
