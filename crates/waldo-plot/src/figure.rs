//! The general figure: a grid of panels, each with axes, ticks, labels, a legend and any
//! number of line, point (with error bars) and bar series.
//!
//! ```
//! use waldo_plot::{Figure, Panel, Series, Style};
//! let mut p = Panel::new("closure", "row", "mm");
//! p.series.push(Series::line("index", vec![(0.0, 1.0), (1.0, 2.0)], Style::color(0)));
//! let svg = Figure::new("example", 1).panel(p).render();
//! assert!(svg.as_str().contains("<polyline"));
//! ```

use crate::axis::{ticks, Range, Scale, Ticks};
use crate::svg::{escape, Anchor, Canvas, Svg};

/// Ten distinguishable colours (the common "tab10" set); [`Style::color`] picks by index.
pub const PALETTE: [&str; 10] =
    ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"];

/// How a series is drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Style {
    /// Any SVG colour.
    pub color: String,
    pub dashed: bool,
    /// Stroke width (px).
    pub width: f64,
    /// Marker radius of point series (px).
    pub marker: f64,
}

impl Style {
    /// A solid style in palette colour `k` (modulo the palette).
    pub fn color(k: usize) -> Style {
        Style { color: PALETTE[k % PALETTE.len()].to_string(), dashed: false, width: 1.6, marker: 3.0 }
    }
    /// The same, dashed.
    pub fn dashed(mut self) -> Style {
        self.dashed = true;
        self
    }
    /// The same with another stroke width.
    pub fn width(mut self, w: f64) -> Style {
        self.width = w;
        self
    }
    /// A named colour.
    pub fn named(color: &str) -> Style {
        Style { color: color.to_string(), ..Style::color(0) }
    }

    fn stroke(&self) -> String {
        let dash = if self.dashed { r#" stroke-dasharray="6 4""# } else { "" };
        format!(
            r#"stroke="{}" stroke-width="{}"{dash} stroke-linejoin="round""#,
            escape(&self.color),
            crate::svg::px(self.width)
        )
    }
}

/// One data series of a panel.
#[derive(Debug, Clone, PartialEq)]
pub enum Series {
    /// A polyline through (x, y); it breaks at non-finite points.
    Line { label: String, points: Vec<(f64, f64)>, style: Style },
    /// Markers at (x, y), with optional symmetric error bars ±e in y.
    Points { label: String, points: Vec<(f64, f64)>, y_err: Option<Vec<f64>>, style: Style },
    /// One bar per category of the panel (grouped beside the panel's other bar series).
    Bars { label: String, values: Vec<f64>, style: Style },
}

impl Series {
    pub fn line(label: &str, points: Vec<(f64, f64)>, style: Style) -> Series {
        Series::Line { label: label.to_string(), points, style }
    }
    pub fn points(label: &str, points: Vec<(f64, f64)>, style: Style) -> Series {
        Series::Points { label: label.to_string(), points, y_err: None, style }
    }
    pub fn points_with_errors(label: &str, points: Vec<(f64, f64)>, y_err: Vec<f64>, style: Style) -> Series {
        Series::Points { label: label.to_string(), points, y_err: Some(y_err), style }
    }
    pub fn bars(label: &str, values: Vec<f64>, style: Style) -> Series {
        Series::Bars { label: label.to_string(), values, style }
    }
    /// Whether the series has anything to draw (legends list only those).
    pub fn has_data(&self) -> bool {
        match self {
            Series::Line { points, .. } => {
                points.iter().filter(|(x, y)| x.is_finite() && y.is_finite()).nth(1).is_some()
            }
            Series::Points { points, .. } => points.iter().any(|(x, y)| x.is_finite() && y.is_finite()),
            Series::Bars { values, .. } => values.iter().any(|v| v.is_finite()),
        }
    }
    fn label(&self) -> &str {
        match self {
            Series::Line { label, .. } | Series::Points { label, .. } | Series::Bars { label, .. } => label,
        }
    }
    fn style(&self) -> &Style {
        match self {
            Series::Line { style, .. } | Series::Points { style, .. } | Series::Bars { style, .. } => style,
        }
    }
}

/// A horizontal reference line across a panel (a threshold, a well radius).
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    pub y: f64,
    pub label: String,
    pub style: Style,
}

/// Where a panel's legend sits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LegendAt {
    #[default]
    TopRight,
    TopLeft,
    BottomRight,
    BottomLeft,
    /// No legend.
    None,
}

/// One set of axes.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub references: Vec<Reference>,
    /// Category names of a bar panel (the x axis then shows these instead of numbers).
    pub categories: Option<Vec<String>>,
    /// Values the x axis must include (e.g. 0).
    pub x_include: Vec<f64>,
    /// Values the y axis must include.
    pub y_include: Vec<f64>,
    /// Equal data units per pixel on both axes (paths in a plane).
    pub equal_aspect: bool,
    pub legend: LegendAt,
}

