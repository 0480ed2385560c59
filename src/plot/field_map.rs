//! Field maps: one field over the r-z plane in the physical aspect of the box, with a colour
//! bar, optional velocity arrows and the eye of the roll.

use std::ops::Range;
use std::path::Path;

use ndarray::Array2;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::axis::{Axis, Num, extent, fmt_num};
use super::canvas::{
    Area, DrawResult, LABEL_SIZE, MISSING, PlotError, check_box, draw_colour_bar, draw_frame,
    draw_title, font, in_box, input_error, mesh, render, segments, viridis, within,
};

/// Speeds at or below this (in sqrt(g d)) everywhere count as a quiescent bed: a field map then
/// draws no arrows and says "no flow".
pub const NO_FLOW_SPEED: f64 = 1e-8;

/// Arrows are drawn only where the speed is at least this fraction of the largest speed.
pub const ARROW_CUTOFF: f64 = 1e-3;

/// A map of one field over the r-z plane (like Figs 9-10 of the paper): r* horizontal,
/// z* vertical, in the physical aspect of the box.
pub struct FieldMap<'a> {
    pub title: String,
    /// Cell-centre coordinates, r* (len nr) and z* (len nz).
    pub r: &'a [f64],
    pub z: &'a [f64],
    /// The cells' faces, r* (len nr + 1) and z* (len nz + 1), from 0 to the box's radius and
    /// height: each cell is drawn with its own size, which on a stretched grid is not the
    /// midpoint of its neighbours' centres.
    pub r_faces: &'a [f64],
    pub z_faces: &'a [f64],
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
    /// The eye's path (r*, z*), drawn as a line (e.g. up to the eye of a movie's frame);
    /// empty: none. A non-finite point breaks the line.
    pub eye_path: &'a [(f64, f64)],
}

