//! Animated SVG, written by hand: SMIL `<animate calcMode="discrete">` steps the arm's
//! `<polyline>` through the frames (joints are its markers), reveals the hand trace with a
//! stepped dash offset, and shows one time stamp per frame. Coordinates are in pixels, through
//! the same view as the GIF frames.

use std::fmt::Write;

use super::axes::{self, Across, Down, Mark};
use super::raster::arm_half_width;
use super::{Animation, Pane, time_stamp};
use crate::View;
use crate::stroke::thin_indices;

/// `x,y x,y …` of pixel points.
fn points_attr(points: impl Iterator<Item = (f64, f64)>) -> String {
    let mut out = String::new();
    for (i, (x, y)) in points.enumerate() {
        if i > 0 {
            out.push(' ');
        }
        let _ = write!(out, "{x:.1},{y:.1}");
    }
    out
}

/// The attributes that make an animation step through its values once per frame, forever.
fn timing(duration: f64) -> String {
    format!(r#"dur="{duration:.6}s" calcMode="discrete" repeatCount="indefinite""#)
}

pub(super) fn document(anim: &Animation) -> String {
    let o = &anim.options;
    let s = &o.style;
    let frames = anim.frames();
    let n = frames.len();
    let timing = timing(anim.duration());
    let (w, h) = (o.width, o.height);
    let r = s.joint_radius;
    let mut out = String::new();
    // Writing to a String cannot fail.
    let mut put = |text: String| out.push_str(&text);

    put(format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" \
         width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\">\n"
    ));
    put(format!(
        "<defs><marker id=\"joint\" markerUnits=\"userSpaceOnUse\" viewBox=\"-{r} -{r} {d} {d}\" \
         markerWidth=\"{d}\" markerHeight=\"{d}\" refX=\"0\" refY=\"0\" overflow=\"visible\">\
         <circle r=\"{r}\" fill=\"{}\"/></marker></defs>\n",
        s.joint.hex(),
        d = 2 * r.max(1)
    ));
    put(format!(
        "<rect width=\"{w}\" height=\"{h}\" fill=\"{}\"/>\n",
        s.background.hex()
    ));

    let several = anim.panes.len() > 1;
    for pane in &anim.panes {
        let suffix = match (several, pane.axes) {
            (true, Some(a)) => format!("-{}", a.view.name()),
            _ => String::new(),
        };
        put(pane_document(anim, pane, &suffix, &timing));
    }

    // Time stamps: one text per frame, visible during its frame only.
    if o.time_stamp {
        let size = s.font_size;
        put(format!(
            "<g id=\"time\" font-family=\"{}\" font-size=\"{size}\" fill=\"{}\">\n",
            crate::font::FAMILY,
            s.text.hex()
        ));
        let y = 8.0 + 0.8 * f64::from(size);
        for (k, frame) in frames.iter().enumerate() {
            let text = time_stamp(frame.time);
            if n == 1 {
                put(format!("<text x=\"10\" y=\"{y:.1}\">{text}</text>\n"));
                continue;
            }
            let (a, b) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
            let (values, times) = if k == 0 {
                ("visible;hidden".to_string(), format!("0;{b:.6}"))
            } else if k + 1 == n {
                ("hidden;visible".to_string(), format!("0;{a:.6}"))
            } else {
                (
                    "hidden;visible;hidden".to_string(),
                    format!("0;{a:.6};{b:.6}"),
                )
            };
            put(format!(
                "<text x=\"10\" y=\"{y:.1}\" visibility=\"hidden\">{text}<animate \
                 attributeName=\"visibility\" values=\"{values}\" keyTimes=\"{times}\" \
                 {timing}/></text>\n"
            ));
        }
        put("</g>\n".to_string());
    }
    put("</svg>\n".to_string());
    out
}

