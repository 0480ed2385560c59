//! The drawing framework shared by all figures: the embedded font and colours, the PNG
//! writing (to a temporary file, renamed into place) under a title, the input checks the
//! figures share, panels (a chart with the plots' mesh, lines, markers and a legend in its
//! emptiest corner) and the colour bar of field maps.

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicUsize, Ordering};

use plotters::chart::MeshStyle;
use plotters::coord::Shift;
use plotters::coord::ranged1d::{BoldPoints, Ranged};
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::colors::colormaps::ViridisRGB;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::{FontStyle, register_font};

use super::axis::{Axis, tick_label};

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

// ---------------------------------------------------------------------------------------------
// Font and colours
// ---------------------------------------------------------------------------------------------

const FONT: &str = "sans-serif";
static FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

const TITLE_SIZE: f64 = 28.0;
pub(super) const DESC_SIZE: f64 = 22.0;
pub(super) const LABEL_SIZE: f64 = 18.0;
pub(super) const LEGEND_SIZE: f64 = 18.0;

/// Registers the embedded font as "sans-serif", once per process.
fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    if *REGISTERED.get_or_init(|| register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()) {
        Ok(())
    } else {
        Err("the embedded font assets/DejaVuSans.ttf could not be parsed".into())
    }
}

pub(super) fn font(size: f64) -> TextStyle<'static> {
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

pub(super) fn palette(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

pub(super) const MISSING: RGBColor = RGBColor(200, 200, 200);
pub(super) const NOT_CONVERGED: RGBColor = RGBColor(150, 150, 150);

/// The colour map of field maps, `f` in [0, 1].
pub(super) fn viridis(f: f64) -> RGBColor {
    ViridisRGB::get_color(f.clamp(0.0, 1.0))
}

// ---------------------------------------------------------------------------------------------
// Writing PNGs
// ---------------------------------------------------------------------------------------------

pub(super) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
pub(super) type Chart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<Axis, Axis>>;
pub(super) type DrawResult<T = ()> = Result<T, Box<dyn std::error::Error>>;

pub(super) fn input_error(path: &Path, what: impl Into<String>) -> PlotError {
    PlotError::Input {
        path: path.to_path_buf(),
        what: what.into(),
    }
}

/// The temporary file an image is drawn to: in the same directory (so the rename is
/// atomic), hidden, unique to this process and call, and ending in the image's extension
/// (plotters picks the format from it).
fn temp_path(path: &Path) -> PathBuf {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "plot".into());
    let ext = path
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let call = CALLS.fetch_add(1, Ordering::Relaxed);
    path.with_file_name(format!(".{stem}.{}-{call}.tmp.{ext}", std::process::id()))
}

/// Draws a `size` PNG with `draw` to a temporary file and renames it to `path`.
pub(super) fn render<T>(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> DrawResult<T>,
) -> Result<T, PlotError> {
    write_image(path, "png", |tmp| {
        paint(BitMapBackend::new(tmp, size).into_drawing_area(), draw)
    })
}

/// Draws a `size` image on white into `buffer` (RGB, 3 bytes a pixel) with `draw`.
pub(super) fn render_rgb<T>(
    buffer: &mut [u8],
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> DrawResult<T>,
) -> DrawResult<T> {
    paint(
        BitMapBackend::with_buffer(buffer, size).into_drawing_area(),
        draw,
    )
}

/// White, then `draw`, then out to the backend.
fn paint<T>(root: Area, draw: impl FnOnce(&Area) -> DrawResult<T>) -> DrawResult<T> {
    root.fill(&WHITE)?;
    let out = draw(&root)?;
    root.present()?;
    Ok(out)
}

/// Writes the image `path`, whose name must end in `.ext`, with `write` to a temporary file
/// renamed to `path` when it succeeds (removed when it fails).
pub(super) fn write_image<T>(
    path: &Path,
    ext: &str,
    write: impl FnOnce(&Path) -> DrawResult<T>,
) -> Result<T, PlotError> {
    let named = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case(ext));
    if !named {
        return Err(input_error(
            path,
            format!("the file name must end in .{ext}"),
        ));
    }
    ensure_font().map_err(|message| PlotError::Draw {
        path: path.to_path_buf(),
        message,
    })?;
    let tmp = temp_path(path);
    let drawn = write(&tmp);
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

