//! The static marks around a spatial pane: frame, caption, ticks and axis names in metres (the
//! isometric pane: an axis triad of a stated length), as pixel-space lines and texts that the
//! raster and SVG writers both draw.

use super::{Pane, PaneAxes};
use crate::Rgb;
use crate::plot::tick_label;

/// Horizontal anchor of a text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Across {
    Left,
    Centre,
    Right,
}

/// Vertical anchor of a text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Down {
    Top,
    Middle,
    Bottom,
}

/// One drawn mark, in pixels.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum Mark {
    /// A polyline.
    Line {
        points: Vec<(f64, f64)>,
        colour: Rgb,
        width: u32,
    },
    /// A text anchored at a point.
    Text {
        at: (f64, f64),
        text: String,
        size: u32,
        anchor: (Across, Down),
        colour: Rgb,
    },
}

/// Text sizes of the pane marks, in pixels.
const CAPTION: u32 = 14;
const LABEL: u32 = 12;

/// The round step (1, 2 or 5 × 10ᵏ) nearest above `raw`.
pub(crate) fn nice_step(raw: f64) -> f64 {
    let p = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&s| s >= raw * (1.0 - 1e-12))
        .unwrap_or(10.0 * p)
}

/// The round length (1, 2 or 5 × 10ᵏ) nearest below `raw`.
fn nice_below(raw: f64) -> f64 {
    let p = 10f64.powf(raw.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * p)
        .find(|&s| s <= raw * (1.0 + 1e-12))
        .unwrap_or(p)
}

/// Multiples of a round step inside `[lo, hi]`, about one per `per_px` pixels of `px` pixels.
fn ticks(lo: f64, hi: f64, px: f64, per_px: f64) -> (Vec<f64>, f64) {
    let count = (px / per_px).max(2.0);
    let step = nice_step((hi - lo) / count);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    ((first..=last).map(|k| k as f64 * step).collect(), step)
}

/// A scale bar in the top right corner of a planar picture: a round length (1, 2 or 5 ×
/// 10ᵏ m) of about a fifth of the width, with end ticks, and its length in metres to its left.
fn scale_bar(pane: &Pane, text: Rgb, line: Rgb) -> Vec<Mark> {
    let t = &pane.view;
    let width = f64::from(t.width);
    let length = nice_below(0.2 * width / t.scale());
    let (right, y) = (width - 14.0, 18.0);
    let left = right - length * t.scale();
    let mut out = vec![Mark::Line {
        points: vec![(left, y), (right, y)],
        colour: line,
        width: 2,
    }];
    for x in [left, right] {
        out.push(Mark::Line {
            points: vec![(x, y - 5.0), (x, y + 5.0)],
            colour: line,
            width: 2,
        });
    }
    out.push(Mark::Text {
        at: (left - 8.0, y),
        text: format!("{} m", tick_label(length, length)),
        size: LABEL + 2,
        anchor: (Across::Right, Down::Middle),
        colour: text,
    });
    out
}

/// The ground under the arm (not in a view from above): a line at [`Pane::ground_row`]
/// (never above the bottom `base_bottom` of the base mark) from the leftmost to the
/// rightmost reach, widened by `overhang` pixels, hatched below.
pub(super) fn ground(
    pane: &Pane,
    below: f64,
    base_bottom: f64,
    overhang: f64,
    line: Rgb,
) -> Vec<Mark> {
    if pane.axes.is_some_and(|a| a.view == crate::View::Top) {
        return Vec::new();
    }
    let t = &pane.view;
    let row = pane.ground_row(below).max(base_bottom);
    let (mut x0, mut x1) = (
        t.to_pixel((pane.reach.1, 0.0)).0 - overhang,
        t.to_pixel((pane.reach.2, 0.0)).0 + overhang,
    );
    let (mut bottom, mut limit_left) = (f64::from(t.height), 0.0);
    let mut limit_right = f64::from(t.width);
    if let Some(a) = pane.axes {
        (limit_left, limit_right, bottom) = (a.rect.left, a.rect.right(), a.rect.bottom());
    }
    x0 = x0.max(limit_left + 1.0);
    x1 = x1.min(limit_right - 1.0);
    if row > bottom || x1 <= x0 {
        return Vec::new();
    }
    let mut out = vec![Mark::Line {
        points: vec![(x0, row), (x1, row)],
        colour: line,
        width: 2,
    }];
    let hatch = 7.0f64.min(bottom - row);
    let mut x = x0 + hatch;
    while hatch >= 2.0 && x <= x1 {
        out.push(Mark::Line {
            points: vec![(x, row), (x - hatch, row + hatch)],
            colour: line,
            width: 1,
        });
        x += 10.0;
    }
    out
}

