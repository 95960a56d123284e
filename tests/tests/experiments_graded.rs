//! The joint, updates and width studies are graded like `sim` (issue 23), at reduced
//! size (one variant): each report has the graded-verdict table with one row per
//! declared claim, a tally that matches the rows, and no sign-only verdict lines; the
//! updates claim "66.1 % fewer cells" is graded against the paper's number; the width
//! study names its by-construction identity (the pitch limit never binds).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use vctp_tests::{unique_prefix, ScratchDir};

/// The grade of claim `id` in a report's verdict table.
fn grade_of<'a>(report: &'a str, id: &str) -> &'a str {
    let line = report
        .lines()
        .find(|l| l.starts_with(&format!("| {id} | ")))
        .unwrap_or_else(|| panic!("no row {id}:\n{report}"));
    let grade = line
        .split(" | **")
        .nth(1)
        .and_then(|s| s.split("** |").next())
        .unwrap_or_else(|| panic!("no grade in {line}"));
    grade
}

/// Runs one study on one variant without figures and returns its report, checking
/// the tally line against the verdict rows `ids`.
fn graded_report(dir: &ScratchDir, study: &str, ids: &[&str]) -> String {
    let out_dir = format!("exp-{study}");
    let args = [
        "experiments",
        study,
        "--variants",
        "1",
        "--no-figures",
        "--out",
        out_dir.as_str(),
    ];
    let out = dir.vctp(&args);
    assert!(
        out.status.success(),
        "{study}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report = std::fs::read_to_string(dir.path().join(&out_dir).join("report.md")).unwrap();
    assert!(report.contains("## Graded verdicts"), "{report}");
    assert!(
        !report.contains("— holds:") && !report.contains("— does not hold:"),
        "{study}: sign-only verdict lines remain:\n{report}"
    );
    let grades: Vec<&str> = ids.iter().map(|id| grade_of(&report, id)).collect();
    let count = |g: &str| grades.iter().filter(|x| **x == g).count();
    let tally = format!(
        "{} reproduced, {} direction only, {} not reproduced (of {})",
        count("reproduced"),
        count("direction only"),
        count("not reproduced"),
        ids.len()
    );
    assert!(report.contains(&tally), "{study}: no `{tally}`:\n{report}");
    report
}

#[test]
fn joint_updates_and_width_are_graded() {
    let dir = ScratchDir::new(&unique_prefix("exp_graded"));

    let joint: Vec<String> = (1..=13).map(|k| format!("J{k}")).collect();
    let ids: Vec<&str> = joint.iter().map(String::as_str).collect();
    let report = graded_report(&dir, "joint", &ids);
    // Every query reaches its goal; the grass row is a calibration row, not a claim.
    assert_eq!(grade_of(&report, "J1"), "reproduced");
    assert!(report.contains("## Calibration (not counted)"), "{report}");
    assert!(report.contains("this row: Center surface, w_s 4, 6°/6°"));

    let updates: Vec<String> = (1..=10).map(|k| format!("U{k}")).collect();
    let ids: Vec<&str> = updates.iter().map(String::as_str).collect();
    let report = graded_report(&dir, "updates", &ids);
    // Bit-identical selective updates; the reduction is graded against the paper's
    // −66.1 % on cells (the band is printed), not "any reduction".
    assert_eq!(grade_of(&report, "U1"), "reproduced");
    let u2 = report.lines().find(|l| l.starts_with("| U2 | ")).unwrap();
    assert!(u2.contains("| −66.1 % (33.9 vs 100) |"), "{u2}");
    assert!(u2.contains("±35 % of the paper's"), "{u2}");
    assert!(report.contains("| recomputed cells (%) | recomputed pairs (%) |"));

    let report = graded_report(&dir, "width", &["W1", "W2", "W3"]);
    assert_eq!(grade_of(&report, "W1"), "reproduced");
    // The scene's start is on open ground: the 3.0 m body is never rejected.
    assert_eq!(grade_of(&report, "W3"), "not reproduced");
    assert!(
        report.contains("## By construction (not counted)"),
        "{report}"
    );
    assert!(report.contains("the pitch limit does not decide reachability"));
}
