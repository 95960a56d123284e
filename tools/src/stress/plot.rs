//! The sweep's figure (PNG): end-to-end latency percentiles against the rate, one
//! panel per map, one colour per patch size (p99 solid with points, p50 dashed), the
//! p99 bar as a red line. Log–log axes. Drawn with `plotters` like the other figures
//! (`crate::plot`: bitmap backend, embedded font).

use super::sweep::SweepRow;
use crate::plot::{pe, register_font, ROUTE_COLOURS};
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// Draws `rows` into a PNG at `path`.
pub(super) fn draw(path: &Path, rows: &[SweepRow], p99_bar_ms: f64) -> Result<()> {
    register_font();
    let mut maps: Vec<(String, usize)> = Vec::new();
    for r in rows {
        if !maps.iter().any(|(m, _)| *m == r.map) {
            maps.push((r.map.clone(), r.map_cells));
        }
    }
    let mut patches: Vec<f64> = Vec::new();
    for r in rows {
        if !patches.contains(&r.patch_m) {
            patches.push(r.patch_m);
        }
    }
    let measured = |r: &&SweepRow| r.end_to_end.n > 0;
    let (mut x0, mut x1) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut y0, mut y1) = (f64::INFINITY, p99_bar_ms);
    for r in rows.iter().filter(measured) {
        x0 = x0.min(r.rate_hz);
        x1 = x1.max(r.rate_hz);
        y0 = y0.min(r.end_to_end.p50_ms);
        y1 = y1.max(r.end_to_end.p99_ms);
    }
    if !x0.is_finite() {
        (x0, x1, y0) = (1.0, 10.0, 0.1);
    }
    let (x0, x1) = (x0 / 1.3, x1 * 1.3);
    let (y0, y1) = ((y0 / 1.5).max(1e-3), y1 * 1.5);
    let panels = maps.len().max(1) as u32;
    let root = BitMapBackend::new(path, (520 * panels, 440)).into_drawing_area();
    root.fill(&WHITE).map_err(pe)?;
    let areas = root.split_evenly((1, panels as usize));
    for ((map, cells), area) in maps.iter().zip(areas.iter()) {
        let mut chart = ChartBuilder::on(area)
            .caption(format!("{map} ({cells} cells)"), ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(36)
            .y_label_area_size(52)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(pe)?;
        chart
            .configure_mesh()
            .x_desc("increments per second")
            .y_desc("end to end, ms")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(pe)?;
        chart
            .draw_series(LineSeries::new(
                [(x0, p99_bar_ms), (x1, p99_bar_ms)],
                RED.stroke_width(1),
            ))
            .map_err(pe)?
            .label(format!("p99 bar {p99_bar_ms} ms"))
            .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], RED));
        for (k, patch) in patches.iter().enumerate() {
            let colour = ROUTE_COLOURS[(k + 1) % ROUTE_COLOURS.len()];
            let pts: Vec<&SweepRow> = rows
                .iter()
                .filter(measured)
                .filter(|r| r.map == *map && r.patch_m == *patch)
                .collect();
            if pts.is_empty() {
                continue;
            }
            let p99: Vec<(f64, f64)> = pts
                .iter()
                .map(|r| (r.rate_hz, r.end_to_end.p99_ms))
                .collect();
            let p50: Vec<(f64, f64)> = pts
                .iter()
                .map(|r| (r.rate_hz, r.end_to_end.p50_ms))
                .collect();
            chart
                .draw_series(LineSeries::new(p99.clone(), colour.stroke_width(2)))
                .map_err(pe)?
                .label(format!("{patch} m patch: p99 (●), p50 (dashed)"))
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 18, y)], colour.stroke_width(2))
                });
            // A failing step is drawn hollow.
            chart
                .draw_series(pts.iter().map(|r| {
                    let style = if r.verdict.pass {
                        colour.filled()
                    } else {
                        colour.stroke_width(2)
                    };
                    Circle::new((r.rate_hz, r.end_to_end.p99_ms), 4, style)
                }))
                .map_err(pe)?;
            chart
                .draw_series(DashedLineSeries::new(p50, 6, 4, colour.stroke_width(1)))
                .map_err(pe)?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 12))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(pe)?;
    }
    root.present().map_err(pe)?;
    Ok(())
}
