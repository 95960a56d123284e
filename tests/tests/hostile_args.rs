//! Issue 13 sweep: every numeric flag of every command and daemon with hostile
//! values {0, −1, 1e-300, 1e20, NaN, inf, text}. No run may panic (exit code 101)
//! or outlive a 20 s watchdog. Where a value is accepted, another argument (a
//! missing map or vehicle file, an unwritable output) makes the command stop right
//! after parsing, so that the sweep only exercises the argument checks.
//!
//! Also: non-regular files (a FIFO, `/dev/zero`) and concatenated recordings as
//! `--map` end promptly with an error naming the file.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::Path;
use std::time::Duration;
use vctp_tests::{bin, unique_prefix, ProcBuilder, ScratchDir, Watchdog};

const VALUES: [&str; 7] = ["0", "-1", "1e-300", "1e20", "NaN", "inf", "text"];
const LIMIT: Duration = Duration::from_secs(20);
const MISSING: &str = "/nonexistent/vctp-hostile/missing.mcap";

/// Runs `program args…` and checks it ends within [`LIMIT`] without a panic.
/// Returns (exit code, stderr).
fn run_bounded(program: &Path, args: &[String]) -> (i32, String) {
    let name = format!("{} {}", program.display(), args.join(" "));
    let mut p = ProcBuilder::new(&name, program)
        .args(args.iter().cloned())
        .env("VCTP_LOG", "warn")
        .spawn();
    let Some(status) = p.wait_timeout(LIMIT) else {
        p.kill9();
        panic!(
            "`{name}` ran longer than {LIMIT:?}; stderr:\n{}",
            p.stderr_text()
        );
    };
    // The stderr reader thread may still be draining the pipe.
    let mut err = p.stderr_text();
    for _ in 0..50 {
        std::thread::sleep(Duration::from_millis(20));
        let now = p.stderr_text();
        if !now.is_empty() && now == err {
            break;
        }
        err = now;
    }
    let code = status.code().unwrap_or(-1);
    assert_ne!(code, 101, "`{name}` panicked:\n{err}");
    assert!(
        !err.contains("panicked at"),
        "`{name}` printed a panic:\n{err}"
    );
    assert!(
        !err.contains("..="),
        "`{name}` printed Rust range syntax:\n{err}"
    );
    (code, err)
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// One swept flag: the program, the arguments before the flag (subcommand and
/// arguments that make an accepted value stop quickly), the flag, and how a value
/// is embedded (e.g. as one component of `X,Y,PSI`).
struct Case {
    program: &'static str,
    before: Vec<&'static str>,
    flag: &'static str,
    template: &'static str,
}

fn case(program: &'static str, before: &[&'static str], flag: &'static str) -> Case {
    Case {
        program,
        before: before.to_vec(),
        flag,
        template: "{}",
    }
}

fn cases() -> Vec<Case> {
    let run = ["run", "--map", MISSING];
    let plan = ["plan", "--map", MISSING];
    let field = ["field", "--map", MISSING];
    let rep = ["--map", MISSING];
    let costd = ["--vehicle", MISSING];
    let planner = ["--vehicle", MISSING];
    let mut v = vec![
        case("vctp", &run, "--rate"),
        case("vctp", &run, "--timeout-s"),
        case("vctp", &plan, "--time-budget-s"),
        case("vctp", &plan, "--goal-tolerance"),
        case("vctp", &plan, "--body-weight"),
        case("vctp", &plan, "--lateral-priority"),
        case("vctp", &field, "--body-weight"),
        case("vctp", &field, "--lateral-priority"),
        // stress: an unknown policy stops an accepted value right after start-up.
        case("vctp", &["stress", "--policy", "Z"], "--rate"),
        case("vctp", &["stress", "--policy", "Z"], "--patch"),
        case("vctp", &["stress", "--policy", "Z"], "--duration"),
        case("vctp", &["stress", "--policy", "Z"], "--amplitude"),
        case("vctp", &["stress", "--policy", "Z"], "--step-duration"),
        case("vctp", &["stress", "--policy", "Z"], "--p99-bar-ms"),
        case("vctp", &["bench", "field"], "--reps"),
        case("vctp", &["bench", "plan"], "--reps"),
        case(
            "vctp",
            &["scenario", "cross-slope", "--out", MISSING],
            "--variant",
        ),
        case("replayer", &rep, "--rate"),
        case("replayer", &rep, "--start-delay-ms"),
        case("replayer", &rep, "--wait-subscribers"),
        case("replayer", &rep, "--wait-timeout-ms"),
        case("replayer", &rep, "--exit-after-done"),
        case("costd", &costd, "--verify-every"),
        case("costd", &costd, "--slow-ms"),
        case("plannerd", &planner, "--time-budget-s"),
        case("plannerd", &planner, "--slow-ms"),
        Case {
            program: "vctp",
            before: vec!["stress", "--policy", "Z"],
            flag: "--slow-consumer",
            template: "plannerd:{}",
        },
    ];
    for (flag, templates) in [
        ("--start", &["{},0,0", "0,{},0", "0,0,{}"][..]),
        ("--goal", &["{},0", "0,{}"][..]),
    ] {
        for t in templates {
            v.push(Case {
                program: "vctp",
                before: run.to_vec(),
                flag,
                template: t,
            });
            v.push(Case {
                program: "vctp",
                before: plan.to_vec(),
                flag,
                template: t,
            });
        }
    }
    v
}

