//! Figures of the graded studies (issue 23): a fixed colour *and* line style per
//! method (so overlapping routes stay distinguishable), costs in the legends,
//! surface colours or an elevation ramp with 0.5 m contours under the routes;
//! per-map small multiples (one panel per variant); sensitivity curves.

use super::claims::{variant_of, FamilyRows};
use super::maps::ScenarioMap;
use super::report::{f, CostKind};
use super::runner::RunOptions;
use crate::plot::{self, pe};
use anyhow::Result;
use costd::Method;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;
use terrain::TerrainMap;

/// How a method's route is drawn: colour, dash (None: solid), width.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Style {
    /// Colour.
    pub colour: RGBColor,
    /// Dash and gap lengths, px (None: solid).
    pub dash: Option<(i32, i32)>,
    /// Stroke width, px.
    pub width: u32,
}

/// The style of a method (Okabe–Ito colours; solid lines are drawn first, then the
/// dashed ones, wider under narrower, so that overlapping routes stay visible).
pub(crate) fn style(m: Method) -> Style {
    let s = |r, g, b, dash, width| Style {
        colour: RGBColor(r, g, b),
        dash,
        width,
    };
    match m {
        Method::Baseline => s(0, 0, 0, None, 6),
        Method::NoSurface => s(120, 120, 120, Some((3, 5)), 3),
        Method::SlopeMagnitude => s(0, 158, 115, Some((14, 6)), 5),
        Method::HeadingAverage => s(204, 121, 167, Some((4, 4)), 4),
        Method::CenterCell => s(230, 159, 0, Some((12, 6)), 4),
        Method::CenterSurface => s(86, 180, 233, Some((8, 4)), 4),
        Method::BodyCenter => s(213, 94, 0, Some((6, 6)), 5),
        Method::BodyContacts => s(240, 228, 66, Some((2, 4)), 3),
        Method::Vctp => s(0, 114, 178, None, 3),
    }
}

/// One route to draw.
pub(crate) struct Drawn<'a> {
    /// Method (style).
    pub method: Method,
    /// Poses.
    pub poses: &'a [[f64; 3]],
    /// Legend text (method and cost).
    pub label: String,
}

/// The key of elevation backgrounds.
const RELIEF_KEY: &str = "contours every 0.5 m, purple low, yellow high";

/// Contour interval of elevation backgrounds, m.
const CONTOUR_M: f64 = 0.5;

type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Draws the map's cells: surface colours, or for `elevation` a ramp with dark
/// contour lines every [`CONTOUR_M`].
fn background<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    map: &TerrainMap,
    elevation: bool,
) -> Result<()> {
    let g = *map.geometry();
    let r = f64::from(g.resolution_m);
    let z = map.z_support();
    let (zmin, span) = plot::z_range(z);
    let band = |k: usize| (f64::from(z[k]) / CONTOUR_M).floor();
    let cells = (0..g.height).flat_map(|j| (0..g.width).map(move |i| (i, j)));
    chart
        .draw_series(cells.map(|(i, j)| {
            let k = g.index(i, j);
            let colour = if elevation && z[k].is_finite() {
                let contour = (i + 1 < g.width && band(g.index(i + 1, j)) != band(k))
                    || (j + 1 < g.height && band(g.index(i, j + 1)) != band(k));
                if contour {
                    RGBColor(40, 40, 40)
                } else {
                    plot::ramp((f64::from(z[k]) - zmin) / span)
                }
            } else if map.surface_observed(k) {
                plot::surface_style(map.surface()[k]).0
            } else {
                WHITE
            };
            let (x, y) = (
                g.origin_x_m + f64::from(i) * r,
                g.origin_y_m + f64::from(j) * r,
            );
            Rectangle::new([(x, y), (x + r, y + r)], colour.filled())
        }))
        .map_err(pe)?;
    Ok(())
}