/// Height of the title band above a figure's panels.
pub(super) const PANEL_TOP: u32 = 56;

/// Draws a figure of `size` under `title`: `draw` gets the whole image (for text placed in
/// pixels) and the body below the title band (for the panels).
pub(super) fn render_figure<T>(
    path: &Path,
    size: (u32, u32),
    title: &str,
    draw: impl FnOnce(&Area, &Area) -> DrawResult<T>,
) -> Result<T, PlotError> {
    render(path, size, |root| {
        draw_title(root, title)?;
        let body = root
            .clone()
            .shrink((0, PANEL_TOP as i32), (size.0, size.1 - PANEL_TOP));
        draw(root, &body)
    })
}

/// Draws `text` centred at the top of `area`, shrinking the font until it fits.
pub(super) fn draw_title(area: &Area, text: &str) -> DrawResult {
    if text.is_empty() {
        return Ok(());
    }
    let (w, _) = area.dim_in_pixel();
    let mut size = TITLE_SIZE;
    loop {
        let style = font(size).pos(Pos::new(HPos::Center, VPos::Top));
        let (tw, _) = area.estimate_text_size(text, &style)?;
        if tw + 20 <= w || size <= 14.0 {
            area.draw_text(text, &style, (w as i32 / 2, 14))?;
            return Ok(());
        }
        size -= 1.0;
    }
}

// ---------------------------------------------------------------------------------------------
// Input checks shared by the figures
// ---------------------------------------------------------------------------------------------

/// An error unless the box has a positive finite radius and height.
pub(super) fn check_box(path: &Path, radius: f64, height: f64) -> Result<(), PlotError> {
    if !(radius.is_finite() && radius > 0.0 && height.is_finite() && height > 0.0) {
        return Err(input_error(
            path,
            format!("the box must have a positive radius and height, not {radius} x {height}"),
        ));
    }
    Ok(())
}

/// Whether `v` is finite and in [0, hi] (a coordinate inside the box).
pub(super) fn within(v: f64, hi: f64) -> bool {
    v.is_finite() && (0.0..=hi).contains(&v)
}

/// Whether (r, z) is finite and inside the box [0, radius] x [0, height].
pub(super) fn in_box((r, z): (f64, f64), radius: f64, height: f64) -> bool {
    within(r, radius) && within(z, height)
}

/// An error "`what` has `len` values but `of` has `n`" unless `len == n`.
pub(super) fn check_len(
    path: &Path,
    what: &str,
    len: usize,
    of: &str,
    n: usize,
) -> Result<(), PlotError> {
    if len == n {
        return Ok(());
    }
    Err(input_error(
        path,
        format!("{what} has {len} values but {of} has {n}"),
    ))
}

/// An error "`what` has no finite values" unless one of `values` is finite where its
/// abscissa (the same index of `at`) is `usable`.
pub(super) fn check_finite(
    path: &Path,
    what: &str,
    values: &[f64],
    at: &[f64],
    usable: impl Fn(f64) -> bool,
) -> Result<(), PlotError> {
    if values
        .iter()
        .zip(at)
        .any(|(v, a)| v.is_finite() && usable(*a))
    {
        return Ok(());
    }
    Err(input_error(path, format!("{what} has no finite values")))
}

// ---------------------------------------------------------------------------------------------
// Panels: charts with the plot's mesh, lines, markers and a legend in the emptiest corner
// ---------------------------------------------------------------------------------------------

/// A panel's chart: margins (top, right, bottom, left) and the label areas below and left.
const MARGINS: (u32, u32, u32, u32) = (12, 24, 8, 8);
const X_LABEL_AREA: u32 = 62;
const Y_LABEL_AREA: u32 = 88;

/// The pixels a panel's margins and label areas take across and down (a caption adds to
/// the height).
pub(super) const PANEL_FRAME: (u32, u32) = (
    Y_LABEL_AREA + MARGINS.1 + MARGINS.3,
    X_LABEL_AREA + MARGINS.0 + MARGINS.2,
);

