//! The work–precision plot: run time against L1 density error, log–log, one panel a case and
//! one line a variant, as SVG and PNG with an embedded font.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::runner::Row;
use super::variants::VARIANTS;
use crate::error::{Error, Result};
use crate::verify::CASES;

/// Colours of the variants in the plot (in [`VARIANTS`] order).
const COLOURS: [RGBColor; 12] = [
    RGBColor(0, 0, 0),
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(120, 120, 120),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Registers the embedded DejaVu Sans as plotters' "sans-serif" (once; later calls are no-ops).
pub(crate) fn register_font() -> Result<()> {
    static DONE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *DONE.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular()).is_ok()
    });
    if ok { Ok(()) } else { Err(Error::input("the embedded font does not load")) }
}

fn plot_error<E: std::fmt::Debug>(e: E) -> Error {
    Error::Io { context: "drawing the work–precision plot".into(), source: std::io::Error::other(format!("{e:?}")) }
}

/// Draws run time against L1 density error, one panel a case, one line a variant.
fn draw<DB: DrawingBackend>(root: DrawingArea<DB, plotters::coord::Shift>, rows: &[Row], title: &str) -> Result<()> {
    root.fill(&WHITE).map_err(plot_error)?;
    let (head, body) = root.split_vertically(40);
    head.draw_text(title, &("sans-serif", 22).into_font().color(&BLACK), (20, 10)).map_err(plot_error)?;
    let panels = body.split_evenly((2, 4));
    for (k, panel) in panels.iter().enumerate() {
        if k == CASES.len() {
            // the legend
            let mut y = 30;
            panel.draw_text("variants", &("sans-serif", 18).into_font().color(&BLACK), (20, y)).map_err(plot_error)?;
            for (v, colour) in VARIANTS.iter().zip(COLOURS) {
                y += 28;
                panel
                    .draw(&PathElement::new(vec![(20, y + 8), (60, y + 8)], colour.stroke_width(3)))
                    .map_err(plot_error)?;
                panel.draw_text(v.name, &("sans-serif", 16).into_font().color(&BLACK), (70, y)).map_err(plot_error)?;
            }
            y += 40;
            panel
                .draw_text("x: L1 density error", &("sans-serif", 14).into_font().color(&BLACK), (20, y))
                .map_err(plot_error)?;
            panel
                .draw_text("y: wall-clock seconds", &("sans-serif", 14).into_font().color(&BLACK), (20, y + 20))
                .map_err(plot_error)?;
            continue;
        }
        let Some(case) = CASES.get(k) else { continue };
        let pts: Vec<(&Row, f64, f64)> = rows
            .iter()
            .filter(|r| r.case == case.name)
            .filter_map(|r| r.l1_density.filter(|e| *e > 0.0).map(|e| (r, e, r.wall_s.max(1e-3))))
            .collect();
        if pts.is_empty() {
            panel
                .draw_text(
                    &format!("{}: no finished run", case.name),
                    &("sans-serif", 16).into_font().color(&BLACK),
                    (20, 30),
                )
                .map_err(plot_error)?;
            continue;
        }
        let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, 0.0f64, f64::INFINITY, 0.0f64);
        for (_, x, y) in &pts {
            x0 = x0.min(*x);
            x1 = x1.max(*x);
            y0 = y0.min(*y);
            y1 = y1.max(*y);
        }
        let (x0, x1, y0, y1) = (x0 / 1.4, x1 * 1.4, y0 / 1.6, y1 * 1.6);
        let mut chart = ChartBuilder::on(panel)
            .caption(case.name, ("sans-serif", 18))
            .margin(10)
            .x_label_area_size(34)
            .y_label_area_size(52)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())
            .map_err(plot_error)?;
        chart
            .configure_mesh()
            .x_labels(4)
            .y_labels(5)
            .x_desc("L1 density error")
            .y_desc("wall s")
            .axis_desc_style(("sans-serif", 13))
            .x_label_formatter(&|x| format!("{x:.0e}"))
            .y_label_formatter(&|y| format!("{y:.0e}"))
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(plot_error)?;
        for (v, colour) in VARIANTS.iter().zip(COLOURS) {
            let mut mine: Vec<(usize, f64, f64)> =
                pts.iter().filter(|(r, _, _)| r.variant == v.name).map(|(r, x, y)| (r.particles, *x, *y)).collect();
            if mine.is_empty() {
                continue;
            }
            // joined in order of resolution
            mine.sort_by_key(|p| p.0);
            let line: Vec<(f64, f64)> = mine.iter().map(|p| (p.1, p.2)).collect();
            chart.draw_series(LineSeries::new(line.clone(), colour.stroke_width(2))).map_err(plot_error)?;
            chart.draw_series(line.iter().map(|p| Circle::new(*p, 3, colour.filled()))).map_err(plot_error)?;
        }
    }
    root.present().map_err(plot_error)?;
    Ok(())
}

/// Plot size in pixels.
const PLOT_SIZE: (u32, u32) = (1600, 840);

/// Writes the plot as `work-precision.svg` and `work-precision.png` in `dir`; returns the paths.
pub fn write_plots(dir: &Path, rows: &[Row], title: &str) -> Result<(PathBuf, PathBuf)> {
    register_font()?;
    let svg = dir.join("work-precision.svg");
    let png = dir.join("work-precision.png");
    draw(SVGBackend::new(&svg, PLOT_SIZE).into_drawing_area(), rows, title)?;
    draw(BitMapBackend::new(&png, PLOT_SIZE).into_drawing_area(), rows, title)?;
    Ok((svg, png))
}
