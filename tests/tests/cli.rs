//! End-to-end tests of the `vctp` command line: the real binary (built by
//! `cargo build --workspace --bins`) runs in a scratch directory per test.
//! Covers `scenario`, `map info`, `field`, `plan` and their error paths (docs/design.md §11:
//! bad input exits non-zero with an error naming the file or field, never a panic).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use std::path::Path;
use std::process::Output;
use terrain::recording::read_recording;
use terrain::Policy;
use vctp_tests::{unique_prefix, ScratchDir};

/// All scenario families, as the command line spells them.
const FAMILIES: [&str; 5] = [
    "surface-avoidance",
    "cross-slope",
    "contact-placement",
    "joint-bank",
    "hidden-object",
];

/// Runs `vctp ARGS` inside `dir`.
fn vctp(dir: &ScratchDir, args: &[&str]) -> Output {
    dir.vctp(args)
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Asserts exit 0 and no panic; returns stdout.
fn ok(args: &[&str], out: &Output) -> String {
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(
        out.status.success(),
        "vctp {args:?} failed ({}):\nstdout:\n{stdout}\nstderr:\n{stderr}",
        out.status
    );
    assert!(
        !stderr.contains("panicked"),
        "vctp {args:?} panicked:\n{stderr}"
    );
    stdout
}

/// Runs `vctp ARGS` in `dir` and asserts it succeeded; returns stdout.
fn run_ok(dir: &ScratchDir, args: &[&str]) -> String {
    ok(args, &vctp(dir, args))
}

/// Runs `vctp ARGS` in `dir` and asserts a clean failure: a non-zero exit (not a
/// signal), no panic, and every one of `needles` in stderr. Returns stderr.
fn run_fails(dir: &ScratchDir, args: &[&str], needles: &[&str]) -> String {
    let out = vctp(dir, args);
    let stderr = text(&out.stderr);
    assert!(
        !out.status.success(),
        "vctp {args:?} should fail but exited 0:\nstdout:\n{}",
        text(&out.stdout)
    );
    assert!(
        out.status.code().is_some(),
        "vctp {args:?} died by a signal ({}):\n{stderr}",
        out.status
    );
    assert!(
        !stderr.contains("panicked"),
        "vctp {args:?} panicked:\n{stderr}"
    );
    for needle in needles {
        assert!(
            stderr.contains(needle),
            "vctp {args:?}: stderr does not name `{needle}`:\n{stderr}"
        );
    }
    stderr
}

fn json_file(path: &Path) -> Value {
    let s = std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
    serde_json::from_str(&s).unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()))
}

fn num(v: &Value, what: &str) -> f64 {
    v.as_f64()
        .unwrap_or_else(|| panic!("{what} is not a number: {v}"))
}

/// Writes scenario `family` variant `variant` to `dir/name`.
fn scenario(dir: &ScratchDir, family: &str, variant: u32, name: &str) {
    run_ok(
        dir,
        &[
            "scenario",
            family,
            "--variant",
            &variant.to_string(),
            "--out",
            name,
        ],
    );
}

