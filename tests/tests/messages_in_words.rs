//! Messages in words (issue 21 item 7): what `vctp` prints to a user — summaries,
//! diagnoses, errors — never shows Rust's Debug forms (`Some(…)`, `None`, `Ok(…)`,
//! `Err(…)`, `Struct { field: … }`) nor a comparison whose two numbers print
//! equal ("0.08 m beyond 0.08 m"). The corpus covers each command's success and
//! failure paths that a user meets: plans that reach, fail at the start, fail at
//! the goal or are cut off; map info; the import commands' refusals; bad flags.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use vctp_tests::{unique_prefix, ScratchDir};

/// The Debug forms and equal-number comparisons in `text`, one line each.
fn debug_forms(text: &str) -> Vec<String> {
    let mut bad = Vec::new();
    for line in text.lines() {
        let debug = ["Some(", "None", "Ok(", "Err(", " { ", "\\\""]
            .iter()
            .any(|p| line.contains(p))
            // JSON lines are data, not prose; braces in them are the format's.
            && !line.trim_start().starts_with('{');
        if debug || equal_comparison(line) {
            bad.push(line.to_string());
        }
    }
    bad
}

/// "X beyond Y" / "X exceeds Y" where X and Y print the same number.
fn equal_comparison(line: &str) -> bool {
    for word in [" beyond ", " exceeds ", " above "] {
        if let Some((left, right)) = line.split_once(word) {
            let last_num = |s: &str| -> Option<String> {
                s.split(|c: char| !(c.is_ascii_digit() || c == '.'))
                    .rfind(|t| t.chars().any(|c| c.is_ascii_digit()))
                    .map(str::to_string)
            };
            let first_num = |s: &str| -> Option<String> {
                s.split(|c: char| !(c.is_ascii_digit() || c == '.'))
                    .find(|t| t.chars().any(|c| c.is_ascii_digit()))
                    .map(str::to_string)
            };
            if let (Some(a), Some(b)) = (last_num(left), first_num(right)) {
                if a == b {
                    return true;
                }
            }
        }
    }
    false
}

#[test]
fn the_checker_finds_debug_forms_and_equal_comparisons() {
    assert_eq!(debug_forms("frame Some(\"map\")").len(), 1);
    assert_eq!(debug_forms("residual 0.08 m beyond ρ_max 0.08 m").len(), 1);
    assert!(debug_forms("residual 0.081 m beyond ρ_max 0.080 m").is_empty());
    assert!(debug_forms("{\"outcome\": null}").is_empty());
}

#[test]
fn user_facing_output_is_in_words() {
    let dir = ScratchDir::new(&unique_prefix("messages"));
    let mut corpus: Vec<(String, String)> = Vec::new();
    let mut run = |args: &[&str]| {
        let o = dir.vctp(args);
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr)
        );
        corpus.push((args.join(" "), text));
    };
    run(&["scenario", "hidden-object", "--out", "h.mcap"]);
    run(&[
        "scenario",
        "cross-slope",
        "--variant",
        "3",
        "--out",
        "c.mcap",
    ]);
    run(&["scenario", "rough", "--size-m", "20", "--out", "r.mcap"]);
    run(&["map", "info", "h.mcap"]);
    run(&["map", "info", "r.mcap"]);
    // Reaches; start off the map; goal off the map; a start on an obstacle; a
    // goal walled in by the map edge.
    run(&["plan", "--map", "c.mcap"]);
    run(&[
        "plan", "--map", "r.mcap", "--start", "2,2,45", "--goal", "18,18",
    ]);
    run(&[
        "plan", "--map", "c.mcap", "--start", "-50,12,0", "--goal", "35,12",
    ]);
    run(&[
        "plan", "--map", "c.mcap", "--start", "5,12,0", "--goal", "90,12",
    ]);
    run(&[
        "plan",
        "--map",
        "c.mcap",
        "--start",
        "0.3,0.3,0",
        "--goal",
        "35,12",
    ]);
    run(&["plan", "--map", "h.mcap", "--json", "p.json"]);
    run(&[
        "plan", "--map", "c.mcap", "--policy", "F", "--start", "5,12,90", "--goal", "5,20",
    ]);
    run(&["field", "--map", "c.mcap", "--check-selective"]);
    run(&["catalogue"]);
    // Refusals.
    run(&[
        "plan",
        "--map",
        "missing.mcap",
        "--start",
        "0,0,0",
        "--goal",
        "1,1",
    ]);
    run(&["map", "info", "missing.mcap"]);
    run(&["map", "from-las", "missing.las", "--out", "x.mcap"]);
    run(&["map", "from-dem", "missing.asc", "--out", "x.mcap"]);
    run(&["map", "from-bag", "missing", "--out", "x.mcap"]);
    run(&[
        "plan", "--map", "c.mcap", "--start", "nan,0,0", "--goal", "1,1",
    ]);
    run(&["scenario", "nonesuch", "--out", "x.mcap"]);
    let mut found = Vec::new();
    for (cmd, text) in &corpus {
        for line in debug_forms(text) {
            found.push(format!("vctp {cmd}: {line}"));
        }
    }
    for (cmd, text) in &corpus {
        println!(
            "vctp {cmd}\n  {}",
            text.lines().take(3).collect::<Vec<_>>().join("\n  ")
        );
    }
    println!("{} commands checked", corpus.len());
    assert!(
        found.is_empty(),
        "Debug forms in user output:\n{}",
        found.join("\n")
    );
}

#[test]
fn a_spent_budget_names_the_flag_that_raises_it() {
    let dir = ScratchDir::new(&unique_prefix("budget"));
    assert!(dir
        .vctp(&["scenario", "rough", "--size-m", "20", "--out", "r.mcap"])
        .status
        .success());
    let plan = |extra: &[&str]| {
        let mut args = vec![
            "plan", "--map", "r.mcap", "--start", "2,2,45", "--goal", "18,18",
        ];
        args.extend_from_slice(extra);
        let o = dir.vctp(&args);
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
        )
    };
    let (code, text) = plan(&["--max-expansions", "20"]);
    assert_eq!(code, Some(4), "{text}");
    assert!(
        text.contains("outcome    budget_exhausted")
            && text.contains("spent all 20 lattice expansions (--max-expansions)"),
        "{text}"
    );
    // The default budget reaches the goal.
    let (code, text) = plan(&[]);
    assert_eq!(code, Some(0), "{text}");
    let help = String::from_utf8_lossy(&dir.vctp(&["plan", "--help"]).stdout).into_owned();
    assert!(
        help.contains("--max-expansions") && help.contains("[default: 750000]"),
        "{help}"
    );
}
