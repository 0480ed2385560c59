//! PNG plots of vibrobed results: field maps of the r-z plane, vertical profiles, the start-up
//! of the roll, parameter sweeps and work-precision diagrams.
//!
//! The module is self-contained: it takes plain data (slices and `ndarray` arrays) and writes
//! PNG files; it knows nothing of HDF5 or of the solver.
//!
//! Text is rendered with `ab_glyph` from the DejaVu Sans font embedded in the binary
//! (`assets/DejaVuSans.ttf`, licence in `assets/DejaVuSans-LICENSE.txt`), so plotting needs
//! neither fontconfig nor freetype nor any system font.
//!
//! Every PNG is drawn to a temporary file in the target's directory and renamed into place,
//! so a crash never leaves a half-written file under the final name.
//!
//! Conventions: lengths are in particle diameters (r* = r / d, z* = z / d), time in
//! sqrt(d / g), temperature in g d, as in the rest of the crate.

pub mod figures;

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

use ndarray::Array2;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{BoldPoints, DefaultFormatting, KeyPointHint, Ranged};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, register_font};

/// Speeds at or below this (in sqrt(g d)) everywhere count as a quiescent bed: a field map then
/// draws no arrows and says "no flow".
pub const NO_FLOW_SPEED: f64 = 1e-8;

/// Arrows are drawn only where the speed is at least this fraction of the largest speed.
pub const ARROW_CUTOFF: f64 = 1e-3;

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The data cannot be plotted (empty, all NaN, mismatched lengths, ...).
    #[error("cannot plot {}: {what}", .path.display())]
    Input { path: PathBuf, what: String },
    /// plotters failed while drawing or encoding the PNG.
    #[error("drawing {} failed: {message}", .path.display())]
    Draw { path: PathBuf, message: String },
    /// The finished PNG could not be moved into place.
    #[error("cannot write {}: {source}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// A map of one field over the r-z plane (like Figs 9-10 of the paper): r* horizontal,
/// z* vertical, in the physical aspect of the box.
pub struct FieldMap<'a> {
    pub title: String,
    /// Cell-centre coordinates, r* (len nr) and z* (len nz).
    pub r: &'a [f64],
    pub z: &'a [f64],
    /// Extent of the box: r in [0, radius], z in [0, height].
    pub radius: f64,
    pub height: f64,
    /// Colour field at cell centres, indexed `[j, i]` = (z index, r index), shape nz x nr.
    pub colour: &'a Array2<f64>,
    /// Name of the colour field, e.g. "packing fraction η".
    pub colour_label: String,
    /// Logarithmic colour scale (e.g. for a Knudsen number); non-positive cells are grey.
    pub log_colour: bool,
    /// Optional velocity (u_r, u_z) at cell centres, same shape as `colour`, drawn as arrows
    /// scaled so that the largest is about 0.9 of a cell.
    pub velocity: Option<(&'a Array2<f64>, &'a Array2<f64>)>,
    /// Optional eye of the roll (r*, z*), marked and labelled. A non-finite eye is not drawn.
    pub eye: Option<(f64, f64)>,
}

/// Vertical profiles: eta against z* and T* against z*, one line per curve.
pub struct Profiles<'a> {
    pub title: String,
    /// Heights z* shared by all curves.
    pub z: &'a [f64],
    pub curves: Vec<Profile<'a>>,
}

/// One profile, e.g. at one radius.
pub struct Profile<'a> {
    /// Legend entry, e.g. "r* = 0.5".
    pub label: String,
    /// Packing fraction at each z (NaN: gap).
    pub eta: &'a [f64],
    /// Temperature T* at each z (NaN or non-positive on a log axis: gap).
    pub temperature: &'a [f64],
}

/// The start-up of the roll: Omega*(t), the eye's path, and optional extra series.
pub struct Startup<'a> {
    pub title: String,
    pub time: &'a [f64],
    /// Omega* at each time; NaN means "no roll yet".
    pub omega: &'a [f64],
    pub eye_r: &'a [f64],
    pub eye_z: &'a [f64],
    /// Extent of the box, for the eye's path.
    pub radius: f64,
    pub height: f64,
    /// Drawn as a vertical dashed line.
    pub formation_time: Option<f64>,
    /// 90 % of it is drawn as a horizontal dashed line.
    pub steady_omega: Option<f64>,
    /// Extra series against time, e.g. ("η_wall - η_axis at z* = 1", values); a third panel.
    pub extra: Vec<(String, &'a [f64])>,
}

/// A parameter sweep: Omega* and the eye against the parameter (like Figs 13, 15).
pub struct SweepPlot<'a> {
    pub title: String,
    /// Name of the parameter, with units, for the x axis.
    pub parameter: String,
    pub x: &'a [f64],
    pub omega: &'a [f64],
    pub eye_r: &'a [f64],
    pub eye_z: &'a [f64],
    /// Non-converged points are drawn hollow and grey.
    pub converged: &'a [bool],
}

/// A work-precision diagram: relative error against wall time, log-log.
pub struct WorkPrecision<'a> {
    pub title: String,
    pub series: Vec<WorkSeries<'a>>,
    /// Optional tolerance (relative, e.g. 0.01), drawn as a dashed line labelled "1%".
    pub tolerance: Option<f64>,
}

/// One quantity of a work-precision diagram (eye r*, eye z*, Omega*, ...).
pub struct WorkSeries<'a> {
    pub label: String,
    pub wall_seconds: &'a [f64],
    /// Relative error; non-positive and NaN points are skipped.
    pub error: &'a [f64],
    /// Label of each point, e.g. its grid "24x48"; empty for no labels.
    pub point_labels: Vec<String>,
}

// ---------------------------------------------------------------------------------------------
// Fonts, sizes, colours
// ---------------------------------------------------------------------------------------------

const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

const TITLE_SIZE: f64 = 28.0;
const DESC_SIZE: f64 = 22.0;
const LABEL_SIZE: f64 = 18.0;
const LEGEND_SIZE: f64 = 18.0;
const TIME_DESC: &str = "time t* = t √(g / d)";

/// Registers the embedded font as "sans-serif", once per process.
fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    if *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()) {
        Ok(())
    } else {
        Err("the embedded font assets/DejaVuSans.ttf could not be parsed".into())
    }
}

fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font())
}

/// Distinct line colours (Tableau 10).
const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

fn palette(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

const MISSING: RGBColor = RGBColor(200, 200, 200);
const NOT_CONVERGED: RGBColor = RGBColor(150, 150, 150);

/// The colour map of field maps, `f` in [0, 1].
fn viridis(f: f64) -> RGBColor {
    ViridisRGB::get_color(f.clamp(0.0, 1.0))
}

// ---------------------------------------------------------------------------------------------
// Axes: one coordinate type for linear and logarithmic axes, with our own ticks
// ---------------------------------------------------------------------------------------------

/// A linear or logarithmic axis over `lo..hi` (`lo > 0` if logarithmic).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Axis {
    lo: f64,
    hi: f64,
    log: bool,
}

impl Axis {
    fn lin(lo: f64, hi: f64) -> Self {
        Axis { lo, hi, log: false }
    }

    /// Position of `v` along the axis, 0 at `lo`, 1 at `hi`.
    fn frac(&self, v: f64) -> f64 {
        if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }

    /// The value at fraction `f` of the axis.
    fn at(&self, f: f64) -> f64 {
        if self.log {
            (self.lo.ln() + f * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + f * (self.hi - self.lo)
        }
    }

    fn contains(&self, v: f64) -> bool {
        v.is_finite() && v >= self.lo && v <= self.hi && (!self.log || v > 0.0)
    }

    /// An axis that covers the finite values (positive ones if `log`) with a small margin,
    /// including 0 if `zero` (linear only). `None` if there is no such value.
    fn fit(values: impl IntoIterator<Item = f64>, log: bool, zero: bool) -> Option<Self> {
        let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
        for v in values {
            if v.is_finite() && (!log || v > 0.0) {
                min = min.min(v);
                max = max.max(v);
            }
        }
        if min > max {
            return None;
        }
        if log {
            let (a, b) = (min.log10(), max.log10());
            let pad = if b - a < 1e-9 { 0.15 } else { 0.04 * (b - a) };
            return Some(Axis {
                lo: 10f64.powf(a - pad),
                hi: 10f64.powf(b + pad),
                log: true,
            });
        }
        if zero {
            min = min.min(0.0);
            max = max.max(0.0);
        }
        let span = max - min;
        if span <= 1e-12 * max.abs().max(min.abs()) || span == 0.0 {
            let half = if max == 0.0 { 1.0 } else { 0.1 * max.abs() };
            return Some(Axis::lin(min - half, max + half));
        }
        let pad = 0.04 * span;
        let lo = if zero && min == 0.0 { 0.0 } else { min - pad };
        let hi = if zero && max == 0.0 { 0.0 } else { max + pad };
        Some(Axis::lin(lo, hi))
    }
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let f = self.frac(*value);
        (f64::from(limit.0) + f64::from(limit.1 - limit.0) * f).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        let major = hint.bold_points().max(2);
        let light = hint.weight().allow_light_points();
        if self.log {
            log_ticks(self.lo, self.hi, major, light)
        } else {
            linear_ticks(self.lo, self.hi, major, light)
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

/// The largest over the smallest of the positive finite values (1 if there are none).
fn positive_ratio(values: impl IntoIterator<Item = f64>) -> f64 {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if hi >= lo { hi / lo } else { 1.0 }
}

/// A 1-2-5 step giving at most about `n` intervals over `span`.
fn nice_step(span: f64, n: usize) -> f64 {
    let raw = span / n as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let r = raw / mag;
    let m = if r <= 1.0 {
        1.0
    } else if r <= 2.0 {
        2.0
    } else if r <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

fn multiples(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let eps = 1e-9 * step;
    let k0 = ((lo - eps) / step).ceil() as i64;
    let k1 = ((hi + eps) / step).floor() as i64;
    (k0..=k1).map(|k| k as f64 * step).collect()
}

/// Ticks of a linear axis: 1-2-5 steps, at most about `major` of them; with `light`, the
/// minor ticks too (a fifth or a quarter of a step).
fn linear_ticks(lo: f64, hi: f64, major: usize, light: bool) -> Vec<f64> {
    if lo.is_nan() || hi.is_nan() || hi <= lo {
        return vec![];
    }
    let step = nice_step(hi - lo, major);
    if !light {
        return multiples(lo, hi, step);
    }
    let mantissa = step / 10f64.powf(step.log10().floor());
    let sub = if (mantissa - 2.0).abs() < 1e-6 {
        4.0
    } else {
        5.0
    };
    multiples(lo, hi, step / sub)
}

/// Ticks of a logarithmic axis: decades if at least two fall in the range, otherwise
/// 1-2-5 or 1..9 multiples of decades, otherwise linear ticks.
fn log_ticks(lo: f64, hi: f64, major: usize, light: bool) -> Vec<f64> {
    if lo.is_nan() || hi.is_nan() || hi <= lo || lo <= 0.0 {
        return vec![];
    }
    let inside = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let with_mantissas = |ms: &[f64]| -> Vec<f64> {
        (d0..=d1)
            .flat_map(|d| ms.iter().map(move |m| m * 10f64.powi(d)))
            .filter(|v| inside(*v))
            .collect()
    };
    let decades = with_mantissas(&[1.0]);
    let all: Vec<f64> = with_mantissas(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
    let one_two_five = with_mantissas(&[1.0, 2.0, 5.0]);
    if decades.len() >= 3 || (decades.len() == 2 && one_two_five.len() > major) {
        if light {
            return if decades.len() <= 8 { all } else { decades };
        }
        let stride = decades.len().div_ceil(major);
        return decades.into_iter().step_by(stride).collect();
    }
    if one_two_five.len() >= 3 && one_two_five.len() <= major + 1 {
        return if light { all } else { one_two_five };
    }
    if all.len() >= 3 {
        return all;
    }
    linear_ticks(lo, hi, major, light)
}

/// A compact tick label: no trailing zeros, exponent notation for very small or large values.
fn fmt_tick(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return if v.is_nan() { "NaN".into() } else { "0".into() };
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let e = a.log10().floor() as i32;
        let m = v / 10f64.powi(e);
        let m = trim_zeros(format!("{m:.2}"));
        return if m == "1" {
            format!("1e{e}")
        } else if m == "-1" {
            format!("-1e{e}")
        } else {
            format!("{m}e{e}")
        };
    }
    let decimals = (5 - a.log10().floor() as i32).clamp(0, 8) as usize;
    trim_zeros(format!("{v:.decimals$}"))
}

fn trim_zeros(s: String) -> String {
    if s.contains('.') {
        let t = s.trim_end_matches('0').trim_end_matches('.');
        if t == "-0" { "0".into() } else { t.into() }
    } else {
        s
    }
}

/// A number for a label, to 3 significant digits.
fn fmt_num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.2e}");
    }
    let decimals = (2 - a.log10().floor() as i32).clamp(0, 6) as usize;
    format!("{v:.decimals$}")
}

#[allow(clippy::ptr_arg)]
fn tick_label(v: &f64) -> String {
    fmt_tick(*v)
}

/// Splits a polyline at missing points (None) into runs of present ones.
fn segments<T>(points: impl IntoIterator<Item = Option<T>>) -> Vec<Vec<T>> {
    let mut out = vec![];
    let mut run = vec![];
    for p in points {
        match p {
            Some(p) => run.push(p),
            None => {
                if !run.is_empty() {
                    out.push(std::mem::take(&mut run));
                }
            }
        }
    }
    if !run.is_empty() {
        out.push(run);
    }
    out
}

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type Chart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<Axis, Axis>>;
type DrawResult<T = ()> = Result<T, Box<dyn std::error::Error>>;

fn input_error(path: &Path, what: impl Into<String>) -> PlotError {
    PlotError::Input {
        path: path.to_path_buf(),
        what: what.into(),
    }
}

/// The temporary file a PNG is drawn to: in the same directory (so the rename is atomic),
/// hidden, unique to this process and call, and ending in `.png` (plotters picks the format
/// from the extension).
fn temp_path(path: &Path) -> PathBuf {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "plot".into());
    let call = CALLS.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{stem}.{}-{call}.tmp.png", std::process::id()))
}

