//! PNG plots in the style of the paper's figures, drawn with `plotters`.

use super::error::CliError;
use plotters::coord::combinators::LogCoord;
use plotters::coord::types::RangedCoordu32;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::path::Path;
use std::sync::Once;

/// DejaVu Sans, bundled so that plots have text on any machine (licence in `config/fonts`).
const FONT: &[u8] = include_bytes!("../../config/fonts/DejaVuSans.ttf");

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // A bundled, known-good font cannot fail to parse; if it did, text would be missing only.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

fn plot_err<E: std::fmt::Display>(e: E) -> CliError {
    CliError::new("plot_failed", e.to_string(), 9)
}

/// Draws into an RGB buffer of `size` and writes it to `path` as a PNG with the `png` crate the
/// map loader uses already: plotters' own encoder would bring in the `image` crate, the slowest
/// unit of a fresh build after the DDS stack.
fn to_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(DrawingArea<BitMapBackend<'_>, Shift>) -> Result<(), CliError>,
) -> Result<(), CliError> {
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    draw(BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area())?;
    let file = std::fs::File::create(path).map_err(plot_err)?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(plot_err)?;
    writer.write_image_data(&pixels).map_err(plot_err)?;
    writer.finish().map_err(plot_err)
}

/// One learning curve: a label and the steps of each episode, one series per run.
pub struct Curves<'a> {
    /// Method name.
    pub label: &'a str,
    /// Steps per episode, one vector per run.
    pub runs: Vec<&'a [u64]>,
}

/// Path length per episode, one panel per method (the paper's Figs. 5-7), log scale on y.
pub fn learning_curves(
    path: &Path,
    title: &str,
    curves: &[Curves<'_>],
    optimal: usize,
) -> Result<(), CliError> {
    register_font();
    let cols = if curves.len() > 1 { 2 } else { 1 };
    let rows = curves.len().div_ceil(cols);
    to_png(path, (640 * cols as u32, 400 * rows as u32), |root| {
        root.fill(&WHITE).map_err(plot_err)?;
        let root = root.titled(title, ("sans-serif", 22)).map_err(plot_err)?;
        let panels = root.split_evenly((rows, cols));
        for (i, (c, panel)) in curves.iter().zip(panels.iter()).enumerate() {
            let episodes = c.runs.iter().map(|r| r.len()).max().unwrap_or(1).max(1) as u32;
            let top = c
                .runs
                .iter()
                .flat_map(|r| r.iter())
                .copied()
                .max()
                .unwrap_or(1)
                .max(2) as f64;
            let low = floor(
                c.runs.iter().flat_map(|r| r.iter()).map(|s| *s as f64),
                optimal,
            );
            let frame = CurveFrame {
                caption: (c.label, 18),
                margin: 10,
                y_desc: "path length (steps)",
            };
            let mut chart = curve_chart(panel, &frame, episodes, low, top)?;
            let colour = COLOURS[i % COLOURS.len()];
            for run in &c.runs {
                chart
                    .draw_series(LineSeries::new(
                        run.iter()
                            .enumerate()
                            .map(|(e, s)| (e as u32 + 1, (*s).max(1) as f64)),
                        colour.mix(0.35),
                    ))
                    .map_err(plot_err)?;
            }
            optimum_and_legend(&mut chart, optimal, episodes)?;
        }
        root.present().map_err(plot_err)
    })
}

/// Mean path length per episode of several methods on one chart (the paper's Fig. 8).
pub fn mean_curves(
    path: &Path,
    title: &str,
    curves: &[Curves<'_>],
    optimal: usize,
) -> Result<(), CliError> {
    register_font();
    to_png(path, (900, 500), |root| {
        root.fill(&WHITE).map_err(plot_err)?;
        let means: Vec<Vec<f64>> = curves.iter().map(|c| mean(&c.runs)).collect();
        let episodes = means.iter().map(Vec::len).max().unwrap_or(1).max(2) as u32;
        let top = means.iter().flatten().copied().fold(2.0, f64::max);
        let low = floor(means.iter().flatten().copied(), optimal);
        let frame = CurveFrame {
            caption: (title, 20),
            margin: 12,
            y_desc: "mean path length (steps)",
        };
        let mut chart = curve_chart(&root, &frame, episodes, low, top)?;
        for (i, (c, m)) in curves.iter().zip(&means).enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            chart
                .draw_series(LineSeries::new(
                    m.iter()
                        .enumerate()
                        .map(|(e, v)| (e as u32 + 1, v.max(1.0))),
                    colour.stroke_width(2),
                ))
                .map_err(plot_err)?
                .label(c.label)
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 15, y)], colour.stroke_width(2))
                });
        }
        optimum_and_legend(&mut chart, optimal, episodes)?;
        root.present().map_err(plot_err)
    })
}

type CurveChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordu32, LogCoord<f64>>>;

/// What differs between the curve charts: the caption and its size, the margin, the y label.
struct CurveFrame<'t> {
    caption: (&'t str, u32),
    margin: u32,
    y_desc: &'t str,
}

/// A chart of path lengths per episode on `area`, log scale on y from `low` to above `top`,
/// its mesh drawn.
fn curve_chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    frame: &CurveFrame<'_>,
    episodes: u32,
    low: f64,
    top: f64,
) -> Result<CurveChart<'a, 'b>, CliError> {
    let mut chart = ChartBuilder::on(area)
        .caption(frame.caption.0, ("sans-serif", frame.caption.1))
        .margin(frame.margin)
        .x_label_area_size(35)
        .y_label_area_size(55)
        .build_cartesian_2d(1u32..episodes, (low..top * 1.2).log_scale())
        .map_err(plot_err)?;
    chart
        .configure_mesh()
        .x_desc("episode")
        .y_desc(frame.y_desc)
        .draw()
        .map_err(plot_err)?;
    Ok(chart)
}

/// The A* optimum as a horizontal line, and the legend.
fn optimum_and_legend<'a, 'b: 'a>(
    chart: &mut CurveChart<'a, 'b>,
    optimal: usize,
    episodes: u32,
) -> Result<(), CliError> {
    let y = optimal.max(1) as f64;
    chart
        .draw_series(LineSeries::new([(1, y), (episodes, y)], BLACK))
        .map_err(plot_err)?
        .label(format!("A* optimum ({optimal})"))
        .legend(|(x, y)| PathElement::new([(x, y), (x + 15, y)], BLACK));
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(plot_err)
}

/// Bottom of a log axis: a little below the smallest value and the optimum.
fn floor(values: impl Iterator<Item = f64>, optimal: usize) -> f64 {
    let min = values.fold(optimal.max(1) as f64, f64::min);
    (min * 0.7).max(0.5)
}

fn mean(runs: &[&[u64]]) -> Vec<f64> {
    let len = runs.iter().map(|r| r.len()).max().unwrap_or(0);
    (0..len)
        .map(|e| {
            let v: Vec<f64> = runs
                .iter()
                .filter_map(|r| r.get(e))
                .map(|s| *s as f64)
                .collect();
            v.iter().sum::<f64>() / v.len().max(1) as f64
        })
        .collect()
}

/// Grouped bars: episodes to convergence per goal, one bar per method (the paper's Fig. 9).
/// `None` (not converged) is drawn as a hollow bar at the episode budget.
pub fn grouped_bars(
    path: &Path,
    title: &str,
    labels: &[&str],
    values: &[Vec<Option<u32>>],
    budget: u32,
) -> Result<(), CliError> {
    register_font();
    let groups = values.first().map_or(0, Vec::len).max(1);
    to_png(path, (1000, 480), |root| {
        root.fill(&WHITE).map_err(plot_err)?;
        let top = values
            .iter()
            .flatten()
            .map(|v| v.unwrap_or(budget))
            .max()
            .unwrap_or(1)
            .max(1) as f64;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(35)
            .y_label_area_size(55)
            .build_cartesian_2d(0f64..groups as f64 + 1.0, 0f64..top * 1.1)
            .map_err(plot_err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_desc("goal")
            .y_desc("episodes to convergence")
            .x_labels(groups.min(25))
            .x_label_formatter(&|x| format!("{}", x.round() as i64))
            .draw()
            .map_err(plot_err)?;
        let width = 0.8 / labels.len().max(1) as f64;
        for (m, (label, series)) in labels.iter().zip(values).enumerate() {
            let colour = COLOURS[m % COLOURS.len()];
            chart
                .draw_series(series.iter().enumerate().map(|(g, v)| {
                    let x0 = g as f64 + 1.0 - 0.4 + m as f64 * width;
                    let style = if v.is_some() {
                        colour.filled()
                    } else {
                        colour.stroke_width(1)
                    };
                    Rectangle::new([(x0, 0.0), (x0 + width, v.unwrap_or(budget) as f64)], style)
                }))
                .map_err(plot_err)?
                .label(*label)
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 12, y + 5)], colour.filled())
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(plot_err)?;
        root.present().map_err(plot_err)
    })
}
