//! Wide polylines at sub-pixel resolution: anti-aliased in raster images, with fractional
//! coordinates in SVG, with round joins and caps in both.
//!
//! plotters hands its backends integer pixel coordinates, so a curve drawn through it moves in
//! whole-pixel steps (a smooth curve looks stair-stepped) and its wide polylines join with
//! miters (a sharp corner grows a spike). A [`Stroke`] keeps the exact coordinates instead.
//!
//! Raster: a pixel whose centre lies at distance `d` from the polyline (the nearest point of
//! any of its segments) is covered by `c = clamp(w/2 + 1/2 − d, 0, 1)` of a stroke `w` pixels
//! wide, and takes `(1 − c)·background + c·colour`. Taking the distance to the whole polyline
//! (not blending segment by segment) gives round joins and caps and never blends a pixel
//! twice; a single point is a disc of diameter `w`. Pixel `(i, j)` has its centre at the
//! coordinates `(i, j)`, as plotters places its integer points.

use std::fmt::Write;

use crate::{Rgb, RgbImage};

/// A polyline in pixel coordinates (column, row from the top).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Stroke {
    /// The points, in order; one point is a dot.
    pub(crate) points: Vec<(f64, f64)>,
    /// Colour.
    pub(crate) colour: Rgb,
    /// Width in pixels (a dot's diameter).
    pub(crate) width: f64,
}

/// An axis-aligned region in pixel coordinates: `x0 ≤ x ≤ x1`, `y0 ≤ y ≤ y1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Clip {
    pub(crate) x0: f64,
    pub(crate) y0: f64,
    pub(crate) x1: f64,
    pub(crate) y1: f64,
}

impl Stroke {
    pub(crate) fn new(points: Vec<(f64, f64)>, colour: Rgb, width: f64) -> Self {
        Stroke {
            points,
            colour,
            width,
        }
    }
}

/// Distance from `p` to the segment `a`–`b`.
fn distance(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 {
        (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p.0 - a.0 - s * dx).hypot(p.1 - a.1 - s * dy)
}

/// The part of segment `a`–`b` inside `c` (Liang–Barsky), if any.
fn clip_segment(a: (f64, f64), b: (f64, f64), c: &Clip) -> Option<((f64, f64), (f64, f64))> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - c.x0),
        (dx, c.x1 - a.0),
        (-dy, a.1 - c.y0),
        (dy, c.y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1).then_some((
        (a.0 + t0 * dx, a.1 + t0 * dy),
        (a.0 + t1 * dx, a.1 + t1 * dy),
    ))
}

