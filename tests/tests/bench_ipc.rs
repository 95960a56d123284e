//! `vctp bench ipc --compare uds` and `vctp stress --points` as their users run them,
//! tiny: the JSON objects have the documented shape, both IPC transports delivered
//! every message intact (checksums, counted by the receiving children) and the
//! sensor-to-route run answered every scan. Nothing here asserts on a measured time.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::time::Duration;
use vctp_tests::{vctp_json, Watchdog};

#[test]
fn bench_ipc_compares_both_transports_and_delivers_every_message_intact() {
    let _wd = Watchdog::new("bench_ipc", Duration::from_secs(120));
    let v = vctp_json(
        &[
            "bench",
            "ipc",
            "--sizes",
            "1700,40000,3000000",
            "--compare",
            "uds",
            "--messages",
            "5",
            "--warmup",
            "2",
            "--period-us",
            "20000",
            "--json",
        ],
        Duration::from_secs(100),
    );
    let sizes = v["sizes"].as_array().expect("sizes");
    assert_eq!(sizes.len(), 3, "{v}");
    for (s, bytes) in sizes.iter().zip([1700, 40000, 3_000_000]) {
        assert_eq!(s["bytes"].as_u64(), Some(bytes));
        for t in ["iceoryx2", "uds"] {
            let f = &s[t];
            for k in ["p50_us", "p99_us", "max_us"] {
                assert!(f[k].as_f64().is_some_and(|x| x > 0.0), "{t} {k}: {s}");
            }
            assert_eq!(f["n"].as_u64(), Some(5), "{t}: {s}");
            assert_eq!(f["received"].as_u64(), Some(7), "{t}: {s}");
            assert_eq!(f["intact"].as_u64(), Some(7), "{t}: {s}");
        }
        for k in ["ratio_p50", "ratio_p99", "ratio_in_loan_p50"] {
            assert!(s[k].as_f64().is_some_and(|x| x > 0.0), "{k}: {s}");
        }
        // The in-loan clock is stamped after the copy, message by message, so its
        // figures can only be the same or lower (an ordering, not a timing).
        let l = &s["iceoryx2_in_loan"];
        assert_eq!(l["n"].as_u64(), Some(5), "{s}");
        for k in ["p50_us", "p99_us", "max_us"] {
            let (with_copy, in_loan) = (s["iceoryx2"][k].as_f64(), l[k].as_f64());
            assert!(
                in_loan.is_some_and(|x| x > 0.0 && Some(x) <= with_copy),
                "{k}: {s}"
            );
        }
    }
}

#[test]
fn stress_points_answers_every_scan_with_a_route_message() {
    let _wd = Watchdog::new("stress_points", Duration::from_secs(300));
    let v = vctp_json(
        &[
            "stress",
            "--points",
            "--rate",
            "5",
            "--duration",
            "1",
            "--json",
        ],
        Duration::from_secs(280),
    );
    assert_eq!(v["type"], "stress-points", "{v}");
    assert_eq!(v["scans"].as_u64(), Some(5), "{v}");
    assert_eq!(v["dropped"].as_u64(), Some(0), "{v}");
    let s = &v["scan_to_route"];
    assert_eq!(s["n"].as_u64(), Some(5), "{v}");
    for k in ["p50_ms", "p99_ms", "max_ms"] {
        assert!(s[k].as_f64().is_some_and(|x| x > 0.0), "{k}: {v}");
    }
    for stage in ["fusion", "field", "plan"] {
        assert!(v["stages"][stage]["n"].as_u64().is_some(), "{stage}: {v}");
    }
}
