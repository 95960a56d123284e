//! Selective updates equal full rebuilds bit for bit (docs/design.md §5), for every method,
//! over random maps and random increments.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::{header, map_from, RES};
use costd::{Compiler, Method, QueryField, SimdLevel};
use ipc_types::{cell_flags, MapCell};
use proptest::prelude::*;
use terrain::{ChangeSet, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};

const W: u32 = 30;
const H: u32 = 25;

/// A small deterministic generator (splitmix64), so that a proptest seed fixes a case.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f32 {
        (self.next() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn below(&mut self, n: u32) -> u32 {
        (self.next() % u64::from(n)) as u32
    }
}

/// Terrain: a tilted plane with noise and a raised block (steps), plus random cell
/// states (holes, surfaces incl. unlabelled and uncatalogued IDs, obstructions).
struct Terrain {
    a: f32,
    b: f32,
    block: (u32, u32, u32, u32, f32),
}

impl Terrain {
    fn new(r: &mut Rng) -> Self {
        Self {
            a: (r.unit() - 0.5) * 0.6,
            b: (r.unit() - 0.5) * 0.6,
            block: (
                r.below(W),
                r.below(H),
                1 + r.below(8),
                1 + r.below(8),
                r.unit() * 0.5,
            ),
        }
    }

    fn cell(&self, r: &mut Rng, i: u32, j: u32) -> MapCell {
        let roll = r.unit();
        if roll < 0.06 {
            return MapCell::UNOBSERVED;
        }
        let (bi, bj, bw, bh, dz) = self.block;
        let step = if i >= bi && i < bi + bw && j >= bj && j < bj + bh {
            dz
        } else {
            0.0
        };
        let z = self.a * i as f32 * RES + self.b * j as f32 * RES + step + r.unit() * 0.04;
        let mut c = MapCell {
            z_support_m: z,
            z_upper_m: z,
            confidence: 0.0,
            surface: 0,
            flags: cell_flags::GEOMETRY_OBSERVED,
            reserved: 0,
        };
        let sid = r.below(10) as u8; // 0 unlabelled, 8 and 9 not catalogued
        if sid != 0 {
            c.surface = sid;
            c.confidence = r.unit();
            c.flags |= cell_flags::SURFACE_OBSERVED;
        }
        if r.unit() < 0.01 {
            c.flags |= cell_flags::OBSTRUCTION;
        }
        if r.unit() < 0.01 {
            c.z_upper_m = z + 0.5;
        }
        c
    }
}

/// A random initial map and a sequence of maps after each increment with its change set.
fn scenario(seed: u64, increments: usize) -> (TerrainMap, Vec<(TerrainMap, ChangeSet)>) {
    let mut r = Rng(seed);
    let t = Terrain::new(&mut r);
    let mut cells = Vec::new();
    for j in 0..H {
        for i in 0..W {
            cells.push(t.cell(&mut r, i, j));
        }
    }
    let map0 = map_from(W, H, |i, j| cells[(j * W + i) as usize]);
    let mut map = map0.clone();
    let mut steps = Vec::new();
    for _ in 0..increments {
        let (pw, ph) = (1 + r.below(8), 1 + r.below(8));
        let (i0, j0) = (r.below(W - pw + 1), r.below(H - ph + 1));
        let t2 = Terrain::new(&mut r);
        let mut patch = Vec::new();
        for j in j0..j0 + ph {
            for i in i0..i0 + pw {
                let old = map.cell(map.geometry().index(i, j));
                let c = match r.below(4) {
                    0 => old,
                    // Below the 1e-4 change tolerance: not a change.
                    1 if old.flags & cell_flags::GEOMETRY_OBSERVED != 0 => MapCell {
                        z_support_m: old.z_support_m + 5e-5,
                        z_upper_m: old.z_upper_m + 5e-5,
                        ..old
                    },
                    _ => t2.cell(&mut r, i, j),
                };
                patch.push(c);
            }
        }
        let changes = map
            .apply(&header(W, H, (i0, j0, pw, ph), false), &patch)
            .unwrap();
        steps.push((map.clone(), changes));
    }
    (map0, steps)
}

fn compiler(method: Method) -> Compiler {
    Compiler::new(
        &VehicleParams::default(),
        &Policy::builtin("A").unwrap(),
        method,
        &SurfaceCatalogue::builtin(),
        RES,
    )
    .unwrap()
}

