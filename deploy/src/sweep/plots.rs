//! The sweep's figures: `sweep.svg/png` (line plots along the first axis, one line per
//! combination of the others) and, with two axes or more, `heatmap.svg/png` (the first two axes;
//! each cell the best point over the other axes).

use super::grid::{describe, Axis};
use super::point::PointResult;
use crate::report::claims;
use crate::report::ecdf_plot::{colour, register_font};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

const SIZE: (u32, u32) = (1400, 1000);
/// Lines with a legend entry; more than this get lines only.
const MAX_LEGEND: usize = 12;

/// What a panel plots of a point.
type Value = Box<dyn Fn(&PointResult) -> Option<f64>>;

struct Panel {
    title: String,
    y_max: f64,
    value: Value,
}

fn panels(points: &[PointResult], against_paper: bool) -> Vec<Panel> {
    let largest = points
        .iter()
        .flat_map(|p| p.summaries.iter().map(|s| s.robots))
        .max()
        .unwrap_or(0);
    let frac = move |title: &str, f: fn(&crate::report::SizeSummary) -> f64| Panel {
        title: format!("{title} ({largest} robots)"),
        y_max: 1.0,
        value: Box::new(move |p: &PointResult| p.size(largest).map(f)),
    };
    let longest = points
        .iter()
        .filter_map(|p| p.size(largest).and_then(|s| s.median_reach_s[1]))
        .fold(60.0f64, f64::max);
    let mut out = vec![
        frac("detected", |s| s.detected),
        frac("reached 50 %", |s| s.reach[1]),
        Panel {
            title: format!("median to 50 % of {largest} robots, s"),
            y_max: (longest / 50.0).ceil() * 50.0,
            value: Box::new(move |p: &PointResult| {
                p.size(largest).and_then(|s| s.median_reach_s[1])
            }),
        },
    ];
    out.push(if against_paper {
        let worst = points
            .iter()
            .map(|p| p.score())
            .filter(|s| s.is_finite())
            .fold(1.0f64, f64::max);
        Panel {
            title: "distance to the paper's claims (score)".into(),
            y_max: worst.ceil(),
            value: Box::new(|p: &PointResult| Some(claims::score(&p.claims))),
        }
    } else {
        let most = points
            .iter()
            .map(|p| p.location_changes_per_robot_hour)
            .fold(1.0f64, f64::max);
        Panel {
            title: "location changes per robot-hour".into(),
            y_max: (most / 5.0).ceil() * 5.0,
            value: Box::new(|p: &PointResult| Some(p.location_changes_per_robot_hour)),
        }
    });
    out
}

/// The points of one line: same values on every axis but the first.
fn lines(points: &[PointResult]) -> Vec<(String, Vec<&PointResult>)> {
    let mut out: Vec<(String, Vec<&PointResult>)> = Vec::new();
    for p in points {
        let key = describe(&p.point[1.min(p.point.len())..]);
        match out.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push(p),
            None => out.push((key, vec![p])),
        }
    }
    out
}

fn draw_lines<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    axes: &[Axis],
    points: &[PointResult],
    against_paper: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plotting: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let first = &axes[0];
    let n = first.values.len();
    let groups = lines(points);
    for (area, panel) in root
        .split_evenly((2, 2))
        .iter()
        .zip(panels(points, against_paper))
    {
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(55)
            .build_cartesian_2d(-0.25..(n as f64 - 0.75), 0.0..panel.y_max)
            .map_err(err)?;
        let labels = first.values.clone();
        chart
            .configure_mesh()
            .x_desc(first.flag.as_str())
            .x_labels(n.max(2))
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    labels.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .label_style(("sans-serif", 15))
            .draw()
            .map_err(err)?;
        for (li, (label, group)) in groups.iter().enumerate() {
            let col = colour(li);
            let pts: Vec<(f64, f64)> = group
                .iter()
                .filter_map(|p| {
                    let x = first
                        .values
                        .iter()
                        .position(|v| Some(v.as_str()) == p.value(&first.flag))?;
                    Some((x as f64, (panel.value)(p)?))
                })
                .collect();
            let series = chart
                .draw_series(LineSeries::new(pts.clone(), col.stroke_width(2)))
                .map_err(err)?;
            if groups.len() <= MAX_LEGEND && !label.starts_with('(') {
                series.label(label.clone()).legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2))
                });
            }
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 4, col.filled())))
                .map_err(err)?;
        }
        if groups.len() <= MAX_LEGEND && groups.len() > 1 {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()
                .map_err(err)?;
        }
    }
    root.present().map_err(err)
}

