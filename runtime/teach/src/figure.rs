//! Figure 2 drawn: one panel per verb and world, the fraction of successful executions per
//! episode for each method, with one standard deviation as error bars. PNG and SVG, with a
//! bundled font so that a machine without fonts draws the same picture.

use crate::experiment::{Curve, Point};
use crate::method::MethodKind;
use crate::TeachError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

fn colour(curve: &Curve) -> RGBColor {
    match (curve.method, curve.taught.is_some()) {
        (MethodKind::Vfsm, false) => RGBColor(31, 119, 180),
        (MethodKind::Vfsm, true) => RGBColor(44, 160, 44),
        (MethodKind::VfsmSignature, false) => RGBColor(23, 190, 207),
        (MethodKind::VfsmSignature, true) => RGBColor(188, 189, 34),
        (MethodKind::Ml, _) => RGBColor(214, 39, 40),
        (MethodKind::Irl, _) => RGBColor(148, 103, 189),
        (MethodKind::IrlUnpadded, _) => RGBColor(255, 127, 14),
    }
}

fn legend(curve: &Curve) -> String {
    match &curve.taught {
        Some(t) if curve.method == MethodKind::VfsmSignature => {
            format!("VFSM (signature), bootstrapped from {t}")
        }
        Some(t) => format!("VFSM, bootstrapped from {t}"),
        None => match curve.method {
            MethodKind::Vfsm => "VFSM".into(),
            MethodKind::VfsmSignature => "VFSM (signature)".into(),
            MethodKind::Ml => "ML".into(),
            MethodKind::Irl => "IRL".into(),
            MethodKind::IrlUnpadded => "IRL, unpadded".into(),
        },
    }
}

/// The panels: (title, curves in it).
fn panels(curves: &[Curve]) -> Vec<(String, Vec<&Curve>)> {
    let mut out: Vec<(String, Vec<&Curve>)> = Vec::new();
    for c in curves {
        let title = format!("{} ({})", c.verb, c.world.to_uppercase());
        match out.iter_mut().find(|(t, _)| *t == title) {
            Some((_, list)) => list.push(c),
            None => out.push((title, vec![c])),
        }
    }
    out
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    curves: &[Curve],
    points: &[Point],
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let panels = panels(curves);
    let cols = panels.len().clamp(1, 3);
    let rows = panels.len().div_ceil(cols).max(1);
    let areas = root.split_evenly((rows, cols));
    for ((title, members), area) in panels.iter().zip(areas) {
        let last = points
            .iter()
            .filter(|p| members.iter().any(|c| c.id == p.curve))
            .map(|p| p.episode)
            .max()
            .unwrap_or(1);
        let mut chart = ChartBuilder::on(&area)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(35)
            .y_label_area_size(45)
            .build_cartesian_2d(0.5f64..(f64::from(last) + 0.5), -0.05f64..1.05f64)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(if members.iter().any(|c| c.taught.is_some()) {
                "episode (go episodes for the bootstrapped curve)"
            } else {
                "episode"
            })
            .x_labels(last.min(12) as usize)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_desc("fraction successful")
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(|e| e.to_string())?;
        for c in members {
            let colour = colour(c);
            let mine: Vec<&Point> = points.iter().filter(|p| p.curve == c.id).collect();
            let line = mine.iter().map(|p| (f64::from(p.episode), p.success));
            chart
                .draw_series(LineSeries::new(line, colour.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(legend(c))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
            chart
                .draw_series(mine.iter().map(|p| {
                    let x = f64::from(p.episode);
                    ErrorBar::new_vertical(
                        x,
                        (p.success - p.success_sd).max(0.0),
                        p.success,
                        (p.success + p.success_sd).min(1.0),
                        colour.filled(),
                        6,
                    )
                }))
                .map_err(|e| e.to_string())?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .label_font(("sans-serif", 13))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Writes 8-bit RGB `pixels` of `size` as a PNG file.
fn write_png(path: &Path, size: (u32, u32), pixels: &[u8]) -> Result<(), String> {
    let file = std::fs::File::create(path).map_err(|e| e.to_string())?;
    let mut encoder = ::png::Encoder::new(std::io::BufWriter::new(file), size.0, size.1);
    encoder.set_color(::png::ColorType::Rgb);
    encoder.set_depth(::png::BitDepth::Eight);
    let mut writer = encoder.write_header().map_err(|e| e.to_string())?;
    writer.write_image_data(pixels).map_err(|e| e.to_string())?;
    writer.finish().map_err(|e| e.to_string())
}

/// Draws the figure as PNG and SVG.
pub fn write(curves: &[Curve], points: &[Point], png: &Path, svg: &Path) -> Result<(), TeachError> {
    // Registering twice is harmless; the font is embedded so no system font is needed.
    let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    let n = panels(curves).len();
    let cols = n.clamp(1, 3) as u32;
    let rows = n.div_ceil(3).max(1) as u32;
    let size = (420 * cols, 320 * rows);
    let out = |path: &Path, e: String| TeachError::Output {
        path: path.display().to_string(),
        reason: e,
    };
    let mut pixels = vec![0u8; size.0 as usize * size.1 as usize * 3];
    draw(
        BitMapBackend::with_buffer(&mut pixels, size).into_drawing_area(),
        curves,
        points,
    )
    .map_err(|e| out(png, e))?;
    write_png(png, size, &pixels).map_err(|e| out(png, e))?;
    draw(
        SVGBackend::new(svg, size).into_drawing_area(),
        curves,
        points,
    )
    .map_err(|e| out(svg, e))?;
    Ok(())
}
