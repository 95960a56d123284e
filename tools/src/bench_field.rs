//! The field benchmark's measurement on any map, shared by `vctp bench field` and
//! `vctp bench scale`: median full rebuild and selective update after a 2 × 2 m
//! patch at the map centre, then a bit-identity check against a full rebuild.

use anyhow::Result;
use costd::{Compiler, Method, SimdLevel};
use ipc_types::{MapCell, MapIncrementHeader};
use serde::Serialize;
use std::time::Instant;
use terrain::{Policy, SurfaceCatalogue, TerrainMap, VehicleParams};

/// Edge of the selective-update patch, m.
pub(crate) const PATCH_M: f32 = 2.0;
/// Height the patch is raised by (alternating with the original), m.
pub(crate) const PATCH_RAISE_M: f32 = 0.12;

/// The timings of one map (medians and minima over the repetitions).
#[derive(Debug, Clone)]
pub(crate) struct FieldFigures {
    /// Full rebuild (`Compiler::rebuild`), median, ms.
    pub full_ms: f64,
    /// Full rebuild, fastest, ms.
    pub full_ms_min: f64,
    /// Process CPU time (all threads) per full rebuild, mean over the repetitions,
    /// ms; 0 where /proc is missing. Comparable on a shared machine, unlike wall time.
    pub full_cpu_ms: f64,
    /// Selective update (`Compiler::update`), median, ms.
    pub selective_ms: f64,
    /// Selective update, fastest, ms.
    pub selective_ms_min: f64,
    /// Pairs the last selective update recomputed.
    pub recomputed_pairs: u64,
    /// Fraction of all pairs the last selective update recomputed.
    pub recomputed_fraction: f64,
    /// After the last update the field equals a full rebuild bit for bit.
    pub selective_equals_full: bool,
}

/// What a field benchmark ran and its timings: the part of the `bench field` and
/// `bench scale` reports they share.
#[derive(Debug, Serialize)]
pub(crate) struct RebuildRun {
    pub method: String,
    pub policy: String,
    /// Instruction set of the kernel (`scalar`, `avx2`).
    pub simd: &'static str,
    pub threads: usize,
    pub reps: usize,
    pub full_ms: f64,
    pub full_ms_min: f64,
    /// Process CPU per full rebuild (all threads), ms.
    pub full_cpu_ms: f64,
    pub selective_ms: f64,
    pub selective_ms_min: f64,
}

/// Builds the benchmark's compiler (built-in vehicle and catalogue, `policy`,
/// `method`, kernel `simd`, at `map`'s resolution) and [`measure`]s it `reps` times;
/// returns the compiler, the run for the report and all the figures.
pub(crate) fn measure_run(
    map: &mut TerrainMap,
    policy: &Policy,
    method: Method,
    simd: SimdLevel,
    reps: usize,
) -> Result<(Compiler, RebuildRun, FieldFigures)> {
    let reps = reps.max(1);
    let mut compiler = Compiler::new(
        &VehicleParams::default(),
        policy,
        method,
        &SurfaceCatalogue::builtin(),
        map.geometry().resolution_m,
    )?
    .with_simd(simd)?;
    let fig = measure(&mut compiler, map, reps)?;
    let run = RebuildRun {
        method: method.to_string(),
        policy: policy.name.clone(),
        simd: compiler.simd_level().name(),
        threads: super::bench::worker_threads(),
        reps,
        full_ms: fig.full_ms,
        full_ms_min: fig.full_ms_min,
        full_cpu_ms: fig.full_cpu_ms,
        selective_ms: fig.selective_ms,
        selective_ms_min: fig.selective_ms_min,
    };
    Ok((compiler, run, fig))
}

/// CPU time of all threads of this process so far, ns (from
/// /proc/self/task/*/schedstat; 0 where it is missing).
pub(crate) fn process_cpu_ns() -> u64 {
    let Ok(dir) = std::fs::read_dir("/proc/self/task") else {
        return 0;
    };
    dir.filter_map(|e| e.ok())
        .filter_map(|e| std::fs::read_to_string(e.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .sum()
}

fn min(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::INFINITY, f64::min)
}

/// Times `reps` full rebuilds of `map`'s field, then `reps` selective updates after a
/// [`PATCH_M`] square patch at the map centre (raised by [`PATCH_RAISE_M`],
/// alternating with the original so every update changes the map; only
/// `Compiler::update` is timed, not `TerrainMap::apply`; one warm-up update). The map
/// is left as the last update made it.
pub(crate) fn measure(
    compiler: &mut Compiler,
    map: &mut TerrainMap,
    reps: usize,
) -> Result<FieldFigures> {
    let reps = reps.max(1);
    let g = *map.geometry();
    let mut field = compiler.full(map)?;
    let mut full = Vec::with_capacity(reps);
    let cpu0 = process_cpu_ns();
    for _ in 0..reps {
        let t = Instant::now();
        compiler.rebuild(map, &mut field)?;
        full.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let full_cpu_ms = process_cpu_ns().saturating_sub(cpu0) as f64 / 1e6 / reps as f64;
    let side = ((PATCH_M / g.resolution_m).round() as u32).max(1);
    let (pw, ph) = (side.min(g.width), side.min(g.height));
    let (i0, j0) = (g.width / 2 - pw / 2, g.height / 2 - ph / 2);
    let original: Vec<MapCell> = (j0..j0 + ph)
        .flat_map(|j| (i0..i0 + pw).map(move |i| (i, j)))
        .map(|(i, j)| map.cell(g.index(i, j)))
        .collect();
    let raised: Vec<MapCell> = original
        .iter()
        .map(|c| MapCell {
            z_support_m: c.z_support_m + PATCH_RAISE_M,
            z_upper_m: c.z_upper_m + PATCH_RAISE_M,
            ..*c
        })
        .collect();
    let header = MapIncrementHeader {
        patch_i0: i0,
        patch_j0: j0,
        patch_w: pw,
        patch_h: ph,
        ..map.header_template()
    };
    let mut selective = Vec::with_capacity(reps);
    let (mut pairs, mut fraction) = (0u64, 0.0f64);
    for k in 0..reps + 1 {
        let cells = if k % 2 == 0 { &raised } else { &original };
        let changes = map.apply(&header, cells)?;
        let t = Instant::now();
        let stats = compiler.update(map, &changes, &mut field)?;
        let ms = t.elapsed().as_secs_f64() * 1e3;
        if k > 0 {
            selective.push(ms); // the first update warms the scratch buffers
        }
        pairs = stats.recomputed_pairs;
        fraction = stats.fraction();
    }
    let equal = field.bit_equal(&compiler.full(map)?);
    Ok(FieldFigures {
        full_ms_min: min(&full),
        full_cpu_ms,
        selective_ms_min: min(&selective),
        full_ms: super::bench::median_ms(full),
        selective_ms: super::bench::median_ms(selective),
        recomputed_pairs: pairs,
        recomputed_fraction: fraction,
        selective_equals_full: equal,
    })
}
