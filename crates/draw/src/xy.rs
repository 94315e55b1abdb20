//! Paths in the plane at equal aspect ratio (hand paths), in one or more panels side by side.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::backend;
use crate::font::FAMILY;
use crate::output::check_finite_points;
use crate::plot::{self, Figure, min_max, series_colour, tick_label};
use crate::{DrawError, RgbImage};

/// Radius of the start and end markers in pixels.
const MARKER: i32 = 5;

/// One labelled path: points `(x, y)` in metres.
#[derive(Debug, Clone, PartialEq)]
pub struct XyPath {
    /// Legend label, e.g. `"minimum jerk"`.
    pub label: String,
    /// The points, in order.
    pub points: Vec<(f64, f64)>,
    /// Mark the first point with a dot and the last with a square.
    pub mark_ends: bool,
}

impl XyPath {
    /// A path without end markers.
    pub fn new(label: impl Into<String>, points: impl Into<Vec<(f64, f64)>>) -> Self {
        XyPath {
            label: label.into(),
            points: points.into(),
            mark_ends: false,
        }
    }

    /// Marks the start (dot) and end (square).
    pub fn with_end_markers(mut self) -> Self {
        self.mark_ends = true;
        self
    }
}

/// One panel of paths, with an optional caption.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct XyPanel {
    /// Caption above the panel (may be empty).
    pub caption: String,
    /// The paths.
    pub paths: Vec<XyPath>,
}

impl XyPanel {
    /// An empty panel with a caption.
    pub fn new(caption: impl Into<String>) -> Self {
        XyPanel {
            caption: caption.into(),
            paths: Vec::new(),
        }
    }

    /// Adds a path.
    pub fn path(mut self, path: XyPath) -> Self {
        self.paths.push(path);
        self
    }
}

/// Paths in the plane with equal aspect ratio; several panels are laid side by side at one
/// common scale and view, so that they compare directly.
///
/// ```no_run
/// use armdyn_draw::{XyPanel, XyPath, XyPlot};
/// let straight = vec![(0.3, 0.2), (0.4, 0.3), (0.5, 0.4)];
/// let curved = vec![(0.3, 0.2), (0.45, 0.27), (0.5, 0.4)];
/// XyPlot::new("hand paths")
///     .panel(XyPanel::new("minimum jerk").path(XyPath::new("hand", straight).with_end_markers()))
///     .panel(XyPanel::new("minimum torque change").path(XyPath::new("hand", curved).with_end_markers()))
///     .save("paths.svg")?;
/// # Ok::<(), armdyn_draw::DrawError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct XyPlot {
    /// Title above the panels.
    pub title: String,
    /// Horizontal axis label; default `"x [m]"`.
    pub x_label: String,
    /// Vertical axis label; default `"y [m]"`.
    pub y_label: String,
    /// The panels, left to right.
    pub panels: Vec<XyPanel>,
    /// Size in pixels; default `None`: 600 px high, 560 px wide per panel.
    pub size: Option<(u32, u32)>,
}

impl XyPlot {
    /// A figure with a title and no panels yet.
    pub fn new(title: impl Into<String>) -> Self {
        XyPlot {
            title: title.into(),
            x_label: "x [m]".to_string(),
            y_label: "y [m]".to_string(),
            panels: Vec::new(),
            size: None,
        }
    }

    /// Adds a panel to the right of the others.
    pub fn panel(mut self, panel: XyPanel) -> Self {
        self.panels.push(panel);
        self
    }

    /// Adds a path to the last panel (to a new panel without caption if there is none).
    pub fn path(mut self, path: XyPath) -> Self {
        match self.panels.last_mut() {
            Some(panel) => panel.paths.push(path),
            None => self.panels.push(XyPanel::new("").path(path)),
        }
        self
    }

    /// Sets the size in pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.size = Some((width, height));
        self
    }

    /// Renders to an RGB image.
    pub fn render_rgb(&self) -> Result<RgbImage, DrawError> {
        plot::render_rgb(self)
    }

    /// Renders to an SVG document.
    pub fn to_svg(&self) -> Result<String, DrawError> {
        plot::render_svg(self)
    }

    /// Saves as `.png` or `.svg`, chosen by the extension of `path`.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), DrawError> {
        plot::save(self, path.as_ref())
    }

    fn all_points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.panels
            .iter()
            .flat_map(|p| &p.paths)
            .flat_map(|p| p.points.iter().copied())
    }
}

fn chart_builder<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
) -> ChartBuilder<'a, 'b, DB> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70);
    builder
}

impl Figure for XyPlot {
    fn size(&self) -> (u32, u32) {
        let n = self.panels.len().clamp(1, 1000) as u32;
        self.size.unwrap_or((560 * n, 600))
    }

