//! Sensor inputs turned into registered points for fusion: ROS 2 bags
//! ([`ros2`]).

pub mod live;
pub mod ros2;