#[test]
fn scenario_writes_recording_and_map_info_reports_it() {
    let dir = ScratchDir::new(&unique_prefix("cli_scenario"));
    let stdout = run_ok(
        &dir,
        &[
            "scenario",
            "contact-placement",
            "--variant",
            "0",
            "--out",
            "cp0.mcap",
        ],
    );
    let path = dir.join("cp0.mcap");
    assert!(path.is_file(), "cp0.mcap not written; stdout:\n{stdout}");
    let rec = read_recording(&path).unwrap();
    let info = rec
        .scenario
        .as_ref()
        .expect("the scenario record is missing");
    assert_eq!(
        (info.family.as_str(), info.variant),
        ("contact-placement", 0)
    );
    // The printed start pose and goal are the recorded ones.
    let start = format!(
        "x {:.2} m, y {:.2} m, psi {:.1}°",
        info.start_x_m, info.start_y_m, info.start_psi_deg
    );
    let goal = format!("x {:.2} m, y {:.2} m", info.goal_x_m, info.goal_y_m);
    let line = |key: &str| {
        stdout
            .lines()
            .find(|l| l.starts_with(key))
            .unwrap_or_else(|| panic!("no `{key}` line in:\n{stdout}"))
            .to_string()
    };
    assert!(line("start").contains(&start), "{stdout}");
    assert!(line("goal").contains(&goal), "{stdout}");
    assert!(line("grid").contains("200 × 120"), "{stdout}");

    let text = run_ok(&dir, &["map", "info", "cp0.mcap"]);
    assert!(text.contains("200 × 120 cells"), "{text}");
    let coverage = text
        .lines()
        .find(|l| l.starts_with("coverage:"))
        .unwrap_or_else(|| panic!("no coverage line:\n{text}"));
    assert_eq!(coverage.matches("(100.0 %)").count(), 2, "{coverage}");
    assert!(text.contains("contact-placement variant 0"), "{text}");

    let json: Value = serde_json::from_str(&run_ok(&dir, &["map", "info", "cp0.mcap", "--json"]))
        .expect("map info --json is not JSON");
    assert_eq!(json["geometry"]["width"], 200);
    assert_eq!(json["geometry"]["height"], 120);
    assert_eq!(json["total_cells"], 200 * 120);
    assert_eq!(json["increments"], rec.increments.len());
    assert_eq!(num(&json["geometry_coverage"], "geometry_coverage"), 1.0);
    assert_eq!(num(&json["surface_coverage"], "surface_coverage"), 1.0);
    let binned: u64 = json["surfaces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["cells"].as_u64().unwrap())
        .sum();
    assert_eq!(binned, 200 * 120, "the surface histogram covers every cell");
}

#[test]
fn every_family_generates_and_reads_back() {
    let dir = ScratchDir::new(&unique_prefix("cli_families"));
    // A different valid variant per family, up to the last one (7).
    for (k, family) in FAMILIES.iter().enumerate() {
        let variant = [0, 3, 5, 7, 1][k];
        let name = format!("{family}.mcap");
        scenario(&dir, family, variant, &name);
        let json: Value = serde_json::from_str(&run_ok(&dir, &["map", "info", &name, "--json"]))
            .expect("map info --json is not JSON");
        let sc = json["scenario"].as_str().unwrap_or_default();
        assert!(
            sc.starts_with(&format!("{family} variant {variant}")),
            "{family}: {json}"
        );
        assert!(
            json["increments"].as_u64().unwrap() >= 1,
            "{family}: {json}"
        );
    }
}

#[test]
fn bad_variant_and_unknown_family_fail_clearly() {
    let dir = ScratchDir::new(&unique_prefix("cli_badscen"));
    let args = [
        "scenario",
        "cross-slope",
        "--variant",
        "8",
        "--out",
        "x.mcap",
    ];
    run_fails(&dir, &args, &["variant 8"]);
    let args = [
        "scenario",
        "sand-dunes",
        "--variant",
        "0",
        "--out",
        "y.mcap",
    ];
    run_fails(&dir, &args, &["sand-dunes", "family"]);
    assert!(!dir.join("x.mcap").exists() && !dir.join("y.mcap").exists());
}

#[test]
fn field_json_has_the_documented_shape_and_invariants() {
    let dir = ScratchDir::new(&unique_prefix("cli_field"));
    scenario(&dir, "contact-placement", 0, "cp0.mcap");
    run_ok(
        &dir,
        &["field", "--map", "cp0.mcap", "--json", "field.json"],
    );
    let v = json_file(&dir.join("field.json"));
    let grid = &v["grid"];
    assert_eq!(grid["origin"].as_array().map(Vec::len), Some(2), "{grid}");
    assert!((num(&grid["resolution"], "resolution") - 0.2).abs() < 1e-6);
    let (w, h) = (
        grid["width"].as_u64().unwrap(),
        grid["height"].as_u64().unwrap(),
    );
    assert_eq!((w, h), (200, 120));
    assert_eq!(v["method"], "vctp");
    assert_eq!(v["policy"], "A");
    let policy = Policy::builtin("A").unwrap();
    let cells = v["cells"].as_array().expect("cells is not an array");
    assert_eq!(cells.len() as u64, w * h);
    let (mut admissible, mut inadmissible) = (0usize, 0usize);
    for (index, cell) in cells.iter().enumerate() {
        let headings = cell.as_array().expect("a cell is not an array");
        assert_eq!(headings.len(), 8, "cell {index}");
        for (hd, q) in headings.iter().enumerate() {
            let at = format!("cell {index} heading {hd}");
            for key in [
                "reasons",
                "unknown",
                "pitch_rad",
                "roll_rad",
                "F",
                "T",
                "U",
                "K",
            ] {
                assert!(q.get(key).is_some(), "{at}: no `{key}` in {q}");
            }
            assert!(q["unknown"].is_boolean(), "{at}: {q}");
            let reasons = q["reasons"].as_u64().expect("reasons is not an integer");
            assert!(reasons < 64, "{at}: unknown reason bits {reasons}");
            if reasons != 0 {
                inadmissible += 1;
                assert!(q["K"].is_null(), "{at}: inadmissible but K = {}", q["K"]);
                continue;
            }
            admissible += 1;
            let k = num(&q["K"], &format!("{at} K"));
            assert!(k >= 1.0, "{at}: K {k} < 1");
            let f = num(&q["F"], &format!("{at} F"));
            let t = num(&q["T"], &format!("{at} T"));
            let u = num(&q["U"], &format!("{at} U"));
            for (name, x) in [("F", f), ("T", t), ("U", u)] {
                assert!((0.0..=1.0 + 1e-6).contains(&x), "{at}: {name} = {x}");
            }
            // Method vctp: K = 1 + w_a·F + w_s·T + w_u·U (docs/design.md §5), in f32.
            let expect = 1.0 + policy.w_a * f + policy.w_s * t + policy.w_u * u;
            assert!(
                (k - expect).abs() <= 1e-5 * expect,
                "{at}: K {k} ≠ {expect}"
            );
            num(&q["pitch_rad"], &format!("{at} pitch"));
            num(&q["roll_rad"], &format!("{at} roll"));
        }
    }
    // The course is drivable, and the map's rim is outside the footprint domain.
    assert!(
        admissible > cells.len() * 4,
        "only {admissible} admissible pairs"
    );
    assert!(inadmissible > 0, "no inadmissible pair at the map rim");
}

#[test]
fn field_check_selective_is_equal_on_hidden_object() {
    let dir = ScratchDir::new(&unique_prefix("cli_selective"));
    scenario(&dir, "hidden-object", 0, "hidden-object.mcap");
    let increments = read_recording(&dir.join("hidden-object.mcap"))
        .unwrap()
        .increments
        .len();
    let stdout = run_ok(
        &dir,
        &["field", "--map", "hidden-object.mcap", "--check-selective"],
    );
    assert!(
        stdout.contains(&format!("{increments}/{increments} equal")),
        "expected {increments}/{increments} equal:\n{stdout}"
    );
}

#[test]
fn field_without_an_output_is_an_error() {
    let dir = ScratchDir::new(&unique_prefix("cli_fieldnone"));
    scenario(&dir, "joint-bank", 0, "jb.mcap");
    run_fails(
        &dir,
        &["field", "--map", "jb.mcap"],
        &["--json", "--check-selective"],
    );
}

/// Checks a planned route's JSON: reached, spacing, metrics keys, no violations;
/// returns the last sample's (x, y).
fn check_reached(v: &Value) -> (f64, f64) {
    assert_eq!(v["outcome"], "reached", "{}", v["outcome"]);
    let samples = v["samples"].as_array().expect("samples is not an array");
    assert!(samples.len() >= 2, "{} samples", samples.len());
    for pair in samples.windows(2) {
        let ds = num(&pair[1]["s_m"], "s_m") - num(&pair[0]["s_m"], "s_m");
        assert!(ds.abs() <= 0.1 + 1e-6, "samples {ds} m apart: {pair:?}");
    }
    for s in samples {
        for key in ["x", "y", "psi_rad", "dir", "v_mps", "kappa", "s_m"] {
            assert!(s.get(key).is_some(), "no `{key}` in sample {s}");
        }
        let dir = s["dir"].as_i64().unwrap();
        assert!(dir == 1 || dir == -1, "dir {dir}");
    }
    let metrics = &v["metrics"];
    for key in [
        "length_m",
        "t_known",
        "f_bar",
        "c_s",
        "c_z",
        "u_bar",
        "g_bar",
        "q",
        "gear_changes",
        "j",
    ] {
        assert!(metrics.get(key).is_some(), "no metric `{key}` in {metrics}");
    }
    assert!(num(&metrics["length_m"], "length_m") > 0.0);
    assert_eq!(v["violations"], 0, "checker violations");
    assert!(v["expansions"]["grid"].as_u64().is_some());
    assert!(v["expansions"]["lattice"].as_u64().is_some());
    let last = samples.last().unwrap();
    (num(&last["x"], "x"), num(&last["y"], "y"))
}

#[test]
fn plan_reaches_the_scenario_goal() {
    let dir = ScratchDir::new(&unique_prefix("cli_plan"));
    scenario(&dir, "contact-placement", 0, "cp0.mcap");
    let info = read_recording(&dir.join("cp0.mcap"))
        .unwrap()
        .scenario
        .unwrap();
    let stdout = run_ok(&dir, &["plan", "--map", "cp0.mcap", "--json", "plan.json"]);
    assert!(stdout.contains("outcome    reached"), "{stdout}");
    let v = json_file(&dir.join("plan.json"));
    let end = check_reached(&v);
    let start: Vec<f64> = v["start"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| num(x, "start"))
        .collect();
    assert!((start[0] - info.start_x_m).abs() < 1e-9 && (start[1] - info.start_y_m).abs() < 1e-9);
    assert!((start[2] - info.start_psi_deg.to_radians()).abs() < 1e-9);
    let goal = (num(&v["goal"][0], "goal"), num(&v["goal"][1], "goal"));
    assert_eq!(goal, (info.goal_x_m, info.goal_y_m));
    // Exact endpoints: the route ends at the goal and begins at the start.
    let miss = (end.0 - goal.0).hypot(end.1 - goal.1);
    assert!(miss <= 0.05, "route ends {miss} m from the goal");
    assert!(num(&v["goal_distance_m"], "goal_distance_m") <= 0.05);
    assert!(num(&v["start_offset_m"], "start_offset_m") <= 1e-6);
    let first = &v["samples"][0];
    let d0 = (num(&first["x"], "x") - start[0]).hypot(num(&first["y"], "y") - start[1]);
    assert!(d0 <= 1e-6, "route starts {d0} m from the start");
}

#[test]
fn plan_start_and_goal_overrides_are_used() {
    let dir = ScratchDir::new(&unique_prefix("cli_override"));
    scenario(&dir, "contact-placement", 0, "cp0.mcap");
    // A negative heading must parse as a value, not as a flag.
    let args = [
        "plan",
        "--map",
        "cp0.mcap",
        "--start",
        "6,11,-10",
        "--goal",
        "30,13",
        "--json",
        "plan.json",
    ];
    let stdout = run_ok(&dir, &args);
    assert!(
        stdout.contains("start (6.00, 11.00, -10.0°) → goal (30.00, 13.00)"),
        "{stdout}"
    );
    let v = json_file(&dir.join("plan.json"));
    let end = check_reached(&v);
    assert_eq!(num(&v["start"][0], "start x"), 6.0);
    assert_eq!(num(&v["start"][1], "start y"), 11.0);
    assert!((num(&v["start"][2], "start psi") - (-10f64).to_radians()).abs() < 1e-12);
    assert_eq!(
        (num(&v["goal"][0], "gx"), num(&v["goal"][1], "gy")),
        (30.0, 13.0)
    );
    let tolerance_m = plannerd::PlannerParams::default().goal_tolerance_m;
    assert!(
        (end.0 - 30.0).hypot(end.1 - 13.0) <= tolerance_m + 1e-6,
        "{end:?}"
    );
    let first = &v["samples"][0];
    let d0 = (num(&first["x"], "x") - 6.0).hypot(num(&first["y"], "y") - 11.0);
    assert!(d0 < 0.5, "route starts {d0} m from the given start");

    run_fails(
        &dir,
        &["plan", "--map", "cp0.mcap", "--goal", "30"],
        &["--goal", "30"],
    );
    run_fails(
        &dir,
        &["plan", "--map", "cp0.mcap", "--start", "1,2,nan"],
        &["--start"],
    );
}

/// A goal outside the grid is a planning outcome, not an error: `vctp plan` reports
/// `goal_outside_map` with no route and exits 3 (the no-route class, see
/// `vctp plan --help`).
#[test]
fn plan_goal_outside_the_map_is_reported() {
    let dir = ScratchDir::new(&unique_prefix("cli_outside"));
    scenario(&dir, "surface-avoidance", 0, "sa.mcap");
    let args = [
        "plan",
        "--map",
        "sa.mcap",
        "--goal",
        "100,100",
        "--json",
        "plan.json",
    ];
    let out = vctp(&dir, &args);
    assert_eq!(out.status.code(), Some(3), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    assert!(stdout.contains("outcome    goal_outside_map"), "{stdout}");
    assert!(stdout.contains("route      none"), "{stdout}");
    let v = json_file(&dir.join("plan.json"));
    assert_eq!(v["outcome"], "goal_outside_map");
    assert_eq!(v["samples"].as_array().map(Vec::len), Some(0));
    assert!(v["metrics"].is_null(), "{}", v["metrics"]);
}

/// Bad recordings: missing, truncated, corrupted and not MCAP. Every reading
/// command fails cleanly and names the file.
#[test]
fn bad_recordings_fail_cleanly_naming_the_file() {
    let dir = ScratchDir::new(&unique_prefix("cli_badrec"));
    scenario(&dir, "hidden-object", 0, "ho.mcap");
    let good = std::fs::read(dir.join("ho.mcap")).unwrap();
    std::fs::write(dir.join("truncated.mcap"), &good[..good.len() / 2]).unwrap();
    let mut flipped = good.clone();
    let at = flipped.len() / 3;
    for b in &mut flipped[at..at + 64] {
        *b ^= 0xFF;
    }
    std::fs::write(dir.join("flipped.mcap"), &flipped).unwrap();
    std::fs::write(
        dir.join("text.mcap"),
        "this is a plain text file, not an MCAP recording\n".repeat(20),
    )
    .unwrap();
    std::fs::write(dir.join("empty.mcap"), b"").unwrap();
    for name in [
        "missing.mcap",
        "truncated.mcap",
        "flipped.mcap",
        "text.mcap",
        "empty.mcap",
    ] {
        run_fails(&dir, &["map", "info", name], &["error", name]);
        run_fails(
            &dir,
            &["field", "--map", name, "--json", "f.json"],
            &["error", name],
        );
        run_fails(
            &dir,
            &["field", "--map", name, "--check-selective"],
            &[name],
        );
        run_fails(&dir, &["plan", "--map", name], &["error", name]);
    }
    assert!(
        !dir.join("f.json").exists(),
        "a field was written from a bad file"
    );
}

/// Any single flipped byte of a recording is detected (magic, record lengths,
/// chunk and section CRCs): `map info` rejects it, naming the file, without a panic.
#[test]
fn single_byte_corruption_is_always_detected() {
    let dir = ScratchDir::new(&unique_prefix("cli_flip"));
    scenario(&dir, "joint-bank", 2, "jb.mcap");
    let good = std::fs::read(dir.join("jb.mcap")).unwrap();
    // ~100 positions spread over header, chunks, summary and footer, plus the ends.
    let step = (good.len() / 100).max(1);
    let mut positions: Vec<usize> = (0..good.len()).step_by(step).collect();
    positions.push(good.len() - 1);
    for at in positions {
        let mut bad = good.clone();
        bad[at] ^= 0x5A;
        std::fs::write(dir.join("bad.mcap"), &bad).unwrap();
        let out = vctp(&dir, &["map", "info", "bad.mcap"]);
        let stderr = text(&out.stderr);
        assert!(!stderr.contains("panicked"), "byte {at}: panic:\n{stderr}");
        assert!(
            !out.status.success() && out.status.code().is_some(),
            "byte {at} of {} flipped, but map info accepted it ({})",
            good.len(),
            out.status
        );
        assert!(stderr.contains("bad.mcap"), "byte {at}: {stderr}");
    }
}

#[test]
fn bad_policy_and_vehicle_name_the_problem() {
    let dir = ScratchDir::new(&unique_prefix("cli_badcfg"));
    scenario(&dir, "cross-slope", 0, "cs.mcap");
    run_fails(
        &dir,
        &["plan", "--map", "cs.mcap", "--policy", "Z"],
        &["policy", "`Z`"],
    );
    run_fails(
        &dir,
        &[
            "field", "--map", "cs.mcap", "--policy", "Q", "--json", "f.json",
        ],
        &["policy", "`Q`"],
    );
    std::fs::write(
        dir.join("steep.toml"),
        "pitch_max_deg = 95.0\nroll_max_deg = 15.0\nw_a = 4.0\nw_s = 4.0\nw_u = 0.5\nw_t = 1.0\n",
    )
    .unwrap();
    run_fails(
        &dir,
        &["plan", "--map", "cs.mcap", "--policy", "steep.toml"],
        &["steep.toml", "pitch_max_deg"],
    );

    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../config/vehicle.toml");
    let vehicle = std::fs::read_to_string(&shipped).unwrap();
    assert!(
        vehicle.contains("wheel_radius_m = 0.275"),
        "config/vehicle.toml changed"
    );
    let bad = vehicle.replace("wheel_radius_m = 0.275", "wheel_radius_m = -0.1");
    std::fs::write(dir.join("vehicle.toml"), bad).unwrap();
    let needles = ["vehicle.toml", "wheel_radius_m"];
    run_fails(
        &dir,
        &["plan", "--map", "cs.mcap", "--vehicle", "vehicle.toml"],
        &needles,
    );
    run_fails(
        &dir,
        &[
            "field",
            "--map",
            "cs.mcap",
            "--vehicle",
            "vehicle.toml",
            "--json",
            "f.json",
        ],
        &needles,
    );
    run_fails(
        &dir,
        &["plan", "--map", "cs.mcap", "--vehicle", "nonexistent.toml"],
        &["nonexistent.toml"],
    );
    assert!(!dir.join("f.json").exists());
}

/// Fuzz regression (docs/fuzzing.md): a 66-byte file whose uncompressed chunk is
/// shorter than its first record header. mcap 0.26 underflows on it (a panic with
/// overflow checks, which the debug binary has); the framing pre-pass of the
/// recording reader refuses it first, so the binary fails cleanly.
#[test]
fn fuzzed_short_chunk_recording_is_rejected() {
    let dir = ScratchDir::new(&unique_prefix("cli_fuzzchunk"));
    let mut file = b"\x89MCAP0\r\n\x06".to_vec();
    file.extend_from_slice(&1051u64.to_le_bytes()); // chunk record length
    file.extend_from_slice(&48_378_511_622_144u64.to_le_bytes()); // message_start_time
    file.extend_from_slice(&[0; 16]); // message_end_time, uncompressed_size
    file.extend_from_slice(&[0; 8]); // uncompressed_crc (none), compression ""
    file.extend_from_slice(&4u64.to_le_bytes()); // records length: 4 bytes
    file.extend_from_slice(&[0; 9]); // a 9-byte record header
    assert_eq!(file.len(), 66);
    std::fs::write(dir.join("short-chunk.mcap"), &file).unwrap();
    run_fails(
        &dir,
        &["map", "info", "short-chunk.mcap"],
        &["short-chunk.mcap"],
    );
    run_fails(
        &dir,
        &["plan", "--map", "short-chunk.mcap"],
        &["short-chunk.mcap"],
    );
}

/// Runs `vctp ARGS` in `dir` and returns (exit code, stdout, stderr), asserting it
/// neither panicked nor died by a signal.
fn run_code(dir: &ScratchDir, args: &[&str]) -> (i32, String, String) {
    let out = vctp(dir, args);
    let (stdout, stderr) = (text(&out.stdout), text(&out.stderr));
    assert!(
        !stderr.contains("panicked"),
        "vctp {args:?} panicked:\n{stderr}"
    );
    let code = out
        .status
        .code()
        .unwrap_or_else(|| panic!("vctp {args:?} died by a signal:\n{stderr}"));
    (code, stdout, stderr)
}

#[test]
fn plan_exit_codes_follow_the_outcome_class() {
    let dir = ScratchDir::new(&unique_prefix("cli_exit"));
    scenario(&dir, "hidden-object", 0, "ho.mcap");
    let (code, out, _) = run_code(&dir, &["plan", "--map", "ho.mcap"]);
    assert_eq!(code, 0, "reached: {out}");
    // Start inadmissible (next to the obstruction): 3.
    let (code, out, _) = run_code(&dir, &["plan", "--map", "ho.mcap", "--start", "20,12,0"]);
    assert_eq!(code, 3, "{out}");
    assert!(out.contains("outcome    start_inadmissible"), "{out}");
    // Usage / input errors: 2 (bad numbers, an unknown option, a missing file, a
    // non-positive tolerance, body-cost flags for a method without body cost).
    for args in [
        &["plan", "--map", "ho.mcap", "--start", "1,2"][..],
        &["plan", "--map", "ho.mcap", "--no-such-flag"][..],
        &["plan", "--map", "missing.mcap"][..],
        &["plan", "--map", "ho.mcap", "--goal-tolerance", "0"][..],
        &[
            "plan",
            "--map",
            "ho.mcap",
            "--method",
            "vctp",
            "--body-weight",
            "4",
        ][..],
        &[
            "plan",
            "--map",
            "ho.mcap",
            "--method",
            "body-center",
            "--lateral-priority",
            "0",
        ][..],
    ] {
        let (code, _, err) = run_code(&dir, args);
        assert_eq!(code, 2, "vctp {args:?}: {err}");
        assert!(!err.is_empty(), "vctp {args:?} printed no error");
    }
    // Partial or budget exhausted: 4 (a budget far too small for any plan).
    let (code, out, _) = run_code(
        &dir,
        &["plan", "--map", "ho.mcap", "--time-budget-s", "0.000000001"],
    );
    assert_eq!(code, 4, "{out}");
    assert!(out.contains("outcome    budget_exhausted"), "{out}");
    // The codes are documented in --help, which also lists every method.
    let help = run_ok(&dir, &["plan", "--help"]);
    for needle in [
        "Exit codes",
        "0 reached",
        "2 usage",
        "3 no route",
        "4 incomplete",
        "5 cancelled",
    ] {
        assert!(
            help.contains(needle),
            "--help does not say `{needle}`:\n{help}"
        );
    }
    for m in costd::Method::ALL {
        assert!(
            help.contains(&m.to_string()),
            "--help does not list method {m}:\n{help}"
        );
    }
}

#[test]
fn plan_explains_an_inadmissible_start_and_suggests_the_nearest_admissible_one() {
    let dir = ScratchDir::new(&unique_prefix("cli_why"));
    scenario(&dir, "hidden-object", 0, "ho.mcap");
    let args = [
        "plan", "--map", "ho.mcap", "--start", "20,12,0", "--json", "p.json",
    ];
    let (code, out, _) = run_code(&dir, &args);
    assert_eq!(code, 3, "{out}");
    assert!(out.contains("why        start pair inadmissible:"), "{out}");
    assert!(
        out.contains("clearance"),
        "the obstruction is the reason: {out}"
    );
    assert!(out.contains("nearest    same heading: --start"), "{out}");
    let v = json_file(&dir.join("p.json"));
    assert_eq!(v["outcome"], "start_inadmissible");
    assert_eq!(v["exit_code"], 3);
    let d = &v["start_diagnosis"];
    assert!(
        d["reasons"].as_array().is_some_and(|r| !r.is_empty()),
        "{d}"
    );
    // The suggested start is admissible: planning from it is accepted.
    let near = d["nearest_same_heading"]
        .as_array()
        .expect("a nearby start");
    let (x, y, psi) = (
        num(&near[0], "x"),
        num(&near[1], "y"),
        num(&near[2], "psi").to_degrees(),
    );
    assert!((x - 20.0).hypot(y - 12.0) <= 5.0);
    let s = format!("{x},{y},{psi}");
    let (code, out, _) = run_code(&dir, &["plan", "--map", "ho.mcap", "--start", &s]);
    assert!(!out.contains("start_inadmissible"), "suggested {s}: {out}");
    assert!(code == 0 || code == 4, "suggested {s}: {out}");
    // Outside the map: said in words, nothing suggested far away.
    let (code, out, _) = run_code(&dir, &["plan", "--map", "ho.mcap", "--start", "500,12,0"]);
    assert_eq!(code, 3);
    assert!(out.contains("outside the map"), "{out}");
}

#[test]
fn plan_body_cost_flags_change_the_body_methods_field() {
    let dir = ScratchDir::new(&unique_prefix("cli_body"));
    scenario(&dir, "cross-slope", 0, "cs.mcap");
    let j = |name: &str, extra: &[&str]| {
        let mut args = vec![
            "plan",
            "--map",
            "cs.mcap",
            "--method",
            "body-contacts",
            "--json",
            name,
        ];
        args.extend_from_slice(extra);
        run_ok(&dir, &args);
        let v = json_file(&dir.join(name));
        num(&v["metrics"]["j"], "j")
    };
    let base = j("b1.json", &[]);
    let heavy = j(
        "b16.json",
        &["--body-weight", "16", "--lateral-priority", "4"],
    );
    assert!(
        heavy > base,
        "a 16× body weight must raise J on a slope: {heavy} vs {base}"
    );
}

#[test]
fn plan_goal_tolerance_is_the_fallback_and_is_reported() {
    let dir = ScratchDir::new(&unique_prefix("cli_tol"));
    scenario(&dir, "hidden-object", 0, "ho.mcap");
    // The goal on the obstruction: no exact final connection can exist, so the route
    // ends within the (widened) tolerance and says how far from the goal.
    let args = [
        "plan",
        "--map",
        "ho.mcap",
        "--goal",
        "20,12",
        "--goal-tolerance",
        "3.5",
        "--json",
        "t.json",
    ];
    let (code, out, _) = run_code(&dir, &args);
    let v = json_file(&dir.join("t.json"));
    if v["outcome"] == "reached" {
        assert_eq!(code, 0);
        let gd = num(&v["goal_distance_m"], "goal_distance_m");
        assert!(gd > 0.05 && gd <= 3.5 + 1e-9, "goal distance {gd}: {out}");
        assert!(out.contains("within the goal tolerance"), "{out}");
        let last = v["samples"].as_array().unwrap().last().unwrap().clone();
        let d = (num(&last["x"], "x") - 20.0).hypot(num(&last["y"], "y") - 12.0);
        assert!((d - gd).abs() < 1e-9, "reported {gd}, actual {d}");
    } else {
        assert_ne!(code, 0, "{out}");
    }
}
/// `vctp experiments sim` on one variant and two methods: per-query JSON, the CSV,
/// the report and the PNG figures exist and parse; `--resume` loads finished
/// queries instead of re-running them.
#[test]
fn experiments_sim_writes_results_and_resumes() {
    let dir = ScratchDir::new(&unique_prefix("cli_experiments"));
    let args = [
        "experiments",
        "sim",
        "--variants",
        "1",
        "--methods",
        "baseline,vctp",
        "--budget-s",
        "20",
        "--out",
        "exp",
    ];
    let stdout = run_ok(&dir, &args);
    assert!(stdout.contains("Simulation policy comparisons"), "{stdout}");
    let exp = dir.path().join("exp");
    let report = std::fs::read_to_string(exp.join("report.md")).unwrap();
    assert!(report.contains("| baseline |"), "{report}");
    // The report's fixed content: the declared rule, the graded verdicts, the
    // by-construction, calibration and spread tables, one section per family with its
    // method and comparison tables.
    for fam in [
        "## Rule (declared before the numbers)",
        "## Graded verdicts",
        "## By construction (not counted)",
        "## Calibration (not counted)",
        "## Spread over the maps",
        "## Per-map results",
        "### surface-avoidance (policy A): cost = T̄_known",
        "### cross-slope (policy B): cost = F̄",
        "### contact-placement (policy A): cost = T̄_known",
        "## Endpoints and checks",
    ] {
        assert!(report.contains(fam), "no `{fam}`:\n{report}");
    }
    let table = "| Method | n | Goal % | L (m) | Cost | Q_Θ | C_S / C_Z |";
    assert_eq!(report.matches(table).count(), 3, "{report}");
    let comparison = "| method vs comparator | improved / tied / worsened | identical paths |";
    assert_eq!(report.matches(comparison).count(), 3, "{report}");
    assert_eq!(
        report.matches("\n| vctp vs baseline | 1 / ").count(),
        3,
        "{report}"
    );
    let grade = |id: &str| {
        report
            .lines()
            .find(|l| l.starts_with(&format!("| {id} |")))
            .and_then(|l| l.split("**").nth(1))
            .map(str::to_string)
    };
    // Variant 0 crosses the strip: VCTP's reduction vs Baseline there (≈ −48 %) is
    // outside the ±35 % band of the paper's −28.3 %; claims against a method left out
    // are not graded at all.
    assert_eq!(grade("SA1").as_deref(), Some("direction only"), "{report}");
    assert_eq!(grade("SA2"), None, "{report}");
    assert_eq!(grade("CS1"), None, "{report}");
    // One JSON per query (3 families × 2 methods, and the grass calibration check's
    // joint-bank Center-surface query), each with its row and route.
    let mut jsons: Vec<_> = std::fs::read_dir(exp.join("queries"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    jsons.sort();
    assert_eq!(jsons.len(), 7, "{jsons:?}");
    for p in &jsons {
        let v: Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        assert!(v["row"]["id"].is_string(), "{}", p.display());
        assert!(v["row"]["length_m"].is_number());
        assert!(v["route"].is_array());
    }
    // The CSV: a header and seven rows with the same number of fields.
    let csv = std::fs::read_to_string(exp.join("results.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 8, "{csv}");
    let cols = lines[0].split(',').count();
    assert!(lines[0].split(',').any(|c| c == "t_known"), "{}", lines[0]);
    for l in &lines[1..] {
        assert_eq!(l.split(',').count(), cols, "{l}");
    }
    for fam in ["surface-avoidance", "cross-slope", "contact-placement"] {
        let png = std::fs::read(exp.join(format!("fig-{fam}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{fam}");
        assert!(png.len() > 10_000, "{fam}: {} bytes", png.len());
    }
    // Resume: mark one stored row; a resumed run must load it, not recompute it.
    let marked = &jsons[0];
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(marked).unwrap()).unwrap();
    v["row"]["plan_ms"] = Value::from(-1.0);
    std::fs::write(marked, v.to_string()).unwrap();
    let mut resumed = args.to_vec();
    resumed.push("--resume");
    let stdout = run_ok(&dir, &resumed);
    assert!(stdout.contains("7 loaded by --resume"), "{stdout}");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(marked).unwrap()).unwrap();
    assert_eq!(v["row"]["plan_ms"], -1.0);
    let csv = std::fs::read_to_string(exp.join("results.csv")).unwrap();
    assert!(csv.contains(",-1.0") || csv.contains(",-1,"), "{csv}");
    // Bad arguments fail cleanly, naming the flag.
    run_fails(
        &dir,
        &["experiments", "sim", "--variants", "0", "--out", "x"],
        &["--variants"],
    );
    // `vctp plan --png` draws one route the same way.
    run_ok(&dir, &["scenario", "cross-slope", "--out", "cs.mcap"]);
    run_ok(&dir, &["plan", "--map", "cs.mcap", "--png", "cs.png"]);
    let png = std::fs::read(dir.path().join("cs.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

/// `vctp bench plan` plans on plannerd's compact field by default and on costd's whole
/// field with `--view full`: the same plan (expansions, length) and the same bank
/// outcomes either way, with the repair distribution in the JSON.
#[test]
fn bench_plan_gives_the_same_plan_on_both_field_views() {
    let dir = ScratchDir::new(&unique_prefix("cli_bench_plan"));
    let mut reports = Vec::new();
    for view in ["compact", "full"] {
        let args = [
            "bench", "plan", "--reps", "1", "--blocks", "3", "--view", view, "--json",
        ];
        let v: Value = serde_json::from_str(run_ok(&dir, &args).trim()).unwrap();
        assert_eq!(v["bench"], "plan");
        assert_eq!(v["field_view"], view);
        assert_eq!(v["outcome"], "reached");
        let d = &v["repair_distribution"];
        assert!(d["n"].as_u64().unwrap() >= 1, "{d}");
        for key in ["p50_ms", "p90_ms", "p99_ms", "max_ms"] {
            assert!(d[key].as_f64().unwrap() > 0.0, "{key}: {d}");
        }
        reports.push(v);
    }
    for key in ["grid_expansions", "lattice_expansions", "length_m"] {
        assert_eq!(reports[0][key], reports[1][key], "{key}");
    }
    for key in [
        "n",
        "reached",
        "outcomes",
        "rejoined",
        "p50_grid_expansions",
    ] {
        assert_eq!(
            reports[0]["repair_distribution"][key], reports[1]["repair_distribution"][key],
            "{key}"
        );
    }
}
