//! One frame of the arm drawn into an RGB buffer.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axes::{self, Across, Down, Mark};
use super::{Animation, Pane, time_stamp};
use crate::error::backend;
use crate::font::FAMILY;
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
    {
        let root =
            BitMapBackend::with_buffer(image.data_mut(), (o.width, o.height)).into_drawing_area();
        for pane in &anim.panes {
            draw_pane(&root, anim, pane, index)?;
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

fn draw_pane<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    anim: &Animation,
    pane: &Pane,
    index: usize,
) -> Result<(), DrawError> {
    let o = &anim.options;
    let s = &o.style;
    let view = &pane.view;
    let frame = &pane.frames[index];
    draw_marks(root, &axes::marks(pane, s.text, s.base))?;
    if o.trace && index > 0 {
        // A square brush of 1-pixel paths: plotters' wide strokes break up on paths of
        // many short segments.
        let trace: Vec<_> = pane
            .hand_path(index)
            .map(|p| px(view.to_pixel(p)))
            .collect();
        let w = s.trace_width as i32;
        for (dx, dy) in (0..w).flat_map(|i| (0..w).map(move |j| (i - w / 2, j - w / 2))) {
            let shifted = trace
                .iter()
                .map(|&(x, y)| (x + dx, y + dy))
                .collect::<Vec<_>>();
            root.draw(&PathElement::new(shifted, s.trace.plotters()))
                .map_err(backend)?;
        }
    }

    let (bx, by) = px(view.to_pixel(frame.points[0]));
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
        let ground = by + 3 * r;
        root.draw(&PathElement::new(
            vec![(bx - 3 * r, ground), (bx + 3 * r, ground)],
            base.stroke_width(2),
        ))
        .map_err(backend)?;
        for k in 0..4 {
            let x = bx - 3 * r + (2 * k + 1) * 3 * r / 4;
            root.draw(&PathElement::new(
                vec![(x, ground), (x - r + 1, ground + r - 1)],
                base.stroke_width(1),
            ))
            .map_err(backend)?;
        }
    }

    let chain: Vec<_> = frame.points.iter().map(|&p| px(view.to_pixel(p))).collect();
    if chain.len() > 1 {
        root.draw(&PathElement::new(
            chain.clone(),
            s.link.plotters().stroke_width(s.link_width),
        ))
        .map_err(backend)?;
    }
    if s.joint_radius > 0 {
        for &c in &chain {
            root.draw(&Circle::new(c, s.joint_radius, s.joint.plotters().filled()))
                .map_err(backend)?;
        }
    }
    Ok(())
}
