//! Reading an animated GIF in the tests (shared by `src/plot/movie.rs` and
//! `tests/plot_command.rs`, which include it with `#[path = ...] mod gif;`).

// each including file uses what it needs
#![allow(dead_code)]

use image::AnimationDecoder;
use std::ops::Range;
use std::path::Path;

/// The frames of a GIF, composited as a viewer shows them.
pub fn frames(path: &Path) -> Vec<image::RgbaImage> {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap());
    image::codecs::gif::GifDecoder::new(file)
        .unwrap()
        .into_frames()
        .collect_frames()
        .unwrap()
        .into_iter()
        .map(|f| f.into_buffer())
        .collect()
}

/// Pixels that differ between two frames in columns `cols` and rows `rows`.
pub fn differing(
    a: &image::RgbaImage,
    b: &image::RgbaImage,
    cols: Range<u32>,
    rows: Range<u32>,
) -> usize {
    rows.flat_map(|y| cols.clone().map(move |x| (x, y)))
        .filter(|&(x, y)| a.get_pixel(x, y) != b.get_pixel(x, y))
        .count()
}
