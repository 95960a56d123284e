//! `vctp experiments sensitivity` on a tiny sweep (one variant, two sweeps): the
//! report names the flip points and grades every swept value, one figure per
//! finding, one CSV row per query; an unknown sweep name fails naming the flag.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use vctp_tests::{unique_prefix, ScratchDir};

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn sensitivity_tiny_sweep_reports_flips_and_figures() {
    let dir = ScratchDir::new(&unique_prefix("exp_sensitivity"));
    let args = [
        "experiments",
        "sensitivity",
        "--variants",
        "1",
        "--sweeps",
        "strip-cost,w-a,bank-angle",
        "--out",
        "sens",
    ];
    let out = dir.vctp(&args);
    assert!(
        out.status.success(),
        "{}\n{}",
        text(&out.stdout),
        text(&out.stderr)
    );
    let sens = dir.path().join("sens");
    let report = std::fs::read_to_string(sens.join("report.md")).unwrap();
    for want in [
        "# Sensitivity of the simulation findings",
        "## Rule",
        "## Flip points",
        "| finding | input | nominal | flips (grade or sign change, or an effect appearing) |",
        "| CP1 | compacted strip cost c | 0.012 |",
        "| CP2 | compacted strip cost c | 0.012 |",
        "| CS1 | attitude weight w_a | 4.000 |",
        "| CS5 | attitude weight w_a | 4.000 |",
        "| compacted strip cost c | value | grade | detail |",
        "| attitude weight w_a | value | grade | detail |",
        "![CP1](fig-sensitivity-CP1.png)",
        "![CS1](fig-sensitivity-CS1.png)",
    ] {
        assert!(report.contains(want), "no `{want}`:\n{report}");
    }
    // Every swept value has a row; the strip costs are the ones the catalogue gives.
    for c in [
        "0.000", "0.012", "0.030", "0.045", "0.060", "0.075", "0.090", "0.120",
    ] {
        assert!(
            report.contains(&format!("\n| {c} | ")),
            "no c = {c}:\n{report}"
        );
    }
    // Cross-slope, variant 0: at w_a = 1 VCTP keeps the direct line (no effect, not
    // reproduced); at the nominal w_a = 4 it bends away (F̄ falls on the one map:
    // −45 % with the shortcuts, outside the band, so "direction only" on this one
    // map), and the flip from no effect lies between two swept w_a below 4.
    assert!(
        report.contains("\n| 1.000 | 0.00 | not reproduced | 0 improve; "),
        "{report}"
    );
    assert!(
        report.contains("\n| 4.000 | -4") && report.contains(" | 1 improve; 0.333 vs 0.610"),
        "{report}"
    );
    assert!(
        report.contains(
            "CS1 | attitude weight w_a | 4.000 | between 3.000 and 4.000: not reproduced (0.00) → "
        ),
        "{report}"
    );
    // The joint bank, variant 0: at the seeded bank angles both methods drive the
    // straight 24 m grass run (no effect, not reproduced); at a quarter of them both
    // leave the grass for the flattened shoulder alike (the same longer route).
    assert!(
        report.contains(
            "| J2 | shoulder bank angle (× the seeded 4–9°) | 1.000 | none: not reproduced"
        ),
        "{report}"
    );
    assert!(
        report.contains("\n| 1.000 | 0.00 | not reproduced | 0 improve; 0.083 vs 0.083 |"),
        "{report}"
    );
    assert!(
        report.contains("\n| 0.250 | 0.00 | not reproduced | 24.66 vs 24.66 m |"),
        "{report}"
    );
    // The body study's contacts-vs-center pair follows the same sweeps: at a quarter
    // of the bank angles the center-sampling control leaves the grass for the
    // flattened shoulder while contacts keep the straight run (variant 0).
    assert!(
        report.contains(
            "| B10 | shoulder bank angle (× the seeded 4–9°) | 1.000 | between 0.250 and 0.500: "
        ),
        "{report}"
    );
    assert!(
        report.contains("| B11 | shoulder bank angle (× the seeded 4–9°) | 1.000 |"),
        "{report}"
    );
    // Surface avoidance was not swept.
    assert!(!report.contains("## SA1"), "{report}");
    for id in ["CP1", "CP2", "CS1", "CS5", "J2", "J5", "B10", "B11"] {
        let png = std::fs::read(sens.join(format!("fig-sensitivity-{id}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{id}");
    }
    // 8 strip costs × 2 methods + 7 weights × 2 methods + 6 bank angles × 4
    // methods (VCTP, Center surface, body cost with contacts and center), one
    // variant: 54 rows.
    let csv = std::fs::read_to_string(sens.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 55, "{csv}");
    // An unknown sweep fails cleanly, naming the flag.
    let bad = dir.vctp(&[
        "experiments",
        "sensitivity",
        "--sweeps",
        "nope",
        "--out",
        "x",
    ]);
    assert!(!bad.status.success());
    assert!(
        text(&bad.stderr).contains("--sweeps"),
        "{}",
        text(&bad.stderr)
    );
}
