//! Stacked time-series panels over a common time axis.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::backend;
use crate::font::FAMILY;
use crate::output::check_finite;
use crate::plot::{self, Figure, min_max, padded_range, series_colour, tick_label};
use crate::{DrawError, RgbImage};

/// One labelled curve: a value per time sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label, e.g. `"q1"`.
    pub label: String,
    /// One value per time sample.
    pub values: Vec<f64>,
}

impl Series {
    /// A series with a label and values.
    pub fn new(label: impl Into<String>, values: impl Into<Vec<f64>>) -> Self {
        Series {
            label: label.into(),
            values: values.into(),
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

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawError> {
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
        for (i, (panel, a)) in self.panels.iter().zip(&areas).enumerate() {
            let values = panel.series.iter().flat_map(|s| s.values.iter().copied());
            let (lo, hi) = min_max(values).unwrap_or((-1.0, 1.0));
            let (lo, hi) = padded_range(lo, hi);
            let mut chart = ChartBuilder::on(a)
                .margin(10)
                .x_label_area_size(if i == last { 45 } else { 25 })
                .y_label_area_size(80)
                .build_cartesian_2d(t0..t1, lo..hi)
                .map_err(backend)?;
            let (t_span, y_span) = (t1 - t0, hi - lo);
            let x_tick = move |v: &f64| tick_label(*v, t_span);
            let y_tick = move |v: &f64| tick_label(*v, y_span);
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
            for (k, s) in panel.series.iter().enumerate() {
                let colour = series_colour(k);
                let points = self.time.iter().copied().zip(s.values.iter().copied());
                chart
                    .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                    .map_err(backend)?
                    .label(s.label.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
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