/// The cell value of the heatmap: the best point over the other axes.
fn cell(
    points: &[PointResult],
    a: (&str, &str),
    b: (&str, &str),
    against_paper: bool,
) -> Option<f64> {
    let here = points
        .iter()
        .filter(|p| p.value(a.0) == Some(a.1) && p.value(b.0) == Some(b.1));
    if against_paper {
        here.map(|p| p.score())
            .filter(|s| s.is_finite())
            .reduce(f64::min)
    } else {
        let largest = points
            .iter()
            .flat_map(|p| p.summaries.iter().map(|s| s.robots))
            .max()?;
        here.filter_map(|p| p.size(largest).map(|s| s.reach[1]))
            .reduce(f64::max)
    }
}

fn draw_heatmap<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    axes: &[Axis],
    points: &[PointResult],
    against_paper: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("plotting: {e:?}");
    root.fill(&WHITE).map_err(err)?;
    let (xa, ya) = (&axes[0], &axes[1]);
    let title = if against_paper {
        "distance to the paper's claims (best over the other axes; lower is closer)"
    } else {
        "reached 50 % of the largest swarm (best over the other axes)"
    };
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..xa.values.len() as f64, 0.0..ya.values.len() as f64)
        .map_err(err)?;
    let (xl, yl) = (xa.values.clone(), ya.values.clone());
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(xa.flag.as_str())
        .y_desc(ya.flag.as_str())
        .x_labels(xl.len() * 2 + 1)
        .y_labels(yl.len() * 2 + 1)
        .x_label_formatter(&|x| centre_label(*x, &xl))
        .y_label_formatter(&|y| centre_label(*y, &yl))
        .label_style(("sans-serif", 16))
        .draw()
        .map_err(err)?;
    let values: Vec<(usize, usize, Option<f64>)> = (0..xa.values.len())
        .flat_map(|i| (0..ya.values.len()).map(move |j| (i, j)))
        .map(|(i, j)| {
            let v = cell(
                points,
                (&xa.flag, &xa.values[i]),
                (&ya.flag, &ya.values[j]),
                against_paper,
            );
            (i, j, v)
        })
        .collect();
    let finite: Vec<f64> = values.iter().filter_map(|v| v.2).collect();
    let (lo, hi) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(*v), b.max(*v))
        });
    for (i, j, v) in values {
        let (x, y) = (i as f64, j as f64);
        let fill = match v {
            Some(v) => {
                let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
                // Closest to the paper (or highest reach) is darkest.
                let t = if against_paper { 1.0 - t } else { t };
                let shade = (235.0 - 190.0 * t) as u8;
                RGBColor(shade, shade, 255).filled()
            }
            None => RGBColor(220, 220, 220).filled(),
        };
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(x, y), (x + 1.0, y + 1.0)],
                fill,
            )))
            .map_err(err)?;
        let text = v.map(|v| {
            if against_paper {
                format!("{v:.2}")
            } else {
                format!("{:.0} %", 100.0 * v)
            }
        });
        chart
            .draw_series(std::iter::once(Text::new(
                text.unwrap_or_else(|| "-".into()),
                (x + 0.4, y + 0.5),
                ("sans-serif", 18),
            )))
            .map_err(err)?;
    }
    root.present().map_err(err)
}

fn centre_label(v: f64, labels: &[String]) -> String {
    let k = v - 0.5;
    let i = k.round();
    if (k - i).abs() < 1e-6 && i >= 0.0 {
        labels.get(i as usize).cloned().unwrap_or_default()
    } else {
        String::new()
    }
}

/// Write the figures into `dir`.
pub fn write(
    dir: &Path,
    axes: &[Axis],
    points: &[PointResult],
    against_paper: bool,
) -> Result<Vec<&'static str>, String> {
    if axes.is_empty() || points.is_empty() {
        return Ok(vec![]);
    }
    register_font();
    let mut written = vec!["sweep.svg", "sweep.png"];
    draw_lines(
        SVGBackend::new(&dir.join("sweep.svg"), SIZE).into_drawing_area(),
        axes,
        points,
        against_paper,
    )?;
    draw_lines(
        BitMapBackend::new(&dir.join("sweep.png"), SIZE).into_drawing_area(),
        axes,
        points,
        against_paper,
    )?;
    if axes.len() >= 2 {
        draw_heatmap(
            SVGBackend::new(&dir.join("heatmap.svg"), SIZE).into_drawing_area(),
            axes,
            points,
            against_paper,
        )?;
        draw_heatmap(
            BitMapBackend::new(&dir.join("heatmap.png"), SIZE).into_drawing_area(),
            axes,
            points,
            against_paper,
        )?;
        written.extend(["heatmap.svg", "heatmap.png"]);
    }
    Ok(written)
}
