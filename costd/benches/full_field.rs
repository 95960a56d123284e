//! Full rebuilds of the query field on the rough 100 × 100 m map (250k cells), for
//! quick before/after comparisons of the kernel without building `vctp`:
//! `cargo bench -p costd --bench full_field [-- REPS [SIMD]]`. Prints the median
//! wall time and the process CPU time per rebuild (from /proc/self/task/*/schedstat,
//! so it is meaningful on a shared machine). `vctp bench field|scale` are the
//! benchmarks of record (BENCHMARKS.md).

use costd::{Compiler, Method, SimdLevel};
use mapper::scenario::rough::{self, RoughParams};
use mapper::{MapParams, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};
use std::time::Instant;

/// CPU time of all threads of this process so far, ns (0 where /proc is missing).
fn process_cpu_ns() -> u64 {
    let Ok(dir) = std::fs::read_dir("/proc/self/task") else {
        return 0;
    };
    dir.filter_map(|e| e.ok())
        .filter_map(|e| std::fs::read_to_string(e.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .sum()
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1).filter(|a| a != "--bench");
    let reps: usize = args.next().map_or(Ok(11), |s| s.parse())?;
    let simd: SimdLevel = args.next().map_or(Ok(SimdLevel::Auto), |s| s.parse())?;
    let gen = rough::generate(&RoughParams::default())?;
    let mut map = TerrainMap::new(gen.geometry, gen.info.variant.into(), MapParams::default())?;
    for inc in &gen.increments {
        map.apply(&inc.header, &inc.cells)?;
    }
    let compiler = Compiler::new(
        &VehicleParams::default(),
        &Policy::default(),
        Method::Vctp,
        &SurfaceCatalogue::builtin(),
        gen.geometry.resolution_m,
    )?
    .with_simd(simd)?;
    let mut compiler = compiler;
    let mut field = compiler.full(&map)?;
    let mut wall = Vec::with_capacity(reps);
    let cpu0 = process_cpu_ns();
    for _ in 0..reps.max(1) {
        let t = Instant::now();
        compiler.rebuild(&map, &mut field)?;
        wall.push(t.elapsed().as_secs_f64() * 1e3);
    }
    let cpu_ms = (process_cpu_ns() - cpu0) as f64 / 1e6 / wall.len() as f64;
    wall.sort_by(f64::total_cmp);
    let checksum = field.cells().iter().fold(0u64, |h, c| {
        c.headings.iter().fold(h, |h, q| {
            (h ^ u64::from(q.k.to_bits()) ^ (u64::from(q.pitch_rad.to_bits()) << 32))
                .wrapping_mul(0x100_0000_01b3)
        })
    });
    println!(
        "full field 250k cells, {}: median {:.2} ms wall, min {:.2} ms, {:.2} ms cpu per rebuild, checksum {checksum:016x}",
        compiler.simd_level(),
        wall[wall.len() / 2],
        wall[0],
        cpu_ms
    );
    Ok(())
}
