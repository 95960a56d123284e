//! Suggested starts lead somewhere (issue 21 item 2): when `vctp plan` refuses an
//! inadmissible start it suggests the nearest admissible poses from which a short
//! search actually leaves; planning from each suggestion never ends `no_route` or
//! `start_inadmissible`. On a cluttered rough map (one obstacle per 30 m²), over a
//! grid of requested starts.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use vctp_tests::{unique_prefix, ScratchDir};

fn plan(dir: &ScratchDir, start: &str) -> Value {
    let o = dir.vctp(&[
        "plan", "--map", "r.mcap", "--start", start, "--goal", "27,27", "--json", "p.json",
    ]);
    assert!(o.status.code().is_some(), "vctp plan was killed");
    serde_json::from_slice(&std::fs::read(dir.path().join("p.json")).unwrap()).unwrap()
}

#[test]
fn every_suggested_start_leads_somewhere() {
    let dir = ScratchDir::new(&unique_prefix("suggested-start"));
    let o = dir.vctp(&[
        "scenario",
        "rough",
        "--size-m",
        "30",
        "--obstacle-area-m2",
        "30",
        "--out",
        "r.mcap",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (mut refused, mut suggested) = (0, 0);
    for x in [3.0, 9.0, 15.0, 21.0] {
        for y in [3.0, 9.0, 15.0, 21.0] {
            let j = plan(&dir, &format!("{x},{y},0"));
            if j["outcome"] != "start_inadmissible" {
                continue;
            }
            refused += 1;
            let d = &j["start_diagnosis"];
            for key in ["nearest_same_heading", "nearest_any_heading"] {
                let Some(p) = d[key].as_array() else { continue };
                suggested += 1;
                let s = format!(
                    "{},{},{}",
                    p[0].as_f64().unwrap(),
                    p[1].as_f64().unwrap(),
                    p[2].as_f64().unwrap().to_degrees()
                );
                let again = plan(&dir, &s);
                println!("({x}, {y}) → {key} {s}: {}", again["outcome"]);
                assert!(
                    !matches!(
                        again["outcome"].as_str(),
                        Some("no_route" | "start_inadmissible")
                    ),
                    "the suggestion {s} for ({x}, {y}) leads nowhere: {}",
                    again["outcome"]
                );
            }
        }
    }
    println!("{refused} starts refused, {suggested} suggestions checked");
    assert!(
        refused >= 2 && suggested >= 2,
        "the map gave too few refused starts"
    );
}
