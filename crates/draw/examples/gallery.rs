//! Writes sample pictures of a swinging two-link arm into a folder (default `target/gallery`).
//!
//! `cargo run -p armdyn-draw --example gallery -- OUT_DIR`

use std::f64::consts::PI;
use std::path::PathBuf;

use armdyn_draw::{
    Animation, AnimationOptions, ArmFrame, Panel, SpatialFrame, SpatialPath, TimeSeriesPlot, View,
    XyPanel, XyPath, XyPlot,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(std::env::args().nth(1).unwrap_or("target/gallery".into()));
    std::fs::create_dir_all(&out)?;
    let (l1, l2) = (0.3, 0.33);
    let time: Vec<f64> = (0..=400).map(|i| i as f64 * 0.005).collect();
    let q1: Vec<f64> = time.iter().map(|t| 0.4 + 0.8 * (PI * t).sin()).collect();
    let q2: Vec<f64> = time
        .iter()
        .map(|t| 1.2 - 0.6 * (2.0 * PI * t).cos())
        .collect();
    let w1: Vec<f64> = time.iter().map(|t| 0.8 * PI * (PI * t).cos()).collect();
    let w2: Vec<f64> = time
        .iter()
        .map(|t| 1.2 * PI * (2.0 * PI * t).sin())
        .collect();
    let energy: Vec<f64> = time.iter().map(|t| 3.0 + 0.01 * t).collect();
    TimeSeriesPlot::new("two-link arm", time.clone())
        .panel(
            Panel::new("joint angles [rad]")
                .series("q1", q1.clone())
                .series("q2", q2.clone()),
        )
        .panel(
            Panel::new("joint velocities [rad/s]")
                .series("q1'", w1)
                .series("q2'", w2),
        )
        .panel(Panel::new("energy [J]").series("E", energy))
        .save(out.join("series.png"))?;
    let hand: Vec<(f64, f64)> = q1
        .iter()
        .zip(&q2)
        .map(|(a, b)| {
            (
                l1 * a.cos() + l2 * (a + b).cos(),
                l1 * a.sin() + l2 * (a + b).sin(),
            )
        })
        .collect();
    let straight: Vec<(f64, f64)> = (0..=50)
        .map(|i| {
            let s = i as f64 / 50.0;
            (0.1 + 0.3 * s, 0.4 - 0.1 * s)
        })
        .collect();
    let curved: Vec<(f64, f64)> = straight
        .iter()
        .enumerate()
        .map(|(i, &(x, y))| (x, y + 0.05 * (PI * i as f64 / 50.0).sin()))
        .collect();
    XyPlot::new("hand path")
        .path(XyPath::new("hand", hand.clone()).with_end_markers())
        .save(out.join("hand.png"))?;
    XyPlot::new("hand paths")
        .panel(XyPanel::new("minimum jerk").path(XyPath::new("hand", straight).with_end_markers()))
        .panel(
            XyPanel::new("minimum torque change")
                .path(XyPath::new("hand", curved).with_end_markers()),
        )
        .save(out.join("compare.png"))?;
    XyPlot::new("hand path")
        .path(XyPath::new("hand", hand))
        .save(out.join("hand.svg"))?;
    let frames: Vec<ArmFrame> = time
        .iter()
        .zip(q1.iter().zip(&q2))
        .map(|(&t, (a, b))| {
            let elbow = (l1 * a.cos(), l1 * a.sin());
            let hand = (elbow.0 + l2 * (a + b).cos(), elbow.1 + l2 * (a + b).sin());
            ArmFrame::new(t, [(0.0, 0.0), elbow, hand])
        })
        .collect();
    let animation = Animation::new(&frames, AnimationOptions::default())?;
    animation.save(out.join("arm.gif"))?;
    animation.save(out.join("arm.svg"))?;
    animation
        .render_frame(animation.frame_count() / 2)?
        .save_png(out.join("frame.png"))?;

    // The same swing in 3-D: the arm's plane turns about z while it swings.
    let spatial: Vec<SpatialFrame> = frames
        .iter()
        .map(|f| {
            let (c, s) = ((0.5 * f.time).cos(), (0.5 * f.time).sin());
            let points: Vec<[f64; 3]> = f.points.iter().map(|&(x, y)| [c * x, s * x, y]).collect();
            SpatialFrame::new(f.time, points)
        })
        .collect();
    let options = AnimationOptions {
        width: 900,
        height: 800,
        ..AnimationOptions::default()
    };
    let views = Animation::spatial(&spatial, &View::ALL, options)?;
    views.save(out.join("arm3d.gif"))?;
    views.save(out.join("arm3d.svg"))?;
    views
        .render_frame(views.frame_count() - 1)?
        .save_png(out.join("frame3d.png"))?;
    let hand: Vec<[f64; 3]> = spatial.iter().map(|f| f.points[2]).collect();
    let posture = spatial[spatial.len() / 2].points.clone();
    XyPlot::views(
        "hand path in 3-D",
        &View::ALL,
        &[
            SpatialPath::new("hand", hand).with_end_markers(),
            SpatialPath::new("posture", posture).with_point_markers(),
        ],
        Some([0.0; 3]),
    )
    .size(1000, 1000)
    .save(out.join("views.png"))?;
    Ok(())
}
