//! The paper's Figure 2: empirical CDFs of the time to detect an event and to propagate it to
//! 25 / 50 / 75 % of the swarm, one curve per swarm size, y = fraction of *all* events (so a curve
//! plateaus at the fraction of events that ever got there).

use plotters::coord::Shift;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Once;
use swarm_sim::experiment::RunResult;

const PANELS: [&str; 4] = [
    "a) detection",
    "b) 25 % of the swarm",
    "c) 50 % of the swarm",
    "d) 75 % of the swarm",
];
const SIZE: (u32, u32) = (1200, 900);

/// One curve: swarm size, number of events, sorted delays of the events that got there.
pub struct Curve {
    pub robots: usize,
    pub events: usize,
    pub delays: Vec<f64>,
}

/// Curves per panel, from the runs.
pub fn curves(results: &[RunResult]) -> [Vec<Curve>; 4] {
    let mut by_size: BTreeMap<usize, Vec<&RunResult>> = BTreeMap::new();
    for r in results {
        by_size.entry(r.robots).or_default().push(r);
    }
    std::array::from_fn(|panel| {
        by_size
            .iter()
            .map(|(&robots, runs)| {
                let outcomes: Vec<_> = runs.iter().flat_map(|r| &r.outcomes).collect();
                let mut delays: Vec<f64> = outcomes
                    .iter()
                    .filter_map(|o| {
                        if panel == 0 {
                            o.detect
                        } else {
                            o.reach[panel - 1]
                        }
                    })
                    .collect();
                delays.sort_by(f64::total_cmp);
                Curve {
                    robots,
                    events: outcomes.len(),
                    delays,
                }
            })
            .collect()
    })
}

/// Step-function points of an ECDF over `events` events, extended flat to `x_max`.
pub fn step_points(c: &Curve, x_max: f64) -> Vec<(f64, f64)> {
    let n = c.events.max(1) as f64;
    let mut pts = vec![(0.0, 0.0)];
    for (i, d) in c.delays.iter().enumerate() {
        pts.push((*d, i as f64 / n));
        pts.push((*d, (i + 1) as f64 / n));
    }
    pts.push((x_max, c.delays.len() as f64 / n));
    pts
}

pub(crate) fn register_font() {
    static FONT: Once = Once::new();
    FONT.call_once(|| {
        // The bitmap backend rasterises text itself; give it a font compiled into the binary so
        // PNGs need no system fonts. (SVG text is drawn by the viewer.)
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            epaint_default_fonts::UBUNTU_LIGHT,
        );
    });
}

pub(crate) fn colour(i: usize) -> RGBColor {
    const C: [RGBColor; 6] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
    ];
    C[i % C.len()]
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    panels: &[Vec<Curve>; 4],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plotting: {e:?}");
    let longest = panels
        .iter()
        .flatten()
        .flat_map(|c| c.delays.last())
        .fold(60.0f64, |a, b| a.max(*b));
    let x_max = (longest / 60.0).ceil() * 60.0;
    root.fill(&WHITE).map_err(err)?;
    for (area, (title, curves)) in root
        .split_evenly((2, 2))
        .iter()
        .zip(PANELS.iter().zip(panels))
    {
        let mut chart = ChartBuilder::on(area)
            .caption(*title, ("sans-serif", 24))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(0.0..x_max, 0.0..1.0)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("seconds after the event")
            .y_desc("fraction of events")
            .label_style(("sans-serif", 16))
            .draw()
            .map_err(err)?;
        for (i, c) in curves.iter().enumerate() {
            let col = colour(i);
            chart
                .draw_series(LineSeries::new(step_points(c, x_max), col.stroke_width(3)))
                .map_err(err)?
                .label(format!("{} robots ({} events)", c.robots, c.events))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], col.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 16))
            .draw()
            .map_err(err)?;
    }
    root.present().map_err(err)
}

/// Write the figure as SVG and PNG.
pub fn write(results: &[RunResult], svg: &Path, png: &Path) -> Result<(), String> {
    register_font();
    let panels = curves(results);
    draw(SVGBackend::new(svg, SIZE).into_drawing_area(), &panels)?;
    draw(BitMapBackend::new(png, SIZE).into_drawing_area(), &panels)
}
