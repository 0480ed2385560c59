//! Helpers of the plot tests: where their PNGs go, decoding them, and a bed to draw.

use std::ops::Range;
use std::path::{Path, PathBuf};

use image::RgbImage;
use ndarray::Array2;

use super::FieldMap;

/// Where test PNGs go: `VIBROBED_PLOT_KEEP` (to look at them) or a temporary directory.
pub(super) struct Out {
    dir: PathBuf,
    _tmp: Option<tempfile::TempDir>,
}

impl Out {
    pub(super) fn new(test: &str) -> Self {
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
    pub(super) fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }
    /// The names of the files in the directory.
    pub(super) fn names(&self) -> Vec<String> {
        std::fs::read_dir(&self.dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect()
    }
}

pub(super) fn load(path: &Path) -> RgbImage {
    image::open(path).unwrap().to_rgb8()
}

/// Pixels in rows `rows` and columns `cols` that are clearly darker than the background.
pub(super) fn dark_pixels(img: &RgbImage, cols: Range<u32>, rows: Range<u32>) -> usize {
    rows.flat_map(|y| cols.clone().map(move |x| (x, y)))
        .filter(|(x, y)| {
            let p = img.get_pixel(*x, *y).0;
            p.iter().map(|c| u32::from(*c)).sum::<u32>() < 3 * 128
        })
        .count()
}

pub(super) struct Bed {
    pub(super) r: Vec<f64>,
    pub(super) z: Vec<f64>,
    pub(super) r_faces: Vec<f64>,
    pub(super) z_faces: Vec<f64>,
    pub(super) radius: f64,
    pub(super) height: f64,
}

impl Bed {
    /// nr x nz uniform cells on [0, radius] x [0, height].
    pub(super) fn uniform(nr: usize, nz: usize, radius: f64, height: f64) -> Bed {
        Self::stretched(nr, nz, radius, height, 1.0, 1.0)
    }

    /// The same with the cells of a grid stretched by `r_ratio` and `z_ratio`.
    pub(super) fn stretched(
        nr: usize,
        nz: usize,
        radius: f64,
        height: f64,
        r_ratio: f64,
        z_ratio: f64,
    ) -> Bed {
        use crate::discretization::spacing::Spacing;
        let (r, z) = (
            Spacing::geometric(nr, radius, r_ratio),
            Spacing::geometric(nz, height, z_ratio),
        );
        Bed {
            r: r.centres().to_vec(),
            z: z.centres().to_vec(),
            r_faces: r.faces().to_vec(),
            z_faces: z.faces().to_vec(),
            radius,
            height,
        }
    }
}

pub(super) fn bed(nr: usize, nz: usize) -> Bed {
    Bed::uniform(nr, nz, 12.5, 25.0)
}

pub(super) fn field(b: &Bed, f: impl Fn(f64, f64) -> f64) -> Array2<f64> {
    Array2::from_shape_fn((b.z.len(), b.r.len()), |(j, i)| f(b.r[i], b.z[j]))
}

pub(super) fn map<'a>(b: &'a Bed, colour: &'a Array2<f64>, title: &str) -> FieldMap<'a> {
    FieldMap {
        title: title.into(),
        r: &b.r,
        z: &b.z,
        r_faces: &b.r_faces,
        z_faces: &b.z_faces,
        radius: b.radius,
        height: b.height,
        colour,
        colour_label: "packing fraction η".into(),
        log_colour: false,
        velocity: None,
        eye: None,
        eye_path: &[],
    }
}
