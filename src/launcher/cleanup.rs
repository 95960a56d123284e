//! Removing the iceoryx2 files of a run's own, unique prefix after all its
//! processes have stopped (a killed stage cannot remove its resources, and
//! `/dev/shm` is small on many machines). The stages use the same function when
//! they outlive a killed launcher.

pub use ipc_types::transport::parent::remove_prefix_files;
