//! Route figures (PNG) like the paper's simulation figure: the surface map
//! (categorical colours with a legend) or the support elevation underneath, each
//! route in its own colour, a circle at the start, a star at the goal and the
//! vehicle footprint every few metres. Drawn with `plotters` (bitmap backend) and an
//! embedded font, so no system fonts are needed.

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

/// Why a figure was not drawn: plotters' error in words (the bitmap backend writes
/// the PNG when the figure is presented, so a file that cannot be written shows
/// here too; the caller names the file).
#[derive(Debug, thiserror::Error)]
#[error("drawing the figure: {0}")]
pub(crate) struct PlotError(String);

/// What a figure's results return.
type Result<T, E = PlotError> = std::result::Result<T, E>;

/// A plotters error as a [`PlotError`].
pub(crate) fn pe<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError(e.to_string())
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
pub(crate) fn surface_style(id: u8) -> (RGBColor, &'static str) {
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
pub(crate) fn ramp(t: f64) -> RGBColor {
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

/// The series legend of a route chart: upper left, on a translucent white box.
pub(crate) fn series_legend<'a, DB, CT>(chart: &mut ChartContext<'a, DB, CT>) -> Result<()>
where
    DB: DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(pe)
}

/// The lowest finite elevation and the span above it (1 m when flat or empty).
pub(crate) fn z_range(z: &[f32]) -> (f64, f64) {
    let (zmin, zmax) = z
        .iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(f64::from(v)), b.max(f64::from(v)))
        });
    (zmin, if zmax > zmin { zmax - zmin } else { 1.0 })
}

/// Footprint corners of the body at a pose.
pub(crate) fn footprint(p: [f64; 3], length_m: f64, width_m: f64) -> Vec<(f64, f64)> {
    let (c, s) = (p[2].cos(), p[2].sin());
    let (hl, hw) = (0.5 * length_m, 0.5 * width_m);
    [(hl, hw), (-hl, hw), (-hl, -hw), (hl, -hw), (hl, hw)]
        .iter()
        .map(|&(dx, dy)| (p[0] + c * dx - s * dy, p[1] + s * dx + c * dy))
        .collect()
}

/// Poses every `spacing_m` along the route (first and last included).
pub(crate) fn footprint_poses(poses: &[[f64; 3]], spacing_m: f64) -> Vec<[f64; 3]> {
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
pub(crate) fn star(x: f64, y: f64, r: f64) -> Vec<(f64, f64)> {
    (0..10)
        .map(|k| {
            let a = std::f64::consts::FRAC_PI_2 + k as f64 * std::f64::consts::PI / 5.0;
            let rr = if k % 2 == 0 { r } else { 0.42 * r };
            (x + rr * a.cos(), y + rr * a.sin())
        })
        .collect()
}

/// What part of the map a figure shows, and how (`vctp plan --png`; the
/// experiments' figures use the default: the whole map, blank where no surface).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct PlotView {
    /// The window, map metres `[x0, y0, x1, y1]` (`None`: the whole map).
    pub window_m: Option<[f64; 4]>,
    /// Observed ground without a surface class drawn as shaded relief of its
    /// support elevation (inferred cells paler), not blank like unobserved cells.
    pub relief: bool,
}

impl PlotView {
    /// The view of a plan: the bounding box of the route, start and goal plus
    /// `margin_m`, within the map; shaded relief.
    pub(crate) fn around(
        map: &TerrainMap,
        poses: &[[f64; 3]],
        start: Pose,
        goal: (f64, f64),
        margin_m: f64,
    ) -> Self {
        let g = map.geometry();
        let (w_m, h_m) = g.extent_m();
        let mut b = [start.x_m, start.y_m, start.x_m, start.y_m];
        for (x, y) in poses.iter().map(|p| (p[0], p[1])).chain([goal]) {
            b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)];
        }
        let clip = |v: f64, lo: f64, hi: f64| if v.is_finite() { v.clamp(lo, hi) } else { lo };
        let (mx0, my0) = (g.origin_x_m, g.origin_y_m);
        let (mx1, my1) = (mx0 + w_m, my0 + h_m);
        let mut w = [
            clip(b[0] - margin_m, mx0, mx1),
            clip(b[1] - margin_m, my0, my1),
            clip(b[2] + margin_m, mx0, mx1),
            clip(b[3] + margin_m, my0, my1),
        ];
        if w[2] - w[0] < 1.0 || w[3] - w[1] < 1.0 {
            w = [mx0, my0, mx1, my1];
        }
        Self {
            window_m: Some(w),
            relief: true,
        }
    }
}

