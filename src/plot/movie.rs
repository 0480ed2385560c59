//! Movies: field maps as the frames of an animated GIF, drawn alike (one colour scale and
//! one arrow scale for all, so that the frames compare), e.g. a run's snapshots.
//!
//! The GIF is written with the `gif` crate: every frame is drawn into an RGB buffer and
//! indexed in one palette shared by all frames (the colour map and greys), and a frame
//! stores only the pixels that differ from the frame before (the others transparent), so
//! colours do not shift between frames and a steady stretch costs almost nothing.

use std::collections::HashMap;
use std::path::Path;

use super::axis::Axis;
use super::canvas::{DrawResult, PlotError, input_error, render_rgb, viridis, write_image};
use super::field_map::{FieldMap, draw_on, largest_pixel_speed, map_size, scales};

/// How long each frame shows, in hundredths of a second, and the last one.
pub const FRAME_DELAY_CS: u16 = 10;
pub const LAST_FRAME_DELAY_CS: u16 = 200;

/// The palette: index 0 is the transparent "unchanged" pixel, then greys, then the colour
/// map.
const GREYS: usize = 64;
const TRANSPARENT: u8 = 0;

fn palette() -> Vec<[u8; 3]> {
    let mut p = vec![[255, 0, 255]];
    p.extend((0..GREYS).map(|k| {
        let g = (k * 255 / (GREYS - 1)) as u8;
        [g, g, g]
    }));
    let maps = 256 - p.len();
    p.extend((0..maps).map(|k| {
        let c = viridis(k as f64 / (maps - 1) as f64);
        [c.0, c.1, c.2]
    }));
    p
}

/// Maps RGB pixels to the nearest palette entry (never the transparent one), remembering
/// the colours it has seen.
struct Indexer {
    palette: Vec<[u8; 3]>,
    seen: HashMap<[u8; 3], u8>,
}

impl Indexer {
    fn new() -> Self {
        Indexer {
            palette: palette(),
            seen: HashMap::new(),
        }
    }

    fn index(&mut self, c: [u8; 3]) -> u8 {
        let palette = &self.palette;
        *self.seen.entry(c).or_insert_with(|| {
            let d = |p: &[u8; 3]| -> i32 {
                (0..3)
                    .map(|k| (i32::from(p[k]) - i32::from(c[k])).pow(2))
                    .sum()
            };
            (1..palette.len())
                .min_by_key(|&k| d(&palette[k]))
                .expect("a palette") as u8
        })
    }
}

/// The part of `frame` (indices, `width` wide) that differs from `before`, as (left, top,
/// width, height) and its indices with the unchanged pixels transparent; the whole frame
/// when there is none before it.
fn changed(
    frame: &[u8],
    before: Option<&[u8]>,
    width: usize,
) -> ((usize, usize, usize, usize), Vec<u8>) {
    let height = frame.len() / width;
    let Some(before) = before else {
        return ((0, 0, width, height), frame.to_vec());
    };
    let (mut x0, mut y0, mut x1, mut y1) = (width, height, 0, 0);
    for (k, (a, b)) in frame.iter().zip(before).enumerate() {
        if a != b {
            let (x, y) = (k % width, k / width);
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1));
        }
    }
    if x1 == 0 {
        // nothing changed: one transparent pixel
        return ((0, 0, 1, 1), vec![TRANSPARENT]);
    }
    let mut out = Vec::with_capacity((x1 - x0) * (y1 - y0));
    for y in y0..y1 {
        for x in x0..x1 {
            let k = y * width + x;
            out.push(if frame[k] == before[k] {
                TRANSPARENT
            } else {
                frame[k]
            });
        }
    }
    ((x0, y0, x1 - x0, y1 - y0), out)
}

