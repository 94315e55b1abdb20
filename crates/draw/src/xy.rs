//! Paths in the plane at equal aspect ratio (hand paths), in one or more panels side by side.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::backend;
use crate::font::FAMILY;
use crate::legend::{self, Entry, LEGEND_FONT, LINE_WIDTH, Mark};
use crate::output::check_finite_points;
use crate::plot::{self, Figure, min_max, series_colour, tick_label};
use crate::stroke::{Stroke, thin};
use crate::{DrawError, Rgb, RgbImage, SERIES_COLOURS, View};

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
    /// Mark every point with a dot (the joints of a posture).
    pub mark_points: bool,
}

impl XyPath {
    /// A path without end markers.
    pub fn new(label: impl Into<String>, points: impl Into<Vec<(f64, f64)>>) -> Self {
        XyPath {
            label: label.into(),
            points: points.into(),
            mark_ends: false,
            mark_points: false,
        }
    }

    /// Marks the start (dot) and end (square).
    pub fn with_end_markers(mut self) -> Self {
        self.mark_ends = true;
        self
    }

    /// Marks every point with a dot.
    pub fn with_point_markers(mut self) -> Self {
        self.mark_points = true;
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
    /// Axis labels of this panel (default: the plot's).
    pub axis_labels: Option<(String, String)>,
    /// A base to mark with a grey triangle.
    pub base: Option<(f64, f64)>,
}

impl XyPanel {
    /// An empty panel with a caption.
    pub fn new(caption: impl Into<String>) -> Self {
        XyPanel {
            caption: caption.into(),
            paths: Vec::new(),
            axis_labels: None,
            base: None,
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
    /// Panels per row (0: all in one row).
    pub columns: usize,
    /// Whether every panel shows the same region (paths to compare); otherwise each panel is
    /// centred on its own paths, still at one common scale (views of one arm).
    pub same_region: bool,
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
            columns: 0,
            same_region: true,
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
        self.panels.iter().flat_map(panel_points)
    }

    /// `(rows, columns)` of the layout.
    fn grid(&self) -> (usize, usize) {
        let n = self.panels.len().clamp(1, 1000);
        let columns = if self.columns == 0 {
            n
        } else {
            self.columns.min(n)
        };
        (n.div_ceil(columns), columns)
    }
}

fn panel_points(panel: &XyPanel) -> impl Iterator<Item = (f64, f64)> + '_ {
    panel
        .paths
        .iter()
        .flat_map(|p| p.points.iter().copied())
        .chain(panel.base)
}

/// The centre and extent `(cx, cy, dx, dy)` of a region that shows `points` with 8 % room.
fn region(points: impl Iterator<Item = (f64, f64)>) -> (f64, f64, f64, f64) {
    let points: Vec<(f64, f64)> = points.collect();
    let (x0, x1) = min_max(points.iter().map(|p| p.0)).unwrap_or((0.0, 1.0));
    let (y0, y1) = min_max(points.iter().map(|p| p.1)).unwrap_or((0.0, 1.0));
    let span = (x1 - x0).max(y1 - y0);
    let span = if span > 0.0 { span } else { 1.0 };
    let pad = 0.08 * span;
    (
        0.5 * (x0 + x1),
        0.5 * (y0 + y1),
        (x1 - x0) + 2.0 * pad,
        (y1 - y0) + 2.0 * pad,
    )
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
        let (rows, columns) = self.grid();
        self.size
            .unwrap_or((560 * columns as u32, 600 * rows as u32))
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
            if let Some(base) = panel.base {
                check_finite_points(&format!("panel {i} base"), &[base])?;
            }
        }
        Ok(())
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<Vec<Stroke>, DrawError> {
        root.fill(&WHITE).map_err(backend)?;
        let mut strokes = Vec::new();
        let area = if self.title.is_empty() {
            root.clone()
        } else {
            root.titled(&self.title, (FAMILY, 22)).map_err(backend)?
        };
        let captions = self.panels.iter().any(|p| !p.caption.is_empty());
        let mut areas = Vec::new();
        for a in area
            .split_evenly(self.grid())
            .into_iter()
            .take(self.panels.len())
        {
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
        // every plotting area, so that all panels show the same view at equal aspect (or,
        // without `same_region`, each its own region at the same scale).
        let regions: Vec<(f64, f64, f64, f64)> = if self.same_region {
            vec![region(self.all_points()); self.panels.len()]
        } else {
            self.panels
                .iter()
                .map(|p| region(panel_points(p)))
                .collect()
        };
        let mut dims = Vec::new();
        for a in &areas {
            let probe = chart_builder(a)
                .build_cartesian_2d(0.0..1.0, 0.0..1.0)
                .map_err(backend)?;
            dims.push(probe.plotting_area().dim_in_pixel());
        }
        let scale = dims
            .iter()
            .zip(&regions)
            .map(|(&(w, h), &(_, _, dx, dy))| {
                (f64::from(w.max(1)) / dx).min(f64::from(h.max(1)) / dy)
            })
            .fold(f64::INFINITY, f64::min);

        for (((panel, a), (w, h)), &(cx, cy, _, _)) in
            self.panels.iter().zip(&areas).zip(dims).zip(&regions)
        {
            let (hw, hh) = (0.5 * f64::from(w) / scale, 0.5 * f64::from(h) / scale);
            let mut chart = chart_builder(a)
                .build_cartesian_2d(cx - hw..cx + hw, cy - hh..cy + hh)
                .map_err(backend)?;
            let (x_span, y_span) = (2.0 * hw, 2.0 * hh);
            let x_tick = move |v: &f64| tick_label(*v, x_span);
            let y_tick = move |v: &f64| tick_label(*v, y_span);
            let (x_label, y_label) = match &panel.axis_labels {
                Some((x, y)) => (x.as_str(), y.as_str()),
                None => (self.x_label.as_str(), self.y_label.as_str()),
            };
            chart
                .configure_mesh()
                .x_label_formatter(&x_tick)
                .y_label_formatter(&y_tick)
                .x_desc(x_label)
                .y_desc(y_label)
                .label_style((FAMILY, 14))
                .axis_desc_style((FAMILY, 16))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(backend)?;
            // The paths as sub-pixel strokes over plotters' axes, through plotters' own map
            // from metres to pixels (kept in fractions of a pixel).
            let (xs, ys) = chart.plotting_area().get_pixel_range();
            let frame = legend::Area {
                x0: f64::from(xs.start),
                x1: f64::from(xs.end - 1),
                y0: f64::from(ys.start),
                y1: f64::from(ys.end - 1),
            };
            let (x_lo, y_lo) = (cx - hw, cy - hh);
            let pixel = |(x, y): (f64, f64)| {
                (
                    frame.x0 + (x - x_lo) / x_span * (frame.x1 - frame.x0),
                    frame.y1 - (y - y_lo) / y_span * (frame.y1 - frame.y0),
                )
            };
            let mut entries = Vec::new();
            let mut curves = Vec::new();
            for (k, path) in panel.paths.iter().enumerate() {
                let colour = series_colour(k);
                let rgb = SERIES_COLOURS[k % SERIES_COLOURS.len()];
                let points: Vec<(f64, f64)> = path.points.iter().map(|&p| pixel(p)).collect();
                let points = thin(&points, 0.1);
                strokes.push(Stroke::new(points.clone(), rgb, LINE_WIDTH));
                curves.push(points);
                entries.push(Entry {
                    label: path.label.clone(),
                    colour: rgb,
                    mark: Mark::Line { dashed: false },
                });
                if path.mark_points {
                    chart
                        .draw_series(
                            path.points
                                .iter()
                                .map(|&p| Circle::new(p, MARKER - 1, colour.filled())),
                        )
                        .map_err(backend)?;
                }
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
                let black = Rgb(0, 0, 0);
                entries.push(Entry {
                    label: "start".into(),
                    colour: black,
                    mark: Mark::Disc(MARKER),
                });
                entries.push(Entry {
                    label: "end".into(),
                    colour: black,
                    mark: Mark::Square(MARKER),
                });
            }
            if let Some(base) = panel.base {
                let grey = Rgb(120, 120, 120);
                chart
                    .draw_series([TriangleMarker::new(
                        base,
                        2 * MARKER,
                        grey.plotters().filled(),
                    )])
                    .map_err(backend)?;
                curves.push(vec![pixel(base)]);
                entries.push(Entry {
                    label: "base".into(),
                    colour: grey,
                    mark: Mark::Triangle(MARKER + 1),
                });
            }
            // The legend in a corner no path passes through (else the least covered one).
            let font = (FAMILY, LEGEND_FONT).into_font();
            let box_size = legend::size(root, &entries, &font)?;
            let at = legend::least_covered_corner(&frame, &curves, box_size);
            legend::draw(root, &entries, at, box_size, &font)?;
        }
        Ok(strokes)
    }
}

/// A labelled path in 3-D (`[x, y, z]` in metres), drawn in every view of [`XyPlot::views`].
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialPath {
    /// Legend label.
    pub label: String,
    /// The points, in order.
    pub points: Vec<[f64; 3]>,
    /// Mark the first point with a dot and the last with a square.
    pub mark_ends: bool,
    /// Mark every point with a dot (the joints of a posture).
    pub mark_points: bool,
}

impl SpatialPath {
    /// A path without markers.
    pub fn new(label: impl Into<String>, points: impl Into<Vec<[f64; 3]>>) -> Self {
        SpatialPath {
            label: label.into(),
            points: points.into(),
            mark_ends: false,
            mark_points: false,
        }
    }

