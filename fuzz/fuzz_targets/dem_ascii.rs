//! Fuzz target: ESRI ASCII grids (`mapper::dem::ascii::parse_ascii_grid`) from
//! arbitrary bytes, read through a small-buffered reader so that tokens straddle
//! buffer boundaries.
//!
//! Invariants (`vctp_fuzz::check_dem`): a parsed grid is non-empty, within the post
//! limit, has one height per post, a finite positive spacing and a finite area;
//! errors have text.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mapper::dem::ascii::parse_ascii_grid;
use std::io::BufReader;
use vctp_fuzz::{assert_error_text, check_dem};

fuzz_target!(|data: &[u8]| {
    match parse_ascii_grid(BufReader::with_capacity(7, data)) {
        Ok(g) => check_dem(&g),
        Err(e) => assert_error_text(&e),
    }
});
