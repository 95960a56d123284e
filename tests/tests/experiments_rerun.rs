//! Rerunning `vctp experiments sim` and `sensitivity` gives byte-identical reports
//! (but for the wall-time line) and byte-identical figures (issue 23).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use vctp_tests::{unique_prefix, ScratchDir};

/// The report without its wall-time line, and every figure's bytes by name.
fn outputs(dir: &Path) -> (String, Vec<(String, Vec<u8>)>) {
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let report: String = report
        .lines()
        .filter(|l| !l.starts_with("Wall time of this run"))
        .collect::<Vec<_>>()
        .join("\n");
    let mut figs: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    figs.sort();
    (report, figs)
}

#[test]
fn sim_and_sensitivity_reruns_are_byte_identical() {
    let dir = ScratchDir::new(&unique_prefix("exp_rerun"));
    let runs: [&[&str]; 2] = [
        &[
            "experiments",
            "sim",
            "--variants",
            "2",
            "--methods",
            "baseline,center-cell,heading-average,vctp",
        ],
        &[
            "experiments",
            "sensitivity",
            "--variants",
            "1",
            "--sweeps",
            "w-s",
        ],
    ];
    for (k, args) in runs.iter().enumerate() {
        let mut seen = Vec::new();
        for rep in 0..2 {
            let out_dir = format!("run{k}-{rep}");
            let mut a = args.to_vec();
            a.extend(["--out", out_dir.as_str()]);
            let out = dir.vctp(&a);
            assert!(
                out.status.success(),
                "{a:?}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            seen.push(outputs(&dir.path().join(&out_dir)));
        }
        let (r0, f0) = &seen[0];
        let (r1, f1) = &seen[1];
        assert_eq!(r0, r1, "{args:?}: reports differ");
        assert!(!f0.is_empty(), "{args:?}: no figures");
        assert_eq!(
            f0.iter().map(|f| &f.0).collect::<Vec<_>>(),
            f1.iter().map(|f| &f.0).collect::<Vec<_>>()
        );
        for (a, b) in f0.iter().zip(f1) {
            assert!(a.1 == b.1, "{args:?}: {} differs", a.0);
        }
    }
}