/// Writes the field maps `frames` as an animated GIF `path` (its name must end in .gif),
/// in order, [`FRAME_DELAY_CS`] each and the last [`LAST_FRAME_DELAY_CS`], looping. The
/// frames must be of one grid and box; their colours share one scale (the union of their
/// ranges) and their arrows one length scale (the fastest frame's longest arrow is 0.9 of a
/// cell), so a roll that forms is seen to grow.
pub fn movie(path: &Path, frames: &[FieldMap]) -> Result<(), PlotError> {
    let first = frames
        .first()
        .ok_or_else(|| input_error(path, "a movie needs at least one frame"))?;
    for (k, f) in frames.iter().enumerate() {
        let same = f.r == first.r
            && f.z == first.z
            && f.radius == first.radius
            && f.height == first.height
            && f.log_colour == first.log_colour;
        if !same {
            return Err(input_error(
                path,
                format!("frame {k} is not of the grid and box of the first"),
            ));
        }
    }
    let mut all = frames
        .iter()
        .map(|f| scales(path, f))
        .collect::<Result<Vec<_>, _>>()?;
    let lo = all
        .iter()
        .map(|s| s.colour_axis.lo)
        .fold(f64::INFINITY, f64::min);
    let hi = all
        .iter()
        .map(|s| s.colour_axis.hi)
        .fold(f64::NEG_INFINITY, f64::max);
    let colour_axis = Axis {
        lo,
        hi,
        log: first.log_colour,
    };
    let fastest = frames.iter().map(largest_pixel_speed).fold(0.0, f64::max);
    let note = frames.iter().any(|f| f.velocity.is_some());
    for s in &mut all {
        s.colour_axis = colour_axis;
        s.arrow_pixel_speed = Some(fastest);
        s.note = note;
    }
    let size = map_size(first, note);
    let (w, h) = (size.0 as usize, size.1 as usize);
    if w > usize::from(u16::MAX) || h > usize::from(u16::MAX) {
        return Err(input_error(
            path,
            format!("{w} x {h} pixels is too large for a GIF"),
        ));
    }
    write_image(path, "gif", |tmp| -> DrawResult {
        let file = std::io::BufWriter::new(std::fs::File::create(tmp)?);
        let mut indexer = Indexer::new();
        let flat: Vec<u8> = indexer.palette.iter().flatten().copied().collect();
        let mut gif = gif::Encoder::new(file, w as u16, h as u16, &flat)?;
        gif.set_repeat(gif::Repeat::Infinite)?;
        let mut rgb = vec![0u8; 3 * w * h];
        let mut before: Option<Vec<u8>> = None;
        for (k, (f, s)) in frames.iter().zip(&all).enumerate() {
            render_rgb(&mut rgb, size, |root| draw_on(root, f, s).map(|_| ()))?;
            let indices: Vec<u8> = rgb
                .chunks_exact(3)
                .map(|p| indexer.index([p[0], p[1], p[2]]))
                .collect();
            let ((left, top, width, height), buffer) = changed(&indices, before.as_deref(), w);
            let delay = if k + 1 == frames.len() {
                LAST_FRAME_DELAY_CS
            } else {
                FRAME_DELAY_CS
            };
            gif.write_frame(&gif::Frame {
                delay,
                dispose: gif::DisposalMethod::Keep,
                transparent: Some(TRANSPARENT),
                left: left as u16,
                top: top as u16,
                width: width as u16,
                height: height as u16,
                buffer: buffer.into(),
                ..gif::Frame::default()
            })?;
            before = Some(indices);
        }
        gif.into_inner()?;
        Ok(())
    })
}

#[cfg(test)]
#[path = "../../tests/common/gif.rs"]
mod decoded;

#[cfg(test)]
mod tests {
    use super::super::testing::{Out, bed, field, map};
    use super::decoded::{differing, frames as decode};
    use super::*;