impl Panel {
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Panel {
        Panel { title: title.into(), x_label: x_label.into(), y_label: y_label.into(), ..Panel::default() }
    }
}

/// A titled grid of panels.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    pub cols: usize,
    /// Size of one panel (px).
    pub panel_width: f64,
    pub panel_height: f64,
    pub panels: Vec<Panel>,
}

const TITLE_H: f64 = 34.0;
const LEFT: f64 = 66.0;
const RIGHT: f64 = 18.0;
const TOP: f64 = 30.0;
const BOTTOM: f64 = 48.0;
const FONT: f64 = 12.0;

impl Figure {
    /// An empty figure with `cols` panels per row.
    pub fn new(title: &str, cols: usize) -> Figure {
        Figure { title: title.into(), cols: cols.max(1), panel_width: 480.0, panel_height: 280.0, panels: vec![] }
    }

    /// Add a panel.
    pub fn panel(mut self, p: Panel) -> Figure {
        self.panels.push(p);
        self
    }

    /// Another panel size.
    pub fn panel_size(mut self, w: f64, h: f64) -> Figure {
        self.panel_width = w;
        self.panel_height = h;
        self
    }

    /// Draw the figure.
    pub fn render(&self) -> Svg {
        let rows = self.panels.len().div_ceil(self.cols).max(1);
        let cols = self.cols.min(self.panels.len().max(1));
        let w = cols as f64 * self.panel_width;
        let h = TITLE_H + rows as f64 * self.panel_height;
        let mut c = Canvas::new(w, h);
        c.text(w / 2.0, 22.0, &self.title, 16.0, Anchor::Middle, 0.0, r##"font-weight="bold" fill="#222""##);
        for (k, p) in self.panels.iter().enumerate() {
            let x0 = (k % self.cols) as f64 * self.panel_width;
            let y0 = TITLE_H + (k / self.cols) as f64 * self.panel_height;
            draw_panel(&mut c, p, k, x0, y0, self.panel_width, self.panel_height);
        }
        c.finish(&self.title)
    }
}

/// Fewer points, the same picture: a polyline whose x never decreases (a time series)
/// keeps, per pixel column, its lowest and highest point in their order; any other drops
/// points within a third of a pixel of the last one kept. The ends always stay.
pub fn thin(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    if pts.len() < 3 {
        return pts.to_vec();
    }
    let mut out = Vec::with_capacity(pts.len().min(4096));
    out.push(pts[0]);
    if pts.windows(2).all(|w| w[1].0 >= w[0].0) {
        let mut i = 1;
        while i < pts.len() - 1 {
            let c = pts[i].0.floor();
            let (mut lo, mut hi, mut j) = (i, i, i);
            while j + 1 < pts.len() - 1 && pts[j + 1].0.floor() == c {
                j += 1;
                if pts[j].1 < pts[lo].1 {
                    lo = j;
                }
                if pts[j].1 > pts[hi].1 {
                    hi = j;
                }
            }
            out.push(pts[lo.min(hi)]);
            if lo != hi {
                out.push(pts[lo.max(hi)]);
            }
            i = j + 1;
        }
    } else {
        for p in &pts[1..pts.len() - 1] {
            let q = out[out.len() - 1];
            if (p.0 - q.0).hypot(p.1 - q.1) >= 0.33 {
                out.push(*p);
            }
        }
    }
    out.push(pts[pts.len() - 1]);
    out
}

fn data_ranges(p: &Panel) -> (Range, Range) {
    let mut xr = Range::EMPTY;
    let mut yr = Range::EMPTY;
    for s in &p.series {
        match s {
            Series::Line { points, .. } => {
                for &(x, y) in points {
                    if x.is_finite() && y.is_finite() {
                        xr.add(x);
                        yr.add(y);
                    }
                }
            }
            Series::Points { points, y_err, .. } => {
                for (i, &(x, y)) in points.iter().enumerate() {
                    if !(x.is_finite() && y.is_finite()) {
                        continue;
                    }
                    xr.add(x);
                    let e =
                        y_err.as_ref().and_then(|e| e.get(i)).copied().filter(|e| e.is_finite()).unwrap_or(0.0).abs();
                    yr.add(y - e);
                    yr.add(y + e);
                }
            }
            Series::Bars { values, .. } => {
                for &v in values {
                    yr.add(v);
                }
                yr.add(0.0);
            }
        }
    }
    // A little air above and below the data, so markers at the extremes are not cut
    // by the frame (references and included values are exact).
    if !yr.is_empty() && yr.hi > yr.lo {
        let pad = (yr.hi - yr.lo) * 0.03;
        // Never across zero: data that start at 0 keep an axis that starts at 0.
        let lo = if yr.lo >= 0.0 { (yr.lo - pad).max(0.0) } else { yr.lo - pad };
        let hi = if yr.hi <= 0.0 { (yr.hi + pad).min(0.0) } else { yr.hi + pad };
        yr = Range { lo, hi };
    }
    for r in &p.references {
        yr.add(r.y);
    }
    for &v in &p.x_include {
        xr.add(v);
    }
    for &v in &p.y_include {
        yr.add(v);
    }
    (xr, yr)
}

/// Widen one range so that both axes have the same data units per pixel.
fn equalise(xr: &mut Range, yr: &mut Range, pw: f64, ph: f64) {
    if xr.is_empty() || yr.is_empty() {
        return;
    }
    let ux = (xr.hi - xr.lo).max(1e-9) / pw;
    let uy = (yr.hi - yr.lo).max(1e-9) / ph;
    if ux > uy {
        let half = ux * ph / 2.0;
        let m = (yr.lo + yr.hi) / 2.0;
        *yr = Range { lo: m - half, hi: m + half };
    } else {
        let half = uy * pw / 2.0;
        let m = (xr.lo + xr.hi) / 2.0;
        *xr = Range { lo: m - half, hi: m + half };
    }
}

fn draw_panel(c: &mut Canvas, p: &Panel, k: usize, x0: f64, y0: f64, w: f64, h: f64) {
    let categorical = p.categories.as_ref().filter(|c| !c.is_empty());
    let longest = categorical.map(|c| c.iter().map(|s| s.chars().count()).max().unwrap_or(0)).unwrap_or(0);
    let bottom = if categorical.is_some() { BOTTOM - 14.0 + (longest as f64 * 5.6).min(h * 0.45) } else { BOTTOM };
    let (l, r, t, b) = (x0 + LEFT, x0 + w - RIGHT, y0 + TOP, y0 + h - bottom);
    let (pw, ph) = ((r - l).max(10.0), (b - t).max(10.0));

    c.text(x0 + w / 2.0, y0 + 18.0, &p.title, 13.0, Anchor::Middle, 0.0, r##"fill="#222""##);

    let (mut xr, mut yr) = data_ranges(p);
    if p.equal_aspect {
        equalise(&mut xr, &mut yr, pw, ph);
    }
    let yt = ticks(yr, ((ph / 45.0) as usize).clamp(3, 8));
    let n_cat = categorical.map(|c| c.len()).unwrap_or(0);
    let xt = if categorical.is_some() {
        Ticks { values: vec![-0.5, n_cat as f64 - 0.5], step: 1.0 }
    } else {
        ticks(xr, ((pw / 70.0) as usize).clamp(3, 10))
    };
    let sx = Scale { d0: xt.lo(), d1: xt.hi(), p0: l, p1: r };
    let sy = Scale { d0: yt.lo(), d1: yt.hi(), p0: b, p1: t };

    // Frame and grid.
    c.rect(l, t, pw, ph, r##"fill="#fbfbfb" stroke="#999" stroke-width="1""##);
    for &v in &yt.values {
        let y = sy.map(v);
        c.line(l, y, r, y, r##"stroke="#e4e4e4" stroke-width="1""##);
        c.line(l - 4.0, y, l, y, r##"stroke="#666" stroke-width="1""##);
        c.text(l - 7.0, y + 4.0, &yt.label(v), FONT - 1.0, Anchor::End, 0.0, r##"fill="#333""##);
    }
    if let Some(cats) = categorical {
        for (i, name) in cats.iter().enumerate() {
            let x = sx.map(i as f64);
            c.line(x, b, x, b + 4.0, r##"stroke="#666" stroke-width="1""##);
            c.text(x + 3.0, b + 8.0, name, FONT - 3.0, Anchor::End, -60.0, r##"fill="#333""##);
        }
    } else {
        for &v in &xt.values {
            let x = sx.map(v);
            c.line(x, t, x, b, r##"stroke="#eeeeee" stroke-width="1""##);
            c.line(x, b, x, b + 4.0, r##"stroke="#666" stroke-width="1""##);
            c.text(x, b + 16.0, &xt.label(v), FONT - 1.0, Anchor::Middle, 0.0, r##"fill="#333""##);
        }
    }
    if yt.lo() < 0.0 && yt.hi() > 0.0 {
        let y = sy.map(0.0);
        c.line(l, y, r, y, r##"stroke="#aaa" stroke-width="1""##);
    }
    c.text(x0 + w / 2.0, y0 + h - 8.0, &p.x_label, FONT, Anchor::Middle, 0.0, r##"fill="#222""##);
    c.text(x0 + 16.0, t + ph / 2.0, &p.y_label, FONT, Anchor::Middle, -90.0, r##"fill="#222""##);

    // Data, clipped to the plot area.
    c.clip_group(&format!("clip{k}"), l, t, pw, ph);
    for rf in &p.references {
        let y = sy.map(rf.y);
        c.line(l, y, r, y, &rf.style.stroke());
        if !rf.label.is_empty() {
            c.text(
                l + 4.0,
                y - 3.0,
                &rf.label,
                FONT - 3.0,
                Anchor::Start,
                0.0,
                &format!(r#"fill="{}""#, escape(&rf.style.color)),
            );
        }
    }
    let bar_series: Vec<usize> =
        p.series.iter().enumerate().filter(|(_, s)| matches!(s, Series::Bars { .. })).map(|(i, _)| i).collect();
    for (si, s) in p.series.iter().enumerate() {
        match s {
            Series::Line { points, style, .. } => {
                let mut run: Vec<(f64, f64)> = Vec::new();
                for &(x, y) in points {
                    if x.is_finite() && y.is_finite() {
                        run.push((sx.map(x), sy.map(y)));
                    } else {
                        c.polyline(&thin(&run), &style.stroke());
                        run.clear();
                    }
                }
                c.polyline(&thin(&run), &style.stroke());
            }
            Series::Points { points, y_err, style, .. } => {
                for (i, &(x, y)) in points.iter().enumerate() {
                    if !(x.is_finite() && y.is_finite()) {
                        continue;
                    }
                    let (px_, py_) = (sx.map(x), sy.map(y));
                    if let Some(e) =
                        y_err.as_ref().and_then(|e| e.get(i)).copied().filter(|e| e.is_finite() && *e != 0.0)
                    {
                        let (ya, yb) = (sy.map(y - e.abs()), sy.map(y + e.abs()));
                        let st = format!(r#"stroke="{}" stroke-width="1.2""#, escape(&style.color));
                        c.line(px_, ya, px_, yb, &st);
                        c.line(px_ - 4.0, ya, px_ + 4.0, ya, &st);
                        c.line(px_ - 4.0, yb, px_ + 4.0, yb, &st);
                    }
                    c.circle(
                        px_,
                        py_,
                        style.marker,
                        &format!(r#"fill="{}" stroke="white" stroke-width="0.6""#, escape(&style.color)),
                    );
                }
            }
            Series::Bars { values, style, .. } => {
                let slot = bar_series.iter().position(|&i| i == si).unwrap_or(0);
                let group = bar_series.len().max(1) as f64;
                let cell = (sx.map(1.0) - sx.map(0.0)).abs();
                let bw = cell * 0.8 / group;
                let zero = sy.map(0.0);
                for (i, &v) in values.iter().enumerate() {
                    if !v.is_finite() || i >= n_cat.max(values.len()) {
                        continue;
                    }
                    let xc = sx.map(i as f64) - cell * 0.4 + bw * slot as f64;
                    let y = sy.map(v);
                    c.rect(xc, y.min(zero), bw, (y - zero).abs(), &format!(r#"fill="{}""#, escape(&style.color)));
                }
            }
        }
    }
    c.end_group();

    // Legend.
    let entries: Vec<&Series> = p.series.iter().filter(|s| !s.label().is_empty() && s.has_data()).collect();
    if entries.is_empty() || p.legend == LegendAt::None {
        return;
    }
    let lw = entries.iter().map(|s| s.label().chars().count()).max().unwrap_or(0) as f64 * 6.3 + 36.0;
    let lh = entries.len() as f64 * 15.0 + 6.0;
    let (lx, ly) = match p.legend {
        LegendAt::TopLeft => (l + 6.0, t + 6.0),
        LegendAt::BottomRight => (r - lw - 6.0, b - lh - 6.0),
        LegendAt::BottomLeft => (l + 6.0, b - lh - 6.0),
        _ => (r - lw - 6.0, t + 6.0),
    };
    c.rect(lx, ly, lw, lh, r##"fill="white" fill-opacity="0.85" stroke="#bbb" stroke-width="0.8""##);
    for (i, s) in entries.iter().enumerate() {
        let y = ly + 13.0 + i as f64 * 15.0;
        let st = s.style();
        match s {
            Series::Line { .. } => c.line(lx + 6.0, y - 4.0, lx + 26.0, y - 4.0, &st.stroke()),
            Series::Points { .. } => {
                c.circle(lx + 16.0, y - 4.0, st.marker, &format!(r#"fill="{}""#, escape(&st.color)))
            }
            Series::Bars { .. } => c.rect(lx + 8.0, y - 9.0, 16.0, 9.0, &format!(r#"fill="{}""#, escape(&st.color))),
        }
        c.text(lx + 31.0, y, s.label(), FONT - 1.0, Anchor::Start, 0.0, r##"fill="#222""##);
    }
}
