//! The figure of `vctp bench ipc` (PNG): one-way latency against the payload size,
//! log–log, p99 solid with points and p50 dashed per transport (iceoryx2 also timed
//! from the payload being in the loan), the 50 µs p99 bar
//! of docs/design.md §10 as a red line. Drawn like the other figures (`crate::plot`).

use super::report::{Figures, Report, SizeRow};
use crate::plot::{pe, register_font, series_legend, ROUTE_COLOURS};
use anyhow::Result;
use plotters::prelude::*;
use std::path::Path;

/// How a series reads its figures from a row.
type Pick = fn(&SizeRow) -> Option<&Figures>;

/// The IPC p99 bar, µs.
const P99_BAR_US: f64 = 50.0;

/// Draws `rep` into a PNG at `path`.
pub(super) fn draw(path: &Path, rep: &Report) -> Result<()> {
    register_font();
    let series: [(&str, Pick); 3] = [
        ("iceoryx2 (copy into the loan)", |s| Some(&s.iceoryx2)),
        ("iceoryx2, payload built in the loan", |s| {
            s.iceoryx2_in_loan.as_ref()
        }),
        ("uds (serialise + copy)", |s| s.uds.as_ref()),
    ];
    let (mut y0, mut y1) = (f64::INFINITY, P99_BAR_US);
    for s in &rep.sizes {
        for (_, get) in &series {
            if let Some(f) = get(s) {
                y0 = y0.min(f.p50_us);
                y1 = y1.max(f.p99_us);
            }
        }
    }
    let x0 = rep.sizes.iter().map(|s| s.bytes).min().unwrap_or(1) as f64 / 1.5;
    let x1 = rep.sizes.iter().map(|s| s.bytes).max().unwrap_or(10) as f64 * 1.5;
    let (y0, y1) = ((y0 / 1.5).max(0.1), y1 * 1.5);
    let root = BitMapBackend::new(path, (720, 480)).into_drawing_area();
    root.fill(&WHITE).map_err(pe)?;
    let mut chart = ChartBuilder::on(&root)
        .caption("one-way latency per message", ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(56)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
        .map_err(pe)?;
    chart
        .configure_mesh()
        .x_desc("payload, bytes")
        .y_desc("µs")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(pe)?;
    chart
        .draw_series(LineSeries::new(
            [(x0, P99_BAR_US), (x1, P99_BAR_US)],
            RED.stroke_width(1),
        ))
        .map_err(pe)?
        .label("p99 bar 50 µs")
        .legend(|(x, y)| PathElement::new([(x, y), (x + 18, y)], RED));
    for (k, (name, get)) in series.iter().enumerate() {
        let colour = ROUTE_COLOURS[(2 * k + 2) % ROUTE_COLOURS.len()];
        let pts: Vec<(f64, &Figures)> = rep
            .sizes
            .iter()
            .filter_map(|s| get(s).map(|f| (s.bytes as f64, f)))
            .collect();
        if pts.is_empty() {
            continue;
        }
        let p99: Vec<(f64, f64)> = pts.iter().map(|(x, f)| (*x, f.p99_us)).collect();
        let p50: Vec<(f64, f64)> = pts.iter().map(|(x, f)| (*x, f.p50_us)).collect();
        chart
            .draw_series(LineSeries::new(p99.clone(), colour.stroke_width(2)))
            .map_err(pe)?
            .label(format!("{name}: p99 (●), p50 (dashed)"))
            .legend(move |(x, y)| PathElement::new([(x, y), (x + 18, y)], colour.stroke_width(2)));
        chart
            .draw_series(p99.iter().map(|&p| Circle::new(p, 4, colour.filled())))
            .map_err(pe)?;
        chart
            .draw_series(DashedLineSeries::new(p50, 6, 4, colour.stroke_width(1)))
            .map_err(pe)?;
    }
    series_legend(&mut chart)?;
    root.present().map_err(pe)?;
    Ok(())
}
