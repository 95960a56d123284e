//! Route figures (PNG) like the paper's simulation figure: the surface map
//! (categorical colours with a legend) or the support elevation underneath, each
//! route in its own colour, a circle at the start, a star at the goal and the
//! vehicle footprint every few metres. Drawn with `plotters` (bitmap backend) and an
//! embedded font, so no system fonts are needed.

use anyhow::{anyhow, Result};
use plannerd::Pose;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::Once;
use terrain::scenario::surface_ids as sid;
use terrain::{TerrainMap, VehicleParams};

/// What is drawn under the routes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Background {
    /// Surface IDs in categorical colours.
    Surface,
    /// Support elevation as a colour ramp.
    Elevation,
}

/// One route of a figure.
pub(crate) struct RouteLayer<'a> {
    /// Legend label.
    pub label: String,
    /// Poses `(x_m, y_m, psi_rad)` along the route.
    pub poses: &'a [[f64; 3]],
    /// Footprint (length, width) of this route's vehicle, m (None: the figure's).
    pub body_m: Option<(f64, f64)>,
}

/// Spacing of the drawn vehicle footprints along a route, m.
pub(crate) const FOOTPRINT_SPACING_M: f64 = 3.0;

static FONT: Once = Once::new();

pub(crate) fn register_font() {
    FONT.call_once(|| {
        // The embedded Noto Sans is a valid font (the crate's purpose); a failure
        // would only drop text, so it is ignored rather than aborting the figure.
        let _ =
            plotters::style::register_font("sans-serif", FontStyle::Normal, ttf_noto_sans::REGULAR);
    });
}

pub(crate) fn pe<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("drawing the figure: {e}")
}

/// Route colours (distinct, colour-blind friendly order).
pub(crate) const ROUTE_COLOURS: [RGBColor; 8] = [
    RGBColor(0, 0, 0),
    RGBColor(230, 159, 0),
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(204, 121, 167),
    RGBColor(0, 158, 115),
    RGBColor(86, 180, 233),
    RGBColor(240, 228, 66),
];

/// The surface colour and name of an ID.
fn surface_style(id: u8) -> (RGBColor, &'static str) {
    match id {
        sid::PAVEMENT => (RGBColor(150, 150, 150), "pavement"),
        sid::GRAVEL => (RGBColor(196, 178, 140), "gravel"),
        sid::DIRT => (RGBColor(168, 130, 90), "dirt"),
        sid::GRASS => (RGBColor(120, 180, 95), "grass"),
        sid::DRY_SAND => (RGBColor(236, 214, 140), "dry sand"),
        sid::MUD => (RGBColor(95, 70, 50), "mud"),
        sid::SNOW => (RGBColor(235, 240, 250), "snow"),
        sid::COMPACTED => (RGBColor(90, 90, 110), "compacted track"),
        _ => (RGBColor(220, 200, 220), "other"),
    }
}

