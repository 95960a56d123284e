//! `vctp field`: compile the eight-heading query field of a recording's final map
//! (`--json OUT.json`), or check selective updates against full rebuilds increment
//! by increment (`--check-selective`).

use crate::common::{replay, ReplayError};
use crate::CommandError;
use clap::Args as ClapArgs;
use costd::{BodyCostParams, Compiler, CompilerParams, CostError, Method, QueryField};
use serde::Serialize;
use stage::{ConfigArgs, Configs};
use std::convert::Infallible;
use std::io::Write;
use std::path::{Path, PathBuf};
use terrain::recording::{read_recording, Recording};
use terrain::{Heading, TerrainMap};

/// Why one increment of `--check-selective` could not be checked.
#[derive(Debug, thiserror::Error)]
pub enum SelectiveStepError {
    /// Compiling or updating the field failed.
    #[error(transparent)]
    Cost(#[from] CostError),
    /// A bug: the selective field is missing after the first increment.
    #[error("internal: no field after the first increment")]
    NoField,
}

/// Why [`check_selective`] failed.
#[derive(Debug, thiserror::Error)]
pub enum SelectiveError {
    /// The replay (or one increment's check) failed.
    #[error(transparent)]
    Replay(#[from] ReplayError<SelectiveStepError>),
    /// The final full rebuild failed.
    #[error(transparent)]
    Cost(#[from] CostError),
}

/// Why [`write_json`] failed.
#[derive(Debug, thiserror::Error)]
pub enum WriteJsonError {
    /// Creating or writing the file.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// Serialising the field.
    #[error(transparent)]
    Json(#[from] serde_json::Error),
}

/// Arguments of `vctp field`.
#[derive(ClapArgs)]
pub struct Args {
    /// The MCAP recording of map increments.
    #[arg(long)]
    pub map: PathBuf,
    /// `--policy`, `--vehicle` and `--surfaces`.
    #[command(flatten)]
    pub config: ConfigArgs,
    /// Method (Table I): baseline, no-surface, slope-magnitude, heading-average,
    /// center-cell, center-surface, body-center, body-contacts, vctp.
    #[arg(long, default_value = "vctp")]
    pub method: Method,
    /// Body-cost weight (body-cost methods only).
    #[arg(long, default_value_t = 1.0, value_parser = ipc_types::bounds::bounded_f64(0.0, 1e6, ""))]
    pub body_weight: f64,
    /// Body-cost lateral priority (body-cost methods only).
    #[arg(long, default_value_t = 1.0, value_parser = ipc_types::bounds::bounded_f64(0.0, 1e6, ""))]
    pub lateral_priority: f64,
    /// Write the final field as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Replay increment by increment and compare selective updates with full
    /// rebuilds; exits non-zero if any differ.
    #[arg(long)]
    pub check_selective: bool,
}

/// Runs `vctp field`.
pub fn run(args: Args) -> Result<(), CommandError> {
    if args.json.is_none() && !args.check_selective {
        return Err(CommandError::NothingToDo);
    }
    if let Some(out) = &args.json {
        let mut inputs = vec![args.map.as_path()];
        inputs.extend(args.config.input_paths());
        crate::common::refuse_overwriting_inputs("--json", out, &inputs)?;
    }
    let Configs {
        policy,
        vehicle,
        catalogue,
    } = args.config.load()?;
    let rec = read_recording(&args.map)?; // the error names the file

    let first = rec
        .increments
        .first()
        .ok_or_else(|| CommandError::Empty(args.map.clone()))?;
    let params = CompilerParams {
        body: BodyCostParams {
            weight: args.body_weight,
            lateral_priority: args.lateral_priority,
            ..BodyCostParams::default()
        },
        ..CompilerParams::default()
    };
    let mut compiler = Compiler::with_params(
        &vehicle,
        &policy,
        args.method,
        &catalogue,
        first.header.resolution_m,
        params,
    )?;
    let (map, field) = if args.check_selective {
        let (map, field, report) = check_selective(&mut compiler, &rec, &args.map)?;
        println!(
            "{}/{} equal; mean recomputed fraction {:.4} ({} increments, method {}, policy {})",
            report.equal,
            report.increments,
            report.mean_fraction,
            report.increments,
            args.method,
            policy.name
        );
        if report.equal != report.increments {
            return Err(CommandError::Differs(report.differing));
        }
        (map, field)
    } else {
        let map = replay(&rec, &args.map, |_, _| Ok::<(), Infallible>(()))?;
        let field = compiler.full(&map)?;
        (map, field)
    };
    if let Some(out) = &args.json {
        write_json(out, &field, args.method, &policy.name).map_err(|source| {
            CommandError::WriteJson {
                path: out.clone(),
                source,
            }
        })?;
        eprintln!(
            "wrote {} ({}×{} cells × 8 headings)",
            out.display(),
            map.geometry().width,
            map.geometry().height
        );
    }
    Ok(())
}

/// One increment of `--check-selective`.
pub struct IncrementCheck {
    /// The selective field equals the full rebuild bit for bit (reasons, flags, values).
    pub equal: bool,
    /// Fraction of (cell, heading) pairs the selective path recomputed.
    pub fraction: f64,
    /// Fraction of cells with at least one recomputed heading (the paper's measure).
    pub cell_fraction: f64,
    /// The selective path itself chose a full rebuild (new map, large change).
    pub full_rebuild: bool,
    /// Wall time of the selective update, s.
    pub selective_s: f64,
    /// Wall time of the full rebuild, s.
    pub full_s: f64,
}

/// Outcome of `--check-selective`.
pub struct SelectiveReport {
    /// Increments checked.
    pub increments: usize,
    /// Increments after which the selective field equalled the full rebuild.
    pub equal: usize,
    /// Indices of the increments after which they differed.
    pub differing: Vec<usize>,
    /// Mean fraction of pairs the selective path recomputed.
    pub mean_fraction: f64,
    /// Per increment, in order.
    pub per_increment: Vec<IncrementCheck>,
}

/// Replays `rec` increment by increment, updating one field selectively and
/// comparing it with a full rebuild after every increment.
pub fn check_selective(
    compiler: &mut Compiler,
    rec: &Recording,
    path: &Path,
) -> Result<(TerrainMap, QueryField, SelectiveReport), SelectiveError> {
    let mut field: Option<QueryField> = None;
    let mut report = SelectiveReport {
        increments: 0,
        equal: 0,
        differing: Vec::new(),
        mean_fraction: 0.0,
        per_increment: Vec::new(),
    };
    let mut fraction_sum = 0.0;
    let map = replay(rec, path, |map, changes| {
        let index = report.increments;
        report.increments += 1;
        let t0 = std::time::Instant::now();
        let stats = match field.as_mut() {
            Some(f) => compiler.update(map, changes, f)?,
            None => compiler.rebuild(map, field.insert(QueryField::new(*map.geometry())))?,
        };
        let Some(f) = field.as_mut() else {
            return Err(SelectiveStepError::NoField);
        };
        let selective_s = t0.elapsed().as_secs_f64();
        fraction_sum += stats.fraction();
        let t1 = std::time::Instant::now();
        let full = compiler.full(map)?;
        let full_s = t1.elapsed().as_secs_f64();
        let equal = f.bit_equal(&full);
        report.per_increment.push(IncrementCheck {
            equal,
            fraction: stats.fraction(),
            cell_fraction: stats.recomputed_cells.len() as f64 / map.geometry().len().max(1) as f64,
            full_rebuild: stats.full_rebuild,
            selective_s,
            full_s,
        });
        if equal {
            report.equal += 1;
        } else {
            report.differing.push(index);
            *f = full;
        }
        Ok(())
    })?;
    if report.increments > 0 {
        report.mean_fraction = fraction_sum / report.increments as f64;
    }
    let field = match field {
        Some(f) => f,
        None => compiler.full(&map)?,
    };
    Ok((map, field, report))
}

#[derive(Serialize)]
struct GridJson {
    origin: [f64; 2],
    resolution: f32,
    width: u32,
    height: u32,
}

#[derive(Serialize)]
#[allow(non_snake_case)]
struct PairJson {
    reasons: u8,
    unknown: bool,
    pitch_rad: f32,
    roll_rad: f32,
    F: f32,
    T: f32,
    U: f32,
    K: Option<f32>,
}

#[derive(Serialize)]
struct FieldJson<'a> {
    grid: GridJson,
    method: &'a str,
    policy: &'a str,
    cells: Vec<[PairJson; Heading::COUNT]>,
}

/// Writes the field in the `vctp field --json` format (K null when inadmissible).
pub fn write_json(
    path: &Path,
    field: &QueryField,
    method: Method,
    policy: &str,
) -> Result<(), WriteJsonError> {
    let g = field.geometry();
    let doc = FieldJson {
        grid: GridJson {
            origin: [g.origin_x_m, g.origin_y_m],
            resolution: g.resolution_m,
            width: g.width,
            height: g.height,
        },
        method: method.name(),
        policy,
        cells: field
            .cells()
            .iter()
            .map(|c| {
                c.headings.map(|q| PairJson {
                    reasons: q.reasons,
                    unknown: q.unknown != 0,
                    pitch_rad: q.pitch_rad,
                    roll_rad: q.roll_rad,
                    F: q.f,
                    T: q.t,
                    U: q.u,
                    K: q.admissible().then_some(q.k),
                })
            })
            .collect(),
    };
    let file = std::fs::File::create(path)?;
    let mut w = std::io::BufWriter::new(file);
    serde_json::to_writer(&mut w, &doc)?;
    w.write_all(b"\n")?;
    w.flush()?;
    Ok(())
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use ipc_types::{reasons, CellCost, HeadingCost};
    use terrain::{GridGeometry, Policy, SurfaceCatalogue, VehicleParams};

    #[test]
    fn json_layout_and_null_k() {
        let g = GridGeometry::new(1.0, 2.0, 0.2, 2, 1).unwrap();
        let mut field = QueryField::new(g);
        let ok = HeadingCost {
            k: 1.5,
            f: 0.25,
            t: 0.0,
            u: 1.0,
            unknown: 1,
            ..HeadingCost::default()
        };
        let bad = HeadingCost {
            k: f32::INFINITY,
            reasons: reasons::CLEARANCE,
            ..HeadingCost::default()
        };
        field.cells_mut()[1] = CellCost { headings: [ok; 8] };
        field.cells_mut()[0] = CellCost { headings: [bad; 8] };
        let path = std::env::temp_dir().join(format!("vctp-field-{}.json", std::process::id()));
        write_json(&path, &field, Method::Vctp, "A").unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        std::fs::remove_file(&path).ok();
        assert_eq!(v["grid"]["origin"][0], 1.0);
        assert_eq!(v["grid"]["width"], 2);
        assert_eq!(v["method"], "vctp");
        assert_eq!(v["cells"].as_array().unwrap().len(), 2);
        assert_eq!(v["cells"][0].as_array().unwrap().len(), 8);
        assert!(v["cells"][0][3]["K"].is_null());
        assert_eq!(v["cells"][0][3]["reasons"], 16);
        assert_eq!(v["cells"][1][7]["K"], 1.5);
        assert_eq!(v["cells"][1][7]["F"], 0.25);
        assert_eq!(v["cells"][1][7]["unknown"], true);
    }

    #[test]
    fn check_selective_replays_a_scenario() {
        let sc = terrain::scenario::generate(terrain::scenario::Family::CrossSlope, 1).unwrap();
        let rec = Recording {
            increments: sc.increments,
            scenario: Some(sc.info),
        };
        let mut c = Compiler::new(
            &VehicleParams::default(),
            &Policy::builtin("A").unwrap(),
            Method::HeadingAverage,
            &SurfaceCatalogue::builtin(),
            terrain::scenario::RESOLUTION_M,
        )
        .unwrap();
        let (map, field, report) = check_selective(&mut c, &rec, Path::new("x.mcap")).unwrap();
        assert_eq!(report.equal, report.increments);
        assert_eq!(report.increments, rec.increments.len());
        assert!(report.mean_fraction > 0.0 && report.mean_fraction <= 1.0);
        assert!(field.bit_equal(&c.full(&map).unwrap()));
    }

    #[test]
    fn policy_errors_name_the_input() {
        assert_eq!(crate::common::load_policy("F").unwrap().pitch_max_deg, 5.0);
        let e = crate::common::load_policy("/nonexistent/p.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("p.toml"), "{e}");
    }
}
