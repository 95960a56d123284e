//! Sensor inputs turned into registered points for fusion: ROS 2 bags
//! ([`ros2`]) and live point samples ([`live`]); [`hygiene`] holds the per-return
//! rules both use.

pub mod hygiene;
pub mod live;
pub mod ros2;