/// A blue→yellow ramp for t in [0, 1].
fn ramp(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    let stops = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let x = t * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let u = x - i as f64;
    let (a, b) = (stops[i], stops[i + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * u).round().clamp(0.0, 255.0) as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Footprint corners of the body at a pose.
fn footprint(p: [f64; 3], length_m: f64, width_m: f64) -> Vec<(f64, f64)> {
    let (c, s) = (p[2].cos(), p[2].sin());
    let (hl, hw) = (0.5 * length_m, 0.5 * width_m);
    [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw), (hl, hw)]
        .iter()
        .map(|&(dx, dy)| (p[0] + c * dx - s * dy, p[1] + s * dx + c * dy))
        .collect()
}

/// Poses every `spacing_m` along the route (first and last included).
fn footprint_poses(poses: &[[f64; 3]], spacing_m: f64) -> Vec<[f64; 3]> {
    let mut out = Vec::new();
    let mut next = 0.0;
    let mut s = 0.0;
    for (k, p) in poses.iter().enumerate() {
        if k > 0 {
            let q = poses[k - 1];
            s += (p[0] - q[0]).hypot(p[1] - q[1]);
        }
        if s >= next {
            out.push(*p);
            next = s + spacing_m;
        }
    }
    if let (Some(l), Some(o)) = (poses.last(), out.last()) {
        if (l[0] - o[0]).hypot(l[1] - o[1]) > 0.5 * spacing_m {
            out.push(*l);
        }
    }
    out
}

/// A five-pointed star centred at (x, y), outer radius r (m).
fn star(x: f64, y: f64, r: f64) -> Vec<(f64, f64)> {
    (0..10)
        .map(|k| {
            let a = std::f64::consts::FRAC_PI_2 + k as f64 * std::f64::consts::PI / 5.0;
            let rr = if k % 2 == 0 { r } else { 0.42 * r };
            (x + rr * a.cos(), y + rr * a.sin())
        })
        .collect()
}

/// Draws `routes` over `map` into a PNG at `path`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn draw_routes(
    path: &Path,
    map: &TerrainMap,
    background: Background,
    title: &str,
    routes: &[RouteLayer<'_>],
    start: Pose,
    goal: (f64, f64),
    vehicle: &VehicleParams,
) -> Result<()> {
    register_font();
    let g = *map.geometry();
    let (w_m, h_m) = g.extent_m();
    let (x0, y0) = (g.origin_x_m, g.origin_y_m);
    let (x1, y1) = (x0 + w_m, y0 + h_m);
    // 25 px per metre of plot, plus margins and a right-hand legend strip.
    let ppm = (1000.0 / w_m.max(1.0)).clamp(5.0, 40.0);
    let plot_w = (w_m * ppm).round() as u32;
    let plot_h = (h_m * ppm).round() as u32;
    let (img_w, img_h) = (plot_w + 60 + 170, plot_h + 50 + 45);
    let root = BitMapBackend::new(path, (img_w, img_h)).into_drawing_area();
    root.fill(&WHITE).map_err(pe)?;
    let (main, side) = root.split_horizontally(img_w - 170);
    let mut chart = ChartBuilder::on(&main)
        .caption(title, ("sans-serif", 20))
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(44)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(pe)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(pe)?;

    // Background cells.
    let r = f64::from(g.resolution_m);
    let n = (g.width * g.height) as usize;
    let z = map.z_support();
    let (zmin, zmax) = z
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(f64::from(v)), b.max(f64::from(v)))
        });
    let zspan = if zmax > zmin { zmax - zmin } else { 1.0 };
    let mut present: Vec<u8> = Vec::new();
    let obstruction = map.obstruction();
    let cells = (0..n).map(|idx| {
        let (i, j) = ((idx as u32 % g.width) as f64, (idx as u32 / g.width) as f64);
        let colour = if obstruction.get(idx).copied().unwrap_or(false) {
            RGBColor(200, 30, 30)
        } else {
            match background {
                Background::Surface if map.surface_observed(idx) => {
                    surface_style(map.surface()[idx]).0
                }
                Background::Elevation if map.geometry_observed(idx) && z[idx].is_finite() => {
                    ramp((f64::from(z[idx]) - zmin) / zspan)
                }
                _ => RGBColor(255, 255, 255),
            }
        };
        Rectangle::new(
            [
                (x0 + i * r, y0 + j * r),
                (x0 + (i + 1.0) * r, y0 + (j + 1.0) * r),
            ],
            colour.filled(),
        )
    });
    chart.draw_series(cells).map_err(pe)?;
    if background == Background::Surface {
        for idx in 0..n {
            if map.surface_observed(idx) {
                let s = map.surface()[idx];
                if !present.contains(&s) {
                    present.push(s);
                }
            }
        }
        present.sort_unstable();
    }
    let any_obstruction = obstruction.iter().any(|&o| o);

    // Routes, footprints.
    for (k, route) in routes.iter().enumerate() {
        let colour = ROUTE_COLOURS[k % ROUTE_COLOURS.len()];
        let (bl, bw) = route
            .body_m
            .unwrap_or((vehicle.body_length_m, vehicle.body_width_m));
        for p in footprint_poses(route.poses, FOOTPRINT_SPACING_M) {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    footprint(p, bl, bw),
                    colour.stroke_width(1),
                )))
                .map_err(pe)?;
        }
        // Later routes are drawn thinner so identical paths stay visible.
        let width = (2 * (routes.len() - k)).max(2) as u32;
        chart
            .draw_series(LineSeries::new(
                route.poses.iter().map(|p| (p[0], p[1])),
                colour.stroke_width(width.min(8)),
            ))
            .map_err(pe)?
            .label(route.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 22, y)], colour.stroke_width(3))
            });
    }
    chart
        .draw_series(std::iter::once(Circle::new(
            (start.x_m, start.y_m),
            7,
            ShapeStyle::from(&BLACK).stroke_width(2),
        )))
        .map_err(pe)?;
    chart
        .draw_series(std::iter::once(Polygon::new(
            star(goal.0, goal.1, 0.7),
            RGBColor(255, 215, 0).filled(),
        )))
        .map_err(pe)?;
    chart
        .draw_series(std::iter::once(PathElement::new(
            {
                let mut s = star(goal.0, goal.1, 0.7);
                s.push(s[0]);
                s
            },
            BLACK.stroke_width(1),
        )))
        .map_err(pe)?;
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(pe)?;

    // Side legend: surfaces or the elevation scale.
    let font = ("sans-serif", 14).into_font();
    let mut y = 50;
    let text = |s: &str, x: i32, y: i32| -> Result<()> {
        side.draw(&Text::new(s.to_string(), (x, y), font.clone()))
            .map_err(pe)
    };
    match background {
        Background::Surface => {
            text("surface", 10, y)?;
            y += 22;
            for s in &present {
                let (c, name) = surface_style(*s);
                side.draw(&Rectangle::new([(10, y), (30, y + 14)], c.filled()))
                    .map_err(pe)?;
                side.draw(&Rectangle::new(
                    [(10, y), (30, y + 14)],
                    BLACK.stroke_width(1),
                ))
                .map_err(pe)?;
                text(name, 38, y)?;
                y += 20;
            }
        }
        Background::Elevation => {
            text("elevation (m)", 10, y)?;
            y += 22;
            let steps = 8;
            for k in 0..=steps {
                let t = 1.0 - k as f64 / steps as f64;
                side.draw(&Rectangle::new([(10, y), (30, y + 16)], ramp(t).filled()))
                    .map_err(pe)?;
                // + 0.0 turns a rounded −0.00 into 0.00.
                let v = ((zmin + t * zspan) * 100.0).round() / 100.0 + 0.0;
                text(&format!("{v:.2}"), 38, y)?;
                y += 18;
            }
        }
    }
    if any_obstruction {
        y += 6;
        side.draw(&Rectangle::new(
            [(10, y), (30, y + 14)],
            RGBColor(200, 30, 30).filled(),
        ))
        .map_err(pe)?;
        text("obstruction", 38, y)?;
        y += 20;
    }
    y += 10;
    side.draw(&Circle::new(
        (20, y + 7),
        6,
        ShapeStyle::from(&BLACK).stroke_width(2),
    ))
    .map_err(pe)?;
    text("start", 38, y)?;
    y += 20;
    let px_star: Vec<(i32, i32)> = star(20.0, f64::from(y + 7), 8.0)
        .into_iter()
        // Pixel rows grow downwards: mirror so the star points up.
        .map(|(x, yy)| {
            (
                x.round() as i32,
                (2.0 * f64::from(y + 7) - yy).round() as i32,
            )
        })
        .collect();
    side.draw(&Polygon::new(
        px_star.clone(),
        RGBColor(255, 215, 0).filled(),
    ))
    .map_err(pe)?;
    let mut outline = px_star;
    outline.push(outline[0]);
    side.draw(&PathElement::new(outline, BLACK.stroke_width(1)))
        .map_err(pe)?;
    text("goal", 38, y)?;
    y += 24;
    text(
        &format!(
            "footprint {:.1} × {:.1} m",
            vehicle.body_length_m, vehicle.body_width_m
        ),
        10,
        y,
    )?;
    text(&format!("every {FOOTPRINT_SPACING_M:.0} m"), 10, y + 18)?;
    root.present().map_err(pe)?;
    Ok(())
}

/// Draws one planned route (or none) over the surface map: `vctp plan --png`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn draw_plan(
    path: &Path,
    map: &TerrainMap,
    route: Option<&plannerd::Route>,
    title: &str,
    label: &str,
    start: Pose,
    goal: (f64, f64),
    vehicle: &VehicleParams,
) -> Result<()> {
    let poses: Vec<[f64; 3]> = route
        .map(|r| {
            r.samples
                .iter()
                .map(|s| [s.x_m, s.y_m, s.psi_rad])
                .collect()
        })
        .unwrap_or_default();
    let layers = [RouteLayer {
        label: if poses.is_empty() {
            format!("{label}: no route")
        } else {
            label.to_string()
        },
        poses: &poses,
        body_m: None,
    }];
    draw_routes(
        path,
        map,
        Background::Surface,
        title,
        &layers,
        start,
        goal,
        vehicle,
    )
}
