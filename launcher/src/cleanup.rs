//! Removing the iceoryx2 files of a run's own, unique prefix after all its
//! processes have stopped (`ipc_types::transport::remove_prefix_files`).

pub use ipc_types::transport::remove_prefix_files;