    /// Marks the start (dot) and end (square).
    pub fn with_end_markers(mut self) -> Self {
        self.mark_ends = true;
        self
    }

    /// Marks every point with a dot.
    pub fn with_point_markers(mut self) -> Self {
        self.mark_points = true;
        self
    }

    /// The path seen in `view`.
    pub fn project(&self, view: View) -> XyPath {
        XyPath {
            label: self.label.clone(),
            points: self.points.iter().map(|&p| view.project(p)).collect(),
            mark_ends: self.mark_ends,
            mark_points: self.mark_points,
        }
    }
}

impl XyPlot {
    /// Spatial paths (a hand's path, postures of the arm) seen in `views`: one panel per view,
    /// captioned, with the view's axis labels in metres (see [`View::axis_labels`]) and the
    /// base marked, each centred on its own paths, all at one scale; two panels per row when
    /// there are several ([`View::ALL`] gives the 2 × 2 layout).
    pub fn views(
        title: impl Into<String>,
        views: &[View],
        paths: &[SpatialPath],
        base: Option<[f64; 3]>,
    ) -> XyPlot {
        let mut plot = XyPlot::new(title);
        plot.same_region = false;
        plot.columns = if views.len() > 1 { 2 } else { 1 };
        for &view in views {
            let (x, y) = view.axis_labels();
            let mut panel = XyPanel::new(view.caption());
            panel.axis_labels = Some((x.to_string(), y.to_string()));
            panel.base = base.map(|b| view.project(b));
            panel.paths = paths.iter().map(|p| p.project(view)).collect();
            plot.panels.push(panel);
        }
        plot
    }
}
