//! The live mapper's increments (surface model, publish deadband) carried through
//! costd's incremental update give a field bit-equal to a full rebuild of the map
//! the receiver holds, and that map is bit-equal to fusion's published map — in
//! process, on a scanner driving over a slope with a block on it.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use costd::{Compiler, Method};
use mapper::fusion::{Fusion, FusionParams, Point, PointLabel, PublishDeadband, SurfaceParams};
use terrain::{GridGeometry, MapParams, Policy, SurfaceCatalogue, TerrainMap, VehicleParams};

const SENSOR_H_M: f64 = 1.8;

fn ground(x: f64, y: f64) -> f64 {
    let block = (12.0..13.0).contains(&x) && (9.0..10.5).contains(&y);
    0.02 * x + 0.01 * y + if block { 0.6 } else { 0.0 }
}

/// A 24-ring × 360-azimuth scan from (sx, sy), in the map frame, every ray on the
/// ground; surfaces by 5 m band.
fn scan(sx: f64, sy: f64) -> Vec<Point> {
    let mut out = Vec::new();
    for ring in 0..24 {
        let el = (-50.0 + 40.0 * f64::from(ring) / 23.0f64).to_radians();
        let r = SENSOR_H_M / (-el.tan());
        for az in 0..360 {
            let a = f64::from(az).to_radians() + 0.01 * sx;
            let (x, y) = (sx + r * a.cos(), sy + r * a.sin());
            let label = if (x / 5.0).floor() as i64 % 2 == 0 {
                2
            } else {
                3
            };
            out.push(Point::labelled(
                x,
                y,
                ground(x, y),
                PointLabel::Surface(label),
            ));
        }
    }
    out
}

#[test]
fn live_increments_through_costd_equal_the_full_rebuild() {
    let g = GridGeometry::new(0.0, 0.0, 0.2, 100, 100).unwrap();
    let params = FusionParams {
        surface: Some(SurfaceParams {
            max_edge_m: 1.5,
            body_band_m: 2.3,
        }),
        publish_deadband: PublishDeadband::LIVE,
        ..FusionParams::default()
    };
    let mut fusion = Fusion::new(g, 3, params).unwrap();
    let mut receiver = TerrainMap::new(g, 0, MapParams::default()).unwrap();
    let (vehicle, policy) = (VehicleParams::default(), Policy::default());
    let catalogue = SurfaceCatalogue::builtin();
    let mut compiler = Compiler::new(&vehicle, &policy, Method::Vctp, &catalogue, 0.2).unwrap();
    let mut field = terrain::QueryField::new(g);
    let (mut incremental, mut published) = (0, 0);
    // 12 scans driving east, then the last pose seen three more times.
    let xs: Vec<f64> = (0..12).map(|k| 5.0 + 0.4 * f64::from(k)).collect();
    for (k, x) in xs.iter().chain([9.4; 3].iter()).enumerate() {
        let out = fusion.add_batch(&scan(*x, 10.0), k as u64 + 1).unwrap();
        let Some(inc) = out.increment else { continue };
        published += 1;
        let changes = receiver.apply(&inc.header, &inc.cells).unwrap();
        assert_eq!(changes.cells, out.changes.cells, "scan {k}");
        let stats = compiler.update(&receiver, &changes, &mut field).unwrap();
        incremental += u32::from(!stats.full_rebuild);
    }
    assert!(published >= 12, "every moving scan changes the map");
    assert!(incremental > 0, "some updates must be incremental");
    for k in 0..g.len() {
        let (a, b) = (fusion.map().cell(k), receiver.cell(k));
        assert!(
            a.flags == b.flags
                && a.surface == b.surface
                && a.z_support_m.to_bits() == b.z_support_m.to_bits()
                && a.z_upper_m.to_bits() == b.z_upper_m.to_bits()
                && a.confidence.to_bits() == b.confidence.to_bits(),
            "cell {k}: {a:?} vs {b:?}"
        );
    }
    assert_eq!(fusion.map().obstruction(), receiver.obstruction());
    assert!(
        receiver.obstruction().iter().any(|&o| o),
        "the block is an obstruction"
    );
    let full = compiler.full(&receiver).unwrap();
    assert!(
        field.bit_equal(&full),
        "incremental field differs from the full rebuild"
    );
}
