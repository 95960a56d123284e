//! Goals: any client → plannerd on `vctp/plan/goals` (fixed-size payload, no user
//! header: the header fields live in the payload itself).

use iceoryx2::prelude::ZeroCopySend;

use crate::header::wire_header;

/// Bits of [`GoalRequest::flags`].
pub mod goal_flags {
    /// Cancel the goal `goal_id` (start and goal fields are ignored).
    pub const CANCEL: u32 = 1 << 0;
    /// All bits defined by protocol v1.
    pub const ALL: u32 = CANCEL;
}

wire_header!(
    stamp,
    /// A planning request (88 bytes, little-endian): the stamp prefix
    /// ([`crate::header`]) with `flags` = [`goal_flags`] and `stamp_ns` the client time
    /// of the request (informational). A new `goal_id` supersedes the previous goal
    /// (which is answered as cancelled).
    #[derive(Debug, Clone, Copy, PartialEq, Default, ZeroCopySend)]
    #[type_name("vctp.GoalRequest.v1")]
    pub struct GoalRequest {
        /// Map the pose refers to; 0 = the current map. Offset 32.
        pub map_id: u64,
        /// Client-chosen goal identity, echoed in every [`crate::RouteHeader`]. Offset 40.
        pub goal_id: u64,
        /// Start x, m. Offset 48.
        pub start_x_m: f64,
        /// Start y, m. Offset 56.
        pub start_y_m: f64,
        /// Start heading ψ, rad (0 = +x, counter-clockwise). Offset 64.
        pub start_psi_rad: f64,
        /// Goal x, m. Offset 72.
        pub goal_x_m: f64,
        /// Goal y, m. Offset 80.
        pub goal_y_m: f64,
    }
);

impl GoalRequest {
    /// Encoded size in bytes.
    pub const SIZE: usize = 88;
}