/// Draws `stroke` into `image`, only inside `clip` (default: the whole image).
pub(crate) fn rasterize(image: &mut RgbImage, stroke: &Stroke, clip: Option<Clip>) {
    let (w, h) = (image.width(), image.height());
    if w == 0 || h == 0 || stroke.points.is_empty() || stroke.width.is_nan() {
        return;
    }
    let image_clip = Clip {
        x0: 0.0,
        y0: 0.0,
        x1: f64::from(w - 1),
        y1: f64::from(h - 1),
    };
    let c = match clip {
        Some(c) => Clip {
            x0: c.x0.max(0.0),
            y0: c.y0.max(0.0),
            x1: c.x1.min(image_clip.x1),
            y1: c.y1.min(image_clip.y1),
        },
        None => image_clip,
    };
    if !(c.x0 <= c.x1 && c.y0 <= c.y1) {
        return;
    }
    let half = 0.5 * stroke.width.max(0.0);
    let reach = half + 0.5;
    // Segments clipped to the region grown by the stroke's reach: what lies farther out
    // cannot cover a pixel inside.
    let grown = Clip {
        x0: c.x0 - reach,
        y0: c.y0 - reach,
        x1: c.x1 + reach,
        y1: c.y1 + reach,
    };
    let points = &stroke.points;
    let pairs: Vec<((f64, f64), (f64, f64))> = if points.len() == 1 {
        vec![(points[0], points[0])]
    } else {
        points.windows(2).map(|s| (s[0], s[1])).collect()
    };
    let mut segments = Vec::with_capacity(pairs.len());
    for (a, b) in pairs {
        if let Some(s) = clip_segment(a, b, &grown) {
            segments.push(s);
        }
    }
    if segments.is_empty() {
        return;
    }
    // The pixels the segments can cover, and the coverage of each (the largest over the
    // segments: the distance to the polyline).
    let (mut bx0, mut by0, mut bx1, mut by1) = (f64::MAX, f64::MAX, f64::MIN, f64::MIN);
    for &(a, b) in &segments {
        bx0 = bx0.min(a.0.min(b.0));
        by0 = by0.min(a.1.min(b.1));
        bx1 = bx1.max(a.0.max(b.0));
        by1 = by1.max(a.1.max(b.1));
    }
    let ix0 = (bx0 - reach).max(c.x0).ceil() as i64;
    let iy0 = (by0 - reach).max(c.y0).ceil() as i64;
    let ix1 = (bx1 + reach).min(c.x1).floor() as i64;
    let iy1 = (by1 + reach).min(c.y1).floor() as i64;
    if ix0 > ix1 || iy0 > iy1 {
        return;
    }
    let bw = (ix1 - ix0 + 1) as usize;
    let bh = (iy1 - iy0 + 1) as usize;
    let mut coverage = vec![0f32; bw * bh];
    for &(a, b) in &segments {
        // Pieces of at most 16 px keep each piece's box close to the stroke.
        let length = (b.0 - a.0).hypot(b.1 - a.1);
        let pieces = (length / 16.0).ceil().max(1.0) as usize;
        for k in 0..pieces {
            let s0 = k as f64 / pieces as f64;
            let s1 = (k + 1) as f64 / pieces as f64;
            let p = (a.0 + s0 * (b.0 - a.0), a.1 + s0 * (b.1 - a.1));
            let q = (a.0 + s1 * (b.0 - a.0), a.1 + s1 * (b.1 - a.1));
            let x_lo = ((p.0.min(q.0) - reach).ceil() as i64).max(ix0);
            let x_hi = ((p.0.max(q.0) + reach).floor() as i64).min(ix1);
            let y_lo = ((p.1.min(q.1) - reach).ceil() as i64).max(iy0);
            let y_hi = ((p.1.max(q.1) + reach).floor() as i64).min(iy1);
            for y in y_lo..=y_hi {
                let row = (y - iy0) as usize * bw;
                for x in x_lo..=x_hi {
                    let d = distance((x as f64, y as f64), p, q);
                    let cov = (reach - d).clamp(0.0, 1.0) as f32;
                    let cell = &mut coverage[row + (x - ix0) as usize];
                    if cov > *cell {
                        *cell = cov;
                    }
                }
            }
        }
    }
    let Rgb(r, g, b) = stroke.colour;
    let data = image.data_mut();
    for y in 0..bh {
        for x in 0..bw {
            let cov = coverage[y * bw + x];
            if cov <= 0.0 {
                continue;
            }
            let i = 3 * ((iy0 as usize + y) * w as usize + ix0 as usize + x);
            let mix = |old: u8, new: u8| {
                (f32::from(old) + cov * (f32::from(new) - f32::from(old))).round() as u8
            };
            data[i] = mix(data[i], r);
            data[i + 1] = mix(data[i + 1], g);
            data[i + 2] = mix(data[i + 2], b);
        }
    }
}