/// A mesh in the plot's style (fonts, tick labels, axis names), to be finished by the caller.
pub(super) fn mesh<'a, 'c, 'd>(
    chart: &'c mut Chart<'a, 'd>,
    x_desc: &str,
    y_desc: &str,
) -> MeshStyle<'a, 'c, Axis, Axis, BitMapBackend<'d>> {
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(font(LABEL_SIZE))
        .axis_desc_style(font(DESC_SIZE))
        .x_label_formatter(&tick_label)
        .y_label_formatter(&tick_label);
    mesh
}

pub(super) fn line_style(c: RGBColor) -> ShapeStyle {
    c.stroke_width(2)
}

/// A chart with axis lines, grid, tick labels and axis names, and where its data lie.
pub(super) struct Panel<'a, 'b> {
    pub(super) chart: Chart<'a, 'b>,
    pub(super) occupied: Occupancy,
}

impl<'a, 'b: 'a> Panel<'a, 'b> {
    /// A panel filling `area`, with an optional caption above the chart.
    pub(super) fn new(
        area: &'a Area<'b>,
        (x, y): (Axis, Axis),
        caption: Option<&str>,
        x_desc: &str,
        y_desc: &str,
    ) -> DrawResult<Self> {
        let mut builder = ChartBuilder::on(area);
        builder
            .margin_top(MARGINS.0)
            .margin_right(MARGINS.1)
            .margin_bottom(MARGINS.2)
            .margin_left(MARGINS.3)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA);
        if let Some(caption) = caption {
            builder.caption(caption, font(DESC_SIZE));
        }
        let mut chart = builder.build_cartesian_2d(x, y)?;
        mesh(&mut chart, x_desc, y_desc)
            .x_labels(7)
            .y_labels(8)
            .bold_line_style(BLACK.mix(0.12))
            .light_line_style(BLACK.mix(0.04))
            .axis_style(BLACK.stroke_width(1))
            .draw()?;
        Ok(Panel {
            chart,
            occupied: Occupancy::new(x, y),
        })
    }

    /// A line with an optional legend entry, split at missing points.
    pub(super) fn line(
        &mut self,
        points: impl IntoIterator<Item = Option<(f64, f64)>>,
        style: ShapeStyle,
        label: Option<&str>,
    ) -> DrawResult {
        let segs = segments(points);
        for seg in &segs {
            self.occupied.add_polyline(seg);
        }
        let annotated = self
            .chart
            .draw_series(segs.into_iter().map(|s| PathElement::new(s, style)))?;
        if let Some(label) = label {
            annotated
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
        }
        Ok(())
    }

    /// A dashed straight line with an optional legend entry (not counted in the occupancy).
    pub(super) fn dashed(
        &mut self,
        from: (f64, f64),
        to: (f64, f64),
        style: ShapeStyle,
        label: Option<&str>,
    ) -> DrawResult {
        let annotated =
            self.chart
                .draw_series(DashedLineSeries::new(vec![from, to], 9, 6, style))?;
        if let Some(label) = label {
            annotated.label(label).legend(move |(x, y)| {
                DashedPathElement::new(vec![(x, y), (x + 24, y)], 6, 4, style)
            });
        }
        Ok(())
    }

    /// Circles of `radius` pixels at `centres`, with the legend entry `label`.
    pub(super) fn circles(
        &mut self,
        centres: impl IntoIterator<Item = (f64, f64)>,
        radius: i32,
        style: ShapeStyle,
        label: &str,
    ) -> DrawResult {
        self.chart
            .draw_series(centres.into_iter().map(|c| Circle::new(c, radius, style)))?
            .label(label)
            .legend(move |(x, y)| Circle::new((x + 12, y), radius, style));
        Ok(())
    }

    /// The legend, of `entries` lines, in the corner with the fewest data.
    pub(super) fn legend(&mut self, entries: usize) -> DrawResult {
        self.chart
            .configure_series_labels()
            .position(self.occupied.corner(entries))
            .margin(12)
            .label_font(font(LEGEND_SIZE))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK.mix(0.4))
            .draw()?;
        Ok(())
    }
}