    fn validate(&self) -> Result<(), DrawError> {
        if self.panels.is_empty() {
            return Err(DrawError::Empty("the list of panels".into()));
        }
        for (i, panel) in self.panels.iter().enumerate() {
            if panel.paths.is_empty() {
                return Err(DrawError::Empty(format!("panel {i} ('{}')", panel.caption)));
            }
            for path in &panel.paths {
                let name = format!("path '{}'", path.label);
                if path.points.is_empty() {
                    return Err(DrawError::Empty(name));
                }
                check_finite_points(&name, &path.points)?;
            }
        }
        Ok(())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
        root.fill(&WHITE).map_err(backend)?;
        let area = if self.title.is_empty() {
            root.clone()
        } else {
            root.titled(&self.title, (FAMILY, 22)).map_err(backend)?
        };
        let captions = self.panels.iter().any(|p| !p.caption.is_empty());
        let mut areas = Vec::new();
        for a in area.split_evenly((1, self.panels.len())) {
            areas.push(if captions {
                // A blank caption keeps every panel's plotting area the same height.
                let caption = self.panels[areas.len()].caption.as_str();
                a.titled(if caption.is_empty() { " " } else { caption }, (FAMILY, 18))
                    .map_err(backend)?
            } else {
                a
            });
        }

        // One scale (pixels per metre) for all panels: the largest that fits the data into
        // every plotting area, so that all panels show the same view at equal aspect.
        let (x0, x1) = min_max(self.all_points().map(|p| p.0)).unwrap_or((0.0, 1.0));
        let (y0, y1) = min_max(self.all_points().map(|p| p.1)).unwrap_or((0.0, 1.0));
        let span = (x1 - x0).max(y1 - y0);
        let span = if span > 0.0 { span } else { 1.0 };
        let pad = 0.08 * span;
        let (dx, dy) = ((x1 - x0) + 2.0 * pad, (y1 - y0) + 2.0 * pad);
        let mut dims = Vec::new();
        for a in &areas {
            let probe = chart_builder(a)
                .build_cartesian_2d(0.0..1.0, 0.0..1.0)
                .map_err(backend)?;
            dims.push(probe.plotting_area().dim_in_pixel());
        }
        let scale = dims
            .iter()
            .map(|&(w, h)| (f64::from(w.max(1)) / dx).min(f64::from(h.max(1)) / dy))
            .fold(f64::INFINITY, f64::min);
        let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));

        for ((panel, a), (w, h)) in self.panels.iter().zip(&areas).zip(dims) {
            let (hw, hh) = (0.5 * f64::from(w) / scale, 0.5 * f64::from(h) / scale);
            let mut chart = chart_builder(a)
                .build_cartesian_2d(cx - hw..cx + hw, cy - hh..cy + hh)
                .map_err(backend)?;
            let (x_span, y_span) = (2.0 * hw, 2.0 * hh);
            let x_tick = move |v: &f64| tick_label(*v, x_span);
            let y_tick = move |v: &f64| tick_label(*v, y_span);
            chart
                .configure_mesh()
                .x_label_formatter(&x_tick)
                .y_label_formatter(&y_tick)
                .x_desc(self.x_label.as_str())
                .y_desc(self.y_label.as_str())
                .label_style((FAMILY, 14))
                .axis_desc_style((FAMILY, 16))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(backend)?;
            for (k, path) in panel.paths.iter().enumerate() {
                let colour = series_colour(k);
                chart
                    .draw_series(LineSeries::new(
                        path.points.iter().copied(),
                        colour.stroke_width(2),
                    ))
                    .map_err(backend)?
                    .label(path.label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
                if path.mark_ends {
                    let (first, last) = (path.points[0], path.points[path.points.len() - 1]);
                    chart
                        .draw_series([Circle::new(first, MARKER, colour.filled())])
                        .map_err(backend)?;
                    chart
                        .draw_series([EmptyElement::at(last)
                            + Rectangle::new(
                                [(-MARKER, -MARKER), (MARKER, MARKER)],
                                colour.filled(),
                            )])
                        .map_err(backend)?;
                }
            }
            if panel.paths.iter().any(|p| p.mark_ends) {
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                    .map_err(backend)?
                    .label("start")
                    .legend(|c| Circle::new(c, MARKER, BLACK.filled()));
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
                    .map_err(backend)?
                    .label("end")
                    .legend(|(x, y)| {
                        Rectangle::new(
                            [(x - MARKER, y - MARKER), (x + MARKER, y + MARKER)],
                            BLACK.filled(),
                        )
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FAMILY, 14))
                .draw()
                .map_err(backend)?;
        }
        Ok(())
    }
}
