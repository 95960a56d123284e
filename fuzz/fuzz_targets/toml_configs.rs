//! Fuzz target: the TOML configuration loaders — vehicle
//! (`terrain::VehicleParams::from_toml`, what `terrain::config_files::load_vehicle`
//! runs on a file's text), policy (`Policy::from_toml`, `load_policy`), surface
//! catalogue (`SurfaceCatalogue::from_toml`, `load_catalogue`), the mapper's self
//! box (`mapper::sensors::hygiene::SelfBox::from_toml`), LAS class table
//! (`ClassTable::from_toml`) and bag config (`BagConfig::from_toml`).
//!
//! The first byte picks the loader, the rest is the text (UTF-8 only, as
//! `config_files::read` enforces). Invariants: an accepted vehicle or policy passes
//! its own validation again; an accepted catalogue's surfaces are found by their
//! IDs; an accepted self box is finite with min ≤ max; errors have text.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mapper::sensors::hygiene::SelfBox;
use mapper::sensors::ros2::BagConfig;
use mapper::survey::ClassTable;
use terrain::{Policy, SurfaceCatalogue, VehicleParams};
use vctp_fuzz::assert_error_text;

fuzz_target!(|data: &[u8]| {
    let Some((&selector, text)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(text) else {
        return;
    };
    let catalogue = SurfaceCatalogue::builtin();
    match selector % 6 {
        0 => match VehicleParams::from_toml(text) {
            Ok(v) => assert!(v.validate().is_ok()),
            Err(e) => assert_error_text(&e),
        },
        1 => match Policy::from_toml(text, "fuzz") {
            Ok(p) => assert!(p.validate("fuzz").is_ok()),
            Err(e) => assert_error_text(&e),
        },
        2 => match SurfaceCatalogue::from_toml(text) {
            Ok(c) => {
                for s in c.iter() {
                    assert_eq!(c.get(s.id).map(|g| g.id), Some(s.id));
                }
            }
            Err(e) => assert_error_text(&e),
        },
        3 => match SelfBox::from_toml(text) {
            Ok(b) => {
                for a in 0..3 {
                    assert!(b.min_m[a].is_finite() && b.max_m[a].is_finite());
                    assert!(b.min_m[a] <= b.max_m[a], "{b:?}");
                }
                assert!(b.min_range_m.is_finite() && b.min_range_m >= 0.0, "{b:?}");
            }
            Err(e) => assert_error_text(&e),
        },
        4 => {
            if let Err(e) = ClassTable::from_toml(text, &catalogue) {
                assert_error_text(&e);
            }
        }
        _ => {
            if let Err(e) = BagConfig::from_toml(text, &catalogue) {
                assert!(!e.is_empty());
            }
        }
    }
});
