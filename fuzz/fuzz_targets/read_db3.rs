//! Fuzz target: a ROS 2 sqlite3 bag (`.db3`) from arbitrary bytes
//! (`mapper::sensors::ros2::read_bag` on a scratch file in `/dev/shm`, SQLite
//! opens paths: `db3::read_db3` for the first pass and again for each scan) and
//! every scan it yields (at most 8).
//!
//! The first byte picks the options (topic, label field, requested frame); the
//! rest is the file. Invariants as `read_bag`: no panic; a scan's kept points plus
//! its counted drops are the message's points; errors have text.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mapper::sensors::ros2::read_bag;
use vctp_fuzz::{bag_options, check_bag, scratch_file};

fuzz_target!(|data: &[u8]| {
    let Some((&selector, file)) = data.split_first() else {
        return;
    };
    let Some(path) = scratch_file("db3", file) else {
        return;
    };
    check_bag(read_bag(&path, &bag_options(selector)));
});