/// The marks of `pane`: for a planar pane a scale bar, for a spatial one its frame, caption
/// and axes. `text` and `line` are the style's text and base colours.
pub(super) fn marks(pane: &Pane, text: Rgb, line: Rgb) -> Vec<Mark> {
    let Some(PaneAxes { view, rect }) = pane.axes else {
        return scale_bar(pane, text, line);
    };
    let t = &pane.view;
    let (l, r, top, b) = (rect.left, rect.right(), rect.top, rect.bottom());
    let mut out = vec![Mark::Line {
        points: vec![(l, top), (r, top), (r, b), (l, b), (l, top)],
        colour: line,
        width: 1,
    }];
    let put = |out: &mut Vec<Mark>, at, s: String, size, anchor| {
        out.push(Mark::Text {
            at,
            text: s,
            size,
            anchor,
            colour: text,
        })
    };
    let centre = 0.5 * (l + r);
    if view.is_axis_aligned() {
        put(
            &mut out,
            (centre, top - 5.0),
            view.caption().to_string(),
            CAPTION,
            (Across::Centre, Down::Bottom),
        );
        let (x_name, y_name) = view.axis_labels();
        let (m_left, m_top) = t.to_metres((l, top));
        let (m_right, m_bottom) = t.to_metres((r, b));
        let (xs, x_step) = ticks(m_left, m_right, rect.width, 70.0);
        for v in xs {
            let px = t.to_pixel((v, 0.0)).0;
            out.push(Mark::Line {
                points: vec![(px, b), (px, b + 4.0)],
                colour: line,
                width: 1,
            });
            put(
                &mut out,
                (px, b + 6.0),
                tick_label(v, 10.0 * x_step),
                LABEL,
                (Across::Centre, Down::Top),
            );
        }
        let (ys, y_step) = ticks(m_bottom, m_top, rect.height, 50.0);
        for v in ys {
            let py = t.to_pixel((0.0, v)).1;
            out.push(Mark::Line {
                points: vec![(l - 4.0, py), (l, py)],
                colour: line,
                width: 1,
            });
            put(
                &mut out,
                (l - 6.0, py),
                tick_label(v, 10.0 * y_step),
                LABEL,
                (Across::Right, Down::Middle),
            );
        }
        put(
            &mut out,
            (centre, b + 22.0),
            x_name.to_string(),
            LABEL,
            (Across::Centre, Down::Top),
        );
        put(
            &mut out,
            (l - super::PANE_LEFT + 4.0, top - 5.0),
            y_name.to_string(),
            LABEL,
            (Across::Left, Down::Bottom),
        );
    } else {
        // An axis triad in the lower left corner, about 40 px long, of a round length.
        let length = nice_below(40.0 / t.scale());
        put(
            &mut out,
            (centre, top - 5.0),
            format!("{}, axes {} m", view.caption(), tick_label(length, length)),
            CAPTION,
            (Across::Centre, Down::Bottom),
        );
        let o = (l + 40.0, b - 30.0);
        for (axis, name) in [
            ([1.0, 0.0, 0.0], "x"),
            ([0.0, 1.0, 0.0], "y"),
            ([0.0, 0.0, 1.0], "z"),
        ] {
            let (u, v) = view.project(axis);
            let k = length * t.scale();
            let end = (o.0 + k * u, o.1 - k * v);
            out.push(Mark::Line {
                points: vec![o, end],
                colour: text,
                width: 2,
            });
            let norm = u.hypot(v).max(1e-9);
            put(
                &mut out,
                (end.0 + 8.0 * u / norm, end.1 - 8.0 * v / norm),
                name.to_string(),
                LABEL,
                (Across::Centre, Down::Middle),
            );
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_are_round() {
        assert_eq!(nice_step(0.13), 0.2);
        assert_eq!(nice_step(0.2), 0.2);
        assert_eq!(nice_step(0.21), 0.5);
        assert_eq!(nice_step(0.6), 1.0);
        assert_eq!(nice_below(0.13), 0.1);
        assert_eq!(nice_below(0.07), 0.05);
        let (t, step) = ticks(-0.43, 0.61, 350.0, 70.0);
        assert_eq!(step, 0.5);
        assert_eq!(t, [0.0, 0.5]);
    }
}
