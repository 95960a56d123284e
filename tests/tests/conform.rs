//! `vctp conform costd|plannerd -- COMMAND`: the project's own costd passes every check; a
//! candidate computing another method fails the field check, one that never
//! publishes fails `connect` (the rest not run), one that does not come back after
//! kill -9 fails `restart`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use std::time::Duration;
use vctp_tests::{bin, unique_prefix, ProcBuilder, ScratchDir, Watchdog};

/// `vctp conform STAGE --json [extra…] -- command…`: (exit code, report).
fn conform_stage(stage: &str, extra: &[&str], command: &[&str]) -> (Option<i32>, Value) {
    let mut p = ProcBuilder::new("vctp conform", bin("vctp"))
        .args(["conform", stage, "--json"])
        .args(extra.iter().copied())
        .arg("--")
        .args(command.iter().copied())
        .spawn();
    let code = p
        .wait_timeout(Duration::from_secs(120))
        .expect("exits")
        .code();
    let out = p.all_lines(Duration::from_secs(2)).join("\n");
    let v: Value = serde_json::from_str(&out)
        .unwrap_or_else(|e| panic!("{e}: {out}\nstderr: {}", p.stderr_text()));
    (code, v)
}

fn conform(extra: &[&str], command: &[&str]) -> (Option<i32>, Value) {
    conform_stage("costd", extra, command)
}

fn verdict<'a>(v: &'a Value, id: &str) -> &'a Value {
    let c = v["checks"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["id"] == id)
        .unwrap_or_else(|| panic!("no check {id}: {v}"));
    &c["passed"]
}

#[test]
fn the_reference_costd_conforms() {
    let _wd = Watchdog::new("conform costd", Duration::from_secs(150));
    let costd = bin("costd").display().to_string();
    let (code, v) = conform(&[], &[&costd, "--policy", "A", "--method", "vctp"]);
    assert_eq!(code, Some(0), "{v}");
    assert_eq!(v["passed"], true);
    assert_eq!(v["checks"].as_array().unwrap().len(), 8, "{v}");
}

#[test]
fn broken_candidates_fail_the_checks_they_break() {
    let _wd = Watchdog::new("conform broken", Duration::from_secs(240));
    let costd = bin("costd").display().to_string();
    // Another cost method: the protocol holds, the field does not.
    let (code, v) = conform(&[], &[&costd, "--policy", "A", "--method", "baseline"]);
    assert_eq!(code, Some(1), "{v}");
    for ok in ["connect", "seq", "complete", "snapshot", "restart"] {
        assert_eq!(verdict(&v, ok), true, "{ok}: {v}");
    }
    assert_eq!(verdict(&v, "field"), false, "{v}");
    // Publishes nothing: `connect` fails, nothing else runs.
    let (code, v) = conform(&["--timeout-s", "3"], &["sh", "-c", "sleep 30"]);
    assert_eq!(code, Some(1), "{v}");
    assert_eq!(verdict(&v, "connect"), false, "{v}");
    assert!(verdict(&v, "field").is_null(), "{v}");
    // Does not come back after kill -9 (its second start exits at once).
    let dir = ScratchDir::new(&unique_prefix("conform"));
    let mark = dir.join("started");
    let script = format!(
        "if [ -e '{m}' ]; then exit 0; fi; touch '{m}'; exec \"$0\" --policy A --method vctp \"$@\"",
        m = mark.display()
    );
    let (code, v) = conform(&["--timeout-s", "5"], &["sh", "-c", &script, &costd]);
    assert_eq!(code, Some(1), "{v}");
    assert_eq!(verdict(&v, "field"), true, "{v}");
    assert_eq!(verdict(&v, "restart"), false, "{v}");
}