/// Draws the routes (footprints for the first only), start and goal; labels the
/// routes when `legend`.
fn routes<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    drawn: &[Drawn<'_>],
    start: (f64, f64),
    goal: (f64, f64),
    scale: f64,
) -> Result<()> {
    let mut order: Vec<&Drawn<'_>> = drawn.iter().collect();
    // Stable: methods of equal rank keep the caller's order.
    order.sort_by_key(|d| {
        let st = style(d.method);
        (st.dash.is_some(), std::cmp::Reverse(st.width))
    });
    for d in order {
        let st = style(d.method);
        let w = ((f64::from(st.width) * scale).round() as u32).max(2);
        let pts: Vec<(f64, f64)> = d.poses.iter().map(|p| (p[0], p[1])).collect();
        let line = st.colour.stroke_width(w);
        let anno = match st.dash {
            None => chart.draw_series(LineSeries::new(pts, line)).map_err(pe)?,
            Some((on, off)) => chart
                .draw_series(DashedLineSeries::new(
                    pts,
                    (f64::from(on) * scale).round() as i32,
                    (f64::from(off) * scale).round() as i32,
                    line,
                ))
                .map_err(pe)?,
        };
        let (on, off) = st.dash.unwrap_or((10, 0));
        anno.label(d.label.clone()).legend(move |(x, y)| {
            // Three dashes (contiguous when solid) as the legend sample.
            let seg = |k: i32| {
                let a = (k * (on + off)).min(28);
                PathElement::new(vec![(a, 0), ((a + on).min(28), 0)], line)
            };
            EmptyElement::at((x, y)) + seg(0) + seg(1) + seg(2)
        });
    }
    chart
        .draw_series(std::iter::once(Circle::new(
            start,
            (7.0 * scale).round() as i32,
            ShapeStyle::from(&BLACK).stroke_width(2),
        )))
        .map_err(pe)?;
    chart
        .draw_series(std::iter::once(Polygon::new(
            plot::star(goal.0, goal.1, 0.7),
            RGBColor(255, 215, 0).filled(),
        )))
        .map_err(pe)?;
    Ok(())
}