/// The marks, trace, base and arm of one pane; ids end in `suffix`.
fn pane_document(anim: &Animation, pane: &Pane, suffix: &str, timing: &str) -> String {
    let o = &anim.options;
    let s = &o.style;
    let n = pane.frames.len();
    let r = s.joint_radius;
    let mut out = String::new();
    let mut put = |text: String| out.push_str(&text);
    put(marks_svg(&axes::marks(pane, s.text, s.base)));
    // Hand trace: the hand at every input sample (thinned to a quarter pixel), dashed so
    // that only its length up to the frame's hand shows.
    let full: Vec<(f64, f64)> = pane.hand.iter().map(|h| pane.view.to_pixel(h.1)).collect();
    let kept = thin_indices(&full, 0.25);
    let hand: Vec<(f64, f64)> = kept.iter().map(|&i| full[i]).collect();
    let mut along = vec![0.0];
    for pair in hand.windows(2) {
        let step = (pair[1].0 - pair[0].0).hypot(pair[1].1 - pair[0].1);
        along.push(along[along.len() - 1] + step);
    }
    let total = along[along.len() - 1];
    if o.trace && total > 0.0 {
        // Frame k's trace ends at its hand, past the last kept sample before its time.
        let offsets: Vec<String> = pane
            .frames
            .iter()
            .map(|f| {
                let before = kept.partition_point(|&i| pane.hand[i].0 < f.time);
                let so_far = match before {
                    0 => 0.0,
                    j => {
                        let (p, q) = (hand[j - 1], pane.view.to_pixel(f.hand()));
                        (along[j - 1] + (q.0 - p.0).hypot(q.1 - p.1)).min(total)
                    }
                };
                format!("{:.2}", total - so_far)
            })
            .collect();
        put(format!(
            "<polyline id=\"trace{suffix}\" points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" \
             stroke-linejoin=\"round\" stroke-dasharray=\"{total:.2} {total:.2}\" \
             stroke-dashoffset=\"{total:.2}\">\
             <animate attributeName=\"stroke-dashoffset\" values=\"{}\" {timing}/></polyline>\n",
            points_attr(hand.iter().copied()),
            s.trace.hex(),
            s.trace_width,
            offsets.join(";"),
        ));
    }

    // Base: a triangle standing on hatched ground, moved with the first point if it moves.
    let bases: Vec<(f64, f64)> = pane
        .frames
        .iter()
        .map(|f| pane.view.to_pixel(f.points[0]))
        .collect();
    let r = f64::from(r.max(3));
    let ground = 3.0 * r;
    put(format!(
        "<g id=\"base{suffix}\" transform=\"translate({:.1},{:.1})\" fill=\"{c}\" stroke=\"{c}\">",
        bases[0].0,
        bases[0].1,
        c = s.base.hex(),
    ));
    if pane.axes.is_some_and(|a| a.view == View::Top) {
        // Seen from above, the base is a circle with a cross.
        put(format!(
            "<circle r=\"{:.1}\" fill=\"none\" stroke-width=\"2\"/>\
             <line x1=\"{:.1}\" y1=\"0\" x2=\"{:.1}\" y2=\"0\" stroke-width=\"1\"/>\
             <line x1=\"0\" y1=\"{:.1}\" x2=\"0\" y2=\"{:.1}\" stroke-width=\"1\"/>",
            2.0 * r,
            -ground,
            ground,
            -ground,
            ground
        ));
    } else {
        put(format!(
            "<polygon points=\"0,0 {:.1},{ground:.1} {:.1},{ground:.1}\" stroke=\"none\"/>",
            -2.0 * r,
            2.0 * r,
        ));
    }
    if bases.iter().any(|&b| b != bases[0]) {
        let values: Vec<String> = bases
            .iter()
            .map(|b| format!("{:.1},{:.1}", b.0, b.1))
            .collect();
        put(format!(
            "<animateTransform attributeName=\"transform\" type=\"translate\" values=\"{}\" {timing}/>",
            values.join(";")
        ));
    }
    put("</g>\n".to_string());
    if pane.axes.is_none_or(|a| a.view != View::Top) {
        put(marks_svg(&axes::ground(
            pane,
            arm_half_width(anim),
            bases[0].1 + ground,
            ground,
            s.base,
        )));
    }

    // The arm: one polyline whose points step through the frames; joints are its markers.
    let chain = |k: usize| {
        let points = &pane.frames[k].points;
        // A lone base is drawn as a two-point line so that its marker shows.
        let extra = (points.len() == 1).then_some(points[0]);
        points_attr(
            points
                .iter()
                .copied()
                .chain(extra)
                .map(|p| pane.view.to_pixel(p)),
        )
    };
    let values: Vec<String> = (0..n).map(chain).collect();
    put(format!(
        "<polyline id=\"arm{suffix}\" points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{}\" \
         stroke-linejoin=\"round\" stroke-linecap=\"round\" marker-start=\"url(#joint)\" \
         marker-mid=\"url(#joint)\" marker-end=\"url(#joint)\">\
         <animate attributeName=\"points\" values=\"{}\" {timing}/></polyline>\n",
        values[0],
        s.link.hex(),
        s.link_width,
        values.join(";"),
    ));

    // Muscles: one polyline each, its points and colour stepping through the frames (drawn
    // while every frame has the same muscles).
    let muscles = pane.frames[0].muscles.len();
    let same = pane.frames.iter().all(|f| {
        f.muscles.len() == muscles
            && f.muscles
                .iter()
                .zip(&pane.frames[0].muscles)
                .all(|(m, first)| m.points.len() == first.points.len())
    });
    if same {
        for i in 0..muscles {
            if pane.frames[0].muscles[i].points.len() < 2 {
                continue;
            }
            let line = |k: usize| {
                points_attr(
                    pane.frames[k].muscles[i]
                        .points
                        .iter()
                        .map(|&p| pane.view.to_pixel(p)),
                )
            };
            let colour =
                |k: usize| super::activation_colour(pane.frames[k].muscles[i].activation).hex();
            let lines: Vec<String> = (0..n).map(line).collect();
            let colours: Vec<String> = (0..n).map(colour).collect();
            put(format!(
                "<polyline class=\"muscle\" points=\"{}\" fill=\"none\" stroke=\"{}\" \
                 stroke-width=\"{}\" stroke-linecap=\"round\">\
                 <animate attributeName=\"points\" values=\"{}\" {timing}/>\
                 <animate attributeName=\"stroke\" values=\"{}\" {timing}/></polyline>\n",
                lines[0],
                colours[0],
                super::raster::muscle_width(s),
                lines.join(";"),
                colours.join(";"),
            ));
        }
    }

    out
}

