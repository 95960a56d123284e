//! `vctp stress --vehicle-sim`: a simulated vehicle (`vctp sim-vehicle`) drives the
//! route while the bumps stream in, and once per second the stress publisher drops
//! a 1 × 1 m obstruction on the newest route a few metres ahead of the vehicle
//! instead of a bump. Reported: the latency from that increment (its `sent_ns`, as
//! carried by the `Withdrawn`) to the repaired route (docs/design.md §6 "Vehicle
//! progress").

use ipc_types::transport::PoseSubscriber;
use ipc_types::{cell_flags, MapCell, MapIncrementHeader, RouteEvent, RouteHeader, RouteSample};
use launcher::summary::Percentiles;
use serde_json::{json, Value};
use std::time::{Duration, Instant};
use terrain::TerrainMap;

/// How far ahead of the vehicle along the route a block is dropped, m.
pub(super) const BLOCK_AHEAD_M: f64 = 8.0;
/// How often a block replaces a bump.
const BLOCK_EVERY: Duration = Duration::from_secs(1);
/// Block edge, cells (1 m at 0.2 m; at least one cell).
const BLOCK_M: f64 = 1.0;

/// The vehicle's options of a stress step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct StressVehicle {
    /// Simulated seconds per wall second.
    pub time_scale: f64,
}

/// Drops blocks ahead of the vehicle.
#[derive(Debug)]
pub(super) struct Blocker {
    poses: PoseSubscriber,
    xy_m: Option<(f64, f64)>,
    last_block: Option<Instant>,
    /// Blocks published.
    pub blocks: u64,
}

/// The point `ahead_m` along `samples` beyond the sample nearest to `xy_m`.
pub(super) fn point_ahead(
    samples: &[RouteSample],
    xy_m: (f64, f64),
    ahead_m: f64,
) -> Option<(f64, f64)> {
    let d = |s: &RouteSample| (s.x_m - xy_m.0).hypot(s.y_m - xy_m.1);
    let nearest = samples.iter().min_by(|a, b| d(a).total_cmp(&d(b)))?;
    let target = nearest.s_m + ahead_m;
    samples
        .iter()
        .find(|s| s.s_m >= target)
        .map(|s| (s.x_m, s.y_m))
}

impl Blocker {
    /// Subscribes to the vehicle's poses on `node`.
    pub(super) fn create(
        node: &iceoryx2::node::Node<iceoryx2::service::ipc::Service>,
    ) -> anyhow::Result<Self> {
        Ok(Self {
            poses: PoseSubscriber::create(node)?,
            xy_m: None,
            last_block: None,
            blocks: 0,
        })
    }

    /// A block increment on `map`'s grid ahead of the vehicle on `route`, when one
    /// is due (once per second, with a pose and a route).
    pub(super) fn due_block(
        &mut self,
        map: &TerrainMap,
        route: Option<&[RouteSample]>,
    ) -> Option<(MapIncrementHeader, Vec<MapCell>)> {
        if let Ok(b) = self.poses.take_newest() {
            if let Some(p) = b.newest {
                self.xy_m = Some((p.x_m, p.y_m));
            }
        }
        if self.last_block.is_some_and(|t| t.elapsed() < BLOCK_EVERY) {
            return None;
        }
        let (x, y) = point_ahead(route?, self.xy_m?, BLOCK_AHEAD_M)?;
        let g = map.geometry();
        let r = f64::from(g.resolution_m);
        let n = ((BLOCK_M / r).round() as u32).max(1);
        let i = ((x - g.origin_x_m) / r - 0.5 * f64::from(n)).round();
        let j = ((y - g.origin_y_m) / r - 0.5 * f64::from(n)).round();
        if i < 0.0
            || j < 0.0
            || i + f64::from(n) > f64::from(g.width)
            || j + f64::from(n) > f64::from(g.height)
        {
            return None;
        }
        let (i0, j0) = (i as u32, j as u32);
        let mut cells = Vec::with_capacity((n * n) as usize);
        for jj in j0..j0 + n {
            for ii in i0..i0 + n {
                let mut c = map.cell(jj as usize * g.width as usize + ii as usize);
                let ground = if c.z_support_m.is_finite() {
                    c.z_support_m
                } else {
                    0.0
                };
                c.z_support_m = ground;
                c.z_upper_m = ground + 1.5;
                c.flags |= cell_flags::GEOMETRY_OBSERVED | cell_flags::OBSTRUCTION;
                cells.push(c);
            }
        }
        self.last_block = Some(Instant::now());
        self.blocks += 1;
        Some((
            MapIncrementHeader {
                patch_i0: i0,
                patch_j0: j0,
                patch_w: n,
                patch_h: n,
                ..map.header_template()
            },
            cells,
        ))
    }
}

/// Latencies, ms, from a blocking increment (the `Withdrawn`'s `source_sent_ns`)
/// to the `Repaired` that follows it.
pub(super) fn block_to_repair_ms(routes: &[RouteHeader]) -> Vec<f64> {
    let mut out = Vec::new();
    let mut source: Option<u64> = None;
    for r in routes {
        if r.event == RouteEvent::Withdrawn.code() {
            source = (r.source_sent_ns != 0).then_some(r.source_sent_ns);
        } else if r.event == RouteEvent::Repaired.code() {
            if let Some(s) = source.take() {
                if r.sent_ns >= s {
                    out.push((r.sent_ns - s) as f64 / 1e6);
                }
            }
        }
    }
    out
}

/// The report lines and JSON of the vehicle part of a step.
pub(super) fn report(routes: &[RouteHeader], blocks: u64) -> (Vec<String>, Value) {
    let p = Percentiles::of(&block_to_repair_ms(routes));
    let text = vec![
        format!("  vehicle: blocks dropped ahead of it  {blocks}"),
        format!("  vehicle: block increment → repaired  {}", p.text()),
    ];
    (
        text,
        json!({"blocks": blocks, "block_to_repaired": p.to_json()}),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latency_from_the_blocking_increment_to_the_repair() {
        let h = |event: RouteEvent, sent_ns: u64, source_sent_ns: u64| RouteHeader {
            event: event.code(),
            sent_ns,
            source_sent_ns,
            ..RouteHeader::default()
        };
        let routes = [
            h(RouteEvent::Planned, 1, 0),
            h(RouteEvent::Withdrawn, 5_000_000, 2_000_000),
            h(RouteEvent::Repaired, 9_000_000, 2_000_000),
            h(RouteEvent::Withdrawn, 20_000_000, 0),
            h(RouteEvent::Repaired, 21_000_000, 0),
        ];
        assert_eq!(block_to_repair_ms(&routes), vec![7.0]);
    }

    #[test]
    fn the_block_goes_ahead_along_the_route() {
        let samples: Vec<RouteSample> = (0..100)
            .map(|k| RouteSample {
                x_m: f64::from(k) * 0.1,
                s_m: f64::from(k) * 0.1,
                ..RouteSample::default()
            })
            .collect();
        let (x, _) = point_ahead(&samples, (2.0, 0.3), 5.0).unwrap();
        assert!((x - 7.0).abs() < 0.11);
        assert!(point_ahead(&samples, (8.0, 0.0), 5.0).is_none());
    }
}
