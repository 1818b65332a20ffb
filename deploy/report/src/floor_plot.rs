//! The paper's Figure 1: the floor plans with a swarm at its start (`environments.svg/png`): rooms
//! and corridor, walls, doors, the robots where the first run of the largest swarm places them,
//! and the people at their start.

use super::ecdf_plot::{colour, register_font};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use protocol::{FloorPlan, LocationKind, Pose};
use std::path::Path;
use std::sync::Arc;

const SIZE: (u32, u32) = (1400, 1100);

/// One panel: a plan and who stands where at the start.
pub struct Scene {
    pub plan: Arc<FloorPlan>,
    pub robots: Vec<Pose>,
    pub robot_radius: f64,
    pub people: Vec<(String, f64, f64)>,
}

/// The scene at t = 0 of a world built like the experiment builds it.
pub fn scene(
    plan: Arc<FloorPlan>,
    world: &world_service::WorldConfig,
    robots: usize,
    seed: u64,
) -> Result<Scene, String> {
    let w = world_service::World::new(plan.clone(), world.clone(), robots, seed)
        .map_err(|e| format!("environment {}: {e}", plan.name))?;
    Ok(Scene {
        robots: w.robot_ids().filter_map(|id| w.pose(id)).collect(),
        robot_radius: world.robot.radius,
        people: w
            .people()
            .iter()
            .map(|p| (p.person.0.clone(), p.x, p.y))
            .collect(),
        plan,
    })
}

fn fill(kind: LocationKind, i: usize) -> RGBAColor {
    match kind {
        LocationKind::Corridor => RGBColor(225, 225, 225).to_rgba(),
        _ => colour(i).mix(0.18),
    }
}

fn draw_scene<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, s: &Scene) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plotting: {e:?}");
    let (lo, hi) = s.plan.bounds();
    let (pw, ph) = area.dim_in_pixel();
    // Equal scale on both axes: widen the shorter range to the panel's aspect.
    let (mut w, mut h) = (hi.x - lo.x + 1.0, hi.y - lo.y + 1.0);
    let aspect = f64::from(pw.max(1)) / f64::from(ph.max(1)) * 0.92;
    if w / h < aspect {
        w = h * aspect;
    } else {
        h = w / aspect;
    }
    let (cx, cy) = ((lo.x + hi.x) / 2.0, (lo.y + hi.y) / 2.0);
    let mut chart = ChartBuilder::on(area)
        .caption(
            format!("environment {} ({} robots)", s.plan.name, s.robots.len()),
            ("sans-serif", 22),
        )
        .margin(10)
        .build_cartesian_2d(cx - w / 2.0..cx + w / 2.0, cy - h / 2.0..cy + h / 2.0)
        .map_err(err)?;
    for (i, l) in s.plan.locations.iter().enumerate() {
        let pts: Vec<(f64, f64)> = l.polygon.iter().map(|p| (p.x, p.y)).collect();
        chart
            .draw_series(std::iter::once(Polygon::new(pts.clone(), fill(l.kind, i))))
            .map_err(err)?;
        // The name in the location's top-left corner, clear of the people and robots in it.
        let (x0, y1) = pts
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(x, y), p| {
                (x.min(p.0), y.max(p.1))
            });
        chart
            .draw_series(std::iter::once(Text::new(
                l.name.clone(),
                (x0 + 0.12, y1 - 0.08),
                ("sans-serif", 15)
                    .into_font()
                    .color(&RGBColor(80, 80, 80))
                    .pos(Pos::new(HPos::Left, VPos::Top)),
            )))
            .map_err(err)?;
    }
    for wall in &s.plan.walls {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(wall.a.x, wall.a.y), (wall.b.x, wall.b.y)],
                BLACK.stroke_width(3),
            )))
            .map_err(err)?;
    }
    for d in &s.plan.doors {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![
                    (d.segment.a.x, d.segment.a.y),
                    (d.segment.b.x, d.segment.b.y),
                ],
                RGBColor(44, 160, 44).stroke_width(2),
            )))
            .map_err(err)?;
    }
    // A scale bar under the plan's left edge.
    let bar = if hi.x - lo.x > 8.0 { 2.0 } else { 1.0 };
    let y_bar = lo.y - 0.35;
    chart
        .draw_series([
            PathElement::new(
                vec![(lo.x, y_bar), (lo.x + bar, y_bar)],
                BLACK.stroke_width(3),
            ),
            PathElement::new(
                vec![(lo.x, y_bar - 0.1), (lo.x, y_bar + 0.1)],
                BLACK.stroke_width(2),
            ),
            PathElement::new(
                vec![(lo.x + bar, y_bar - 0.1), (lo.x + bar, y_bar + 0.1)],
                BLACK.stroke_width(2),
            ),
        ])
        .map_err(err)?;
    chart
        .draw_series(std::iter::once(Text::new(
            format!("{bar} m"),
            (lo.x + bar + 0.15, y_bar),
            ("sans-serif", 14)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center)),
        )))
        .map_err(err)?;
    let px_per_m = f64::from(pw) / w;
    let r = ((s.robot_radius * px_per_m).round() as i32).max(3);
    for p in &s.robots {
        let tip = (
            p.x + 2.0 * s.robot_radius * p.theta.cos(),
            p.y + 2.0 * s.robot_radius * p.theta.sin(),
        );
        chart
            .draw_series([EmptyElement::at((p.x, p.y))
                + Circle::new((0, 0), r, RGBColor(31, 119, 180).filled())])
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(p.x, p.y), tip],
                BLACK.stroke_width(2),
            )))
            .map_err(err)?;
    }
    for (name, x, y) in &s.people {
        chart
            .draw_series([EmptyElement::at((*x, *y))
                + Cross::new((0, 0), 7, RGBColor(214, 39, 40).stroke_width(3))
                + Text::new(name.clone(), (8, -8), ("sans-serif", 15))])
            .map_err(err)?;
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, scenes: &[Scene]) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plotting: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let (_, height) = root.dim_in_pixel();
    let (plans, key) = root.split_vertically(height.saturating_sub(LEGEND_PX));
    let cols = (scenes.len() as f64).sqrt().ceil().max(1.0) as usize;
    let rows = scenes.len().div_ceil(cols).max(1);
    for (area, s) in plans.split_evenly((rows, cols)).iter().zip(scenes) {
        draw_scene(area, s)?;
    }
    legend(&key).map_err(err)?;
    root.present().map_err(err)
}

