//! Line plots written as SVG (plotters' SVG backend: no system fonts, no C libraries).
//!
//! A [`Figure`] is a grid of [`Panel`]s; each panel has two [`Axis`] (linear or logarithmic,
//! a label with its unit, an optional fixed range) and named [`Series`] drawn as solid or
//! dashed lines with a legend. Non-finite points (and non-positive ones on a log axis) break a
//! line instead of spoiling the range.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::prelude::*;
use std::path::Path;

/// A qualitative palette (distinct hues readable on white).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// One named line.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates.
    pub y: Vec<f64>,
    /// Dashed instead of solid.
    pub dashed: bool,
    /// Palette index (default: the series' position in its panel).
    pub color: Option<usize>,
}

impl Series {
    /// A solid line with the next palette colour.
    pub fn new(name: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            name: name.into(),
            x,
            y,
            dashed: false,
            color: None,
        }
    }

    /// The same line dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }

    /// The same line in palette colour `i`.
    pub fn color(mut self, i: usize) -> Self {
        self.color = Some(i);
        self
    }
}

/// An axis: label (with unit), scale, optional range.
#[derive(Debug, Clone)]
pub struct Axis {
    /// Label, e.g. "frequency f [Hz]".
    pub label: String,
    /// Logarithmic scale.
    pub log: bool,
    /// Fixed range; None = from the data (log: at most `log_decades` decades below the maximum).
    pub range: Option<(f64, f64)>,
    /// Decades kept below the data maximum on an automatic log range.
    pub log_decades: f64,
}

impl Axis {
    /// A linear axis with an automatic range.
    pub fn linear(label: impl Into<String>) -> Self {
        Axis {
            label: label.into(),
            log: false,
            range: None,
            log_decades: 8.0,
        }
    }

    /// A logarithmic axis with an automatic range.
    pub fn log(label: impl Into<String>) -> Self {
        Axis {
            log: true,
            ..Axis::linear(label)
        }
    }

    /// The same axis with a fixed range.
    pub fn range(mut self, lo: f64, hi: f64) -> Self {
        self.range = Some((lo, hi));
        self
    }

    /// The same (log) axis keeping `d` decades below the data maximum.
    pub fn decades(mut self, d: f64) -> Self {
        self.log_decades = d;
        self
    }

    fn resolve(&self, values: impl Iterator<Item = f64>) -> (f64, f64) {
        if let Some(r) = self.range {
            return r;
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values.filter(|v| v.is_finite() && (!self.log || *v > 0.0)) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if !lo.is_finite() {
            return if self.log { (0.1, 1.0) } else { (0.0, 1.0) };
        }
        if self.log {
            lo = lo.max(hi * 10f64.powf(-self.log_decades));
            // whole decades look tidy on a log axis
            let lo = 10f64.powf(lo.log10().floor());
            let hi = 10f64.powf(hi.log10().ceil());
            if hi <= lo {
                (lo, lo * 10.0)
            } else {
                (lo, hi)
            }
        } else if hi > lo {
            let pad = 0.04 * (hi - lo);
            (
                if lo >= 0.0 && lo - pad < 0.0 {
                    0.0
                } else {
                    lo - pad
                },
                hi + pad,
            )
        } else {
            (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0))
        }
    }
}

/// Where a panel's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendPos {
    /// Top right corner (default).
    #[default]
    UpperRight,
    /// Top left corner.
    UpperLeft,
}

/// One chart.
#[derive(Debug, Clone)]
pub struct Panel {
    /// Caption above the chart.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// The lines.
    pub series: Vec<Series>,
    /// Legend position.
    pub legend: LegendPos,
}

impl Panel {
    /// A panel without series.
    pub fn new(title: impl Into<String>, x: Axis, y: Axis) -> Self {
        Panel {
            title: title.into(),
            x,
            y,
            series: Vec::new(),
            legend: LegendPos::UpperRight,
        }
    }

    /// Adds a series.
    pub fn with(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Moves the legend.
    pub fn legend(mut self, pos: LegendPos) -> Self {
        self.legend = pos;
        self
    }
}

/// A grid of panels under a common title.
#[derive(Debug, Clone)]
pub struct Figure {
    /// Title over the whole figure.
    pub title: String,
    /// The panels, row by row.
    pub panels: Vec<Panel>,
    /// Panels per row.
    pub columns: usize,
    /// Size of one panel, px.
    pub panel_size: (u32, u32),
}

impl Figure {
    /// A figure with `columns` panels per row, 640×420 px each.
    pub fn new(title: impl Into<String>, columns: usize) -> Self {
        Figure {
            title: title.into(),
            panels: Vec::new(),
            columns: columns.max(1),
            panel_size: (640, 420),
        }
    }

    /// Adds a panel.
    pub fn with(mut self, p: Panel) -> Self {
        self.panels.push(p);
        self
    }

