//! The paper's Figure 2: empirical CDFs of the time to detect an event and to propagate it to
//! 25 / 50 / 75 % of the swarm, one curve per swarm size, y = fraction of *all* events (so a curve
//! plateaus at the fraction of events that ever got there).

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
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

pub fn register_font() {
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

pub fn colour(i: usize) -> RGBColor {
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

/// The paper's reference marks on each panel: `(fraction of events, label)` and
/// `(seconds, label)`, from its Sec. II.
type Marks = (
    &'static [(f64, &'static str)],
    &'static [(f64, &'static str)],
);
const PAPER_MARKS: [Marks; 4] = [
    (
        &[
            (0.65, "paper: > 65 % (all sizes)"),
            (0.90, "paper: 90 % (12 robots)"),
        ],
        &[(50.0, "paper: most within 50 s")],
    ),
    (&[(0.70, "paper: ~70 % (8 and 12 robots)")], &[]),
    (
        &[(0.65, "paper: 65 % (12 robots)")],
        &[(250.0, "paper: typically 250 s")],
    ),
    (
        &[(0.50, "paper: > 50 % (12 robots)")],
        &[(250.0, "paper: typically 250 s")],
    ),
];

/// Every panel's time axis ends here (the run length of the paper) unless a delay is longer, so
/// the figures of every preset read on the same scale.
const X_MAX_S: f64 = 600.0;
/// Where the detection panel's logarithmic axis starts: detections at the event's instant are
/// drawn here.
const LOG_X_MIN_S: f64 = 0.1;

const MARK: RGBColor = RGBColor(110, 110, 110);

/// One panel's curves and marks, on a linear or a logarithmic time axis.
fn panel<'a, DB: DrawingBackend + 'a, X>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, RangedCoordf64>>,
    curves: &[Curve],
    marks: &Marks,
    (x_min, x_max): (f64, f64),
) -> Result<(), String>
where
    DB::ErrorType: 'static,
    X: Ranged<ValueType = f64>,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plotting: {e:?}");
    let dash = |pts: Vec<(f64, f64)>| DashedLineSeries::new(pts, 8, 6, MARK.stroke_width(2));
    for (y, label) in marks.0 {
        chart
            .draw_series(dash(vec![(x_min, *y), (x_max, *y)]))
            .map_err(err)?;
        chart
            .draw_series(std::iter::once(Text::new(
                *label,
                (x_min, *y),
                ("sans-serif", 14)
                    .into_font()
                    .color(&MARK)
                    .pos(Pos::new(HPos::Left, VPos::Bottom)),
            )))
            .map_err(err)?;
    }
    for (x, label) in marks.1 {
        chart
            .draw_series(dash(vec![(*x, 0.0), (*x, 1.0)]))
            .map_err(err)?;
        // Labelled at the top, clear of the legend in the lower right.
        chart
            .draw_series(std::iter::once(Text::new(
                format!(" {label}"),
                (*x, 0.995),
                ("sans-serif", 14)
                    .into_font()
                    .color(&MARK)
                    .pos(Pos::new(HPos::Left, VPos::Top)),
            )))
            .map_err(err)?;
    }
    for (i, c) in curves.iter().enumerate() {
        let col = colour(i);
        let pts = step_points(c, x_max)
            .into_iter()
            .map(|(x, y)| (x.max(x_min), y));
        chart
            .draw_series(LineSeries::new(pts, col.stroke_width(3)))
            .map_err(err)?
            .label(format!("{} robots ({} events)", c.robots, c.events))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], col.stroke_width(3)));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::LowerRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 16))
        .draw()
        .map_err(err)
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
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
        .fold(X_MAX_S, |a, b| a.max(*b));
    let x_max = (longest / 60.0).ceil() * 60.0;
    root.fill(&WHITE).map_err(err)?;
    let root = root.titled(title, ("sans-serif", 20)).map_err(err)?;
    for (k, (area, (name, curves))) in root
        .split_evenly((2, 2))
        .iter()
        .zip(PANELS.iter().zip(panels))
        .enumerate()
    {
        let mut builder = ChartBuilder::on(area);
        builder
            .caption(*name, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(55);
        let mesh = |x_desc: &str| (x_desc.to_string(), ("sans-serif", 16));
        if k == 0 {
            // Detection spans 0.1 s to minutes: a log axis shows its spread.
            let mut chart = builder
                .build_cartesian_2d((LOG_X_MIN_S..x_max).log_scale(), 0.0..1.0)
                .map_err(err)?;
            let (x_desc, font) = mesh("seconds after the event (log)");
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc("fraction of events")
                .label_style(font)
                .draw()
                .map_err(err)?;
            panel(&mut chart, curves, &PAPER_MARKS[k], (LOG_X_MIN_S, x_max))?;
        } else {
            let mut chart = builder
                .build_cartesian_2d(0.0..x_max, 0.0..1.0)
                .map_err(err)?;
            let (x_desc, font) = mesh("seconds after the event");
            chart
                .configure_mesh()
                .x_desc(x_desc)
                .y_desc("fraction of events")
                .label_style(font)
                .draw()
                .map_err(err)?;
            panel(&mut chart, curves, &PAPER_MARKS[k], (0.0, x_max))?;
        }
    }
    root.present().map_err(err)
}

/// Write the figure as SVG and PNG, titled `title` (what produced it: preset, reading, seeds).
pub fn write(results: &[RunResult], title: &str, svg: &Path, png: &Path) -> Result<(), String> {
    register_font();
    let panels = curves(results);
    draw(
        SVGBackend::new(svg, SIZE).into_drawing_area(),
        title,
        &panels,
    )?;
    draw(
        BitMapBackend::new(png, SIZE).into_drawing_area(),
        title,
        &panels,
    )
}
