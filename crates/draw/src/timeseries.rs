//! Stacked time-series panels over a common time axis.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::backend;
use crate::font::FAMILY;
use crate::legend::{self, Entry, LEGEND_FONT, LEGEND_GAP, LINE_WIDTH, Mark};
use crate::output::check_finite;
use crate::plot::{self, Figure, min_max, padded_range, tick_label};
use crate::stroke::{Stroke, dashes, thin};
use crate::{DrawError, RgbImage, SERIES_COLOURS};

/// One labelled curve: a value per time sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label, e.g. `"q1"`.
    pub label: String,
    /// One value per time sample.
    pub values: Vec<f64>,
    /// Drawn dashed (a reference, such as the desired angle beside the actual one).
    pub dashed: bool,
    /// Index into [`SERIES_COLOURS`](crate::SERIES_COLOURS); default `None`: the series'
    /// place among the panel's solid series (a dashed series takes the colour of the solid
    /// series before it).
    pub colour: Option<usize>,
}

impl Series {
    /// A solid series with a label and values.
    pub fn new(label: impl Into<String>, values: impl Into<Vec<f64>>) -> Self {
        Series {
            label: label.into(),
            values: values.into(),
            dashed: false,
            colour: None,
        }
    }
}

/// One panel: a y-axis label (with unit) and its series.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    /// Y-axis label, e.g. `"joint angles [rad]"`.
    pub y_label: String,
    /// The curves.
    pub series: Vec<Series>,
}

impl Panel {
    /// An empty panel with a y-axis label.
    pub fn new(y_label: impl Into<String>) -> Self {
        Panel {
            y_label: y_label.into(),
            series: Vec::new(),
        }
    }

    /// Adds a series.
    pub fn series(mut self, label: impl Into<String>, values: impl Into<Vec<f64>>) -> Self {
        self.series.push(Series::new(label, values));
        self
    }

    /// Adds a dashed series in the colour of the solid series before it (a reference, such
    /// as the desired `q_d1` after `q1`).
    pub fn dashed_series(mut self, label: impl Into<String>, values: impl Into<Vec<f64>>) -> Self {
        let mut series = Series::new(label, values);
        series.dashed = true;
        self.series.push(series);
        self
    }

    /// The colour index of every series: its own, or its place among the solid series (a
    /// dashed one shares the colour of the solid series before it).
    fn colours(&self) -> Vec<usize> {
        let mut solid = 0usize;
        self.series
            .iter()
            .map(|s| {
                let auto = if s.dashed {
                    solid.saturating_sub(1)
                } else {
                    solid += 1;
                    solid - 1
                };
                s.colour.unwrap_or(auto)
            })
            .collect()
    }
}

/// Panels stacked top to bottom over a common time axis, with a title.
///
/// ```no_run
/// use armdyn_draw::{Panel, TimeSeriesPlot};
/// let t = vec![0.0, 0.5, 1.0];
/// TimeSeriesPlot::new("two-link arm", t)
///     .panel(Panel::new("joint angles [rad]").series("q1", [0.0, 0.2, 0.3]).series("q2", [0.1, 0.0, -0.1]))
///     .panel(Panel::new("energy [J]").series("E", [1.0, 1.0, 1.0]))
///     .save("run.png")?;
/// # Ok::<(), armdyn_draw::DrawError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSeriesPlot {
    /// Title above the panels.
    pub title: String,
    /// Label of the time axis, shown under the bottom panel; default `"time [s]"`.
    pub time_label: String,
    /// Time samples shared by all series.
    pub time: Vec<f64>,
    /// The panels, top to bottom.
    pub panels: Vec<Panel>,
    /// Width in pixels; default 1000.
    pub width: u32,
    /// Height in pixels; default `None`: 60 px for the title plus 240 px per panel.
    pub height: Option<u32>,
}

impl TimeSeriesPlot {
    /// A figure with a title and the time samples, and no panels yet.
    pub fn new(title: impl Into<String>, time: impl Into<Vec<f64>>) -> Self {
        TimeSeriesPlot {
            title: title.into(),
            time_label: "time [s]".to_string(),
            time: time.into(),
            panels: Vec::new(),
            width: 1000,
            height: None,
        }
    }

    /// Adds a panel below the others.
    pub fn panel(mut self, panel: Panel) -> Self {
        self.panels.push(panel);
        self
    }