fn check_method(method: Method, map0: &TerrainMap, steps: &[(TerrainMap, ChangeSet)]) {
    let mut c = compiler(method);
    let mut field: QueryField = c.full(map0).unwrap();
    for (k, (map, changes)) in steps.iter().enumerate() {
        let stats = c.update(map, changes, &mut field).unwrap();
        let full = c.full(map).unwrap();
        assert!(
            field.bit_equal(&full),
            "{method}: increment {k} selective != full ({changes:?})"
        );
        assert!(stats.recomputed_cells.windows(2).all(|w| w[0] < w[1]));
        if let Some(rect) = stats.rect {
            let g = map.geometry();
            assert!(stats.recomputed_cells.iter().all(|&c| {
                let (i, j) = g.cell_of(c as usize);
                rect.contains(i, j)
            }));
        } else {
            assert!(stats.recomputed_cells.is_empty());
        }
        if changes.is_empty() {
            assert_eq!(stats.recomputed_pairs, 0);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn selective_equals_full_for_every_method(seed in any::<u64>()) {
        let (map0, steps) = scenario(seed, 4);
        for method in Method::ALL {
            check_method(method, &map0, &steps);
        }
    }
}

/// Panics naming the first pair (cell, heading) whose bits differ.
fn assert_same_bits(a: &QueryField, b: &QueryField, what: &str) {
    assert_eq!(a.geometry(), b.geometry(), "{what}");
    for (c, (x, y)) in a.cells().iter().zip(b.cells()).enumerate() {
        for h in 0..8 {
            assert!(
                x.headings[h].bit_eq(&y.headings[h]),
                "{what}: cell {c} heading {h}: {:?} != {:?}",
                x.headings[h],
                y.headings[h]
            );
        }
    }
}

/// The kernel at every dispatch level this CPU has (and forced scalar) gives the
/// same bits as the scalar kernel, for full rebuilds and selective updates.
fn check_levels(method: Method, map0: &TerrainMap, steps: &[(TerrainMap, ChangeSet)]) {
    let scalar = compiler(method).with_simd(SimdLevel::Scalar).unwrap();
    assert_eq!(scalar.simd_level(), SimdLevel::Scalar);
    let reference: Vec<QueryField> = std::iter::once(map0)
        .chain(steps.iter().map(|(m, _)| m))
        .map(|m| scalar.full(m).unwrap())
        .collect();
    for level in SimdLevel::available() {
        let mut c = compiler(method).with_simd(level).unwrap();
        assert_eq!(c.simd_level(), level);
        let mut field = c.full(map0).unwrap();
        assert_same_bits(&field, &reference[0], &format!("{method} {level} full"));
        for (k, (map, changes)) in steps.iter().enumerate() {
            let what = format!("{method} {level} increment {k}");
            c.update(map, changes, &mut field).unwrap();
            assert_same_bits(&field, &reference[k + 1], &format!("{what} selective"));
            assert_same_bits(&c.full(map).unwrap(), &reference[k + 1], &what);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 8, ..ProptestConfig::default() })]

    #[test]
    fn every_simd_level_gives_the_scalar_bits(seed in any::<u64>()) {
        let (map0, steps) = scenario(seed, 2);
        for method in Method::ALL {
            check_levels(method, &map0, &steps);
        }
    }
}

#[test]
fn simd_levels_on_a_scenario_map() {
    // A paper scenario (partly observed, obstacles, surfaces) at every level.
    let sc = terrain::scenario::generate(terrain::scenario::Family::HiddenObject, 0).unwrap();
    let g = terrain::scenario::geometry();
    let mut map = TerrainMap::new(g, 1, terrain::MapParams::default()).unwrap();
    let mut steps = Vec::new();
    let mut map0 = None;
    for inc in &sc.increments {
        let changes = map.apply(&inc.header, &inc.cells).unwrap();
        match map0 {
            None => map0 = Some(map.clone()),
            Some(_) => steps.push((map.clone(), changes)),
        }
    }
    let map0 = map0.unwrap();
    steps.truncate(3);
    for method in [Method::Vctp, Method::HeadingAverage, Method::BodyContacts] {
        check_levels(method, &map0, &steps);
    }
}

#[test]
fn small_patch_recomputes_a_small_fraction() {
    // 120 × 80 flat map, one 2 × 2 m (10 × 10 cells) patch raised by 0.1 m.
    let (w, h) = (120, 80);
    let flat = |_, _| common::cell(0.0, 3, 1.0);
    let mut map = map_from(w, h, flat);
    let mut c = compiler(Method::Vctp);
    let mut field = c.full(&map).unwrap();
    let patch = vec![common::cell(0.1, 3, 1.0); 100];
    let changes = map
        .apply(&header(w, h, (55, 35, 10, 10), false), &patch)
        .unwrap();
    let stats = c.update(&map, &changes, &mut field).unwrap();
    assert!(field.bit_equal(&c.full(&map).unwrap()));
    assert!(!stats.full_rebuild);
    assert!(
        stats.fraction() > 0.0 && stats.fraction() < 0.2,
        "{}",
        stats.fraction()
    );
    let rect = stats.rect.unwrap();
    assert!(rect.contains(60, 40) && !rect.contains(0, 0));
    // The recomputed pairs are exactly those whose footprint meets the patch: a pair
    // far outside keeps its (flat) value, and every pair whose value changed was
    // recomputed (implied by equality with the full rebuild above).
    assert!(!stats.recomputed_cells.contains(&(40 * w + 10)));
}

#[test]
fn thread_count_does_not_change_bits() {
    let (map0, _) = scenario(42, 0);
    for method in Method::ALL {
        let c = compiler(method);
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| c.full(&map0).unwrap())
        };
        assert!(run(1).bit_equal(&run(3)), "{method}");
    }
}

#[test]
fn new_map_increment_rebuilds_fully() {
    let (map0, steps) = scenario(7, 1);
    let mut c = compiler(Method::Vctp);
    let mut field = c.full(&map0).unwrap();
    // A new map with different content: every pair is recomputed.
    let mut map = steps[0].0.clone();
    let cells: Vec<MapCell> = (0..W * H).map(|_| common::cell(0.5, 3, 1.0)).collect();
    let changes = map
        .apply(&header(W, H, (0, 0, W, H), true), &cells)
        .unwrap();
    assert!(changes.reset);
    let stats = c.update(&map, &changes, &mut field).unwrap();
    assert!(stats.full_rebuild);
    assert_eq!(stats.recomputed_pairs, stats.total_pairs);
    assert_eq!(stats.recomputed_cells.len(), (W * H) as usize);
    assert!(field.bit_equal(&c.full(&map).unwrap()));
    // An empty change set recomputes nothing.
    let stats = c.update(&map, &ChangeSet::default(), &mut field).unwrap();
    assert_eq!((stats.recomputed_pairs, stats.rect), (0, None));
}
