//! Fuzz target: GeoTIFF elevation rasters (`mapper::dem::geotiff::parse_geotiff`:
//! the `tiff` decoder with our size limits, GeoKeys, tiepoint/scale or affine
//! georeference, GDAL NODATA) from arbitrary bytes.
//!
//! Invariants (`vctp_fuzz::check_dem`): a parsed grid is non-empty, within the post
//! limit, has one height per post, a finite positive spacing and a finite area;
//! errors have text.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mapper::dem::geotiff::parse_geotiff;
use std::io::Cursor;
use vctp_fuzz::{assert_error_text, check_dem};

fuzz_target!(|data: &[u8]| {
    match parse_geotiff(Cursor::new(data)) {
        Ok(g) => check_dem(&g),
        Err(e) => assert_error_text(&e),
    }
});