/// One route panel (a whole map) in `area`.
#[allow(clippy::too_many_arguments)]
fn panel(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    map: &TerrainMap,
    elevation: bool,
    title: &str,
    drawn: &[Drawn<'_>],
    (start, goal): ((f64, f64), (f64, f64)),
    (font, scale): (u32, f64),
    legend: bool,
) -> Result<()> {
    let g = *map.geometry();
    let (w, h) = g.extent_m();
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", font))
        .margin(6)
        .x_label_area_size(24)
        .y_label_area_size(30)
        .build_cartesian_2d(
            g.origin_x_m..g.origin_x_m + w,
            g.origin_y_m..g.origin_y_m + h,
        )
        .map_err(pe)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .label_style(("sans-serif", 11))
        .draw()
        .map_err(pe)?;
    background(&mut chart, map, elevation)?;
    routes(&mut chart, drawn, start, goal, scale)?;
    if legend {
        plot::series_legend(&mut chart)?;
    }
    Ok(())
}

/// The route figure of one map (large, with a legend carrying the costs).
pub(crate) fn route_figure(
    path: &Path,
    sm: &ScenarioMap,
    elevation: bool,
    title: &str,
    drawn: &[Drawn<'_>],
) -> Result<()> {
    plot::register_font();
    let root = BitMapBackend::new(path, (1100, 700)).into_drawing_area();
    root.fill(&WHITE).map_err(pe)?;
    let s = sm.start();
    let title = if elevation {
        format!("{title}; {RELIEF_KEY}")
    } else {
        title.to_string()
    };
    panel(
        &root,
        &sm.map,
        elevation,
        &title,
        drawn,
        ((s.x_m, s.y_m), sm.goal()),
        (20, 1.0),
        true,
    )?;
    if !elevation {
        surface_key(&root, &sm.map, 1090)?;
    }
    root.present().map_err(pe)?;
    Ok(())
}

/// Swatches of the surfaces present on `map`, right-aligned at `right` px along the
/// top edge.
fn surface_key(
    area: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    map: &TerrainMap,
    right: i32,
) -> Result<()> {
    let mut ids: Vec<u8> = map.surface().to_vec();
    ids.sort_unstable();
    ids.dedup();
    let mut x = right;
    for id in ids.iter().rev() {
        let (colour, name) = plot::surface_style(*id);
        x -= 30 + 8 * name.len() as i32;
        area.draw(&Rectangle::new([(x, 6), (x + 16, 20)], colour.filled()))
            .map_err(pe)?;
        area.draw(&Rectangle::new(
            [(x, 6), (x + 16, 20)],
            BLACK.stroke_width(1),
        ))
        .map_err(pe)?;
        area.draw(&Text::new(
            name.to_string(),
            (x + 20, 6),
            ("sans-serif", 13),
        ))
        .map_err(pe)?;
    }
    Ok(())
}

/// The legend label of a method's route: its name, cost and length.
pub(crate) fn label(m: Method, kind: CostKind, r: &super::query::PlanRecord) -> String {
    format!(
        "{m}: {} {}, L {} m",
        kind.symbol(),
        kind.of(r).map_or("—".to_string(), |c| f(c, 3)),
        f(r.row.length_m, 2)
    )
}

/// Which per-map figure: its file stem (`fig-{stem}-per-map.png`) and the setting
/// named in its title (e.g. `policy A` or `w_s 4, 6°/6°`).
pub(crate) struct PerMap<'a> {
    /// File stem.
    pub stem: &'a str,
    /// The setting shown.
    pub setting: &'a str,
}

/// Per-map small multiples of a family: one panel per variant with every shown
/// method's route; the panel title gives each method's cost.
pub(crate) fn small_multiples(
    opts: &RunOptions,
    fam: &FamilyRows<'_>,
    shown: &[Method],
    scen: &[ScenarioMap],
    which: &PerMap<'_>,
) -> Result<Option<String>> {
    let shown: Vec<(Method, &[&super::query::PlanRecord])> = shown
        .iter()
        .filter_map(|&m| fam.of(m).map(|l| (m, l)))
        .collect();
    let n = shown.iter().map(|(_, l)| l.len()).min().unwrap_or(0);
    if n == 0 {
        return Ok(None);
    }
    plot::register_font();
    let name = format!("fig-{}-per-map.png", which.stem);
    let cols = 4.min(n);
    let rows = n.div_ceil(cols);
    let (pw, ph) = (430u32, 300u32);
    let path = opts.out.join(&name);
    let root =
        BitMapBackend::new(&path, (pw * cols as u32, ph * rows as u32 + 40)).into_drawing_area();
    root.fill(&WHITE).map_err(pe)?;
    let (top, body) = root.split_vertically(40);
    // The style key across the top.
    let mut x = 10;
    for (m, _) in &shown {
        let st = style(*m);
        let seg = |a: i32, b: i32| {
            PathElement::new(
                vec![(a, 20), (b, 20)],
                st.colour.stroke_width(st.width.max(2)),
            )
        };
        match st.dash {
            None => top.draw(&seg(x, x + 40)).map_err(pe)?,
            Some((on, off)) => {
                let mut s = 0;
                while s < 40 {
                    top.draw(&seg(x + s, x + (s + on).min(40))).map_err(pe)?;
                    s += on + off;
                }
            }
        }
        top.draw(&Text::new(
            m.name().to_string(),
            (x + 46, 13),
            ("sans-serif", 15),
        ))
        .map_err(pe)?;
        x += 60 + 9 * m.name().len() as i32;
    }
    top.draw(&Text::new(
        format!(
            "{} ({}), every variant; cost {} per method in each title{}",
            fam.family.name(),
            which.setting,
            fam.kind.symbol(),
            if fam.kind == CostKind::Attitude {
                format!("; {RELIEF_KEY}")
            } else {
                String::new()
            }
        ),
        (x + 10, 13),
        ("sans-serif", 15),
    ))
    .map_err(pe)?;
    let areas = body.split_evenly((rows, cols));
    for (i, area) in areas.iter().enumerate().take(n) {
        let v = variant_of(shown[0].1[i]);
        let Some(sm) = scen
            .iter()
            .find(|s| s.family == fam.family && s.variant == v)
        else {
            continue;
        };
        let drawn: Vec<Drawn<'_>> = shown
            .iter()
            .map(|(m, l)| Drawn {
                method: *m,
                poses: &l[i].route,
                label: String::new(),
            })
            .collect();
        let costs: Vec<String> = shown
            .iter()
            .map(|(m, l)| {
                format!(
                    "{} {}",
                    short(*m),
                    fam.kind.of(l[i]).map_or("—".to_string(), |c| f(c, 3))
                )
            })
            .collect();
        let s = sm.start();
        panel(
            area,
            &sm.map,
            fam.kind == CostKind::Attitude,
            &format!("v{v}: {}", costs.join(" · ")),
            &drawn,
            ((s.x_m, s.y_m), sm.goal()),
            (13, 0.7),
            false,
        )?;
    }
    root.present().map_err(pe)?;
    Ok(Some(format!(
        "![{fam} per map]({name})\n\n*{fam} ({}): every variant, one panel each; line style per method as in the key; {} per method in each panel's title.*",
        which.setting,
        fam.kind.symbol(),
        fam = fam.family.name()
    )))
}

/// Methods with their records (map order).
pub(crate) type MethodRecords<'a> = Vec<(Method, Vec<&'a super::query::PlanRecord>)>;