    /// Sets the size in pixels.
    pub fn size(mut self, width: u32, height: u32) -> Self {
        self.width = width;
        self.height = Some(height);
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
}

fn series_name(panel: &Panel, series: &Series) -> String {
    format!("panel '{}', series '{}'", panel.y_label, series.label)
}

impl Figure for TimeSeriesPlot {
    fn size(&self) -> (u32, u32) {
        let n = self.panels.len().min(1000) as u32;
        (self.width, self.height.unwrap_or(60 + 240 * n.max(1)))
    }

    fn validate(&self) -> Result<(), DrawError> {
        if self.time.is_empty() {
            return Err(DrawError::Empty("the time axis".into()));
        }
        check_finite("time", &self.time)?;
        if self.panels.is_empty() {
            return Err(DrawError::Empty("the list of panels".into()));
        }
        for panel in &self.panels {
            if panel.series.is_empty() {
                return Err(DrawError::Empty(format!("panel '{}'", panel.y_label)));
            }
            for s in &panel.series {
                if s.values.len() != self.time.len() {
                    return Err(DrawError::LengthMismatch {
                        series: series_name(panel, s),
                        expected: self.time.len(),
                        found: s.values.len(),
                    });
                }
                check_finite(&series_name(panel, s), &s.values)?;
            }
        }
        Ok(())
    }

    fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<Vec<Stroke>, DrawError> {
        root.fill(&WHITE).map_err(backend)?;
        let area = if self.title.is_empty() {
            root.clone()
        } else {
            root.titled(&self.title, (FAMILY, 22)).map_err(backend)?
        };
        let (t0, t1) = min_max(self.time.iter().copied()).unwrap_or((0.0, 1.0));
        let (t0, t1) = if t1 > t0 {
            (t0, t1)
        } else {
            padded_range(t0, t1)
        };
        let areas = area.split_evenly((self.panels.len(), 1));
        let last = self.panels.len() - 1;
        let font = (FAMILY, LEGEND_FONT).into_font();
        let legend_sizes: Vec<(f64, f64)> = self
            .panels
            .iter()
            .map(|p| legend::size(root, &entries(p), &font))
            .collect::<Result<_, _>>()?;
        let ranges: Vec<(f64, f64)> = self
            .panels
            .iter()
            .map(|p| {
                let values = p.series.iter().flat_map(|s| s.values.iter().copied());
                let (lo, hi) = min_max(values).unwrap_or((-1.0, 1.0));
                padded_range(lo, hi)
            })
            .collect();
        // First try: every legend inside its panel, in a corner no curve passes through.
        // Otherwise every panel gives up a strip on the right (the same width for all, so that
        // the time axes stay aligned) and the legends go there.
        let mut placed = Vec::with_capacity(self.panels.len());
        for (i, panel) in self.panels.iter().enumerate() {
            let frame = PanelFrame::new(&areas[i], i == last, (t0, t1), ranges[i], 0)?;
            let curves = frame.curves(&self.time, panel);
            placed.push(legend::free_corner(&frame.area(), &curves, legend_sizes[i]));
        }
        let strip = if placed.iter().all(Option::is_some) {
            0
        } else {
            let widest = legend_sizes.iter().map(|s| s.0).fold(0.0, f64::max);
            (widest + 2.0 * LEGEND_GAP).ceil() as u32
        };
        let mut strokes = Vec::new();
        for (i, (panel, a)) in self.panels.iter().zip(&areas).enumerate() {
            let frame = PanelFrame::new(a, i == last, (t0, t1), ranges[i], strip)?;
            let (lo, hi) = ranges[i];
            let (t_span, y_span) = (t1 - t0, hi - lo);
            let x_tick = move |v: &f64| tick_label(*v, t_span);
            let y_tick = move |v: &f64| tick_label(*v, y_span);
            let mut chart = frame.chart(a)?;
            let mut mesh = chart.configure_mesh();
            mesh.x_label_formatter(&x_tick)
                .y_label_formatter(&y_tick)
                .y_desc(panel.y_label.as_str())
                .label_style((FAMILY, 14))
                .axis_desc_style((FAMILY, 16))
                .light_line_style(RGBColor(235, 235, 235));
            if i == last {
                mesh.x_desc(self.time_label.as_str());
            }
            mesh.draw().map_err(backend)?;
            let curves = frame.curves(&self.time, panel);
            let at = if strip == 0 {
                placed[i].unwrap_or((frame.x0, frame.y0))
            } else {
                (frame.x1 + LEGEND_GAP, frame.y0)
            };
            legend::draw(root, &entries(panel), at, legend_sizes[i], &font)?;
            let colours = panel.colours();
            for ((s, points), &c) in panel.series.iter().zip(curves).zip(&colours) {
                let colour = SERIES_COLOURS[c % SERIES_COLOURS.len()];
                if s.dashed {
                    for piece in dashes(&points, 8.0, 5.0) {
                        strokes.push(Stroke::new(piece, colour, LINE_WIDTH));
                    }
                } else {
                    strokes.push(Stroke::new(points, colour, LINE_WIDTH));
                }
            }
        }
        Ok(strokes)
    }
}

/// The plotting area of a panel in pixels and the map from `(t, value)` to it (plotters'
/// own map, kept in fractions of a pixel).
struct PanelFrame {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    t: (f64, f64),
    v: (f64, f64),
    last: bool,
    strip: u32,
}

impl PanelFrame {
    fn builder<'a, 'b, DB: DrawingBackend>(
        area: &'a DrawingArea<DB, Shift>,
        last: bool,
        strip: u32,
    ) -> ChartBuilder<'a, 'b, DB> {
        let mut builder = ChartBuilder::on(area);
        builder
            .margin(10)
            .margin_right(10 + strip)
            .x_label_area_size(if last { 45 } else { 25 })
            .y_label_area_size(80);
        builder
    }