/// The stroke as an SVG element (a `<polyline>`, or a `<circle>` for a dot), coordinates to
/// 0.01 px, with round joins and caps; `extra` is added to its attributes (e.g. a clip path).
pub(crate) fn svg_element(stroke: &Stroke, extra: &str) -> String {
    let colour = stroke.colour.hex();
    if stroke.points.len() == 1 {
        let (x, y) = stroke.points[0];
        return format!(
            "<circle cx=\"{x:.2}\" cy=\"{y:.2}\" r=\"{:.2}\" fill=\"{colour}\"{extra}/>\n",
            0.5 * stroke.width
        );
    }
    let mut points = String::with_capacity(16 * stroke.points.len());
    for (i, (x, y)) in stroke.points.iter().enumerate() {
        if i > 0 {
            points.push(' ');
        }
        let _ = write!(points, "{x:.2},{y:.2}");
    }
    format!(
        "<polyline points=\"{points}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"{}\" \
         stroke-linejoin=\"round\" stroke-linecap=\"round\"{extra}/>\n",
        stroke.width
    )
}

/// The points of `points` that are at least `tolerance` pixels from the last point kept, and
/// the last point: a polyline that differs from the original by less than `tolerance`
/// (a point dropped lies within `tolerance` of one kept), with far fewer points when the
/// data is denser than the pixels.
pub(crate) fn thin(points: &[(f64, f64)], tolerance: f64) -> Vec<(f64, f64)> {
    thin_indices(points, tolerance)
        .into_iter()
        .map(|i| points[i])
        .collect()
}

/// The indices of the points [`thin`] keeps.
pub(crate) fn thin_indices(points: &[(f64, f64)], tolerance: f64) -> Vec<usize> {
    let mut out: Vec<usize> = Vec::with_capacity(points.len().min(4096));
    for (i, &p) in points.iter().enumerate() {
        match out.last() {
            Some(&l)
                if i + 1 < points.len()
                    && (p.0 - points[l].0).hypot(p.1 - points[l].1) < tolerance => {}
            _ => out.push(i),
        }
    }
    out
}

/// Whether the polyline `points` passes through the region `c` (a single point: lies in it).
pub(crate) fn crosses(points: &[(f64, f64)], c: &Clip) -> bool {
    match points {
        [] => false,
        [p] => clip_segment(*p, *p, c).is_some(),
        _ => points
            .windows(2)
            .any(|s| clip_segment(s[0], s[1], c).is_some()),
    }
}