/// Draws a `size` PNG with `draw` to a temporary file and renames it to `path`.
fn render<T>(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> DrawResult<T>,
) -> Result<T, PlotError> {
    let is_png = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(input_error(path, "the file name must end in .png"));
    }
    ensure_font().map_err(|message| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    })?;
    let tmp = temp_path(path);
    let drawn = (|| -> DrawResult<T> {
        let root = BitMapBackend::new(&tmp, size).into_drawing_area();
        root.fill(&WHITE)?;
        let out = draw(&root)?;
        root.present()?;
        Ok(out)
    })();
    match drawn {
        Ok(out) => std::fs::rename(&tmp, path).map(|()| out).map_err(|source| {
            let _ = std::fs::remove_file(&tmp);
            PlotError::Io {
                path: path.to_path_buf(),
                source,
            }
        }),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(PlotError::Draw {
                path: path.to_path_buf(),
                message: e.to_string(),
            })
        }
    }
}

/// Draws `text` centred at the top of `area`, shrinking the font until it fits.
fn draw_title(area: &Area, text: &str, top: i32) -> DrawResult {
    if text.is_empty() {
        return Ok(());
    }
    let (w, _) = area.dim_in_pixel();
    let mut size = TITLE_SIZE;
    loop {
        let style = font(size).pos(Pos::new(HPos::Center, VPos::Top));
        let (tw, _) = area.estimate_text_size(text, &style)?;
        if tw + 20 <= w || size <= 14.0 {
            area.draw_text(text, &style, (w as i32 / 2, top))?;
            return Ok(());
        }
        size -= 1.0;
    }
}

/// Axis lines, grid, tick labels and axis names in the module's style.
fn draw_mesh(chart: &mut Chart, x_desc: &str, y_desc: &str) -> DrawResult {
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(font(LABEL_SIZE))
        .axis_desc_style(font(DESC_SIZE))
        .x_label_formatter(&tick_label)
        .y_label_formatter(&tick_label)
        .x_labels(7)
        .y_labels(8)
        .bold_line_style(BLACK.mix(0.12))
        .light_line_style(BLACK.mix(0.04))
        .axis_style(BLACK.stroke_width(1))
        .draw()?;
    Ok(())
}

fn draw_legend<'a, 'b: 'a>(chart: &mut Chart<'a, 'b>, position: SeriesLabelPosition) -> DrawResult {
    chart
        .configure_series_labels()
        .position(position)
        .margin(12)
        .label_font(font(LEGEND_SIZE))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()?;
    Ok(())
}

/// Where the data lie in a chart, to put the legend in the emptiest corner.
struct Occupancy {
    x: Axis,
    y: Axis,
    /// Positions as fractions of the axes.
    pts: Vec<(f64, f64)>,
}

impl Occupancy {
    fn new(x: Axis, y: Axis) -> Self {
        Occupancy { x, y, pts: vec![] }
    }

    fn add_point(&mut self, p: (f64, f64)) {
        self.pts.push((self.x.frac(p.0), self.y.frac(p.1)));
    }

    /// A polyline, sampled densely enough that long straight segments count too.
    fn add_polyline(&mut self, pts: &[(f64, f64)]) {
        if let Some(first) = pts.first() {
            self.add_point(*first);
        }
        for w in pts.windows(2) {
            let (a, b) = (
                (self.x.frac(w[0].0), self.y.frac(w[0].1)),
                (self.x.frac(w[1].0), self.y.frac(w[1].1)),
            );
            let steps = ((b.0 - a.0).hypot(b.1 - a.1) / 0.02)
                .ceil()
                .clamp(1.0, 100.0) as usize;
            for k in 1..=steps {
                let f = k as f64 / steps as f64;
                self.pts
                    .push((a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1)));
            }
        }
    }

    /// The corner with the fewest data under a legend of `entries` lines (upper right on ties).
    fn corner(&self, entries: usize) -> SeriesLabelPosition {
        let w = 0.42;
        let h = (0.075 * entries as f64 + 0.06).min(0.7);
        let corners = [
            (SeriesLabelPosition::UpperRight, true, true),
            (SeriesLabelPosition::UpperLeft, false, true),
            (SeriesLabelPosition::LowerRight, true, false),
            (SeriesLabelPosition::LowerLeft, false, false),
        ];
        let count = |right: bool, upper: bool| {
            self.pts
                .iter()
                .filter(|(x, y)| {
                    (if right { *x > 1.0 - w } else { *x < w })
                        && (if upper { *y > 1.0 - h } else { *y < h })
                })
                .count()
        };
        let mut best = (SeriesLabelPosition::UpperRight, usize::MAX);
        for (pos, right, upper) in corners {
            let c = count(right, upper);
            if c < best.1 {
                best = (pos, c);
            }
        }
        best.0
    }
}

fn line_style(c: RGBColor) -> ShapeStyle {
    c.stroke_width(2)
}

/// A chart on `area` with the module's margins and label areas.
fn chart_on<'a, 'b>(
    area: &'a Area<'b>,
    x: Axis,
    y: Axis,
    caption: Option<&str>,
) -> DrawResult<Chart<'a, 'b>> {
    let mut builder = ChartBuilder::on(area);
    builder
        .margin_top(12)
        .margin_right(24)
        .margin_left(8)
        .margin_bottom(8)
        .x_label_area_size(62)
        .y_label_area_size(88);
    if let Some(caption) = caption {
        builder.caption(caption, font(DESC_SIZE));
    }
    Ok(builder.build_cartesian_2d(x, y)?)
}

/// A line with a legend entry, split at missing points.
fn draw_line(
    chart: &mut Chart,
    occupied: &mut Occupancy,
    points: impl IntoIterator<Item = Option<(f64, f64)>>,
    style: ShapeStyle,
    label: Option<&str>,
) -> DrawResult {
    let segs = segments(points);
    for seg in &segs {
        occupied.add_polyline(seg);
    }
    let annotated = chart.draw_series(segs.into_iter().map(|s| PathElement::new(s, style)))?;
    if let Some(label) = label {
        annotated
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
    }
    Ok(())
}