/// Height of the legend strip under the plans, px.
const LEGEND_PX: u32 = 40;

/// What the marks mean: robot (with its heading), person, door, wall.
fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let font = ("sans-serif", 16)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    let y = (LEGEND_PX / 2) as i32;
    let mut x = 30;
    let label = |area: &DrawingArea<DB, Shift>, x: &mut i32, text: &str| {
        let r = area.draw(&Text::new(text.to_string(), (*x + 28, y), font.clone()));
        *x += 28 + 9 * text.len() as i32 + 40;
        r
    };
    area.draw(&Circle::new((x + 8, y), 6, RGBColor(31, 119, 180).filled()))?;
    area.draw(&PathElement::new(
        vec![(x + 8, y), (x + 20, y)],
        BLACK.stroke_width(2),
    ))?;
    label(area, &mut x, "robot (line: heading)")?;
    area.draw(&Cross::new(
        (x + 10, y),
        7,
        RGBColor(214, 39, 40).stroke_width(3),
    ))?;
    label(area, &mut x, "person")?;
    area.draw(&PathElement::new(
        vec![(x, y), (x + 20, y)],
        RGBColor(44, 160, 44).stroke_width(3),
    ))?;
    label(area, &mut x, "door")?;
    area.draw(&PathElement::new(
        vec![(x, y), (x + 20, y)],
        BLACK.stroke_width(3),
    ))?;
    label(area, &mut x, "wall")?;
    Ok(())
}

/// Write the figure as SVG and PNG.
pub fn write(scenes: &[Scene], svg: &Path, png: &Path) -> Result<(), String> {
    register_font();
    draw(SVGBackend::new(svg, SIZE).into_drawing_area(), scenes)?;
    draw(BitMapBackend::new(png, SIZE).into_drawing_area(), scenes)
}

/// The scenes of an experiment: each environment with the first run of its largest swarm.
pub fn experiment_scenes(spec: &swarm_sim::ExperimentSpec) -> Result<Vec<Scene>, String> {
    let largest = spec.sizes.iter().copied().max().unwrap_or(0);
    spec.jobs()
        .into_iter()
        .filter(|&(_, size, run, _)| size == largest && run == 0)
        .map(|(e, size, _, seed)| scene(spec.environments[e].clone(), &spec.world, size, seed))
        .collect()
}
