//! What still pictures share: rendering to RGB or SVG, saving by extension, colours, ranges.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::backend;
use crate::image::write_text;
use crate::output::{StillFormat, check_size, still_format};
use crate::stroke::{self, Stroke};
use crate::{DrawError, Rgb, RgbImage};

/// Colours given to the series (and paths) of a panel in turn: a colour-blind-safe set after
/// Okabe and Ito.
pub const SERIES_COLOURS: [Rgb; 8] = [
    Rgb(0, 114, 178),
    Rgb(213, 94, 0),
    Rgb(0, 158, 115),
    Rgb(204, 121, 167),
    Rgb(230, 159, 0),
    Rgb(86, 180, 233),
    Rgb(0, 0, 0),
    Rgb(240, 228, 66),
];

/// An axis tick label for `v` on an axis spanning `span`: ten significant digits, so that the
/// rounding noise of the tick grid (`0.30000000000000004`) does not show, and `0` for a tick
/// within `10⁻⁹·span` of zero (never `-0` or `1e-17`).
pub fn tick_label(v: f64, span: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 || v.abs() <= 1e-9 * span.abs() {
        return "0".into();
    }
    // Rounded to ten significant digits, then printed in the shortest form that reads back.
    let rounded: f64 = format!("{v:.9e}").parse().unwrap_or(v);
    let a = rounded.abs();
    if (1e-4..1e15).contains(&a) {
        format!("{rounded}")
    } else {
        format!("{rounded:e}")
    }
}

/// The colour of series `k`.
pub(crate) fn series_colour(k: usize) -> RGBColor {
    SERIES_COLOURS[k % SERIES_COLOURS.len()].plotters()
}

/// A still picture that can be drawn on any plotters backend.
pub(crate) trait Figure {
    fn size(&self) -> (u32, u32);
    fn validate(&self) -> Result<(), DrawError>;
    /// Draws axes and text through plotters; returns the curves, drawn over that at
    /// sub-pixel resolution (see [`Stroke`]).
    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<Vec<Stroke>, DrawError>;
}

fn prepare<F: Figure>(figure: &F) -> Result<(u32, u32), DrawError> {
    figure.validate()?;
    let (w, h) = figure.size();
    check_size(w, h)?;
    crate::font::ensure_registered()?;
    Ok((w, h))
}

pub(crate) fn render_rgb<F: Figure>(figure: &F) -> Result<RgbImage, DrawError> {
    let (w, h) = prepare(figure)?;
    let mut image = RgbImage::filled(w, h, Rgb(255, 255, 255));
    let strokes = {
        let root = BitMapBackend::with_buffer(image.data_mut(), (w, h)).into_drawing_area();
        let strokes = figure.draw(&root)?;
        root.present().map_err(backend)?;
        strokes
    };
    for s in &strokes {
        stroke::rasterize(&mut image, s, None);
    }
    Ok(image)
}

pub(crate) fn render_svg<F: Figure>(figure: &F) -> Result<String, DrawError> {
    let (w, h) = prepare(figure)?;
    let mut svg = String::new();
    let strokes = {
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        let strokes = figure.draw(&root)?;
        root.present().map_err(backend)?;
        strokes
    };
    let curves: String = strokes.iter().map(|s| stroke::svg_element(s, "")).collect();
    let end = svg.rfind("</svg>").unwrap_or(svg.len());
    svg.insert_str(end, &curves);
    Ok(svg)
}

pub(crate) fn save<F: Figure>(figure: &F, path: &Path) -> Result<(), DrawError> {
    match still_format(path)? {
        StillFormat::Png => render_rgb(figure)?.save_png(path),
        StillFormat::Svg => write_text(path, &render_svg(figure)?),
    }
}

/// A range that shows `[lo, hi]` with 5 % room on each side, or ±1 (or ±10 %) around a constant.
pub(crate) fn padded_range(lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 1e-12 * lo.abs().max(hi.abs()) && span > 0.0 {
        (lo - 0.05 * span, hi + 0.05 * span)
    } else {
        let half = if lo.abs() > 0.0 { 0.1 * lo.abs() } else { 1.0 };
        (lo - half, hi + half)
    }
}

/// Minimum and maximum of some values (`None` if there are none).
pub(crate) fn min_max(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values.into_iter().fold(None, |acc, v| match acc {
        None => Some((v, v)),
        Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
    })
}
