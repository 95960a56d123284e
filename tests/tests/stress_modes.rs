//! `vctp stress` as its users run it: `--sweep` (a tiny grid on the built-in map:
//! table/JSON with a saturation verdict consistent with the steps, and the PNG),
//! `--slow-consumer` (the resync path ends with the final field and route equal
//! to an offline run) and `--map` on a small recording. Nothing here asserts on a
//! measured time: only on counts, verdict logic and final-state equality.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use std::time::Duration;
use terrain::scenario::Family;
use vctp_tests::pipeline::write_scenario;
use vctp_tests::unique_prefix;
use vctp_tests::{ScratchDir, Watchdog};

fn stress(args: &[&str], timeout: Duration) -> Value {
    vctp_tests::vctp_json(&[&["stress"], args].concat(), timeout)
}

#[test]
fn sweep_reports_steps_and_a_consistent_saturation_point() {
    let _wd = Watchdog::new("stress_sweep", Duration::from_secs(300));
    let dir = ScratchDir::new(&unique_prefix("sweep"));
    let png = dir.join("sweep.png");
    let v = stress(
        &[
            "--sweep",
            "--sweep-rates",
            "5,20",
            "--sweep-patches",
            "1",
            "--step-duration",
            "0.5",
            "--step-min-increments",
            "1",
            "--sweep-full",
            "--json",
            "--png",
            png.to_str().unwrap(),
        ],
        Duration::from_secs(280),
    );
    assert_eq!(v["type"], "sweep");
    let steps = v["steps"].as_array().expect("steps");
    assert_eq!(steps.len(), 2, "{v}");
    for (s, rate) in steps.iter().zip([5.0, 20.0]) {
        assert_eq!(s["map"], "builtin");
        assert_eq!(s["rate_hz"].as_f64(), Some(rate));
        assert_eq!(s["patch_m"].as_f64(), Some(1.0));
        let d = &s["detail"];
        // 0.5 s at the rate, and each increment answered (counts, not times).
        assert_eq!(
            d["increments_published"].as_u64(),
            Some((rate * 0.5_f64).round() as u64)
        );
        assert!(d["daemon_counters"]["present"][0].as_bool().unwrap(), "{d}");
        assert!(s["verdict"]["pass"].is_boolean());
        let pass = s["verdict"]["pass"].as_bool().unwrap();
        let parts = ["nothing_dropped", "p99_within_bar", "sustained"]
            .iter()
            .all(|k| s["verdict"][k].as_bool().unwrap());
        assert_eq!(pass, parts, "{s}");
    }
    let sat = v["saturation"].as_array().expect("saturation");
    assert_eq!(sat.len(), 1);
    let pass: Vec<bool> = steps
        .iter()
        .map(|s| s["verdict"]["pass"].as_bool().unwrap())
        .collect();
    // The saturation point is the highest rate below the first failure.
    let expected = match (pass[0], pass[1]) {
        (false, _) => Value::Null,
        (true, false) => 5.0.into(),
        (true, true) => 20.0.into(),
    };
    assert_eq!(sat[0]["saturation_hz"], expected, "{v}");
    // The drop-free rate: the same rule on "nothing dropped and sustained" alone.
    let keeps_up: Vec<bool> = steps
        .iter()
        .map(|s| {
            s["verdict"]["nothing_dropped"].as_bool().unwrap()
                && s["verdict"]["sustained"].as_bool().unwrap()
        })
        .collect();
    let expected = match (keeps_up[0], keeps_up[1]) {
        (false, _) => Value::Null,
        (true, false) => 5.0.into(),
        (true, true) => 20.0.into(),
    };
    assert_eq!(sat[0]["drop_free_hz"], expected, "{v}");
    let bytes = std::fs::read(&png).expect("the PNG was written");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
}

fn assert_final_equal(v: &Value) {
    let f = &v["final_check"];
    for k in [
        "field_at_last_increment",
        "field_equal",
        "route_at_last_increment",
        "offline_route",
        "route_equal",
    ] {
        assert_eq!(f[k], true, "{k}: {v}");
    }
}