/// Splits a polyline at missing points (None) into runs of present ones.
pub(super) fn segments<T>(points: impl IntoIterator<Item = Option<T>>) -> Vec<Vec<T>> {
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

/// Where the data lie in a chart, to put the legend in the emptiest corner.
pub(super) struct Occupancy {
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
    pub(super) fn add_polyline(&mut self, pts: &[(f64, f64)]) {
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

/// A one-pixel black frame around the pixel ranges `(x, y)`.
pub(super) fn draw_frame(root: &Area, (x, y): (&Range<i32>, &Range<i32>)) -> DrawResult {
    root.draw(&Rectangle::new(
        [(x.start, y.start), (x.end - 1, y.end - 1)],
        BLACK.stroke_width(1),
    ))?;
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Colour bar
// ---------------------------------------------------------------------------------------------

/// A vertical colour bar of `axis` (the colour map of [`viridis`]) in `area`, leaving
/// `labels` pixels right of it for the tick labels and `name` (reading upwards) and `bottom`
/// pixels below it. Returns the bar's pixel ranges (x, y).
pub(super) fn draw_colour_bar(
    root: &Area,
    area: &Area,
    axis: Axis,
    name: &str,
    labels: u32,
    bottom: u32,
) -> DrawResult<(Range<i32>, Range<i32>)> {
    let mut bar = ChartBuilder::on(area)
        .margin_bottom(bottom)
        .margin_right(labels)
        .build_cartesian_2d(Axis::lin(0.0, 1.0), axis)?;
    const SLICES: usize = 256;
    bar.draw_series((0..SLICES).map(|k| {
        let f0 = k as f64 / SLICES as f64;
        let f1 = (k + 1) as f64 / SLICES as f64;
        Rectangle::new(
            [(0.0, axis.at(f0)), (1.0, axis.at(f1))],
            viridis(0.5 * (f0 + f1)).filled(),
        )
    }))?;
    let (bx, by) = bar.plotting_area().get_pixel_range();
    draw_frame(root, (&bx, &by))?;
    // Ticks and their labels right of the bar, then the name.
    let tick_style = font(LABEL_SIZE).pos(Pos::new(HPos::Left, VPos::Center));
    let mut widest = 0;
    for v in axis.key_points(BoldPoints(8)) {
        let (_, y) = bar.backend_coord(&(1.0, v));
        root.draw(&PathElement::new(
            vec![(bx.end - 1, y), (bx.end + 5, y)],
            BLACK.stroke_width(1),
        ))?;
        let text = tick_label(&v);
        widest = widest.max(root.estimate_text_size(&text, &tick_style)?.0 as i32);
        root.draw_text(&text, &tick_style, (bx.end + 9, y))?;
    }
    let name_style = font(DESC_SIZE)
        .transform(FontTransform::Rotate270)
        .pos(Pos::new(HPos::Center, VPos::Center));
    let name_size = root.estimate_text_size(name, &font(DESC_SIZE))?;
    let name_x = bx.end + 9 + widest + 10 + name_size.1 as i32 / 2;
    root.draw_text(name, &name_style, (name_x, (by.start + by.end) / 2))?;
    Ok((bx, by))
}

#[cfg(test)]
mod tests {
    use super::super::field_map::field_map;
    use super::super::testing::{Out, bed, field, map};
    use super::*;

    #[test]
    fn png_is_written_atomically_and_only_as_png() {
        let out = Out::new("atomic");
        let b = bed(4, 8);
        let f = field(&b, |r, z| r * z);
        let path = out.path("map.png");
        field_map(&path, &map(&b, &f, "t")).unwrap();
        assert_eq!(out.names(), vec!["map.png".to_string()]);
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
    fn missing_points_split_lines() {
        let pts = [Some(1), None, Some(2), Some(3), None, None];
        assert_eq!(segments(pts), vec![vec![1], vec![2, 3]]);
        assert!(segments([None::<i32>, None]).is_empty());
    }
}
