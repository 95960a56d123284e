//! Fuzz target: the CRS decoders shared by LAS VLRs and GeoTIFF DEMs
//! (`mapper::survey::units`: WKT 1/2 parsing, GeoTIFF keys → units;
//! `mapper::dem::geotiff`: the GeoKey directory and the DEM's CRS).
//!
//! The input is read three ways: as WKT text (lossy UTF-8), as (key, value) u16
//! pairs, and as a GeoKeyDirectoryTag (u16 array). Invariants: determined units
//! have a plausible length (0.1 mm to 10 km); an undetermined result says
//! why; the directory parser returns at most the keys it declares; errors have text.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mapper::dem::geotiff::{crs_from_geokeys, parse_geokey_directory};
use mapper::dem::DemCrs;
use mapper::survey::units::{units_from_geokeys, units_from_wkt, UnitsFound};
use mapper::survey::LengthUnit;
use vctp_fuzz::assert_error_text;

/// A unit the readers hand on: a plausible length (the WKT reader's own bounds,
/// 0.1 mm to 10 km per unit). Its name may be empty (an unquoted WKT unit name).
fn check_unit(u: &LengthUnit) {
    assert!(
        u.metres.is_finite() && (1e-4..=1e4).contains(&u.metres),
        "{u:?}"
    );
}

fn check_found(f: &UnitsFound) {
    match f {
        UnitsFound::Units(u) => {
            check_unit(&u.horizontal);
            check_unit(&u.vertical);
        }
        UnitsFound::Geographic => {}
        UnitsFound::Undetermined(why) => assert!(!why.is_empty()),
    }
}

fuzz_target!(|data: &[u8]| {
    check_found(&units_from_wkt(&String::from_utf8_lossy(data)));
    let words: Vec<u16> = data
        .chunks_exact(2)
        .map(|w| u16::from_le_bytes([w[0], w[1]]))
        .collect();
    let pairs: Vec<(u16, u16)> = words.chunks_exact(2).map(|p| (p[0], p[1])).collect();
    check_found(&units_from_geokeys(&pairs));
    match parse_geokey_directory(&words) {
        Ok(keys) => {
            assert!(keys.len() <= usize::from(words.get(3).copied().unwrap_or(0)));
            match crs_from_geokeys(&keys) {
                Ok(DemCrs::Projected { units, source }) => {
                    check_unit(&units.horizontal);
                    check_unit(&units.vertical);
                    assert!(!source.is_empty());
                }
                Ok(DemCrs::Geographic { name, vertical }) => {
                    assert!(!name.is_empty());
                    check_unit(&vertical);
                }
                Ok(DemCrs::Unstated) => {}
                Err(e) => assert_error_text(&e),
            }
        }
        Err(e) => assert_error_text(&e),
    }
});