/// A "Per-map routes" section of the joint-bank studies: one small-multiples figure
/// per (file stem, setting, the methods' records of that setting in map order), or a
/// note that figures were not drawn.
pub(crate) fn per_map_section(
    opts: &RunOptions,
    no_figures: bool,
    scen: &[ScenarioMap],
    sets: Vec<(&str, &str, MethodRecords<'_>)>,
) -> Result<String> {
    let mut md = String::from("## Per-map routes\n\n");
    if no_figures {
        md.push_str("(figures not drawn: `--no-figures`)\n");
        return Ok(md);
    }
    for (stem, setting, lists) in sets {
        let which = PerMap { stem, setting };
        let shown: Vec<Method> = lists.iter().map(|(m, _)| *m).collect();
        let fam = FamilyRows {
            family: terrain::scenario::Family::JointBank,
            kind: CostKind::Surface,
            lists,
            bc_tie: Vec::new(),
        };
        if let Some(line) = small_multiples(opts, &fam, &shown, scen, &which)? {
            md.push_str(&line);
            md.push_str("\n\n");
        }
    }
    Ok(md)
}

/// A short name for panel titles.
fn short(m: Method) -> &'static str {
    match m {
        Method::Baseline => "BL",
        Method::NoSurface => "NS",
        Method::SlopeMagnitude => "SM",
        Method::HeadingAverage => "HA",
        Method::CenterCell => "CC",
        Method::CenterSurface => "CS",
        Method::BodyCenter => "BC",
        Method::BodyContacts => "BK",
        Method::Vctp => "VCTP",
    }
}
/// One curve of a sensitivity figure: the statistic at each swept value, and the
/// grade there (colour of the marker).
pub(crate) struct Curve {
    /// Panel title (the swept input).
    pub title: String,
    /// x label.
    pub x_label: String,
    /// Points (x, statistic, grade index 0 reproduced / 1 direction / 2 not).
    pub points: Vec<(f64, f64, usize)>,
    /// The scene's (calibrated or declared) value of the input.
    pub nominal: f64,
}