    #[test]
    fn frames_are_the_maps_in_order_on_one_colour_scale_with_their_own_titles() {
        let out = Out::new("movie");
        let b = bed(8, 16);
        // a bed that densifies at the wall (r* > 6) over three frames, the last two the same;
        // at r* < 6 it is the same in every frame
        let etas: Vec<_> = [0.0, 0.1, 0.2, 0.2]
            .iter()
            .map(|a| field(&b, |r, z| 0.3 + a * (r - 6.0).max(0.0) / 6.5 - 0.005 * z))
            .collect();
        let ur = field(&b, |r, z| 0.01 * (r / 12.5) * (z - 12.5));
        let uz = field(&b, |r, _| -0.01 * (r / 12.5 - 0.5));
        let path_so_far = [(10.0, 3.0), (9.0, 4.0), (9.0, 4.0)];
        let times = [0.1, 1.0, 10.0, 10.0];
        let frames: Vec<FieldMap> = etas
            .iter()
            .enumerate()
            .map(|(k, eta)| {
                let mut m = map(&b, eta, &format!("bed: t* = {}", times[k]));
                if k > 0 {
                    m.velocity = Some((&ur, &uz));
                    m.eye = Some(path_so_far[k - 1]);
                    m.eye_path = &path_so_far[..k];
                }
                m
            })
            .collect();
        let path = out.path("movie.gif");
        movie(&path, &frames).unwrap();
        assert_eq!(out.names(), ["movie.gif"], "no temporary file is left");
        let d = decode(&path);
        assert_eq!(d.len(), 4);
        let (w, h) = map_size(&frames[0], true);
        assert_eq!(d[0].dimensions(), (w, h));
        // the title band (the time) differs from frame to frame while the time changes
        let band = 0..62;
        assert!(differing(&d[0], &d[1], 0..w, band.clone()) > 50);
        assert!(differing(&d[1], &d[2], 0..w, band.clone()) > 50);
        assert_eq!(differing(&d[2], &d[3], 0..w, band), 0);
        // the box (plot x 112..612, y 62..1062 here): r* > 6 changes from frame 1 to 2, and
        // r* < 6, the same eta under the same arrows, keeps its colours (one colour scale)
        assert!(differing(&d[1], &d[2], 400..600, 100..800) > 1000);
        assert_eq!(differing(&d[1], &d[2], 120..340, 100..800), 0);
        // the last frame repeats the one before it exactly
        assert_eq!(differing(&d[2], &d[3], 0..w, 0..h), 0);
    }

    #[test]
    fn a_frame_stores_what_changed() {
        let before = [1, 1, 1, 1, 1, 1];
        assert_eq!(changed(&before, Some(&before), 3), ((0, 0, 1, 1), vec![0]));
        let after = [1, 1, 1, 1, 2, 1];
        assert_eq!(changed(&after, Some(&before), 3), ((1, 1, 1, 1), vec![2]));
        let after = [3, 1, 1, 1, 2, 1];
        assert_eq!(
            changed(&after, Some(&before), 3),
            ((0, 0, 2, 2), vec![3, TRANSPARENT, TRANSPARENT, 2])
        );
        assert_eq!(changed(&after, None, 3), ((0, 0, 3, 2), after.to_vec()));
    }

    #[test]
    fn a_movie_refuses_no_frames_mixed_grids_and_other_names() {
        let out = Out::new("movie_errors");
        let (b, c) = (bed(8, 16), bed(4, 8));
        let (f, g) = (field(&b, |r, _| r), field(&c, |r, _| r));
        let e = movie(&out.path("none.gif"), &[]).unwrap_err();
        assert!(e.to_string().contains("at least one frame"), "{e}");
        let e = movie(
            &out.path("mixed.gif"),
            &[map(&b, &f, "a"), map(&c, &g, "b")],
        )
        .unwrap_err();
        assert!(e.to_string().contains("frame 1"), "{e}");
        let e = movie(&out.path("movie.png"), &[map(&b, &f, "a")]).unwrap_err();
        assert!(e.to_string().contains(".gif"), "{e}");
        assert!(out.names().is_empty());
    }
}
