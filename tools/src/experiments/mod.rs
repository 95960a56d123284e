//! `vctp experiments <study> --out DIR`: the paper's simulation studies (Sec. III-E,
//! IV) run as batches of planning queries, with our numbers beside the paper's, a
//! graded verdict per claim, CSV/JSON per query, `DIR/report.md` and figures.
//!
//! Studies: `sim` (Table "Simulation policy comparisons"), `joint` (216-query
//! joint-policy bank), `body` (648-query body-aware comparison), `updates`
//! (selective vs full over every hidden-object increment, and the controlled
//! reveal), `width` (vehicle widths × pitch limits before/after the reveal).
//! One file per study; `grade` (the bands), `claims` / `declared` (the paper's claims
//! of `sim` / of the other studies), `spread`, `runner` (parallel, resumable
//! execution), `query` (one plan), `report` (aggregation and tables) and `maps` are
//! shared.

mod body;
mod claims;
mod declared;
mod figures;
mod grade;
mod joint;
mod maps;
mod paper;
mod query;
mod report;
mod runner;
mod sensitivity;
mod sim;
mod spread;
mod updates;
mod width;

use anyhow::{Context, Result};
use clap::{Args as ClapArgs, ValueEnum};
use costd::Method;
use runner::RunOptions;
use std::path::PathBuf;
use std::time::Instant;

/// A study of `vctp experiments`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Study {
    /// Simulation policy comparisons: three families × variants × methods.
    Sim,
    /// Joint-policy bank: surface weights × allowances × three methods.
    Joint,
    /// Body-aware comparison: VCTP attitude weights vs body-cost settings.
    Body,
    /// Selective vs full updates over the hidden-object increments; controlled reveal.
    Updates,
    /// Vehicle widths × pitch limits before/after the hidden-object reveal.
    Width,
    /// One-at-a-time sweeps of the inputs that decide each `sim` finding.
    Sensitivity,
}

/// Arguments of `vctp experiments`.
#[derive(ClapArgs)]
pub struct Args {
    /// The study to run.
    pub study: Study,
    /// Output directory (created): queries/*.json, results.csv, report.md, figures.
    #[arg(long)]
    pub out: PathBuf,
    /// Variants per family (1..=8; the paper uses all 8).
    #[arg(long, default_value_t = 8)]
    pub variants: u32,
    /// Worker threads (0: one per core).
    #[arg(long, default_value_t = 0)]
    pub jobs: usize,
    /// Skip queries whose JSON result already exists in DIR.
    #[arg(long)]
    pub resume: bool,
    /// Restrict the methods (comma-separated Table I names; `sim` only).
    #[arg(long, value_delimiter = ',')]
    pub methods: Option<Vec<Method>>,
    /// Wall-time budget per plan, s (default: the paper's, 45 s for `sim`, 15 s
    /// for the other studies).
    #[arg(long)]
    pub budget_s: Option<f64>,
    /// Do not draw figures.
    #[arg(long)]
    pub no_figures: bool,
    /// Restrict the sweeps (comma-separated: strip-cost, road-edge, slope, w-a, roll,
    /// pitch, w-s, strip-reach, bank-w-s, grass-cost, bank-angle; `sensitivity` only).
    #[arg(long, value_delimiter = ',')]
    pub sweeps: Option<Vec<String>>,
}

/// Runs `vctp experiments`.
pub fn run(args: Args) -> Result<()> {
    if !(1..=terrain::scenario::VARIANTS).contains(&args.variants) {
        anyhow::bail!(
            "--variants must be 1..={}, got {}",
            terrain::scenario::VARIANTS,
            args.variants
        );
    }
    if let Some(b) = args.budget_s {
        if !(b.is_finite() && b > 0.0) {
            anyhow::bail!("--budget-s must be > 0, got {b}");
        }
    }
    let opts = RunOptions {
        out: args.out.clone(),
        jobs: args.jobs,
        resume: args.resume,
    };
    opts.prepare()?;
    let t0 = Instant::now();
    let report = match args.study {
        Study::Sim => sim::run(&args, &opts)?,
        Study::Joint => joint::run(&args, &opts)?,
        Study::Body => body::run(&args, &opts)?,
        Study::Updates => updates::run(&args, &opts)?,
        Study::Width => width::run(&args, &opts)?,
        Study::Sensitivity => sensitivity::run(&args, &opts)?,
    };
    let secs = t0.elapsed().as_secs_f64();
    let rule = match args.study {
        Study::Sim | Study::Sensitivity => {
            "Grades: see \"Rule\" above (declared in `tools/src/experiments/grade.rs`)."
        }
        _ => GRADED_RULE,
    };
    let text = format!(
        "{report}\n{}\n\n---\nWall time of this run: {secs:.1} s ({} worker threads{}).\n",
        rule,
        if args.jobs == 0 {
            rayon::current_num_threads()
        } else {
            args.jobs
        },
        if args.resume {
            ", resumed: rows loaded from earlier runs are not re-timed"
        } else {
            ""
        }
    );
    let path = args.out.join("report.md");
    runner::write_text(&path, &text).context("writing the report")?;
    println!("{text}");
    eprintln!("wrote {}", path.display());
    Ok(())
}

/// Where the grades of the joint, body, updates and width studies are declared
/// (printed under their reports).
const GRADED_RULE: &str = "Grades: see \"Graded verdicts\" above (bands declared in `tools/src/experiments/grade.rs`, the paper's numbers and the claims in `declared.rs`).";

/// The per-plan budget of a study.
fn budget(args: &Args, default_s: f64) -> std::time::Duration {
    std::time::Duration::from_secs_f64(args.budget_s.unwrap_or(default_s))
}