/// Where a field map's parts lie, in pixels (for tests).
#[derive(Clone, Debug)]
#[cfg_attr(not(test), allow(dead_code))]
pub(super) struct FieldLayout {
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

/// Writes a map of `m.colour` over the r-z plane, with optional velocity arrows and eye.
pub fn field_map(path: &Path, m: &FieldMap) -> Result<(), PlotError> {
    draw_field_map(path, m).map(|_| ())
}

fn draw_field_map(path: &Path, m: &FieldMap) -> Result<FieldLayout, PlotError> {
    let s = scales(path, m)?;
    render(path, map_size(m, s.note), |root| draw_on(root, m, &s))
}

/// What a field map's drawing needs beyond its data, found by [`scales`] from the data
/// (a movie sets some of it for all its frames alike).
pub(super) struct Scales {
    pub(super) title: String,
    pub(super) colour_axis: Axis,
    /// The largest speed, with velocity.
    max_speed: Option<f64>,
    no_flow: bool,
    eye: Option<(f64, f64)>,
    /// The pixel speed drawn as the longest arrow; `None`: this map's own largest.
    pub(super) arrow_pixel_speed: Option<f64>,
    /// Room for the arrows' note under the plot.
    pub(super) note: bool,
}

/// Checks a field map's data and finds its scales.
pub(super) fn scales(path: &Path, m: &FieldMap) -> Result<Scales, PlotError> {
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
    if !m.r.iter().all(|r| within(*r, m.radius)) || !m.z.iter().all(|z| within(*z, m.height)) {
        return Err(input_error(
            path,
            "cell centres must be finite and inside the box",
        ));
    }
    for (name, faces, centres, wall) in [
        ("r", m.r_faces, m.r, m.radius),
        ("z", m.z_faces, m.z, m.height),
    ] {
        let ordered = faces.len() == centres.len() + 1
            && faces.first() == Some(&0.0)
            && faces
                .last()
                .is_some_and(|&f| (f - wall).abs() <= 1e-12 * wall)
            && centres
                .iter()
                .enumerate()
                .all(|(k, &c)| faces[k] < c && c < faces[k + 1]);
        if !ordered {
            return Err(input_error(
                path,
                format!(
                    "the {} {name} faces must run from 0 to {wall} around the {} cell centres",
                    faces.len(),
                    centres.len()
                ),
            ));
        }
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
    let (lo, hi) = extent(m.colour.iter().copied(), m.log_colour).ok_or_else(|| {
        let which = if m.log_colour {
            "positive finite"
        } else {
            "finite"
        };
        let what = format!("colour field '{}' has no {which} values", m.colour_label);
        input_error(path, what)
    })?;
    // Colours span exactly the data (the fit's padding is for line plots) unless it is
    // constant.
    let colour_axis = if hi > lo {
        Axis {
            lo,
            hi,
            log: m.log_colour,
        }
    } else {
        Axis::fit([lo], m.log_colour, false).expect("a finite value")
    };
    let eye = m.eye.filter(|(r, z)| r.is_finite() && z.is_finite());
    if let Some((r, z)) = eye
        && !in_box((r, z), m.radius, m.height)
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
    Ok(Scales {
        title,
        colour_axis,
        max_speed,
        no_flow,
        eye,
        arrow_pixel_speed: None,
        note: max_speed.is_some() && !no_flow,
    })
}

const FM_NOTE: u32 = 26;

/// The image size of a field map of `m`'s box, with room for the arrows' note or not.
pub(super) fn map_size(m: &FieldMap, note: bool) -> (u32, u32) {
    let (_, ph) = field_plot_size(m.radius, m.height);
    let note_h = if note { FM_NOTE } else { 0 };
    (FM_WIDTH, FM_TITLE + ph + FM_BOTTOM + note_h + FM_MARGIN)
}

/// Where the arrows go: pixels per unit of r and z, the smallest cell in pixels, and the
/// stride between arrows in cells.
struct ArrowGrid {
    sx: f64,
    sy: f64,
    cell_px: f64,
    stride: usize,
}

impl ArrowGrid {
    fn of(m: &FieldMap) -> Self {
        let (pw, ph) = field_plot_size(m.radius, m.height);
        let sx = f64::from(pw) / m.radius;
        let sy = f64::from(ph) / m.height;
        let min_gap = |f: &[f64], s: f64| {
            f.windows(2)
                .map(|w| (w[1] - w[0]) * s)
                .fold(f64::INFINITY, f64::min)
        };
        let cell_px = min_gap(m.r_faces, sx).min(min_gap(m.z_faces, sy));
        // At most one arrow per ~18 px, so that fine grids stay readable.
        let stride = ((18.0 / cell_px).ceil() as usize).max(1);
        ArrowGrid {
            sx,
            sy,
            cell_px,
            stride,
        }
    }

    /// The largest pixel speed of the cells that get arrows (0 without velocity).
    pub(super) fn largest(&self, m: &FieldMap) -> f64 {
        let Some((ur, uz)) = m.velocity else {
            return 0.0;
        };
        let (nz, nr) = m.colour.dim();
        let stride = self.stride;
        (0..nz)
            .step_by(stride)
            .flat_map(|j| (0..nr).step_by(stride).map(move |i| (i, j)))
            .map(|(i, j)| (ur[[j, i]] * self.sx).hypot(uz[[j, i]] * self.sy))
            .filter(|p| p.is_finite())
            .fold(0.0, f64::max)
    }
}

/// The pixel speed of the longest arrow of a map of `m`: its own largest.
pub(super) fn largest_pixel_speed(m: &FieldMap) -> f64 {
    ArrowGrid::of(m).largest(m)
}

/// Draws the field map `m` with its scales `s` on `root`, of [`map_size`].
pub(super) fn draw_on(root: &Area, m: &FieldMap, s: &Scales) -> DrawResult<FieldLayout> {
    let (nz, nr) = m.colour.dim();
    let (title, colour_axis, eye, no_flow) = (&s.title, s.colour_axis, s.eye, s.no_flow);
    let (pw, ph) = field_plot_size(m.radius, m.height);
    let note_h = if s.note { FM_NOTE } else { 0 };
    let used = FM_LEFT + pw + FM_BAR_GAP + FM_BAR_WIDTH + FM_BAR_LABELS;
    let x0 = (FM_WIDTH.saturating_sub(used) / 2).max(FM_MARGIN) as i32;
    let size = map_size(m, s.note);
    {
        draw_title(root, title)?;

        // The map.
        let area = root
            .clone()
            .shrink((x0, FM_TITLE as i32), (FM_LEFT + pw, ph + FM_BOTTOM));
        let mut chart = ChartBuilder::on(&area)
            .x_label_area_size(FM_BOTTOM)
            .y_label_area_size(FM_LEFT)
            .build_cartesian_2d(Axis::lin(0.0, m.radius), Axis::lin(0.0, m.height))?;
        let (rf, zf) = (m.r_faces, m.z_faces);
        let cell_colour = |v: f64| {
            if v.is_finite() && (!m.log_colour || v > 0.0) {
                viridis(colour_axis.frac(v))
            } else {
                MISSING
            }
        };
        chart.draw_series((0..nz).flat_map(|j| {
            (0..nr).map(move |i| {
                Rectangle::new(
                    [(rf[i], zf[j]), (rf[i + 1], zf[j + 1])],
                    cell_colour(m.colour[[j, i]]).filled(),
                )
            })
        }))?;
        mesh(&mut chart, "r / d", "z / d")
            .disable_mesh()
            .x_labels(6)
            .y_labels(10)
            .draw()?;
        let (px, py) = chart.plotting_area().get_pixel_range();
        draw_frame(root, (&px, &py))?;

        // Arrows.
        let mut arrows = 0;
        if let (Some((ur, uz)), Some(vmax)) = (m.velocity, s.max_speed)
            && !no_flow
        {
            let grid = ArrowGrid::of(m);
            let (sx, sy, cell_px, stride) = (grid.sx, grid.sy, grid.cell_px, grid.stride);
            let pmax = s.arrow_pixel_speed.unwrap_or_else(|| grid.largest(m));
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
            let note = format!("arrows: largest |u| = {} √(g d)", fmt_num(vmax, Num::Value));
            root.draw_text(
                &note,
                &font(LABEL_SIZE).pos(Pos::new(HPos::Center, VPos::Bottom)),
                (
                    (px.start + px.end) / 2,
                    py.end + (FM_BOTTOM + note_h) as i32 - 2,
                ),
            )?;
        }

        // The eye's path, under its marker.
        let on_path = |&(r, z): &(f64, f64)| in_box((r, z), m.radius, m.height).then_some((r, z));
        for run in segments(m.eye_path.iter().map(on_path)) {
            let pixels: Vec<(i32, i32)> = run.iter().map(|p| chart.backend_coord(p)).collect();
            for (colour, width) in [(BLACK, 4), (WHITE, 2)] {
                root.draw(&PathElement::new(
                    pixels.clone(),
                    colour.stroke_width(width),
                ))?;
            }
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
            let text = format!(
                "eye ({}, {})",
                fmt_num(r, Num::Value),
                fmt_num(z, Num::Value)
            );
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
        let (bxr, byr) = draw_colour_bar(
            root,
            &bar_area,
            colour_axis,
            &m.colour_label,
            FM_BAR_LABELS,
            FM_BOTTOM,
        )?;

        Ok(FieldLayout {
            size,
            plot: (px, py),
            bar: (bxr, byr),
            title: title.clone(),
            arrows,
            colour_axis,
        })
    }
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

#[cfg(test)]
mod tests {
    use super::super::testing::{Bed, Out, bed, dark_pixels, field, load, map};
    use super::*;
    use std::f64::consts::PI;

    fn close(a: [u8; 3], b: RGBColor, tol: i32) -> bool {
        (i32::from(a[0]) - i32::from(b.0)).abs() <= tol
            && (i32::from(a[1]) - i32::from(b.1)).abs() <= tol
            && (i32::from(a[2]) - i32::from(b.2)).abs() <= tol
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

    /// On a stretched grid every cell is drawn with its own size: the thick top cell of a
    /// grid refined toward the base starts at its real lower face, well below the midpoint
    /// of its centre and the one under it (where cells built from the centres would start),
    /// and the thin bottom row ends at its real face. Faces that do not bracket the centres
    /// are refused.
    #[test]
    fn stretched_cells_are_drawn_with_their_own_sizes() {
        let out = Out::new("field_map_stretched");
        let b = Bed::stretched(5, 6, 12.5, 25.0, 0.5, 8.0);
        // the top cell at the colour map's high end, the rest low; the bottom row between
        let f = Array2::from_shape_fn((6, 5), |(j, _)| match j {
            5 => 1.0,
            0 => 0.5,
            _ => 0.0,
        });
        let path = out.path("stretched.png");
        let l = draw_field_map(&path, &map(&b, &f, "stretched")).unwrap();
        let img = load(&path);
        let (px, py) = &l.plot;
        let pixel = |r: f64, z: f64| {
            let x = f64::from(px.start) + r / b.radius * f64::from(px.end - px.start);
            let y = f64::from(py.end) - z / b.height * f64::from(py.end - py.start);
            img.get_pixel(x as u32, y as u32).0
        };
        let (top_face, midpoint) = (b.z_faces[5], 0.5 * (b.z[4] + b.z[5]));
        assert!(midpoint - top_face > 0.5, "{top_face} {midpoint}");
        let r = b.r[2];
        let above = 0.5 * (top_face + midpoint);
        assert!(
            close(pixel(r, above), viridis(1.0), 3),
            "{:?}",
            pixel(r, above)
        );
        assert!(close(pixel(r, top_face - 0.3), viridis(0.0), 3));
        // the bottom row, 0.5 of the colour scale, up to its own face
        let bottom = b.z_faces[1];
        assert!(close(pixel(r, 0.8 * bottom), viridis(0.5), 3));
        assert!(close(pixel(r, bottom + 0.3), viridis(0.0), 3));
        // and the wall column, thinner than the axis column
        assert!(b.r_faces[5] - b.r_faces[4] < b.r_faces[1] - b.r_faces[0]);
        let mut wrong = map(&b, &f, "wrong");
        let shifted: Vec<f64> = b.z_faces.iter().map(|z| z * 0.5).collect();
        wrong.z_faces = &shifted;
        let e = field_map(&out.path("wrong.png"), &wrong).unwrap_err();
        assert!(e.to_string().contains("z faces"), "{e}");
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
        assert_eq!(out.names(), vec!["holes.png".to_string()]);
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

        let wide = Bed::uniform(40, 8, 50.0, 10.0);
        let f = field(&wide, |r, z| r * z);
        let path = out.path("wide.png");
        let l = draw_field_map(&path, &map(&wide, &f, "wide")).unwrap();
        assert_eq!(load(&path).dimensions(), l.size);
        assert_eq!(l.size.0, 800);
        assert!(l.plot.0.len() > 400 && l.plot.1.len() >= 200);
    }
}
