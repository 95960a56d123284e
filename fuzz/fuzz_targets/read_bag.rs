//! Fuzz target: a ROS 2 MCAP bag from arbitrary bytes
//! (`mapper::sensors::ros2::decode_bag`: the framing pre-pass, the hardened MCAP
//! record loop, channel and schema checks, CDR of every cloud and tf message, the
//! tf tree) and every scan it yields (at most 8).
//!
//! The first byte picks the options (topic, label field, requested frame); the
//! rest is the file. Invariants: no panic; a scan's kept points plus its counted
//! drops are the message's points; errors have text.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mapper::sensors::ros2::decode_bag;
use vctp_fuzz::{bag_options, check_bag};

fuzz_target!(|data: &[u8]| {
    let Some((&selector, file)) = data.split_first() else {
        return;
    };
    check_bag(decode_bag(file, &bag_options(selector)));
});