fn dashed_line(
    chart: &mut Chart,
    from: (f64, f64),
    to: (f64, f64),
    style: ShapeStyle,
    label: &str,
) -> DrawResult {
    chart
        .draw_series(DashedLineSeries::new(vec![from, to], 9, 6, style))?
        .label(label)
        .legend(move |(x, y)| DashedPathElement::new(vec![(x, y), (x + 24, y)], 6, 4, style));
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Field map
// ---------------------------------------------------------------------------------------------

/// Where a field map's parts lie, in pixels (for tests).
#[derive(Clone, Debug)]
#[cfg_attr(not(test), allow(dead_code))]
struct FieldLayout {
    size: (u32, u32),
    /// Plot area: x range and y range.
    plot: (Range<i32>, Range<i32>),
    /// Colour bar: x range and y range.
    bar: (Range<i32>, Range<i32>),
    title: String,
    arrows: usize,
    colour_axis: Axis,
}

const FM_WIDTH: u32 = 800;
const FM_TITLE: u32 = 62;
const FM_LEFT: u32 = 84;
const FM_BOTTOM: u32 = 66;
const FM_BAR_GAP: u32 = 28;
const FM_BAR_WIDTH: u32 = 28;
const FM_BAR_LABELS: u32 = 104;
const FM_MARGIN: u32 = 12;
const FM_MAX_PLOT_HEIGHT: f64 = 1000.0;
const FM_MIN_PLOT_HEIGHT: f64 = 200.0;

/// Plot width and height in pixels: physical aspect (square cells on a uniform grid), at
/// most `FM_MAX_PLOT_HEIGHT` tall.
fn field_plot_size(radius: f64, height: f64) -> (u32, u32) {
    let max_w =
        f64::from(FM_WIDTH - 2 * FM_MARGIN - FM_LEFT - FM_BAR_GAP - FM_BAR_WIDTH - FM_BAR_LABELS);
    let mut scale = max_w / radius;
    if scale * height > FM_MAX_PLOT_HEIGHT {
        scale = FM_MAX_PLOT_HEIGHT / height;
    }
    let w = (scale * radius).round().max(80.0);
    let h = (scale * height)
        .round()
        .clamp(FM_MIN_PLOT_HEIGHT, FM_MAX_PLOT_HEIGHT);
    (w as u32, h as u32)
}

/// Cell faces from cell centres inside [lo, hi]: midpoints, and the box's walls at the ends.
fn cell_faces(c: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let mut e = Vec::with_capacity(c.len() + 1);
    e.push(lo);
    e.extend(c.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    e.push(hi);
    e
}

fn check_box(path: &Path, radius: f64, height: f64) -> Result<(), PlotError> {
    if !(radius.is_finite() && radius > 0.0 && height.is_finite() && height > 0.0) {
        return Err(input_error(
            path,
            format!("the box must have a positive radius and height, not {radius} x {height}"),
        ));
    }
    Ok(())
}

/// Writes a map of `m.colour` over the r-z plane, with optional velocity arrows and eye.
pub fn field_map(path: &Path, m: &FieldMap) -> Result<(), PlotError> {
    draw_field_map(path, m).map(|_| ())
}

fn draw_field_map(path: &Path, m: &FieldMap) -> Result<FieldLayout, PlotError> {
    let (nz, nr) = m.colour.dim();
    if nr == 0 || nz == 0 {
        return Err(input_error(
            path,
            format!("colour field '{}' is empty", m.colour_label),
        ));
    }
    if m.r.len() != nr || m.z.len() != nz {
        return Err(input_error(
            path,
            format!(
                "colour field '{}' is {nz} x {nr} (z x r) but there are {} r and {} z centres",
                m.colour_label,
                m.r.len(),
                m.z.len()
            ),
        ));
    }
    check_box(path, m.radius, m.height)?;
    let inside = |v: &f64, hi: f64| v.is_finite() && *v >= 0.0 && *v <= hi;
    if !m.r.iter().all(|r| inside(r, m.radius)) || !m.z.iter().all(|z| inside(z, m.height)) {
        return Err(input_error(
            path,
            "cell centres must be finite and inside the box",
        ));
    }
    if let Some((ur, uz)) = m.velocity
        && (ur.dim() != (nz, nr) || uz.dim() != (nz, nr))
    {
        return Err(input_error(
            path,
            format!(
                "velocity is {:?} and {:?} but the colour field is {:?}",
                ur.dim(),
                uz.dim(),
                (nz, nr)
            ),
        ));
    }
    let colour_axis =
        Axis::fit(m.colour.iter().copied(), m.log_colour, false).ok_or_else(|| {
            input_error(
                path,
                format!(
                    "colour field '{}' has no {} values",
                    m.colour_label,
                    if m.log_colour {
                        "positive finite"
                    } else {
                        "finite"
                    }
                ),
            )
        })?;
    // Colours span exactly the data (the fit's padding is for line plots).
    let colour_axis = {
        let (lo, hi) = m
            .colour
            .iter()
            .filter(|v| colour_axis.contains(**v))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        if hi > lo {
            Axis {
                lo,
                hi,
                log: m.log_colour,
            }
        } else {
            colour_axis
        }
    };
    let eye = m.eye.filter(|(r, z)| r.is_finite() && z.is_finite());
    if let Some((r, z)) = eye
        && !(inside(&r, m.radius) && inside(&z, m.height))
    {
        return Err(input_error(
            path,
            format!("the eye ({r}, {z}) lies outside the box"),
        ));
    }

    let max_speed = m.velocity.map(|(ur, uz)| {
        ur.iter()
            .zip(uz.iter())
            .map(|(a, b)| a.hypot(*b))
            .filter(|s| s.is_finite())
            .fold(0.0, f64::max)
    });
    let no_flow = max_speed.is_some_and(|s| s <= NO_FLOW_SPEED);
    let title = if no_flow {
        format!("{} (no flow)", m.title)
    } else {
        m.title.clone()
    };

    let (pw, ph) = field_plot_size(m.radius, m.height);
    let note_h = if max_speed.is_some() && !no_flow {
        26
    } else {
        0
    };
    let height = FM_TITLE + ph + FM_BOTTOM + note_h + FM_MARGIN;
    let used = FM_LEFT + pw + FM_BAR_GAP + FM_BAR_WIDTH + FM_BAR_LABELS;
    let x0 = (FM_WIDTH.saturating_sub(used) / 2).max(FM_MARGIN) as i32;
    let size = (FM_WIDTH, height);

    render(path, size, |root| {
        draw_title(root, &title, 14)?;

        // The map.
        let area = root
            .clone()
            .shrink((x0, FM_TITLE as i32), (FM_LEFT + pw, ph + FM_BOTTOM));
        let mut chart = ChartBuilder::on(&area)
            .x_label_area_size(FM_BOTTOM)
            .y_label_area_size(FM_LEFT)
            .build_cartesian_2d(Axis::lin(0.0, m.radius), Axis::lin(0.0, m.height))?;
        let rf = cell_faces(m.r, 0.0, m.radius);
        let zf = cell_faces(m.z, 0.0, m.height);
        let cell_colour = |v: f64| {
            if v.is_finite() && (!m.log_colour || v > 0.0) {
                viridis(colour_axis.frac(v))
            } else {
                MISSING
            }
        };
        chart.draw_series((0..nz).flat_map(|j| {
            let (rf, zf) = (&rf, &zf);
            (0..nr).map(move |i| {
                Rectangle::new(
                    [(rf[i], zf[j]), (rf[i + 1], zf[j + 1])],
                    cell_colour(m.colour[[j, i]]).filled(),
                )
            })
        }))?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("r / d")
            .y_desc("z / d")
            .label_style(font(LABEL_SIZE))
            .axis_desc_style(font(DESC_SIZE))
            .x_label_formatter(&tick_label)
            .y_label_formatter(&tick_label)
            .x_labels(6)
            .y_labels(10)
            .draw()?;
        let (px, py) = chart.plotting_area().get_pixel_range();
        root.draw(&Rectangle::new(
            [(px.start, py.start), (px.end - 1, py.end - 1)],
            BLACK.stroke_width(1),
        ))?;

        // Arrows.
        let mut arrows = 0;
        if let (Some((ur, uz)), Some(vmax)) = (m.velocity, max_speed)
            && !no_flow
        {
            let sx = f64::from(pw) / m.radius;
            let sy = f64::from(ph) / m.height;
            let min_gap = |f: &[f64], s: f64| {
                f.windows(2)
                    .map(|w| (w[1] - w[0]) * s)
                    .fold(f64::INFINITY, f64::min)
            };
            let cell_px = min_gap(&rf, sx).min(min_gap(&zf, sy));
            // At most one arrow per ~18 px, so that fine grids stay readable.
            let stride = ((18.0 / cell_px).ceil() as usize).max(1);
            let pixel_speed = |i: usize, j: usize| (ur[[j, i]] * sx).hypot(uz[[j, i]] * sy);
            let pmax = (0..nz)
                .step_by(stride)
                .flat_map(|j| (0..nr).step_by(stride).map(move |i| (i, j)))
                .map(|(i, j)| pixel_speed(i, j))
                .filter(|p| p.is_finite())
                .fold(0.0, f64::max);
            let longest = 0.9 * cell_px * stride as f64;
            for j in (stride / 2..nz).step_by(stride) {
                for i in (stride / 2..nr).step_by(stride) {
                    let (a, b) = (ur[[j, i]], uz[[j, i]]);
                    let speed = a.hypot(b);
                    if !(speed.is_finite() && speed >= ARROW_CUTOFF * vmax) || pmax <= 0.0 {
                        continue;
                    }
                    let (dx, dy) = (a * sx, -b * sy);
                    let p = dx.hypot(dy);
                    let len = longest * p / pmax;
                    let (ux, uy) = (dx / p, dy / p);
                    let centre = chart.backend_coord(&(m.r[i], m.z[j]));
                    let bg = cell_colour(m.colour[[j, i]]);
                    let lum =
                        0.299 * f64::from(bg.0) + 0.587 * f64::from(bg.1) + 0.114 * f64::from(bg.2);
                    let ink = if lum > 150.0 { BLACK } else { WHITE };
                    draw_arrow(root, centre, (ux, uy), len, ink)?;
                    arrows += 1;
                }
            }
            // The arrows' scale, on a line of its own under the axis name.
            let note = format!("arrows: largest |u| = {} √(g d)", fmt_num(vmax));
            root.draw_text(
                &note,
                &font(LABEL_SIZE).pos(Pos::new(HPos::Center, VPos::Bottom)),
                (
                    (px.start + px.end) / 2,
                    py.end + (FM_BOTTOM + note_h) as i32 - 2,
                ),
            )?;
        }

        // Eye.
        if let Some((r, z)) = eye {
            let (ex, ey) = chart.backend_coord(&(r, z));
            for (colour, width) in [(BLACK, 5), (WHITE, 2)] {
                let style = colour.stroke_width(width);
                root.draw(&Circle::new((ex, ey), 10, style))?;
                root.draw(&PathElement::new(vec![(ex - 15, ey), (ex + 15, ey)], style))?;
                root.draw(&PathElement::new(vec![(ex, ey - 15), (ex, ey + 15)], style))?;
            }
            let text = format!("eye ({}, {})", fmt_num(r), fmt_num(z));
            let style = font(LABEL_SIZE).color(&BLACK);
            let (tw, th) = root.estimate_text_size(&text, &style)?;
            let (tw, th) = (tw as i32, th as i32);
            // Right of the marker, or left of it near the right wall.
            let tx = if ex + 20 + tw + 8 < px.end {
                ex + 20
            } else {
                ex - 20 - tw
            };
            let ty = (ey - 14 - th).max(py.start + 4);
            root.draw(&Rectangle::new(
                [(tx - 4, ty - 3), (tx + tw + 4, ty + th + 5)],
                WHITE.mix(0.85).filled(),
            ))?;
            root.draw_text(&text, &style, (tx, ty))?;
        }

        // Colour bar.
        let bx = px.end + FM_BAR_GAP as i32;
        let bar_area = root.clone().shrink(
            (bx, FM_TITLE as i32),
            (FM_BAR_WIDTH + FM_BAR_LABELS, ph + FM_BOTTOM),
        );
        let mut bar = ChartBuilder::on(&bar_area)
            .margin_bottom(FM_BOTTOM)
            .margin_right(FM_BAR_LABELS)
            .build_cartesian_2d(Axis::lin(0.0, 1.0), colour_axis)?;
        const SLICES: usize = 256;
        bar.draw_series((0..SLICES).map(|k| {
            let f0 = k as f64 / SLICES as f64;
            let f1 = (k + 1) as f64 / SLICES as f64;
            Rectangle::new(
                [(0.0, colour_axis.at(f0)), (1.0, colour_axis.at(f1))],
                viridis(0.5 * (f0 + f1)).filled(),
            )
        }))?;
        let (bxr, byr) = bar.plotting_area().get_pixel_range();
        root.draw(&Rectangle::new(
            [(bxr.start, byr.start), (bxr.end - 1, byr.end - 1)],
            BLACK.stroke_width(1),
        ))?;
        // Ticks and their labels right of the bar, then the field's name, reading upwards.
        let tick_style = font(LABEL_SIZE).pos(Pos::new(HPos::Left, VPos::Center));
        let mut widest = 0;
        for v in colour_axis.key_points(BoldPoints(8)) {
            let (_, y) = bar.backend_coord(&(1.0, v));
            root.draw(&PathElement::new(
                vec![(bxr.end - 1, y), (bxr.end + 5, y)],
                BLACK.stroke_width(1),
            ))?;
            let text = fmt_tick(v);
            widest = widest.max(root.estimate_text_size(&text, &tick_style)?.0 as i32);
            root.draw_text(&text, &tick_style, (bxr.end + 9, y))?;
        }
        let name_style = font(DESC_SIZE)
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Center, VPos::Center));
        let name_size = root.estimate_text_size(&m.colour_label, &font(DESC_SIZE))?;
        let name_x = bxr.end + 9 + widest + 10 + name_size.1 as i32 / 2;
        root.draw_text(
            &m.colour_label,
            &name_style,
            (name_x, (byr.start + byr.end) / 2),
        )?;

        Ok(FieldLayout {
            size,
            plot: (px, py),
            bar: (bxr, byr),
            title: title.clone(),
            arrows,
            colour_axis,
        })
    })
}