/// The dashes of the polyline `points`: pieces `on` pixels long along it, `off` pixels apart,
/// the first starting at the first point.
pub(crate) fn dashes(points: &[(f64, f64)], on: f64, off: f64) -> Vec<Vec<(f64, f64)>> {
    let period = on + off;
    if points.len() < 2 || !(on > 0.0 && off >= 0.0) {
        return vec![points.to_vec()];
    }
    let mut out = Vec::new();
    let mut current: Vec<(f64, f64)> = vec![points[0]];
    // Arc length into the current period.
    let mut phase = 0.0f64;
    for s in points.windows(2) {
        let (a, b) = (s[0], s[1]);
        let length = (b.0 - a.0).hypot(b.1 - a.1);
        let at = |d: f64| {
            let f = if length > 0.0 { d / length } else { 0.0 };
            (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1))
        };
        let mut done = 0.0f64;
        while done < length {
            let drawing = phase < on;
            let boundary = if drawing { on } else { period };
            let step = (boundary - phase).min(length - done);
            done += step;
            phase += step;
            if drawing {
                current.push(at(done));
            }
            if phase >= boundary - 1e-12 {
                if drawing {
                    out.push(std::mem::take(&mut current));
                } else {
                    phase = 0.0;
                    current = vec![at(done)];
                }
            }
        }
    }
    if current.len() > 1 {
        out.push(current);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE: Rgb = Rgb(255, 255, 255);
    const BLUE: Rgb = Rgb(0, 0, 255);

    fn blank(w: u32, h: u32) -> RgbImage {
        RgbImage::filled(w, h, WHITE)
    }

    /// Pixels that differ from white.
    fn inked(image: &RgbImage) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        for y in 0..image.height() {
            for x in 0..image.width() {
                if image.pixel(x, y) != Some(WHITE) {
                    out.push((x, y));
                }
            }
        }
        out
    }

    #[test]
    fn a_horizontal_stroke_covers_its_width_and_blends_its_edges() {
        let mut image = blank(40, 20);
        // 4 px wide along row 10: rows 8..=12 are within 2.5 px of the line.
        rasterize(
            &mut image,
            &Stroke::new(vec![(5.0, 10.0), (30.0, 10.0)], BLUE, 4.0),
            None,
        );
        for x in 5..=30 {
            for y in 9..=11 {
                assert_eq!(image.pixel(x, y), Some(BLUE), "({x}, {y})");
            }
            // d = 2: coverage 0.5, half blue.
            let edge = image.pixel(x, 8).unwrap();
            assert_eq!(edge, Rgb(128, 128, 255), "({x}, 8)");
            assert_eq!(image.pixel(x, 7), Some(WHITE));
            assert_eq!(image.pixel(x, 13), Some(WHITE));
        }
        // Round caps: nothing beyond 2.5 px past the ends.
        assert_eq!(image.pixel(2, 10), Some(WHITE));
        assert_eq!(image.pixel(33, 10), Some(WHITE));
        assert_eq!(image.pixel(3, 10).unwrap().0, 128);
    }

    #[test]
    fn a_sharp_corner_has_no_spike() {
        // Two segments meeting at 10°: a miter join would reach 1/sin(5°) ≈ 11 half-widths
        // past the corner. Every inked pixel lies within w/2 + 1/2 of the polyline.
        let corner = (60.0, 40.0);
        let a = (5.0, 30.0);
        let angle = 10f64.to_radians();
        let dir = ((a.0 - corner.0), (a.1 - corner.1));
        let b = (
            corner.0 + dir.0 * angle.cos() - dir.1 * angle.sin(),
            corner.1 + dir.0 * angle.sin() + dir.1 * angle.cos(),
        );
        let points = vec![a, corner, b];
        let mut image = blank(100, 80);
        rasterize(&mut image, &Stroke::new(points.clone(), BLUE, 8.0), None);
        let ink = inked(&image);
        assert!(ink.len() > 400);
        for (x, y) in ink {
            let p = (f64::from(x), f64::from(y));
            let d = distance(p, points[0], points[1]).min(distance(p, points[1], points[2]));
            assert!(d < 4.5, "pixel ({x}, {y}) is {d} px from the polyline");
        }
        // And the corner itself is covered.
        assert_eq!(image.pixel(60, 40), Some(BLUE));
    }

    #[test]
    fn overlapping_segments_blend_once_and_a_dot_is_a_disc() {
        // Back and forth along one line: the same pixels as one pass.
        let mut once = blank(30, 10);
        let mut twice = blank(30, 10);
        rasterize(
            &mut once,
            &Stroke::new(vec![(3.0, 4.3), (25.0, 4.3)], BLUE, 2.0),
            None,
        );
        rasterize(
            &mut twice,
            &Stroke::new(vec![(3.0, 4.3), (25.0, 4.3), (3.0, 4.3)], BLUE, 2.0),
            None,
        );
        assert_eq!(once, twice);
        let mut dot = blank(21, 21);
        rasterize(&mut dot, &Stroke::new(vec![(10.0, 10.0)], BLUE, 10.0), None);
        assert_eq!(dot.pixel(10, 10), Some(BLUE));
        assert_eq!(dot.pixel(14, 10), Some(BLUE));
        assert_eq!(dot.pixel(10, 16), Some(WHITE));
        // The disc's area is π r² = 78.5 px: the coverage sums to it within the edge blend.
        let ink: f64 = inked(&dot)
            .iter()
            .map(|&(x, y)| 1.0 - f64::from(dot.pixel(x, y).unwrap().0) / 255.0)
            .sum();
        assert!((ink - 78.54).abs() < 2.0, "{ink}");
    }

    #[test]
    fn sub_pixel_positions_show_as_a_moving_blend() {
        // A 1 px line at row 5.25 inks rows 5 (¾) and 6 (¼): its position is kept below the
        // pixel grid, where an integer coordinate would put it on row 5 alone.
        let mut image = blank(20, 12);
        rasterize(
            &mut image,
            &Stroke::new(vec![(2.0, 5.25), (17.0, 5.25)], BLUE, 1.0),
            None,
        );
        let shade = |y| 255 - image.pixel(10, y).unwrap().0;
        assert_eq!((shade(4), shade(5), shade(6), shade(7)), (0, 191, 64, 0));
    }

    #[test]
    fn clipping_and_far_points() {
        let mut image = blank(30, 30);
        let clip = Clip {
            x0: 10.0,
            y0: 0.0,
            x1: 19.0,
            y1: 29.0,
        };
        // A line from far outside, through the image: only columns 10..=19 are inked, and
        // the huge coordinates cost nothing.
        rasterize(
            &mut image,
            &Stroke::new(vec![(-1e12, 15.0), (1e12, 15.0)], BLUE, 3.0),
            Some(clip),
        );
        let ink = inked(&image);
        assert!(!ink.is_empty());
        assert!(
            ink.iter()
                .all(|&(x, y)| (10..=19).contains(&x) && (13..=17).contains(&y))
        );
        let mut untouched = blank(10, 10);
        rasterize(
            &mut untouched,
            &Stroke::new(vec![(50.0, 50.0), (80.0, 90.0)], BLUE, 3.0),
            None,
        );
        assert!(inked(&untouched).is_empty());
    }

    #[test]
    fn thinning_keeps_the_ends_and_stays_within_the_tolerance() {
        let points: Vec<(f64, f64)> = (0..=1000)
            .map(|i| {
                let t = f64::from(i) / 1000.0;
                (100.0 * t, 50.0 * (6.0 * t).sin())
            })
            .collect();
        let thin = thin(&points, 0.5);
        assert_eq!(thin.first(), points.first());
        assert_eq!(thin.last(), points.last());
        assert!(thin.len() < 700, "{}", thin.len());
        for p in &points {
            let d = thin
                .windows(2)
                .map(|s| distance(*p, s[0], s[1]))
                .fold(f64::INFINITY, f64::min);
            assert!(d < 0.5, "{p:?} is {d} px from the thinned line");
        }
    }

    #[test]
    fn dashes_alternate_along_the_arc_length() {
        // An L of 10 + 10 px, dashes of 3 on, 2 off: pieces at arc lengths 0–3, 5–8, 10–13
        // (around the corner), 15–18.
        let points = [(0.0, 0.0), (10.0, 0.0), (10.0, 10.0)];
        let d = dashes(&points, 3.0, 2.0);
        assert_eq!(d.len(), 4, "{d:?}");
        assert_eq!(d[0], vec![(0.0, 0.0), (3.0, 0.0)]);
        assert_eq!(d[1], vec![(5.0, 0.0), (8.0, 0.0)]);
        assert_eq!(d[2], vec![(10.0, 0.0), (10.0, 3.0)]);
        assert_eq!(d[3], vec![(10.0, 5.0), (10.0, 8.0)]);
        let region = Clip {
            x0: 4.0,
            y0: -1.0,
            x1: 6.0,
            y1: 1.0,
        };
        assert!(crosses(&points, &region));
        assert!(!crosses(&points[1..], &region));
    }

    #[test]
    fn svg_keeps_fractions_and_rounds_joins() {
        let line = svg_element(
            &Stroke::new(vec![(1.234, 5.678), (9.0, 10.005)], BLUE, 2.0),
            "",
        );
        assert!(line.contains("points=\"1.23,5.68 9.00,10.01\""), "{line}");
        assert!(line.contains("stroke-linejoin=\"round\""));
        let dot = svg_element(&Stroke::new(vec![(3.0, 4.0)], BLUE, 6.0), "");
        assert!(dot.contains("r=\"3.00\""), "{dot}");
    }
}
