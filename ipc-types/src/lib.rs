//! The VCTP shared-memory contract: every type that crosses a process boundary,
//! the service names and the protocol version.
//!
//! `docs/ipc.md` is the normative text of this contract; every layout here is
//! pinned by a test (`tests/layout.rs`) that checks each offset and size against it.
//! All types are `#[repr(C)]`, little-endian on the wire, and carry an explicit
//! versioned iceoryx2 `type_name` so that a stage written in another language
//! (see `tests/python/`) can open the same services.

pub mod codec;
pub mod cost;
pub mod increment;
pub mod services;

pub use codec::DecodeError;
pub use cost::{reasons, CellCost, HeadingCost};
pub use increment::{cell_flags, increment_flags, MapCell, MapIncrementHeader};

/// Version of the IPC contract; carried as `schema_version` in every user header.
pub const PROTOCOL_VERSION: u32 = 1;
