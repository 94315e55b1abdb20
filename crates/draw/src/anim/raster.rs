//! One frame of the arm drawn into an RGB buffer.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axes::{self, Across, Down, Mark};
use super::{Animation, Pane, time_stamp};
use crate::error::backend;
use crate::font::FAMILY;
use crate::stroke::{Clip, Stroke, rasterize, thin};
use crate::{DrawError, RgbImage, View};

fn px(p: (f64, f64)) -> (i32, i32) {
    (p.0.round() as i32, p.1.round() as i32)
}

/// Draws frame `index`: for every pane its axes, trace, base, links and joints, in that order;
/// then the time stamp.
pub(super) fn render(anim: &Animation, index: usize) -> Result<RgbImage, DrawError> {
    crate::font::ensure_registered()?;
    let o = &anim.options;
    let s = &o.style;
    let mut image = RgbImage::filled(o.width, o.height, s.background);
    let mut strokes = Vec::new();
    {
        let root =
            BitMapBackend::with_buffer(image.data_mut(), (o.width, o.height)).into_drawing_area();
        for pane in &anim.panes {
            let clip = pane.axes.map(|a| Clip {
                x0: a.rect.left,
                y0: a.rect.top,
                x1: a.rect.right(),
                y1: a.rect.bottom(),
            });
            strokes.extend(
                draw_pane(&root, anim, pane, index)?
                    .into_iter()
                    .map(|s| (s, clip)),
            );
        }
        if o.time_stamp {
            let font = (FAMILY, s.font_size).into_font().color(&s.text.plotters());
            root.draw(&Text::new(
                time_stamp(anim.frames()[index].time),
                (10, 8),
                font,
            ))
            .map_err(backend)?;
        }
        root.present().map_err(backend)?;
    }
    for (stroke, clip) in &strokes {
        rasterize(&mut image, stroke, *clip);
    }
    Ok(image)
}

fn draw_marks<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    marks: &[Mark],
) -> Result<(), DrawError> {
    for mark in marks {
        match mark {
            Mark::Line {
                points,
                colour,
                width,
            } => {
                let points: Vec<_> = points.iter().map(|&p| px(p)).collect();
                root.draw(&PathElement::new(
                    points,
                    colour.plotters().stroke_width(*width),
                ))
                .map_err(backend)?;
            }
            Mark::Text {
                at,
                text,
                size,
                anchor,
                colour,
            } => {
                let h = match anchor.0 {
                    Across::Left => HPos::Left,
                    Across::Centre => HPos::Center,
                    Across::Right => HPos::Right,
                };
                let v = match anchor.1 {
                    Down::Top => VPos::Top,
                    Down::Middle => VPos::Center,
                    Down::Bottom => VPos::Bottom,
                };
                let font = (FAMILY, *size)
                    .into_font()
                    .color(&colour.plotters())
                    .pos(Pos::new(h, v));
                root.draw(&Text::new(text.as_str(), px(*at), font))
                    .map_err(backend)?;
            }
        }
    }
    Ok(())
}

/// The width of a muscle line, pixels: a third of a link's, at least 2.
pub(super) fn muscle_width(s: &super::ArmStyle) -> f64 {
    (f64::from(s.link_width) / 3.0).max(2.0)
}

/// How far below a point (pixels) the drawn arm reaches: the larger of a joint dot's radius
/// and half a link's width.
pub(super) fn arm_half_width(anim: &Animation) -> f64 {
    let s = &anim.options.style;
    f64::from(s.joint_radius).max(0.5 * f64::from(s.link_width))
}

/// Draws the axes, base and ground of a pane through plotters, and returns its trace, links
/// and joints as strokes (drawn over that, in this order, at sub-pixel resolution).
fn draw_pane<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    anim: &Animation,
    pane: &Pane,
    index: usize,
) -> Result<Vec<Stroke>, DrawError> {
    let o = &anim.options;
    let s = &o.style;
    let view = &pane.view;
    let frame = &pane.frames[index];
    draw_marks(root, &axes::marks(pane, s.text, s.base))?;

    let base_px = view.to_pixel(frame.points[0]);
    let (bx, by) = px(base_px);
    let r = s.joint_radius.max(3) as i32;
    let base = s.base.plotters();
    if pane.axes.is_some_and(|a| a.view == View::Top) {
        // Seen from above, the base is a circle with a cross.
        root.draw(&Circle::new((bx, by), 2 * r, base.stroke_width(2)))
            .map_err(backend)?;
        for (dx, dy) in [(3 * r, 0), (0, 3 * r)] {
            root.draw(&PathElement::new(
                vec![(bx - dx, by - dy), (bx + dx, by + dy)],
                base.stroke_width(1),
            ))
            .map_err(backend)?;
        }
    } else {
        root.draw(&Polygon::new(
            vec![(bx, by), (bx - 2 * r, by + 3 * r), (bx + 2 * r, by + 3 * r)],
            base.filled(),
        ))
        .map_err(backend)?;
        let bottom = base_px.1 + 3.0 * f64::from(r);
        draw_marks(
            root,
            &axes::ground(
                pane,
                arm_half_width(anim),
                bottom,
                3.0 * f64::from(r),
                s.base,
            ),
        )?;
    }

    let mut strokes = Vec::new();
    if o.trace && index > 0 {
        let trace: Vec<(f64, f64)> = pane
            .hand_path(index)
            .into_iter()
            .map(|p| view.to_pixel(p))
            .collect();
        strokes.push(Stroke::new(
            thin(&trace, 0.25),
            s.trace,
            f64::from(s.trace_width),
        ));
    }
    let chain: Vec<(f64, f64)> = frame.points.iter().map(|&p| view.to_pixel(p)).collect();
    if chain.len() > 1 {
        strokes.push(Stroke::new(chain.clone(), s.link, f64::from(s.link_width)));
    }
    for m in &frame.muscles {
        let line: Vec<(f64, f64)> = m.points.iter().map(|&p| view.to_pixel(p)).collect();
        if line.len() > 1 {
            strokes.push(Stroke::new(
                line,
                super::activation_colour(m.activation),
                muscle_width(s),
            ));
        }
    }
    if s.joint_radius > 0 {
        for &c in &chain {
            strokes.push(Stroke::new(
                vec![c],
                s.joint,
                2.0 * f64::from(s.joint_radius),
            ));
        }
    }
    Ok(strokes)
}
