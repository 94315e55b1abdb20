//! Legends of still pictures: a box of labelled samples, placed in a corner of the plotting
//! area that no curve passes through.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::error::backend;
use crate::stroke::{Clip, crosses};
use crate::{DrawError, Rgb};

/// Width of the curves (and the legend's line samples) in pixels.
pub(crate) const LINE_WIDTH: f64 = 2.0;
/// Legend text size, line height, sample line length, inner padding and distance from the
/// plotting area's edges, in pixels.
pub(crate) const LEGEND_FONT: u32 = 14;
const LEGEND_ROW: f64 = 20.0;
const LEGEND_SAMPLE: f64 = 24.0;
const LEGEND_PAD: f64 = 8.0;
pub(crate) const LEGEND_GAP: f64 = 8.0;
/// How far (pixels) a curve must stay from a legend box placed over the plotting area.
const LEGEND_CLEARANCE: f64 = 4.0;

/// What a legend row shows before its label.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Mark {
    /// A line sample, solid or dashed.
    Line {
        /// Dashed (a reference curve).
        dashed: bool,
    },
    /// A filled disc of this radius (a start marker).
    Disc(i32),
    /// A filled square of this half side (an end marker).
    Square(i32),
    /// A filled triangle of this size (the base).
    Triangle(i32),
}

/// One legend row.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Entry {
    pub(crate) label: String,
    pub(crate) colour: Rgb,
    pub(crate) mark: Mark,
}

/// A plotting area in pixels: `x0 ≤ x ≤ x1`, `y0 ≤ y ≤ y1` (rows from the top).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Area {
    pub(crate) x0: f64,
    pub(crate) y0: f64,
    pub(crate) x1: f64,
    pub(crate) y1: f64,
}

/// Width and height of the legend box of `entries`.
pub(crate) fn size<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    font: &FontDesc,
) -> Result<(f64, f64), DrawError> {
    let mut widest = 0u32;
    for e in entries {
        widest = widest.max(
            root.estimate_text_size(&e.label, &TextStyle::from(font.clone()))
                .map_err(backend)?
                .0,
        );
    }
    Ok((
        2.0 * LEGEND_PAD + LEGEND_SAMPLE + 6.0 + f64::from(widest),
        2.0 * LEGEND_PAD + LEGEND_ROW * entries.len() as f64,
    ))
}

/// The corners where a `w × h` box fits in `area`, in the order they are tried: upper right,
/// upper left, lower right, lower left, then upper and lower middle (top-left corners of the
/// box). Empty if the box does not fit.
fn corners(area: &Area, (w, h): (f64, f64)) -> Vec<(f64, f64)> {
    let (left, right) = (area.x0 + LEGEND_GAP, area.x1 - LEGEND_GAP - w);
    let (top, bottom) = (area.y0 + LEGEND_GAP, area.y1 - LEGEND_GAP - h);
    let middle = 0.5 * (left + right);
    if right < left || bottom < top {
        return Vec::new();
    }
    vec![
        (right, top),
        (left, top),
        (right, bottom),
        (left, bottom),
        (middle, top),
        (middle, bottom),
    ]
}

/// The box at `(x, y)` grown by [`LEGEND_CLEARANCE`].
fn grown((x, y): (f64, f64), (w, h): (f64, f64)) -> Clip {
    let c = LEGEND_CLEARANCE;
    Clip {
        x0: x - c,
        y0: y - c,
        x1: x + w + c,
        y1: y + h + c,
    }
}

/// The top-left corner of a `size` box in a corner of `area` (see [`corners`]) that no curve
/// comes within [`LEGEND_CLEARANCE`] of; `None` if there is none.
pub(crate) fn free_corner(
    area: &Area,
    curves: &[Vec<(f64, f64)>],
    size: (f64, f64),
) -> Option<(f64, f64)> {
    corners(area, size).into_iter().find(|&at| {
        let c = grown(at, size);
        curves.iter().all(|points| !crosses(points, &c))
    })
}

/// [`free_corner`], else the corner whose box holds the fewest curve points (the first of
/// equals), else the upper left of `area`.
pub(crate) fn least_covered_corner(
    area: &Area,
    curves: &[Vec<(f64, f64)>],
    size: (f64, f64),
) -> (f64, f64) {
    if let Some(at) = free_corner(area, curves, size) {
        return at;
    }
    let covered = |at: (f64, f64)| {
        let c = grown(at, size);
        curves
            .iter()
            .flatten()
            .filter(|p| (c.x0..=c.x1).contains(&p.0) && (c.y0..=c.y1).contains(&p.1))
            .count()
    };
    corners(area, size)
        .into_iter()
        .map(|at| (covered(at), at))
        .min_by_key(|(n, _)| *n)
        .map_or((area.x0, area.y0), |(_, at)| at)
}

/// Draws the legend box of `entries` with its top-left corner at `at`.
pub(crate) fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[Entry],
    at: (f64, f64),
    (w, h): (f64, f64),
    font: &FontDesc,
) -> Result<(), DrawError> {
    let (x, y) = (at.0.round() as i32, at.1.round() as i32);
    let (w, h) = (w.round() as i32, h.round() as i32);
    root.draw(&Rectangle::new([(x, y), (x + w, y + h)], WHITE.filled()))
        .map_err(backend)?;
    root.draw(&Rectangle::new([(x, y), (x + w, y + h)], BLACK))
        .map_err(backend)?;
    let pad = LEGEND_PAD as i32;
    for (k, e) in entries.iter().enumerate() {
        let row = y + pad + (LEGEND_ROW * (k as f64 + 0.5)).round() as i32;
        let colour = e.colour.plotters();
        let x_sample = x + pad;
        let sample = LEGEND_SAMPLE as i32;
        let centre = (x_sample + sample / 2, row);
        match e.mark {
            Mark::Line { dashed } => {
                let pieces: Vec<(i32, i32)> = if dashed {
                    vec![(0, 8), (13, sample)]
                } else {
                    vec![(0, sample)]
                };
                for (a, b) in pieces {
                    root.draw(&PathElement::new(
                        vec![(x_sample + a, row), (x_sample + b, row)],
                        colour.stroke_width(LINE_WIDTH as u32),
                    ))
                    .map_err(backend)?;
                }
            }
            Mark::Disc(r) => root
                .draw(&Circle::new(centre, r, colour.filled()))
                .map_err(backend)?,
            Mark::Square(r) => root
                .draw(&Rectangle::new(
                    [(centre.0 - r, row - r), (centre.0 + r, row + r)],
                    colour.filled(),
                ))
                .map_err(backend)?,
            Mark::Triangle(r) => root
                .draw(&TriangleMarker::new(centre, r, colour.filled()))
                .map_err(backend)?,
        }
        let style = font
            .clone()
            .color(&BLACK)
            .pos(Pos::new(HPos::Left, VPos::Center));
        root.draw(&Text::new(
            e.label.as_str(),
            (x_sample + sample + 6, row),
            style,
        ))
        .map_err(backend)?;
    }
    Ok(())
}