/// A sensitivity figure: one panel per swept input, the finding's statistic
/// against the input, zero and the paper's value with its band shaded, the
/// nominal input as a dashed vertical line, markers coloured by grade.
pub(crate) fn sensitivity_figure(
    path: &Path,
    title: &str,
    y_label: &str,
    (paper, band): (f64, (f64, f64)),
    curves: &[Curve],
) -> Result<()> {
    plot::register_font();
    let cols = curves.len().clamp(1, 3);
    let rows = curves.len().div_ceil(cols).max(1);
    let root =
        BitMapBackend::new(path, (440 * cols as u32, 320 * rows as u32 + 58)).into_drawing_area();
    root.fill(&WHITE).map_err(pe)?;
    let (top, body) = root.split_vertically(58);
    top.draw(&Text::new(title.to_string(), (10, 8), ("sans-serif", 17)))
        .map_err(pe)?;
    top.draw(&Text::new(
        "green line: the paper's value, shaded: its band; dashed: the value sim uses; markers: green reproduced, orange direction only, red not reproduced",
        (10, 34),
        ("sans-serif", 12),
    ))
    .map_err(pe)?;
    let grade_colour = [
        RGBColor(0, 158, 115),
        RGBColor(230, 159, 0),
        RGBColor(200, 30, 30),
    ];
    for (c, area) in curves.iter().zip(body.split_evenly((rows, cols))) {
        let xs = c.points.iter().map(|p| p.0).chain([c.nominal]);
        let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
        let ys = c
            .points
            .iter()
            .map(|p| p.1)
            .filter(|y| y.is_finite())
            .chain([0.0, paper, band.0, band.1]);
        let (y0, y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(y), b.max(y))
        });
        let (dx, dy) = (((x1 - x0) * 0.05).max(1e-6), ((y1 - y0) * 0.08).max(1e-6));
        let mut chart = ChartBuilder::on(&area)
            .caption(&c.title, ("sans-serif", 15))
            .margin(8)
            .x_label_area_size(34)
            .y_label_area_size(52)
            .build_cartesian_2d(x0 - dx..x1 + dx, y0 - dy..y1 + dy)
            .map_err(pe)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(c.x_label.as_str())
            .y_desc(y_label)
            .label_style(("sans-serif", 11))
            .draw()
            .map_err(pe)?;
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(x0 - dx, band.0), (x1 + dx, band.1)],
                RGBColor(0, 158, 115).mix(0.15).filled(),
            )))
            .map_err(pe)?;
        let hline = |y: f64, st: ShapeStyle| PathElement::new(vec![(x0 - dx, y), (x1 + dx, y)], st);
        chart
            .draw_series(std::iter::once(hline(0.0, BLACK.stroke_width(1))))
            .map_err(pe)?;
        chart
            .draw_series(std::iter::once(hline(
                paper,
                RGBColor(0, 158, 115).stroke_width(2),
            )))
            .map_err(pe)?;
        chart
            .draw_series(DashedLineSeries::new(
                vec![(c.nominal, y0 - dy), (c.nominal, y1 + dy)],
                6,
                4,
                RGBColor(100, 100, 100).stroke_width(1),
            ))
            .map_err(pe)?;
        let pts: Vec<(f64, f64)> = c
            .points
            .iter()
            .filter(|p| p.1.is_finite())
            .map(|p| (p.0, p.1))
            .collect();
        chart
            .draw_series(LineSeries::new(pts, RGBColor(0, 114, 178).stroke_width(2)))
            .map_err(pe)?;
        chart
            .draw_series(
                c.points
                    .iter()
                    .filter(|p| p.1.is_finite())
                    .map(|p| Circle::new((p.0, p.1), 5, grade_colour[p.2.min(2)].filled())),
            )
            .map_err(pe)?;
    }
    root.present().map_err(pe)?;
    Ok(())
}