/// SVG elements of static marks.
fn marks_svg(marks: &[Mark]) -> String {
    let mut out = String::new();
    for mark in marks {
        match mark {
            Mark::Line {
                points,
                colour,
                width,
            } => {
                let _ = writeln!(
                    out,
                    "<polyline points=\"{}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{width}\"/>",
                    points_attr(points.iter().copied()),
                    colour.hex()
                );
            }
            Mark::Text {
                at,
                text,
                size,
                anchor,
                colour,
            } => {
                let across = match anchor.0 {
                    Across::Left => "start",
                    Across::Centre => "middle",
                    Across::Right => "end",
                };
                let down = match anchor.1 {
                    Down::Top => "hanging",
                    Down::Middle => "central",
                    Down::Bottom => "alphabetic",
                };
                let _ = writeln!(
                    out,
                    "<text x=\"{:.1}\" y=\"{:.1}\" font-family=\"{}\" font-size=\"{size}\" \
                     fill=\"{}\" text-anchor=\"{across}\" dominant-baseline=\"{down}\">{}</text>",
                    at.0,
                    at.1,
                    crate::font::FAMILY,
                    colour.hex(),
                    escape(text)
                );
            }
        }
    }
    out
}

/// Text with `&`, `<` and `>` escaped for XML.
fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