#[test]
fn every_numeric_flag_refuses_hostile_values_without_panicking() {
    let _wd = Watchdog::new("hostile args sweep", Duration::from_secs(1500));
    let mut refused = 0usize;
    let mut total = 0usize;
    for c in cases() {
        for value in VALUES {
            let mut args = strings(&c.before);
            args.push(format!("{}={}", c.flag, c.template.replace("{}", value)));
            let (code, err) = run_bounded(&bin(c.program), &args);
            total += 1;
            assert_ne!(code, 0, "{} {args:?} succeeded:\n{err}", c.program);
            if err.contains("invalid value") {
                refused += 1;
            }
        }
    }
    // Most hostile values are refused by the argument checks themselves.
    assert!(
        refused * 2 > total,
        "{refused} of {total} refused at parse time"
    );
}

#[test]
fn range_errors_are_in_words() {
    let (code, err) = run_bounded(&bin("vctp"), &strings(&["stress", "--patch", "1e6"]));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("must be between 0.2 and 40 m"), "{err}");
    let (_, err) = run_bounded(
        &bin("replayer"),
        &strings(&["--map", MISSING, "--rate=1e-300"]),
    );
    assert!(
        err.contains("must be 0 (as fast as possible) or between"),
        "{err}"
    );
    let (_, err) = run_bounded(
        &bin("vctp"),
        &strings(&["plan", "--map", MISSING, "--time-budget-s", "1e20"]),
    );
    assert!(
        err.contains("must be between") && err.contains("and 3600 s"),
        "{err}"
    );
}

fn map_users(map: &Path) -> Vec<(&'static str, Vec<String>)> {
    let m = map.display().to_string();
    vec![
        ("vctp", strings(&["map", "info", &m])),
        ("vctp", strings(&["plan", "--map", &m])),
        (
            "vctp",
            strings(&["field", "--map", &m, "--check-selective"]),
        ),
        ("vctp", strings(&["run", "--map", &m, "--timeout-s", "30"])),
        (
            "replayer",
            strings(&["--map", &m, "--prefix", &unique_prefix("hostilemap")]),
        ),
    ]
}

fn all_refuse(map: &Path, needle: &str) {
    for (program, args) in map_users(map) {
        let (code, err) = run_bounded(&bin(program), &args);
        assert_ne!(code, 0, "{program} {args:?} accepted {}", map.display());
        assert!(err.contains(needle), "{program} {args:?}: {err}");
    }
}

#[test]
fn a_fifo_as_map_is_refused_promptly() {
    let _wd = Watchdog::new("fifo map", Duration::from_secs(300));
    let dir = ScratchDir::new(&unique_prefix("fifo"));
    let fifo = dir.join("pipe.mcap");
    let ok = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(ok.success());
    all_refuse(&fifo, "FIFO");
}

#[test]
fn dev_zero_as_map_is_refused_promptly() {
    let _wd = Watchdog::new("/dev/zero map", Duration::from_secs(300));
    all_refuse(Path::new("/dev/zero"), "character device");
}

#[test]
fn concatenated_recordings_are_refused() {
    let _wd = Watchdog::new("concatenated", Duration::from_secs(300));
    let dir = ScratchDir::new(&unique_prefix("concat"));
    let one = dir.join("one.mcap");
    vctp_tests::pipeline::write_scenario(terrain::scenario::Family::CrossSlope, 0, &one);
    let bytes = std::fs::read(&one).unwrap();
    let two = dir.join("two.mcap");
    std::fs::write(&two, [bytes.clone(), bytes].concat()).unwrap();
    all_refuse(&two, "end magic");
}

#[test]
fn json_output_never_overwrites_the_input() {
    let _wd = Watchdog::new("json overwrite", Duration::from_secs(300));
    let dir = ScratchDir::new(&unique_prefix("overwrite"));
    let map = dir.join("map.mcap");
    vctp_tests::pipeline::write_scenario(terrain::scenario::Family::CrossSlope, 0, &map);
    let before = std::fs::read(&map).unwrap();
    let m = map.display().to_string();
    for args in [
        strings(&["field", "--map", &m, "--json", &m]),
        strings(&["plan", "--map", &m, "--json", &m]),
    ] {
        let (code, err) = run_bounded(&bin("vctp"), &args);
        assert_ne!(code, 0, "{args:?}");
        assert!(err.contains("input"), "{args:?}: {err}");
    }
    assert_eq!(
        std::fs::read(&map).unwrap(),
        before,
        "the recording changed"
    );
}