/// The largest plot side, px: a figure stays a few MB at most whatever the map.
const MAX_PLOT_PX: f64 = 1400.0;

/// Draws `routes` over `map` into a PNG at `path`, on `background` in `view`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn draw_routes(
    path: &Path,
    map: &TerrainMap,
    (background, view): (Background, PlotView),
    title: &str,
    routes: &[RouteLayer<'_>],
    start: Pose,
    goal: (f64, f64),
    vehicle: &VehicleParams,
) -> Result<()> {
    register_font();
    let g = *map.geometry();
    let (w_full, h_full) = g.extent_m();
    let [x0, y0, x1, y1] = view.window_m.unwrap_or([
        g.origin_x_m,
        g.origin_y_m,
        g.origin_x_m + w_full,
        g.origin_y_m + h_full,
    ]);
    let (w_m, h_m) = (x1 - x0, y1 - y0);
    // Large coordinates (a projected survey): axis labels as offsets from a
    // printed origin, so no digit is lost.
    let offset = (view.window_m.is_some() && (x0.abs() >= 1e4 || y0.abs() >= 1e4))
        .then(|| ((x0 / 100.0).floor() * 100.0, (y0 / 100.0).floor() * 100.0));
    // 25 px per metre of plot, plus margins and a right-hand legend strip.
    let ppm = if view.window_m.is_some() {
        (1000.0 / w_m.max(1.0))
            .min(MAX_PLOT_PX / w_m.max(h_m).max(1.0))
            .min(40.0)
    } else {
        (1000.0 / w_m.max(1.0)).clamp(5.0, 40.0)
    };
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
    let (ox, oy) = offset.unwrap_or((0.0, 0.0));
    let (x_desc, y_desc) = match offset {
        Some((ox, oy)) => (format!("x − {ox:.0} (m)"), format!("y − {oy:.0} (m)")),
        None => ("x (m)".to_string(), "y (m)".to_string()),
    };
    let x_fmt = move |v: &f64| format!("{:.0}", v - ox);
    let y_fmt = move |v: &f64| format!("{:.0}", v - oy);
    let mut mesh = chart.configure_mesh();
    mesh.disable_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", 13));
    if offset.is_some() {
        mesh.x_label_formatter(&x_fmt).y_label_formatter(&y_fmt);
    }
    mesh.draw().map_err(pe)?;

    // Background cells.
    let r = f64::from(g.resolution_m);
    let n = (g.width * g.height) as usize;
    let z = map.z_support();
    let (zmin, zspan) = z_range(z);
    let mut present: Vec<u8> = Vec::new();
    let obstruction = map.obstruction();
    // The cells inside the window, one in `stride` along each axis when cells are
    // smaller than pixels (a big survey stays quick to draw and small to store).
    let stride = ((1.0 / (r * ppm)).floor() as u32).max(1);
    let (ci0, cj0) = (
        (((x0 - g.origin_x_m) / r).floor().max(0.0)) as u32,
        (((y0 - g.origin_y_m) / r).floor().max(0.0)) as u32,
    );
    let (ci1, cj1) = (
        (((x1 - g.origin_x_m) / r).ceil() as u32).min(g.width),
        (((y1 - g.origin_y_m) / r).ceil() as u32).min(g.height),
    );
    let inferred = |idx: usize| map.flags()[idx] & ipc_types::cell_flags::INFERRED != 0;
    let relief = |idx: usize, i: u32, j: u32| -> Option<RGBColor> {
        if !(view.relief && map.geometry_observed(idx) && z[idx].is_finite()) {
            return None;
        }
        // Hillshade from the north-west (light at 315°, 45° up) on the support.
        let at = |di: i64, dj: i64| {
            let (a, b) = (i64::from(i) + di, i64::from(j) + dj);
            if !g.contains(a, b) {
                return f64::from(z[idx]);
            }
            let k = g.index(a as u32, b as u32);
            if map.geometry_observed(k) && z[k].is_finite() {
                f64::from(z[k])
            } else {
                f64::from(z[idx])
            }
        };
        let step = r * f64::from(stride);
        let s = i64::from(stride);
        let gx = (at(s, 0) - at(-s, 0)) / (2.0 * step);
        let gy = (at(0, s) - at(0, -s)) / (2.0 * step);
        let (lx, ly, lz) = (-0.5f64, 0.5f64, std::f64::consts::FRAC_1_SQRT_2);
        let shade = ((-gx * lx - gy * ly + lz) / (1.0 + gx * gx + gy * gy).sqrt()).clamp(0.0, 1.0);
        let v = 90.0 + 130.0 * shade;
        let v = if inferred(idx) {
            0.5 * v + 0.5 * 255.0
        } else {
            v
        };
        Some(RGBColor(v as u8, v as u8, (v + 8.0).min(255.0) as u8))
    };
    let cells = (cj0..cj1)
        .step_by(stride as usize)
        .flat_map(|j| (ci0..ci1).step_by(stride as usize).map(move |i| (i, j)));
    let cells = cells.map(|(i, j)| {
        let idx = g.index(i, j);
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
                _ => relief(idx, i, j).unwrap_or(RGBColor(255, 255, 255)),
            }
        };
        let (fi, fj, st) = (f64::from(i), f64::from(j), f64::from(stride));
        Rectangle::new(
            [
                (g.origin_x_m + fi * r, g.origin_y_m + fj * r),
                (g.origin_x_m + (fi + st) * r, g.origin_y_m + (fj + st) * r),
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
    series_legend(&mut chart)?;

    // Side legend: surfaces or the elevation scale.
    let font = ("sans-serif", 14).into_font();
    let mut y = 50;
    let text = |s: &str, x: i32, y: i32| -> Result<()> {
        side.draw(&Text::new(s.to_string(), (x, y), font.clone()))
            .map_err(pe)
    };
    // A legend entry: a bordered colour square and its name.
    let swatch = |c: RGBColor, name: &str, y: i32| -> Result<()> {
        side.draw(&Rectangle::new([(10, y), (30, y + 14)], c.filled()))
            .map_err(pe)?;
        side.draw(&Rectangle::new(
            [(10, y), (30, y + 14)],
            BLACK.stroke_width(1),
        ))
        .map_err(pe)?;
        text(name, 38, y)
    };
    match background {
        Background::Surface => {
            text("surface", 10, y)?;
            y += 22;
            for s in &present {
                let (c, name) = surface_style(*s);
                swatch(c, name, y)?;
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
    if view.relief {
        y += 6;
        for (c, name) in [
            (RGBColor(170, 170, 178), "observed, no class"),
            (RGBColor(212, 212, 216), "inferred (between returns)"),
            (RGBColor(255, 255, 255), "unobserved"),
        ] {
            swatch(c, name, y)?;
            y += 20;
        }
    }
    if let Some((ox, oy)) = offset {
        y += 6;
        text(&format!("origin ({ox:.0}, {oy:.0}) m"), 10, y)?;
        y += 20;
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

/// The margin around route, start and goal of a `vctp plan --png` figure, m.
pub(crate) const PLAN_MARGIN_M: f64 = 10.0;

/// Draws one planned route (or none) over the surface map: `vctp plan --png`,
/// cropped to the route's bounding box plus [`PLAN_MARGIN_M`] unless `full_map`,
/// with observed ground as shaded relief.
#[allow(clippy::too_many_arguments)]
pub(crate) fn draw_plan(
    path: &Path,
    map: &TerrainMap,
    route: Option<&plannerd::Route>,
    (title, label): (&str, &str),
    start: Pose,
    goal: (f64, f64),
    vehicle: &VehicleParams,
    full_map: bool,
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
    let mut view = PlotView::around(map, &poses, start, goal, PLAN_MARGIN_M);
    if full_map {
        view.window_m = None;
    }
    draw_routes(
        path,
        map,
        (Background::Surface, view),
        title,
        &layers,
        start,
        goal,
        vehicle,
    )
}
