//! Fuzz target: a ROS 2 sqlite3 bag (`.db3`) from arbitrary bytes
//! (`mapper::sensors::ros2::db3::read_db3`, through a scratch file in `/dev/shm`:
//! SQLite opens paths) and every scan it yields (at most 8).
//!
//! The first byte picks the options (topic, label field, requested frame); the
//! rest is the file. Invariants as `read_bag`: no panic; a scan's kept points plus
//! its counted drops are the message's points; errors have text.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mapper::sensors::ros2::bag::BagBuilder;
use mapper::sensors::ros2::db3::read_db3;
use vctp_fuzz::{bag_options, check_bag, scratch_file};

fuzz_target!(|data: &[u8]| {
    let Some((&selector, file)) = data.split_first() else {
        return;
    };
    let Some(path) = scratch_file("db3", file) else {
        return;
    };
    let options = bag_options(selector);
    let mut builder = BagBuilder::new(&options);
    match read_db3(&path, &mut builder) {
        Ok(()) => check_bag(builder.finish()),
        Err(e) => vctp_fuzz::assert_error_text(&e),
    }
});