/// `vctp conform plannerd -- COMMAND`: the project's plannerd passes every check;
/// one that answers but never with a route fails `answer`.
#[test]
fn the_reference_plannerd_conforms_and_a_silent_one_does_not() {
    let _wd = Watchdog::new("conform plannerd", Duration::from_secs(240));
    let plannerd = bin("plannerd").display().to_string();
    let run = |extra: &[&str], command: &[&str]| conform_stage("plannerd", extra, command);
    let (code, v) = run(&[], &[&plannerd, "--policy", "A"]);
    assert_eq!(code, Some(0), "{v}");
    assert_eq!(v["checks"].as_array().unwrap().len(), 8, "{v}");
    // A plannerd with a lattice budget of one expansion answers, but never with a
    // route: `answer` and `valid` fail, the stream rules still hold.
    let (code, v) = run(
        &["--timeout-s", "8"],
        &[&plannerd, "--policy", "A", "--max-expansions", "1"],
    );
    assert_eq!(code, Some(1), "{v}");
    assert_eq!(verdict(&v, "connect"), true, "{v}");
    assert_eq!(verdict(&v, "seq"), true, "{v}");
    assert_eq!(verdict(&v, "answer"), false, "{v}");
}

/// The reference foreign plannerd (tests/python/ref_plannerd.py: grid A* written
/// from docs/ipc.md) passes `vctp conform plannerd`: the contract is enough to
/// replace the planning stage. The same script's routes, run through `vctp run
/// --stage plannerd=…`, reach the hidden object's goal. Broken on purpose it fails
/// exactly the rule it breaks: failure flags on reached routes the header check, a
/// goal for another map taken the other-map check.
#[test]
fn the_python_reference_plannerd_conforms() {
    let _wd = Watchdog::new("conform python plannerd", Duration::from_secs(240));
    let python = vctp_tests::python_env::python().display().to_string();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/python/ref_plannerd.py");
    let (code, v) = conform_stage("plannerd", &[], &[&python, script]);
    assert_eq!(code, Some(0), "{v}");
    assert_eq!(v["passed"], true, "{v}");
    // Failure-explanation flags on a reached route break §4.5: `header` fails, the
    // route itself still answers and is valid.
    let (code, v) = conform_stage("plannerd", &[], &[&python, script, "--break", "flags"]);
    assert_eq!(code, Some(1), "{v}");
    assert_eq!(verdict(&v, "header"), false, "{v}");
    assert_eq!(verdict(&v, "answer"), true, "{v}");
    assert_eq!(verdict(&v, "valid"), true, "{v}");
    assert_eq!(verdict(&v, "other-map"), true, "{v}");
    // Taking a goal that names another map breaks §4.7: only `other-map` fails.
    let (code, v) = conform_stage("plannerd", &[], &[&python, script, "--break", "map-id"]);
    assert_eq!(code, Some(1), "{v}");
    assert_eq!(verdict(&v, "other-map"), false, "{v}");
    for ok in [
        "connect", "answer", "seq", "header", "final", "valid", "restart",
    ] {
        assert_eq!(verdict(&v, ok), true, "{ok}: {v}");
    }
}

/// The reference foreign costd (tests/python/ref_costd.py: a numpy cost model of its
/// own, written from docs/ipc.md) keeps every rule of the protocol (`--no-field`:
/// its field is its own); broken on purpose it fails exactly the rule it breaks.
#[test]
fn the_python_reference_costd_conforms_and_its_broken_variants_do_not() {
    let _wd = Watchdog::new("conform python costd", Duration::from_secs(400));
    let python = vctp_tests::python_env::python().display().to_string();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/python/ref_costd.py");
    let (code, v) = conform(&["--no-field"], &[&python, script]);
    assert_eq!(code, Some(0), "{v}");
    assert_eq!(v["checks"].as_array().unwrap().len(), 7, "{v}");
    // Each broken variant: the check it breaks fails, the others that can run pass.
    for (broken, fails, passes) in [
        ("layout", "connect", &[][..]),
        (
            "seq",
            "seq",
            &["connect", "complete", "snapshot", "restart"][..],
        ),
        (
            "resync",
            "restart",
            &["connect", "seq", "complete", "snapshot"][..],
        ),
    ] {
        let (code, v) = conform(
            &["--no-field", "--timeout-s", "8"],
            &[&python, script, "--break", broken],
        );
        assert_eq!(code, Some(1), "{broken}: {v}");
        assert_eq!(verdict(&v, fails), false, "{broken}: {v}");
        for ok in passes {
            assert_eq!(verdict(&v, ok), true, "{broken}, {ok}: {v}");
        }
    }
}