/// An arrow of pixel length `len` centred at `centre`, pointing along the unit vector `dir`.
fn draw_arrow(
    root: &Area,
    centre: (i32, i32),
    dir: (f64, f64),
    len: f64,
    ink: RGBColor,
) -> DrawResult {
    let (cx, cy) = (f64::from(centre.0), f64::from(centre.1));
    let (ux, uy) = dir;
    let tail = (cx - 0.5 * len * ux, cy - 0.5 * len * uy);
    let tip = (cx + 0.5 * len * ux, cy + 0.5 * len * uy);
    let head = (0.4 * len).clamp(2.5, 9.0);
    let half_width = 0.45 * head;
    let base = (tip.0 - head * ux, tip.1 - head * uy);
    let pt = |p: (f64, f64)| (p.0.round() as i32, p.1.round() as i32);
    root.draw(&PathElement::new(
        vec![pt(tail), pt(base)],
        ink.stroke_width(if len > 12.0 { 2 } else { 1 }),
    ))?;
    root.draw(&Polygon::new(
        vec![
            pt(tip),
            pt((base.0 - half_width * uy, base.1 + half_width * ux)),
            pt((base.0 + half_width * uy, base.1 - half_width * ux)),
        ],
        ink.filled(),
    ))?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Profiles
// ---------------------------------------------------------------------------------------------

const PROFILES_SIZE: (u32, u32) = (1200, 720);
const PANEL_TOP: u32 = 56;

/// Writes eta against z* and T* against z*, side by side, one line per curve.
pub fn profiles(path: &Path, p: &Profiles) -> Result<(), PlotError> {
    if p.z.is_empty() {
        return Err(input_error(path, "profiles: z is empty"));
    }
    if p.curves.is_empty() {
        return Err(input_error(path, "profiles: there are no curves"));
    }
    let n = p.z.len();
    for c in &p.curves {
        for (name, v) in [("eta", c.eta), ("temperature", c.temperature)] {
            if v.len() != n {
                return Err(input_error(
                    path,
                    format!(
                        "profile '{}': {name} has {} values but z has {n}",
                        c.label,
                        v.len()
                    ),
                ));
            }
        }
    }
    let z_axis = Axis::fit(p.z.iter().copied(), false, true)
        .ok_or_else(|| input_error(path, "profiles: z has no finite values"))?;
    for c in &p.curves {
        for (name, v) in [("eta", c.eta), ("temperature", c.temperature)] {
            let any = v
                .iter()
                .zip(p.z)
                .any(|(a, z)| a.is_finite() && z.is_finite());
            if !any {
                return Err(input_error(
                    path,
                    format!("profile '{}': {name} has no finite values", c.label),
                ));
            }
        }
    }
    let eta_axis = Axis::fit(
        p.curves.iter().flat_map(|c| c.eta.iter().copied()),
        false,
        true,
    )
    .expect("checked above: finite eta");
    let t_lin = Axis::fit(
        p.curves.iter().flat_map(|c| c.temperature.iter().copied()),
        false,
        false,
    )
    .expect("checked above: finite T");
    let t_log = Axis::fit(
        p.curves.iter().flat_map(|c| c.temperature.iter().copied()),
        true,
        false,
    );
    // A log T axis if the positive temperatures span more than a decade.
    let t_ratio = positive_ratio(p.curves.iter().flat_map(|c| c.temperature.iter().copied()));
    let t_axis = match t_log {
        Some(a) if t_ratio > 10.0 => a,
        _ => t_lin,
    };

    render(path, PROFILES_SIZE, |root| {
        draw_title(root, &p.title, 14)?;
        let body = root.clone().shrink(
            (0, PANEL_TOP as i32),
            (PROFILES_SIZE.0, PROFILES_SIZE.1 - PANEL_TOP),
        );
        let (left, right) = body.split_horizontally(PROFILES_SIZE.0 / 2);
        let panels = [
            (&left, eta_axis, "packing fraction η", true),
            (&right, t_axis, "granular temperature T* = T / (g d)", false),
        ];
        for (area, x_axis, x_desc, is_eta) in panels {
            let mut chart = chart_on(area, x_axis, z_axis, None)?;
            draw_mesh(&mut chart, x_desc, "z / d")?;
            let mut occupied = Occupancy::new(x_axis, z_axis);
            for (k, c) in p.curves.iter().enumerate() {
                let values = if is_eta { c.eta } else { c.temperature };
                let pts = values
                    .iter()
                    .zip(p.z)
                    .map(|(v, z)| (x_axis.contains(*v) && z.is_finite()).then_some((*v, *z)));
                let style = line_style(palette(k));
                draw_line(&mut chart, &mut occupied, pts, style, Some(&c.label))?;
            }
            if is_eta {
                let corner = occupied.corner(p.curves.len());
                draw_legend(&mut chart, corner)?;
            }
        }
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------
// Start-up
// ---------------------------------------------------------------------------------------------

const STARTUP_WIDTH: u32 = 1200;
const STARTUP_LEFT: u32 = 740;

fn startup_size(with_extra: bool) -> (u32, u32) {
    (STARTUP_WIDTH, if with_extra { 960 } else { 680 })
}

/// The box's chart within `area`: physical aspect, centred.
fn box_area<'b>(area: &Area<'b>, radius: f64, height: f64, caption_h: u32) -> Area<'b> {
    let (w, h) = area.dim_in_pixel();
    // Label areas and margins of chart_on: 88 + 8 + 24 across, 62 + 12 + 8 down.
    let avail_w = f64::from(w.saturating_sub(88 + 8 + 24 + 10));
    let avail_h = f64::from(h.saturating_sub(62 + 12 + 8 + caption_h + 10));
    let s = (avail_w / radius).min(avail_h / height);
    let pw = (s * radius).round().max(40.0) as u32;
    let ph = (s * height).round().max(40.0) as u32;
    let cw = pw + 88 + 8 + 24;
    let ch = ph + 62 + 12 + 8 + caption_h;
    area.clone().shrink(
        ((w.saturating_sub(cw)) / 2, (h.saturating_sub(ch)) / 2),
        (cw, ch),
    )
}

/// Writes the start-up of the roll: Omega*(t), the eye's path in the box, and the extra series.
pub fn startup(path: &Path, s: &Startup) -> Result<(), PlotError> {
    let n = s.time.len();
    if n == 0 {
        return Err(input_error(path, "startup: time is empty"));
    }
    let mut series = vec![("omega", s.omega), ("eye_r", s.eye_r), ("eye_z", s.eye_z)];
    series.extend(s.extra.iter().map(|(name, v)| (name.as_str(), *v)));
    for (name, v) in &series {
        if v.len() != n {
            return Err(input_error(
                path,
                format!(
                    "startup: series '{name}' has {} values but time has {n}",
                    v.len()
                ),
            ));
        }
    }
    check_box(path, s.radius, s.height)?;
    // Log time if the positive times span more than two decades; t <= 0 is then left out.
    let log_time = positive_ratio(s.time.iter().copied()) > 100.0;
    let t_ok = |t: f64| t.is_finite() && (!log_time || t > 0.0);
    let usable = |v: &[f64]| v.iter().zip(s.time).any(|(v, t)| v.is_finite() && t_ok(*t));
    for (name, v) in &series {
        if !usable(v) {
            return Err(input_error(
                path,
                format!("startup: series '{name}' has no finite values"),
            ));
        }
    }
    let t_axis = Axis::fit(s.time.iter().copied().filter(|t| t_ok(*t)), log_time, false)
        .ok_or_else(|| input_error(path, "startup: time has no usable values"))?;
    let t_axis = if log_time {
        t_axis
    } else {
        // Linear time starts at the first time, without a margin.
        let lo = s
            .time
            .iter()
            .copied()
            .filter(|t| t.is_finite())
            .fold(f64::INFINITY, f64::min);
        Axis { lo, ..t_axis }
    };
    let target = s.steady_omega.filter(|w| w.is_finite()).map(|w| 0.9 * w);
    let omega_axis = Axis::fit(
        s.omega
            .iter()
            .zip(s.time)
            .filter(|(_, t)| t_ok(**t))
            .map(|(w, _)| *w)
            .chain(target),
        false,
        true,
    )
    .expect("checked above: finite omega");
    let formation = s.formation_time.filter(|t| t_axis.contains(*t));
    let extra_axis = if s.extra.is_empty() {
        None
    } else {
        Axis::fit(
            s.extra
                .iter()
                .flat_map(|(_, v)| v.iter().zip(s.time))
                .filter(|(_, t)| t_ok(**t))
                .map(|(v, _)| *v),
            false,
            false,
        )
    };
    let size = startup_size(extra_axis.is_some());

    render(path, size, |root| {
        draw_title(root, &s.title, 14)?;
        let body = root
            .clone()
            .shrink((0, PANEL_TOP as i32), (size.0, size.1 - PANEL_TOP));
        let (left, right) = body.split_horizontally(STARTUP_LEFT);
        let (omega_area, extra_area) = if extra_axis.is_some() {
            let (a, b) = left.split_vertically((size.1 - PANEL_TOP) / 2);
            (a, Some(b))
        } else {
            (left, None)
        };

        // Omega*(t).
        let mut chart = chart_on(&omega_area, t_axis, omega_axis, None)?;
        draw_mesh(&mut chart, TIME_DESC, "Ω* (angular velocity at the eye)")?;
        let pts = s
            .time
            .iter()
            .zip(s.omega)
            .map(|(t, w)| (t_ok(*t) && w.is_finite()).then_some((*t, *w)));
        let mut occupied = Occupancy::new(t_axis, omega_axis);
        draw_line(
            &mut chart,
            &mut occupied,
            pts,
            line_style(palette(0)),
            Some("Ω*"),
        )?;
        if let Some(tf) = formation {
            dashed_line(
                &mut chart,
                (tf, omega_axis.lo),
                (tf, omega_axis.hi),
                line_style(palette(3)),
                &format!("roll formed, t* = {}", fmt_num(tf)),
            )?;
        }
        if let Some(w) = target {
            dashed_line(
                &mut chart,
                (t_axis.lo, w),
                (t_axis.hi, w),
                line_style(palette(7)),
                &format!("90% of steady Ω* = {}", fmt_num(w)),
            )?;
        }
        let entries = 1 + usize::from(formation.is_some()) + usize::from(target.is_some());
        draw_legend(&mut chart, occupied.corner(entries))?;

        // Extra series.
        if let (Some(area), Some(y_axis)) = (&extra_area, extra_axis) {
            let mut chart = chart_on(area, t_axis, y_axis, None)?;
            draw_mesh(&mut chart, TIME_DESC, "")?;
            let mut occupied = Occupancy::new(t_axis, y_axis);
            for (k, (label, v)) in s.extra.iter().enumerate() {
                let pts = s
                    .time
                    .iter()
                    .zip(*v)
                    .map(|(t, v)| (t_ok(*t) && v.is_finite()).then_some((*t, *v)));
                let style = line_style(palette(k + 1));
                draw_line(&mut chart, &mut occupied, pts, style, Some(label))?;
            }
            draw_legend(&mut chart, occupied.corner(s.extra.len()))?;
        }

        // The eye's path, coloured by time.
        let caption_h = 34;
        let area = box_area(&right, s.radius, s.height, caption_h);
        let mut chart = chart_on(
            &area,
            Axis::lin(0.0, s.radius),
            Axis::lin(0.0, s.height),
            Some("eye of the roll (dark: early, light: late)"),
        )?;
        draw_mesh(&mut chart, "r / d", "z / d")?;
        let in_box = |r: f64, z: f64| {
            r.is_finite()
                && z.is_finite()
                && (0.0..=s.radius).contains(&r)
                && (0.0..=s.height).contains(&z)
        };
        let path_pts: Vec<Option<(f64, f64, f64)>> = (0..n)
            .map(|k| {
                let (t, r, z) = (s.time[k], s.eye_r[k], s.eye_z[k]);
                (t_ok(t) && in_box(r, z)).then_some((t, r, z))
            })
            .collect();
        let present: Vec<(f64, f64, f64)> = path_pts.iter().flatten().copied().collect();
        // Colour by time from the eye's first appearance (dark) to its last (light; the
        // palest yellow is left out, it would not show on white).
        let (f0, f1) = match (present.first(), present.last()) {
            (Some(a), Some(b)) => (t_axis.frac(a.0), t_axis.frac(b.0)),
            _ => (0.0, 1.0),
        };
        let colour_of = |t: f64| {
            let f = if f1 > f0 {
                (t_axis.frac(t) - f0) / (f1 - f0)
            } else {
                1.0
            };
            viridis(0.85 * f)
        };
        let mut occupied = Occupancy::new(Axis::lin(0.0, s.radius), Axis::lin(0.0, s.height));
        for seg in segments(path_pts.iter().copied()) {
            let rz: Vec<(f64, f64)> = seg.iter().map(|p| (p.1, p.2)).collect();
            occupied.add_polyline(&rz);
            chart.draw_series(seg.windows(2).map(|w| {
                PathElement::new(
                    vec![(w[0].1, w[0].2), (w[1].1, w[1].2)],
                    colour_of(w[1].0).stroke_width(3),
                )
            }))?;
        }
        if let (Some(first), Some(last)) = (present.first(), present.last()) {
            let start = BLACK.stroke_width(2);
            chart
                .draw_series(std::iter::once(Circle::new((first.1, first.2), 7, start)))?
                .label(format!("start, t* = {}", fmt_num(first.0)))
                .legend(move |(x, y)| Circle::new((x + 12, y), 7, start));
            let end = palette(3).filled();
            chart
                .draw_series(std::iter::once(Circle::new((last.1, last.2), 7, end)))?
                .label(format!("end, t* = {}", fmt_num(last.0)))
                .legend(move |(x, y)| Circle::new((x + 12, y), 7, end));
            draw_legend(&mut chart, occupied.corner(2))?;
        }
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------
// Sweep
// ---------------------------------------------------------------------------------------------

const SWEEP_SIZE: (u32, u32) = (1200, 640);

/// Writes Omega* and the eye (r*, z*) against the swept parameter.
pub fn sweep(path: &Path, s: &SweepPlot) -> Result<(), PlotError> {
    let n = s.x.len();
    if n == 0 {
        return Err(input_error(path, "sweep: x is empty"));
    }
    let lens = [
        ("omega", s.omega.len()),
        ("eye_r", s.eye_r.len()),
        ("eye_z", s.eye_z.len()),
        ("converged", s.converged.len()),
    ];
    for (name, len) in lens {
        if len != n {
            return Err(input_error(
                path,
                format!("sweep: '{name}' has {len} values but x has {n}"),
            ));
        }
    }
    for (name, v) in [("omega", s.omega), ("eye_r", s.eye_r), ("eye_z", s.eye_z)] {
        if !v
            .iter()
            .zip(s.x)
            .any(|(v, x)| v.is_finite() && x.is_finite())
        {
            return Err(input_error(
                path,
                format!("sweep: '{name}' has no finite values"),
            ));
        }
    }
    let lin_x = Axis::fit(s.x.iter().copied(), false, false)
        .ok_or_else(|| input_error(path, "sweep: x has no finite values"))?;
    let all_positive = s.x.iter().all(|x| !x.is_finite() || *x > 0.0);
    let x_axis = match Axis::fit(s.x.iter().copied(), true, false) {
        Some(a) if all_positive && positive_ratio(s.x.iter().copied()) > 100.0 => a,
        _ => lin_x,
    };
    let mut order: Vec<usize> = (0..n).filter(|k| s.x[*k].is_finite()).collect();
    order.sort_by(|a, b| s.x[*a].total_cmp(&s.x[*b]));
    let omega_axis = Axis::fit(s.omega.iter().copied(), false, true).expect("checked above");
    let eye_axis =
        Axis::fit(s.eye_r.iter().chain(s.eye_z).copied(), false, true).expect("checked above");
    let any_unconverged = order.iter().any(|k| !s.converged[*k]);

    render(path, SWEEP_SIZE, |root| {
        draw_title(root, &s.title, 14)?;
        let body = root.clone().shrink(
            (0, PANEL_TOP as i32),
            (SWEEP_SIZE.0, SWEEP_SIZE.1 - PANEL_TOP),
        );
        let (left, right) = body.split_horizontally(SWEEP_SIZE.0 / 2);
        type Lines<'l> = Vec<(&'l str, &'l [f64])>;
        let panels: [(&Area, Axis, &str, Lines); 2] = [
            (
                &left,
                omega_axis,
                "Ω* (angular velocity at the eye)",
                vec![("Ω*", s.omega)],
            ),
            (
                &right,
                eye_axis,
                "eye of the roll / d",
                vec![("eye r*", s.eye_r), ("eye z*", s.eye_z)],
            ),
        ];
        for (p, (area, y_axis, y_desc, lines)) in panels.into_iter().enumerate() {
            let mut chart = chart_on(area, x_axis, y_axis, None)?;
            draw_mesh(&mut chart, &s.parameter, y_desc)?;
            let mut occupied = Occupancy::new(x_axis, y_axis);
            for (k, (label, v)) in lines.iter().enumerate() {
                let colour = palette(2 * p + k);
                let pts = order
                    .iter()
                    .map(|i| (v[*i].is_finite()).then_some((s.x[*i], v[*i])));
                let style = colour.mix(0.6).stroke_width(2);
                draw_line(&mut chart, &mut occupied, pts, style, None)?;
                let filled = colour.filled();
                chart
                    .draw_series(
                        order
                            .iter()
                            .filter(|i| v[**i].is_finite() && s.converged[**i])
                            .map(|i| Circle::new((s.x[*i], v[*i]), 6, filled)),
                    )?
                    .label(*label)
                    .legend(move |(x, y)| Circle::new((x + 12, y), 6, filled));
                let hollow = NOT_CONVERGED.stroke_width(2);
                for i in order
                    .iter()
                    .filter(|i| v[**i].is_finite() && !s.converged[**i])
                {
                    let c = (s.x[*i], v[*i]);
                    chart.draw_series([
                        Circle::new(c, 6, WHITE.filled()),
                        Circle::new(c, 6, hollow),
                    ])?;
                }
            }
            if any_unconverged {
                let hollow = NOT_CONVERGED.stroke_width(2);
                chart
                    .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
                    .label("not converged")
                    .legend(move |(x, y)| Circle::new((x + 12, y), 6, hollow));
            }
            let entries = lines.len() + usize::from(any_unconverged);
            draw_legend(&mut chart, occupied.corner(entries))?;
        }
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------
// Work-precision
// ---------------------------------------------------------------------------------------------

const WORK_SIZE: (u32, u32) = (1000, 720);

/// The outline of marker shape `k` (circle, triangle, square, diamond, ...) in pixels
/// around its centre.
fn marker_outline(k: usize) -> Vec<(i32, i32)> {
    match k % 4 {
        0 => (0..16)
            .map(|i| {
                let a = f64::from(i) * std::f64::consts::PI / 8.0;
                (
                    (6.0 * a.cos()).round() as i32,
                    (6.0 * a.sin()).round() as i32,
                )
            })
            .collect(),
        1 => vec![(0, -7), (7, 5), (-7, 5)],
        2 => vec![(-5, -5), (5, -5), (5, 5), (-5, 5)],
        _ => vec![(0, -7), (7, 0), (0, 7), (-7, 0)],
    }
}

/// Writes relative error against wall time, log-log, one series per quantity.
pub fn work_precision(path: &Path, w: &WorkPrecision) -> Result<(), PlotError> {
    if w.series.is_empty() {
        return Err(input_error(path, "work-precision: there are no series"));
    }
    let ok = |t: f64, e: f64| t.is_finite() && t > 0.0 && e.is_finite() && e > 0.0;
    for s in &w.series {
        if s.wall_seconds.len() != s.error.len() {
            return Err(input_error(
                path,
                format!(
                    "work-precision series '{}': {} wall times but {} errors",
                    s.label,
                    s.wall_seconds.len(),
                    s.error.len()
                ),
            ));
        }
        if !s.point_labels.is_empty() && s.point_labels.len() != s.error.len() {
            return Err(input_error(
                path,
                format!(
                    "work-precision series '{}': {} point labels but {} points",
                    s.label,
                    s.point_labels.len(),
                    s.error.len()
                ),
            ));
        }
        if !s.wall_seconds.iter().zip(s.error).any(|(t, e)| ok(*t, *e)) {
            return Err(input_error(
                path,
                format!(
                    "work-precision series '{}' has no point with positive finite time and error",
                    s.label
                ),
            ));
        }
    }
    let points = |s: &WorkSeries| -> Vec<(f64, f64, usize)> {
        let mut p: Vec<_> = (0..s.error.len())
            .filter(|k| ok(s.wall_seconds[*k], s.error[*k]))
            .map(|k| (s.wall_seconds[k], s.error[k], k))
            .collect();
        p.sort_by(|a, b| a.0.total_cmp(&b.0));
        p
    };
    let tolerance = w.tolerance.filter(|t| t.is_finite() && *t > 0.0);
    let x_axis = Axis::fit(
        w.series
            .iter()
            .flat_map(|s| points(s).into_iter().map(|p| p.0)),
        true,
        false,
    )
    .expect("checked above");
    let y_axis = Axis::fit(
        w.series
            .iter()
            .flat_map(|s| points(s).into_iter().map(|p| p.1))
            .chain(tolerance),
        true,
        false,
    )
    .expect("checked above");

    render(path, WORK_SIZE, |root| {
        draw_title(root, &w.title, 14)?;
        let body = root.clone().shrink(
            (0, PANEL_TOP as i32),
            (WORK_SIZE.0, WORK_SIZE.1 - PANEL_TOP),
        );
        let mut chart = chart_on(&body, x_axis, y_axis, None)?;
        draw_mesh(&mut chart, "wall time / s", "relative error")?;
        if let Some(tol) = tolerance {
            let style = BLACK.mix(0.55).stroke_width(2);
            chart.draw_series(DashedLineSeries::new(
                vec![(x_axis.lo, tol), (x_axis.hi, tol)],
                9,
                6,
                style,
            ))?;
            let (x, y) = chart.backend_coord(&(x_axis.hi, tol));
            let text = trim_zeros(format!("{:.3}", 100.0 * tol)) + "%";
            root.draw_text(
                &text,
                &font(LEGEND_SIZE)
                    .color(&BLACK.mix(0.7))
                    .pos(Pos::new(HPos::Right, VPos::Bottom)),
                (x - 6, y - 6),
            )?;
        }
        let mut occupied = Occupancy::new(x_axis, y_axis);
        for (k, s) in w.series.iter().enumerate() {
            let colour = palette(k);
            let pts = points(s);
            draw_line(
                &mut chart,
                &mut occupied,
                pts.iter().map(|p| Some((p.0, p.1))),
                colour.stroke_width(2),
                None,
            )?;
            let style = colour.filled();
            chart
                .draw_series(pts.iter().map(|p| {
                    EmptyElement::at((p.0, p.1)) + Polygon::new(marker_outline(k), style)
                }))?
                .label(s.label.as_str())
                .legend(move |(x, y)| {
                    let outline: Vec<_> = marker_outline(k)
                        .into_iter()
                        .map(|(dx, dy)| (x + 12 + dx, y + dy))
                        .collect();
                    Polygon::new(outline, style)
                });
        }
        // Point labels after all lines, so that no line crosses them; each in the first free
        // place around its point inside the plot area.
        let (area_x, area_y) = chart.plotting_area().get_pixel_range();
        // Drawn point labels: box (x0, y0, x1, y1), text, and the pixel x of the point.
        let mut placed: Vec<(i32, i32, i32, i32, String, i32)> = vec![];
        for (k, s) in w.series.iter().enumerate() {
            if s.point_labels.is_empty() {
                continue;
            }
            let colour = palette(k);
            let label_style = font(LABEL_SIZE).color(&colour);
            for p in &points(s) {
                let text = &s.point_labels[p.2];
                if text.is_empty() {
                    continue;
                }
                let (px, py) = chart.backend_coord(&(p.0, p.1));
                let (tw, th) = root.estimate_text_size(text, &label_style)?;
                let (tw, th) = (tw as i32, th as i32);
                // The same label already drawn at this x (the same run) is enough.
                if placed.iter().any(|q| q.4 == *text && (q.5 - px).abs() <= 3) {
                    continue;
                }
                let candidates = [
                    (px + 9, py - th - 6),
                    (px + 9, py + 6),
                    (px - 9 - tw, py - th - 6),
                    (px - 9 - tw, py + 6),
                ];
                let inside = |(x, y): (i32, i32)| {
                    x >= area_x.start + 2
                        && x + tw < area_x.end - 2
                        && y >= area_y.start + 2
                        && y + th < area_y.end - 2
                };
                let free = |(x, y): (i32, i32)| {
                    placed
                        .iter()
                        .all(|q| x + tw < q.0 || q.2 < x || y + th < q.1 || q.3 < y)
                };
                let Some((x, y)) = candidates
                    .iter()
                    .copied()
                    .find(|c| inside(*c) && free(*c))
                    .or_else(|| candidates.iter().copied().find(|c| inside(*c)))
                else {
                    continue;
                };
                root.draw_text(text, &label_style, (x, y))?;
                placed.push((x, y, x + tw, y + th, text.clone(), px));
            }
        }
        draw_legend(&mut chart, occupied.corner(w.series.len()))?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::RgbImage;
    use ndarray::Array2;

    /// Where test PNGs go: `VIBROBED_PLOT_KEEP` (to look at them) or a temporary directory.
    struct Out {
        dir: PathBuf,
        _tmp: Option<tempfile::TempDir>,
    }

    impl Out {
        fn new(test: &str) -> Self {
            match std::env::var_os("VIBROBED_PLOT_KEEP") {
                Some(d) => {
                    let dir = PathBuf::from(d).join(test);
                    std::fs::create_dir_all(&dir).unwrap();
                    Out { dir, _tmp: None }
                }
                None => {
                    let tmp = tempfile::tempdir().unwrap();
                    Out {
                        dir: tmp.path().to_path_buf(),
                        _tmp: Some(tmp),
                    }
                }
            }
        }
        fn path(&self, name: &str) -> PathBuf {
            self.dir.join(name)
        }
    }

    fn load(path: &Path) -> RgbImage {
        image::open(path).unwrap().to_rgb8()
    }

    fn close(a: [u8; 3], b: RGBColor, tol: i32) -> bool {
        (i32::from(a[0]) - i32::from(b.0)).abs() <= tol
            && (i32::from(a[1]) - i32::from(b.1)).abs() <= tol
            && (i32::from(a[2]) - i32::from(b.2)).abs() <= tol
    }

    /// Pixels in rows `rows` and columns `cols` that are clearly darker than the background.
    fn dark_pixels(img: &RgbImage, cols: Range<u32>, rows: Range<u32>) -> usize {
        rows.flat_map(|y| cols.clone().map(move |x| (x, y)))
            .filter(|(x, y)| {
                let p = img.get_pixel(*x, *y).0;
                p.iter().map(|c| u32::from(*c)).sum::<u32>() < 3 * 128
            })
            .count()
    }

    struct Bed {
        r: Vec<f64>,
        z: Vec<f64>,
        radius: f64,
        height: f64,
    }

    fn bed(nr: usize, nz: usize) -> Bed {
        let (radius, height) = (12.5, 25.0);
        let r = (0..nr)
            .map(|i| (i as f64 + 0.5) * radius / nr as f64)
            .collect();
        let z = (0..nz)
            .map(|j| (j as f64 + 0.5) * height / nz as f64)
            .collect();
        Bed {
            r,
            z,
            radius,
            height,
        }
    }

    fn field(b: &Bed, f: impl Fn(f64, f64) -> f64) -> Array2<f64> {
        Array2::from_shape_fn((b.z.len(), b.r.len()), |(j, i)| f(b.r[i], b.z[j]))
    }

    /// A convection roll: up near the axis, down near the wall (stream function
    /// sin^2(pi r / R) sin(pi z / H)).
    fn roll(b: &Bed) -> (Array2<f64>, Array2<f64>) {
        let (kr, kz) = (PI / b.radius, PI / b.height);
        let ur = field(b, |r, z| {
            -0.05 * (kr * r).sin().powi(2) * kz * (kz * z).cos()
        });
        let uz = field(b, |r, z| {
            0.05 * 2.0 * (kr * r).sin() * (kr * r).cos() * kr * (kz * z).sin()
        });
        (ur, uz)
    }
    use std::f64::consts::PI;

    fn map<'a>(b: &'a Bed, colour: &'a Array2<f64>, title: &str) -> FieldMap<'a> {
        FieldMap {
            title: title.into(),
            r: &b.r,
            z: &b.z,
            radius: b.radius,
            height: b.height,
            colour,
            colour_label: "packing fraction η".into(),
            log_colour: false,
            velocity: None,
            eye: None,
        }
    }

    /// The pixel at the centre of cell (i, j).
    fn cell_pixel(l: &FieldLayout, b: &Bed, i: usize, j: usize) -> (u32, u32) {
        let (px, py) = &l.plot;
        let x = f64::from(px.start) + b.r[i] / b.radius * f64::from(px.end - px.start);
        let y = f64::from(py.end) - b.z[j] / b.height * f64::from(py.end - py.start);
        (x as u32, y as u32)
    }

    #[test]
    fn field_map_has_the_box_aspect_and_shows_the_field_in_the_colour_map_direction() {
        let out = Out::new("field_map_direction");
        let b = bed(24, 48);
        let up = field(&b, |_, z| z);
        let path = out.path("up.png");
        let l = draw_field_map(&path, &map(&b, &up, "η increasing with z")).unwrap();
        let img = load(&path);
        assert_eq!(img.dimensions(), l.size);
        assert_eq!(img.width(), 800);
        // Physical aspect: the plot is twice as tall as wide (to a pixel).
        let (w, h) = (l.plot.0.len() as i32, l.plot.1.len() as i32);
        assert!((h - 2 * w).abs() <= 2, "plot {w} x {h}");
        // Lowest cells are the colour map's low end, highest its high end.
        let (lo, hi) = (viridis(0.0), viridis(1.0));
        for i in [0, 12, 23] {
            let (x, y) = cell_pixel(&l, &b, i, 0);
            assert!(
                close(img.get_pixel(x, y).0, lo, 3),
                "bottom {:?}",
                img.get_pixel(x, y)
            );
            let (x, y) = cell_pixel(&l, &b, i, 47);
            assert!(
                close(img.get_pixel(x, y).0, hi, 3),
                "top {:?}",
                img.get_pixel(x, y)
            );
        }
        // The colour bar agrees.
        let (bx, by) = &l.bar;
        let xm = ((bx.start + bx.end) / 2) as u32;
        assert!(close(img.get_pixel(xm, (by.end - 3) as u32).0, lo, 6));
        assert!(close(img.get_pixel(xm, (by.start + 2) as u32).0, hi, 6));

        // A field increasing with r: low on the axis (left), high at the wall (right).
        let out_r = field(&b, |r, _| r);
        let path = out.path("out.png");
        let l = draw_field_map(&path, &map(&b, &out_r, "η increasing with r")).unwrap();
        let img = load(&path);
        let (x, y) = cell_pixel(&l, &b, 0, 20);
        assert!(close(img.get_pixel(x, y).0, lo, 3));
        let (x, y) = cell_pixel(&l, &b, 23, 20);
        assert!(close(img.get_pixel(x, y).0, hi, 3));
    }

    #[test]
    fn log_colour_puts_the_geometric_mean_in_the_middle_of_the_colour_map() {
        let out = Out::new("field_map_log");
        let b = bed(10, 21);
        // 1e-3 at the bottom cell to 1 at the top cell: cell 10 is at 10^-1.5.
        let kn = field(&b, |_, z| {
            10f64.powf(-3.0 + 3.0 * (z - b.z[0]) / (b.z[20] - b.z[0]))
        });
        let mut m = map(&b, &kn, "Knudsen number");
        m.colour_label = "Knudsen number Kn".into();
        m.log_colour = true;
        let path = out.path("log.png");
        let l = draw_field_map(&path, &m).unwrap();
        assert!(l.colour_axis.log);
        let img = load(&path);
        let (x, y) = cell_pixel(&l, &b, 5, 10);
        assert!(
            close(img.get_pixel(x, y).0, viridis(0.5), 3),
            "{:?}",
            img.get_pixel(x, y)
        );
        // On a linear scale the same cell would be almost at the low end.
        assert!(!close(img.get_pixel(x, y).0, viridis(0.03), 20));
    }

    #[test]
    fn titles_and_axis_names_are_rendered_as_text() {
        let out = Out::new("field_map_text");
        let b = bed(8, 16);
        let f = field(&b, |r, z| r + z);
        let with = out.path("with_title.png");
        let l = draw_field_map(&with, &map(&b, &f, "A title")).unwrap();
        let without = out.path("without_title.png");
        draw_field_map(&without, &map(&b, &f, "")).unwrap();
        let (w, _) = l.size;
        let band = 0..(FM_TITLE - 16);
        // The title band has ink with a title and none without, so the check can fail.
        assert!(dark_pixels(&load(&with), 0..w, band.clone()) > 100);
        assert_eq!(dark_pixels(&load(&without), 0..w, band), 0);
        // The axis name "z / d" left of the tick labels, and "r / d" below the plot.
        let img = load(&with);
        let (px, py) = &l.plot;
        let left = 0..px.start as u32 - 45;
        assert!(dark_pixels(&img, left, py.start as u32..py.end as u32) > 30);
        let below = py.end as u32 + 35..py.end as u32 + 60;
        assert!(dark_pixels(&img, px.start as u32..px.end as u32, below) > 30);
    }

    #[test]
    fn arrows_follow_the_flow_and_a_quiescent_bed_says_no_flow() {
        let out = Out::new("field_map_arrows");
        let b = bed(24, 48);
        let eta = field(&b, |r, z| {
            0.55 * (-((z - 12.0) / 6.0).powi(2)).exp() * (1.0 - 0.3 * r / 12.5)
        });
        let (ur, uz) = roll(&b);
        let mut m = map(&b, &eta, "roll");
        m.velocity = Some((&ur, &uz));
        m.eye = Some((6.25, 12.5));
        let l = draw_field_map(&out.path("roll.png"), &m).unwrap();
        assert!(l.arrows > 100, "{} arrows", l.arrows);
        assert!(!l.title.contains("no flow"));

        let zero = Array2::zeros(eta.dim());
        m.velocity = Some((&zero, &zero));
        m.title = "quiescent".into();
        let l = draw_field_map(&out.path("quiescent.png"), &m).unwrap();
        assert_eq!(l.arrows, 0);
        assert_eq!(l.title, "quiescent (no flow)");

        // Speeds below 1e-3 of the largest get no arrow.
        let mut one = Array2::from_elem(eta.dim(), 1e-5);
        one[[20, 10]] = 1.0;
        m.velocity = Some((&one, &zero));
        let l = draw_field_map(&out.path("one.png"), &m).unwrap();
        assert_eq!(l.arrows, 1);
    }

    #[test]
    fn field_map_rejects_bad_input_naming_it() {
        let out = Out::new("field_map_errors");
        let b = bed(8, 16);
        let nan = Array2::from_elem((16, 8), f64::NAN);
        let err = field_map(&out.path("nan.png"), &map(&b, &nan, "t")).unwrap_err();
        assert!(err.to_string().contains("packing fraction"), "{err}");
        let wrong = Array2::zeros((8, 8));
        let err = field_map(&out.path("wrong.png"), &map(&b, &wrong, "t")).unwrap_err();
        assert!(err.to_string().contains("8 x 8"), "{err}");
        let f = field(&b, |r, _| r);
        let mut m = map(&b, &f, "t");
        m.eye = Some((20.0, 1.0));
        assert!(field_map(&out.path("eye.png"), &m).is_err());
        // A NaN eye is simply not drawn; NaN cells are grey.
        m.eye = Some((f64::NAN, 1.0));
        let mut holes = f.clone();
        holes[[3, 3]] = f64::NAN;
        m.colour = &holes;
        field_map(&out.path("holes.png"), &m).unwrap();
        // Nothing was left behind by the failures.
        let names: Vec<_> = std::fs::read_dir(&out.dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names, vec!["holes.png".to_string()]);
    }

    #[test]
    fn profiles_draw_two_panels_and_reject_empty_or_nan_curves() {
        let out = Out::new("profiles");
        let z: Vec<f64> = (0..60).map(|j| (j as f64 + 0.5) * 25.0 / 60.0).collect();
        let eta: Vec<Vec<f64>> = [0.5, 6.0, 12.0]
            .iter()
            .map(|r| {
                z.iter()
                    .map(|z| 0.55 * (-((z - 9.0 - 0.2 * r) / 5.0).powi(2)).exp() + 0.01)
                    .collect()
            })
            .collect();
        let mut temp: Vec<Vec<f64>> = [0.5, 6.0, 12.0]
            .iter()
            .map(|r| {
                z.iter()
                    .map(|z| 30.0 * (-z / 4.0).exp() + 0.2 + 0.01 * r * z)
                    .collect()
            })
            .collect();
        temp[1][30] = f64::NAN;
        let p = Profiles {
            title: "profiles".into(),
            z: &z,
            curves: (0..3)
                .map(|k| Profile {
                    label: format!("r* = {}", [0.5, 6.0, 12.0][k]),
                    eta: &eta[k],
                    temperature: &temp[k],
                })
                .collect(),
        };
        let path = out.path("profiles.png");
        profiles(&path, &p).unwrap();
        let img = load(&path);
        assert_eq!(img.dimensions(), PROFILES_SIZE);
        assert!(dark_pixels(&img, 0..1200, 0..40) > 100, "no title text");

        let empty = Profiles {
            title: "x".into(),
            z: &z,
            curves: vec![],
        };
        let err = profiles(&out.path("empty.png"), &empty).unwrap_err();
        assert!(err.to_string().contains("no curves"), "{err}");
        let nan = vec![f64::NAN; z.len()];
        let bad = Profiles {
            title: "x".into(),
            z: &z,
            curves: vec![Profile {
                label: "r* = 3".into(),
                eta: &nan,
                temperature: &temp[0],
            }],
        };
        let err = profiles(&out.path("nan.png"), &bad).unwrap_err();
        assert!(err.to_string().contains("'r* = 3': eta"), "{err}");
        let short = Profiles {
            title: "x".into(),
            z: &z[..10],
            curves: vec![Profile {
                label: "r* = 4".into(),
                eta: &eta[0],
                temperature: &temp[0],
            }],
        };
        let err = profiles(&out.path("short.png"), &short).unwrap_err();
        assert!(err.to_string().contains("'r* = 4'"), "{err}");
    }

    fn startup_data() -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
        let time: Vec<f64> = (0..400).map(|k| 0.5 * 1.02f64.powi(k)).collect();
        let omega = time
            .iter()
            .map(|t| {
                if *t < 20.0 {
                    f64::NAN
                } else {
                    0.02 * (1.0 - (-(t - 20.0) / 300.0).exp())
                }
            })
            .collect();
        let eye_r = time
            .iter()
            .map(|t| {
                if *t < 20.0 {
                    f64::NAN
                } else {
                    3.0 + 3.5 * (1.0 - (-t / 500.0).exp())
                }
            })
            .collect();
        let eye_z = time
            .iter()
            .map(|t| {
                if *t < 20.0 {
                    f64::NAN
                } else {
                    16.0 - 5.0 * (1.0 - (-t / 800.0).exp())
                }
            })
            .collect();
        (time, omega, eye_r, eye_z)
    }

    #[test]
    fn startup_skips_missing_omega_and_adds_a_panel_for_extra_series() {
        let out = Out::new("startup");
        let (time, omega, eye_r, eye_z) = startup_data();
        let contrast: Vec<f64> = time
            .iter()
            .map(|t| 0.1 * (1.0 - (-t / 200.0).exp()))
            .collect();
        let mut s = Startup {
            title: "start-up".into(),
            time: &time,
            omega: &omega,
            eye_r: &eye_r,
            eye_z: &eye_z,
            radius: 12.5,
            height: 25.0,
            formation_time: Some(20.0),
            steady_omega: Some(0.0199),
            extra: vec![],
        };
        let path = out.path("startup.png");
        startup(&path, &s).unwrap();
        assert_eq!(load(&path).dimensions(), startup_size(false));
        s.extra = vec![("η_wall - η_axis at z* = 1".into(), &contrast)];
        let path = out.path("startup_extra.png");
        startup(&path, &s).unwrap();
        let img = load(&path);
        assert_eq!(img.dimensions(), startup_size(true));
        assert!(dark_pixels(&img, 0..1200, 0..40) > 100, "no title text");

        // Linear time from t = 0 (a short run).
        let lin: Vec<f64> = (0..100).map(|k| k as f64).collect();
        let s_lin = Startup {
            time: &lin,
            omega: &omega[..100],
            eye_r: &eye_r[..100],
            eye_z: &eye_z[..100],
            extra: vec![],
            ..s
        };
        let s_lin = Startup {
            omega: &omega[300..],
            eye_r: &eye_r[300..],
            eye_z: &eye_z[300..],
            ..s_lin
        };
        startup(&out.path("startup_linear.png"), &s_lin).unwrap();

        let nan = vec![f64::NAN; time.len()];
        let none = Startup {
            title: "x".into(),
            time: &time,
            omega: &nan,
            eye_r: &eye_r,
            eye_z: &eye_z,
            radius: 12.5,
            height: 25.0,
            formation_time: None,
            steady_omega: None,
            extra: vec![],
        };
        let err = startup(&out.path("none.png"), &none).unwrap_err();
        assert!(err.to_string().contains("'omega'"), "{err}");
        let short = Startup {
            omega: &omega[..3],
            ..none
        };
        let err = startup(&out.path("short.png"), &short).unwrap_err();
        assert!(err.to_string().contains("'omega' has 3 values"), "{err}");
    }

    /// Pixels of exactly colour `c` (plotters' lines are not anti-aliased).
    fn count_colour(img: &RgbImage, c: RGBColor) -> usize {
        img.pixels().filter(|p| p.0 == [c.0, c.1, c.2]).count()
    }

    #[test]
    fn missing_omega_is_a_gap_not_a_line_to_zero() {
        let out = Out::new("startup_gap");
        // A linear time axis (less than two decades), the NaN half on the left.
        let time: Vec<f64> = (0..200).map(|k| f64::from(k) + 10.0).collect();
        let mut omega = vec![f64::NAN; 200];
        omega[100..].fill(1.0);
        let eye: Vec<f64> = vec![5.0; 200];
        let s = Startup {
            title: "gap".into(),
            time: &time,
            omega: &omega,
            eye_r: &eye,
            eye_z: &eye,
            radius: 12.5,
            height: 25.0,
            formation_time: None,
            steady_omega: None,
            extra: vec![],
        };
        let path = out.path("gap.png");
        startup(&path, &s).unwrap();
        let gap = count_colour(&load(&path), palette(0));
        // The same history with zeros instead of NaN: a line along the bottom and a step.
        let mut zeros = omega.clone();
        zeros[..100].fill(0.0);
        let path = out.path("zeros.png");
        startup(&path, &Startup { omega: &zeros, ..s }).unwrap();
        let zero = count_colour(&load(&path), palette(0));
        // The plot is ~620 px wide and the line 2 px thick: ~620 px of line for half of it.
        assert!(gap > 400, "{gap} line pixels");
        assert!(zero > gap + 800, "{zero} with zeros vs {gap} with NaN");
    }

    #[test]
    fn log_time_leaves_out_t_zero() {
        let out = Out::new("startup_t0");
        let (mut time, omega, eye_r, eye_z) = startup_data();
        time[0] = 0.0;
        let s = Startup {
            title: "t = 0 first".into(),
            time: &time,
            omega: &omega,
            eye_r: &eye_r,
            eye_z: &eye_z,
            radius: 12.5,
            height: 25.0,
            formation_time: Some(0.0),
            steady_omega: None,
            extra: vec![],
        };
        startup(&out.path("t0.png"), &s).unwrap();
    }

    #[test]
    fn fine_grids_thin_the_arrows_and_wide_boxes_still_fit() {
        let out = Out::new("field_map_shapes");
        let b = bed(96, 192);
        let eta = field(&b, |r, z| 0.3 + 0.01 * r - 0.005 * z);
        let (ur, uz) = roll(&b);
        let mut m = map(&b, &eta, "96 x 192");
        m.velocity = Some((&ur, &uz));
        let l = draw_field_map(&out.path("fine.png"), &m).unwrap();
        // About one arrow per 18 px: (500 / 18) x (1000 / 18), not 96 x 192.
        assert!(l.arrows > 500 && l.arrows < 2500, "{} arrows", l.arrows);

        let wide = Bed {
            r: (0..40).map(|i| (f64::from(i) + 0.5) * 1.25).collect(),
            z: (0..8).map(|j| (f64::from(j) + 0.5) * 1.25).collect(),
            radius: 50.0,
            height: 10.0,
        };
        let f = field(&wide, |r, z| r * z);
        let path = out.path("wide.png");
        let l = draw_field_map(&path, &map(&wide, &f, "wide")).unwrap();
        assert_eq!(load(&path).dimensions(), l.size);
        assert_eq!(l.size.0, 800);
        assert!(l.plot.0.len() > 400 && l.plot.1.len() >= 200);
    }

    #[test]
    fn sweep_marks_unconverged_points_and_skips_nan() {
        let out = Out::new("sweep");
        let x = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0];
        let omega = [0.0, 0.004, 0.01, f64::NAN, 0.021, 0.025, 0.027];
        let eye_r = [f64::NAN, 5.0, 5.5, 6.0, 6.2, 6.3, 6.4];
        let eye_z = [f64::NAN, 9.0, 10.0, 11.0, 11.5, 11.8, 12.0];
        let converged = [true, true, true, true, false, true, false];
        let s = SweepPlot {
            title: "sweep".into(),
            parameter: "dimensionless acceleration Γ".into(),
            x: &x,
            omega: &omega,
            eye_r: &eye_r,
            eye_z: &eye_z,
            converged: &converged,
        };
        let path = out.path("sweep.png");
        sweep(&path, &s).unwrap();
        assert_eq!(load(&path).dimensions(), SWEEP_SIZE);
        let nan = [f64::NAN; 7];
        let err = sweep(&out.path("nan.png"), &SweepPlot { eye_z: &nan, ..s }).unwrap_err();
        assert!(err.to_string().contains("'eye_z'"), "{err}");
    }

    #[test]
    fn work_precision_is_log_log_and_rejects_series_without_valid_points() {
        let out = Out::new("work_precision");
        let wall = [2.0, 9.0, 40.0, 170.0];
        let e_r = [0.08, 0.02, 0.005, 0.0012];
        let e_z = [0.05, 0.011, f64::NAN, 0.0008];
        let e_w = [0.2, 0.06, 0.015, 0.0];
        let labels: Vec<String> = ["12x24", "24x48", "48x96", "96x192"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let w = WorkPrecision {
            title: "work-precision".into(),
            series: vec![
                WorkSeries {
                    label: "eye r*".into(),
                    wall_seconds: &wall,
                    error: &e_r,
                    point_labels: labels.clone(),
                },
                WorkSeries {
                    label: "eye z*".into(),
                    wall_seconds: &wall,
                    error: &e_z,
                    point_labels: labels.clone(),
                },
                WorkSeries {
                    label: "Ω*".into(),
                    wall_seconds: &wall,
                    error: &e_w,
                    point_labels: labels.clone(),
                },
            ],
            tolerance: Some(0.01),
        };
        let path = out.path("work.png");
        work_precision(&path, &w).unwrap();
        assert_eq!(load(&path).dimensions(), WORK_SIZE);

        let bad = [0.0, -1.0, f64::NAN, 0.0];
        let w = WorkPrecision {
            title: "x".into(),
            series: vec![WorkSeries {
                label: "Ω*".into(),
                wall_seconds: &wall,
                error: &bad,
                point_labels: vec![],
            }],
            tolerance: None,
        };
        let err = work_precision(&out.path("bad.png"), &w).unwrap_err();
        assert!(err.to_string().contains("'Ω*'"), "{err}");
        let none = WorkPrecision {
            title: "x".into(),
            series: vec![],
            tolerance: None,
        };
        assert!(work_precision(&out.path("none.png"), &none).is_err());
    }

    #[test]
    fn png_is_written_atomically_and_only_as_png() {
        let out = Out::new("atomic");
        let b = bed(4, 8);
        let f = field(&b, |r, z| r * z);
        let path = out.path("map.png");
        field_map(&path, &map(&b, &f, "t")).unwrap();
        let names: Vec<_> = std::fs::read_dir(&out.dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names, vec!["map.png".to_string()]);
        let tmp = temp_path(&path);
        assert_eq!(tmp.parent(), path.parent());
        let name = tmp.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            name.starts_with(".map.") && name.ends_with(".tmp.png"),
            "{name}"
        );
        assert_ne!(
            temp_path(&path),
            tmp,
            "each call has its own temporary file"
        );

        let err = field_map(&out.path("map.jpg"), &map(&b, &f, "t")).unwrap_err();
        assert!(err.to_string().contains(".png"), "{err}");
        // A directory that does not exist is an error, not a panic.
        let missing = out.path("no/such/dir/map.png");
        let err = field_map(&missing, &map(&b, &f, "t")).unwrap_err();
        assert!(err.to_string().contains("no/such/dir"), "{err}");
    }

    #[test]
    fn ticks_and_labels() {
        assert_eq!(
            linear_ticks(0.0, 1.0, 5, false),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        assert_eq!(linear_ticks(0.0, 25.0, 8, false).len(), 6);
        let d = log_ticks(1e-4, 0.5, 8, false);
        assert_eq!(d.len(), 4);
        assert!((d[0] - 1e-4).abs() < 1e-12 && (d[3] - 0.1).abs() < 1e-12);
        // Less than a decade still gets ticks.
        assert!(log_ticks(2.1, 2.9, 8, false).len() >= 2);
        assert!(log_ticks(0.9, 8.0, 8, false).len() >= 3);
        assert_eq!(fmt_tick(0.6000000000000001), "0.6");
        assert_eq!(fmt_tick(25.0), "25");
        assert_eq!(fmt_tick(1e-4), "1e-4");
        assert_eq!(fmt_tick(2e5), "2e5");
        assert_eq!(fmt_tick(0.001), "0.001");
        assert_eq!(fmt_num(0.019908), "0.0199");
        assert_eq!(fmt_num(412.3), "412");
        assert_eq!(positive_ratio([0.0, 2.0, f64::NAN, 50.0, -3.0]), 25.0);
        assert_eq!(positive_ratio([f64::NAN, 0.0]), 1.0);
    }

    #[test]
    fn missing_points_split_lines() {
        let pts = [Some(1), None, Some(2), Some(3), None, None];
        assert_eq!(segments(pts), vec![vec![1], vec![2, 3]]);
        assert!(segments([None::<i32>, None]).is_empty());
    }
}
