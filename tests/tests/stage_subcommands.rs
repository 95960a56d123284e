//! The stages are subcommands of the one `vctp` executable: `vctp run` works with
//! no stage program beside it (it starts `vctp replayer|costd|plannerd` as separate
//! processes; nothing is built at run time), and the subcommands take the stage
//! programs' flags.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::process::Command;
use std::time::Duration;
use terrain::scenario::Family;
use vctp_tests::pipeline::write_scenario;
use vctp_tests::{bin, unique_prefix, ProcBuilder, ScratchDir, Watchdog};

#[test]
fn run_needs_only_the_vctp_executable() {
    let _wd = Watchdog::new("run_alone", Duration::from_secs(180));
    let dir = ScratchDir::new(&unique_prefix("alone"));
    let path = dir.join("surface-avoidance-0.mcap");
    write_scenario(Family::SurfaceAvoidance, 0, &path);
    // A directory with `vctp` and nothing else (no cargo workspace above it either).
    let alone = dir.join("bin");
    std::fs::create_dir_all(&alone).unwrap();
    let exe = alone.join("vctp");
    std::fs::copy(bin("vctp"), &exe).unwrap();
    let mut p = ProcBuilder::new("vctp run (alone)", &exe)
        .arg("run")
        .arg("--map")
        .arg(path.as_os_str())
        .args(["--rate", "0", "--json"])
        .spawn();
    p.expect_success(Duration::from_secs(150));
    let lines = p.all_lines(Duration::from_secs(5));
    assert!(
        lines.iter().any(|l| l.contains("\"type\":\"summary\"")),
        "no summary in {lines:?}"
    );
    assert!(
        !p.stderr_text().contains("cargo"),
        "vctp ran cargo:\n{}",
        p.stderr_text()
    );
}

#[test]
fn stage_subcommands_take_the_stage_flags() {
    for (stage, flag) in [
        ("replayer", "--wait-subscribers"),
        ("costd", "--verify-every"),
        ("plannerd", "--max-expansions"),
    ] {
        let out = Command::new(bin("vctp"))
            .args([stage, "--help"])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && text.contains(flag),
            "vctp {stage} --help:\n{text}"
        );
        let out = Command::new(bin(stage)).arg("--help").output().unwrap();
        let own = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && own.contains(flag),
            "{stage} --help:\n{own}"
        );
        // Test-only flags are accepted but not listed.
        assert!(
            !text.contains("--slow-ms") && !own.contains("--slow-ms"),
            "{stage} --help lists --slow-ms:\n{own}"
        );
    }
    // A bad value is refused by both, naming the flag.
    for program in [
        vec![bin("vctp").into_os_string(), "costd".into()],
        vec![bin("costd").into_os_string()],
    ] {
        let out = Command::new(&program[0])
            .args(&program[1..])
            .args(["--method", "nonsense"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains("--method"),
            "{program:?}:\n{err}"
        );
    }
}