#[test]
fn slow_consumers_resync_and_end_equal_to_offline() {
    let _wd = Watchdog::new("stress_slow", Duration::from_secs(400));
    for stage in ["plannerd", "costd"] {
        // 100 increments at 100 Hz against a daemon that takes ≥ 30 ms per
        // update: its buffers (docs/ipc.md, services) overflow whatever the
        // machine's speed, and the loss must come back through a snapshot.
        let slow = format!("{stage}:30");
        let v = stress(
            &[
                "--slow-consumer",
                &slow,
                "--rate",
                "100",
                "--duration",
                "1",
                "--patch",
                "1",
                "--json",
            ],
            Duration::from_secs(190),
        );
        assert_eq!(v["slow_consumer"]["stage"], stage);
        assert!(
            v["dropped"].as_u64().unwrap() > 0,
            "{stage}: nothing overflowed: {v}"
        );
        assert!(
            v["resyncs"].as_u64().unwrap() >= 1,
            "{stage}: no resync: {v}"
        );
        assert_final_equal(&v);
    }
}

#[test]
fn map_flag_stresses_a_recordings_final_map() {
    let _wd = Watchdog::new("stress_map", Duration::from_secs(240));
    let dir = ScratchDir::new(&unique_prefix("smap"));
    let path = dir.join("cross-slope-1.mcap");
    write_scenario(Family::CrossSlope, 1, &path);
    let v = stress(
        &[
            "--map",
            path.to_str().unwrap(),
            "--rate",
            "20",
            "--duration",
            "1",
            "--check-final",
            "--json",
        ],
        Duration::from_secs(220),
    );
    assert_eq!(v["map"], "cross-slope-1");
    assert_eq!(v["increments_published"], 20);
    let mem = v["memory"].as_array().expect("memory");
    let names: Vec<&str> = mem.iter().filter_map(|m| m["name"].as_str()).collect();
    assert_eq!(names, ["costd", "plannerd"]);
    for m in mem {
        assert!(m["samples"].as_u64().unwrap() >= 1, "{m}");
        let rss = m["rss_mib"].as_array().unwrap();
        let anon = m["anon_mib"].as_array().unwrap();
        // Peak ≥ start and end; RssAnon is part of VmRSS.
        assert!(rss[1].as_f64() >= rss[0].as_f64() && rss[1].as_f64() >= rss[2].as_f64());
        assert!(
            anon[1].as_f64().unwrap() <= rss[1].as_f64().unwrap()
                && anon[1].as_f64().unwrap() > 0.0
        );
    }
    assert_final_equal(&v);
}

#[test]
fn chaos_kills_stages_and_loses_and_leaks_nothing() {
    let _wd = Watchdog::new("stress_chaos", Duration::from_secs(400));
    // 10 s at 50 Hz, a kill every 2–4 s (seeded): ≈ 3 kills of costd or plannerd.
    let v = stress(
        &[
            "--chaos",
            "--duration",
            "10",
            "--kill-every",
            "3",
            "--seed",
            "1",
            "--json",
        ],
        Duration::from_secs(380),
    );
    let c = &v["chaos"];
    assert_eq!(c["pass"], true, "{c}");
    let kills = c["total_kills"].as_u64().unwrap();
    assert!(kills >= 2, "{c}");
    assert_eq!(c["recoveries"].as_u64(), Some(kills), "{c}");
    assert_eq!(c["files_left"].as_array().map(Vec::len), Some(0), "{c}");
    assert_final_equal(&v);
}

#[test]
fn chaos_with_a_replayer_source_kills_every_kind_of_stage_and_loses_nothing() {
    let _wd = Watchdog::new("stress_chaos_replayer", Duration::from_secs(500));
    // 20 s at 50 Hz from a replayer stage (restarts resume, `--resume`), the viewer
    // and a simulated vehicle running, a kill every 0.5–1.5 s: every kind of stage
    // is killed once before any twice, so each of the five is killed.
    let v = stress(
        &[
            "--chaos",
            "--source",
            "replayer",
            "--vehicle-sim",
            "--duration",
            "20",
            "--kill-every",
            "1",
            "--seed",
            "2",
            "--json",
        ],
        Duration::from_secs(480),
    );
    let c = &v["chaos"];
    assert_eq!(c["pass"], true, "{c}");
    for stage in ["costd", "plannerd", "replayer", "foxglove", "sim-vehicle"] {
        assert!(
            c["kills"][stage].as_u64() >= Some(1),
            "{stage} never killed: {c}"
        );
    }
    let kills = c["total_kills"].as_u64().unwrap();
    assert_eq!(c["recoveries"].as_u64(), Some(kills), "{c}");
    assert_eq!(c["files_left"].as_array().map(Vec::len), Some(0), "{c}");
    assert_final_equal(&v);
}