    /// Writes the figure as SVG.
    pub fn write_svg(&self, path: &Path) -> Result<(), String> {
        if let Some(dir) = path.parent() {
            if !dir.as_os_str().is_empty() {
                std::fs::create_dir_all(dir)
                    .map_err(|e| format!("creating {}: {e}", dir.display()))?;
            }
        }
        let cols = self.columns.min(self.panels.len().max(1));
        let rows = self.panels.len().div_ceil(cols).max(1);
        let title_h = if self.title.is_empty() { 0 } else { 44 };
        let size = (
            self.panel_size.0 * cols as u32,
            self.panel_size.1 * rows as u32 + title_h,
        );
        let root = SVGBackend::new(path, size).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| format!("drawing {}: {e:?}", path.display());
        root.fill(&WHITE).map_err(err)?;
        let body = if self.title.is_empty() {
            root.clone()
        } else {
            // 22 px, smaller where a long title would overflow the width (a sans-serif
            // character is about 0.55 of the font size wide).
            let chars = self.title.chars().count().max(1) as f64;
            let font = (f64::from(size.0) / (0.55 * chars)).clamp(11.0, 22.0);
            root.titled(&self.title, ("sans-serif", font).into_font())
                .map_err(err)?
        };
        let areas = body.split_evenly((rows, cols));
        for (panel, area) in self.panels.iter().zip(areas.iter()) {
            draw_panel(panel, area).map_err(|e| format!("drawing {}: {e}", path.display()))?;
        }
        root.present().map_err(err)?;
        Ok(())
    }
}

fn draw_panel<DB: DrawingBackend>(
    p: &Panel,
    area: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), String> {
    let xs =
        p.x.resolve(p.series.iter().flat_map(|s| s.x.iter().copied()));
    // y range from the points whose x is inside the x range
    let ys = p.y.resolve(p.series.iter().flat_map(|s| {
        s.x.iter()
            .zip(&s.y)
            .filter(move |(x, _)| **x >= xs.0 && **x <= xs.1)
            .map(|(_, y)| *y)
    }));
    match (p.x.log, p.y.log) {
        (false, false) => draw_with(p, area, xs.0..xs.1, ys.0..ys.1, xs, ys),
        (true, false) => draw_with(p, area, (xs.0..xs.1).log_scale(), ys.0..ys.1, xs, ys),
        (false, true) => draw_with(p, area, xs.0..xs.1, (ys.0..ys.1).log_scale(), xs, ys),
        (true, true) => draw_with(
            p,
            area,
            (xs.0..xs.1).log_scale(),
            (ys.0..ys.1).log_scale(),
            xs,
            ys,
        ),
    }
}

/// Cuts a polyline to the chart's rectangle [xs]×[ys]: segments are clipped at the edges
/// (Liang–Barsky, in the axes' own linear or logarithmic coordinates), and non-finite points
/// (or non-positive ones on a log axis) break the line. Returns the visible pieces.
fn clip_polyline(
    x: &[f64],
    y: &[f64],
    log: (bool, bool),
    xs: (f64, f64),
    ys: (f64, f64),
) -> Vec<Vec<(f64, f64)>> {
    let fwd = |v: f64, l: bool| if l { v.log10() } else { v };
    let back = |v: f64, l: bool| if l { 10f64.powf(v) } else { v };
    let valid = |v: f64, l: bool| v.is_finite() && (!l || v > 0.0);
    let (x0, x1) = (fwd(xs.0, log.0), fwd(xs.1, log.0));
    let (y0, y1) = (fwd(ys.0, log.1), fwd(ys.1, log.1));
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let flush = |cur: &mut Vec<(f64, f64)>, out: &mut Vec<Vec<(f64, f64)>>| {
        if cur.len() >= 2 {
            out.push(std::mem::take(cur));
        } else {
            cur.clear();
        }
    };
    let n = x.len().min(y.len());
    for k in 1..n {
        let (a, b) = ((x[k - 1], y[k - 1]), (x[k], y[k]));
        if !(valid(a.0, log.0) && valid(a.1, log.1) && valid(b.0, log.0) && valid(b.1, log.1)) {
            flush(&mut cur, &mut out);
            continue;
        }
        let (px, py) = (fwd(a.0, log.0), fwd(a.1, log.1));
        let (dx, dy) = (fwd(b.0, log.0) - px, fwd(b.1, log.1) - py);
        // Liang–Barsky: t in [t0, t1] is inside for every edge
        let (mut t0, mut t1) = (0.0f64, 1.0f64);
        let mut visible = true;
        for (pk, qk) in [(-dx, px - x0), (dx, x1 - px), (-dy, py - y0), (dy, y1 - py)] {
            if pk == 0.0 {
                if qk < 0.0 {
                    visible = false;
                }
            } else {
                let t = qk / pk;
                if pk < 0.0 {
                    t0 = t0.max(t);
                } else {
                    t1 = t1.min(t);
                }
            }
        }
        if !visible || t0 > t1 {
            flush(&mut cur, &mut out);
            continue;
        }
        let at = |t: f64| (back(px + t * dx, log.0), back(py + t * dy, log.1));
        if t0 > 0.0 || cur.is_empty() {
            flush(&mut cur, &mut out);
            cur.push(at(t0));
        }
        cur.push(at(t1));
        if t1 < 1.0 {
            flush(&mut cur, &mut out);
        }
    }
    flush(&mut cur, &mut out);
    out
}

/// Tick label: plain for moderate magnitudes, otherwise scientific (1e-6).
fn tick(v: &f64) -> String {
    let a = v.abs();
    // Linear tick positions are sums of steps: a zero can come out as ±1e-16.
    if a < 1e-14 {
        "0".into()
    } else if (1e-3..1e4).contains(&a) {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        let e = a.log10().floor();
        let m = v / 10f64.powf(e);
        if (m.abs() - 1.0).abs() < 1e-9 {
            format!("{}1e{}", if *v < 0.0 { "-" } else { "" }, e as i32)
        } else {
            format!("{m:.1}e{}", e as i32)
        }
    }
}

fn draw_with<DB, X, Y>(
    p: &Panel,
    area: &DrawingArea<DB, plotters::coord::Shift>,
    xr: X,
    yr: Y,
    xs: (f64, f64),
    ys: (f64, f64),
) -> Result<(), String>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| format!("{e:?}");
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 17).into_font())
        .margin_top(6)
        .margin_right(22)
        .margin_left(8)
        .margin_bottom(6)
        .x_label_area_size(44)
        .y_label_area_size(70)
        .build_cartesian_2d(xr, yr)
        .map_err(e)?;
    chart
        .configure_mesh()
        .x_desc(p.x.label.as_str())
        .y_desc(p.y.label.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .x_labels(9)
        .y_labels(8)
        .light_line_style(RGBColor(235, 235, 235))
        .bold_line_style(RGBColor(205, 205, 205))
        .draw()
        .map_err(e)?;
    for (i, s) in p.series.iter().enumerate() {
        let color = PALETTE[s.color.unwrap_or(i) % PALETTE.len()];
        let style = ShapeStyle {
            color: color.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        let segments = clip_polyline(&s.x, &s.y, (p.x.log, p.y.log), xs, ys);
        let mut first = true;
        for seg in segments {
            let anno = if s.dashed {
                chart
                    .draw_series(DashedLineSeries::new(seg, 7, 4, style))
                    .map_err(e)?
            } else {
                chart.draw_series(LineSeries::new(seg, style)).map_err(e)?
            };
            if first && !s.name.is_empty() {
                // a dashed sample is two short strokes, a solid one a continuous line
                let gap = if s.dashed { 5 } else { 0 };
                anno.label(s.name.as_str()).legend(move |(x, y)| {
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (9, 0)], style)
                        + PathElement::new(vec![(9 + gap, 0), (20, 0)], style)
                });
            }
            first = false;
        }
    }
    if p.series.iter().any(|s| !s.name.is_empty()) {
        let pos = match p.legend {
            LegendPos::UpperRight => SeriesLabelPosition::UpperRight,
            LegendPos::UpperLeft => SeriesLabelPosition::UpperLeft,
        };
        chart
            .configure_series_labels()
            .position(pos)
            .margin(8)
            .label_font(("sans-serif", 13))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

/// Draws a chart of the library ([`railvib::passage::chart::Chart`]: its panels one above the
/// other, each line with its colour index and dash) as SVG.
pub fn draw(chart: &railvib::passage::chart::Chart, path: &Path) -> Result<(), String> {
    let mut figure = Figure::new(chart.title.clone(), 1);
    for p in &chart.panels {
        let x = Axis::linear(p.x_label.clone());
        let legend = if p.legend_left {
            LegendPos::UpperLeft
        } else {
            LegendPos::UpperRight
        };
        let mut panel =
            Panel::new(p.title.clone(), x, Axis::linear(p.y_label.clone())).legend(legend);
        for l in &p.lines {
            let s = Series::new(l.name.clone(), l.x.clone(), l.y.clone()).color(l.color);
            panel = panel.with(if l.dashed { s.dashed() } else { s });
        }
        figure = figure.with(panel);
    }
    figure.write_svg(path)
}

/// `--plot`: a passage's chart ([`railvib::passage::chart::passage_chart`]) over the times or
/// (`over_position`) the leading wheelset's positions, to `path` (nothing without one).
#[allow(clippy::too_many_arguments)]
pub fn passage_plot(
    path: Option<&Path>,
    over_position: bool,
    title: &str,
    what: &str,
    time: &[f64],
    positions: impl FnOnce() -> Option<Vec<f64>>,
    sig: &railvib::passage::PassageSignals,
    reference: Option<&railvib::bridge::coupled::TrainPassage>,
) -> Result<(), String> {
    let Some(path) = path else {
        return Ok(());
    };
    let (x, x_label) = if over_position {
        (
            positions().ok_or("internal: x_wheelset[1] was not recorded")?,
            "leading wheelset position x₁ [m]",
        )
    } else {
        (time.to_vec(), "time t [s]")
    };
    let chart = railvib::passage::chart::passage_chart(title, what, &x, x_label, sig, reference);
    draw(&chart, path)
}