    fn new<DB: DrawingBackend>(
        area: &DrawingArea<DB, Shift>,
        last: bool,
        t: (f64, f64),
        v: (f64, f64),
        strip: u32,
    ) -> Result<Self, DrawError> {
        let chart = Self::builder(area, last, strip)
            .build_cartesian_2d(t.0..t.1, v.0..v.1)
            .map_err(backend)?;
        let (xs, ys) = chart.plotting_area().get_pixel_range();
        Ok(PanelFrame {
            x0: f64::from(xs.start),
            x1: f64::from(xs.end - 1),
            y0: f64::from(ys.start),
            y1: f64::from(ys.end - 1),
            t,
            v,
            last,
            strip,
        })
    }

    fn chart<'a, DB: DrawingBackend>(
        &self,
        area: &'a DrawingArea<DB, Shift>,
    ) -> Result<
        ChartContext<
            'a,
            DB,
            Cartesian2d<
                plotters::coord::types::RangedCoordf64,
                plotters::coord::types::RangedCoordf64,
            >,
        >,
        DrawError,
    > {
        Self::builder(area, self.last, self.strip)
            .build_cartesian_2d(self.t.0..self.t.1, self.v.0..self.v.1)
            .map_err(backend)
    }

    /// The plotting area in pixels.
    fn area(&self) -> legend::Area {
        legend::Area {
            x0: self.x0,
            y0: self.y0,
            x1: self.x1,
            y1: self.y1,
        }
    }

    /// Pixel coordinates of `(t, value)`.
    fn pixel(&self, t: f64, v: f64) -> (f64, f64) {
        (
            self.x0 + (t - self.t.0) / (self.t.1 - self.t.0) * (self.x1 - self.x0),
            self.y1 - (v - self.v.0) / (self.v.1 - self.v.0) * (self.y1 - self.y0),
        )
    }

    /// Every series as a polyline in pixels, thinned to a tenth of a pixel.
    fn curves(&self, time: &[f64], panel: &Panel) -> Vec<Vec<(f64, f64)>> {
        panel
            .series
            .iter()
            .map(|s| {
                let points: Vec<(f64, f64)> = time
                    .iter()
                    .zip(&s.values)
                    .map(|(&t, &v)| self.pixel(t, v))
                    .collect();
                thin(&points, 0.1)
            })
            .collect()
    }
}

/// The legend rows of `panel`: a line sample per series, dashed for a reference.
fn entries(panel: &Panel) -> Vec<Entry> {
    panel
        .series
        .iter()
        .zip(panel.colours())
        .map(|(s, c)| Entry {
            label: s.label.clone(),
            colour: SERIES_COLOURS[c % SERIES_COLOURS.len()],
            mark: Mark::Line { dashed: s.dashed },
        })
        .collect()
}
