//! Sensor inputs turned into registered points for fusion: ROS 2 bags
//! ([`ros2`]) and live point samples ([`live`]), both cleaned by the same
//! per-return rules ([`hygiene`]).

pub mod hygiene;
pub mod live;
pub mod ros2;
