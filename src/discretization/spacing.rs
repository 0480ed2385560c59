//! The cells along one direction of the grid: widths in geometric progression on
//! [0, length], uniform when the ratio is 1 (docs/model.md#grid-and-state).
//!
//! Cell k has the width h0 q^k, q = ratio^(1/(n-1)), so that the last cell is `ratio` times
//! as wide as the first and the widths add up to the length. The faces are the cells'
//! edges and the centres the midpoints of their two faces. The balances take from here
//! every distance and weight they use, precomputed once:
//!
//! ```text
//!   width(k)      face k+1 - face k                     (a cell's extent)
//!   gap(k)        centre k - centre k-1                 (across interior face k)
//!   weights(k)    (w_lower, w_upper), linear interpolation from the two centres to face k
//!   span(k)       centre k+1 - centre k-1, mirrored beyond the walls (centred differences
//!                 of values that live at the centres along this direction)
//!   face_span(k)  face k+1 - face k-1                   (centred differences between faces)
//! ```
//!
//! A uniform spacing computes each of them as the code did before grids could stretch
//! (faces k h, centres (k + 1/2) h, every gap h, every weight exactly 1/2, spans 2 h), so
//! its results are those of that code bit for bit.
//!
//! Faces at x_k = L expm1(k a) / expm1(n a), a = ln q: the positions of a fixed smooth
//! mapping of the fractional index, [`Spacing::position`]. Merging pairs of cells
//! ([`Spacing::coarsened`]) keeps every other face of the same mapping: a geometric grid of
//! ratio q^2 between the same end points.

/// The cells along one direction.
#[derive(Clone, Debug, PartialEq)]
pub struct Spacing {
    n: usize,
    length: f64,
    /// The width of the last cell over the first (1: uniform).
    ratio: f64,
    /// ln q, q the ratio of neighbouring widths: 0 for a uniform spacing.
    stretch: f64,
    /// Built as a uniform spacing (stretch 0).
    uniform: bool,
    faces: Vec<f64>,
    centres: Vec<f64>,
    /// What the balances need at each face (n + 1) and cell (n), kept together so that a
    /// face or a cell of a hot loop looks them up once.
    at_faces: Vec<AtFace>,
    at_cells: Vec<AtCell>,
}

/// The distances and weights at one face of a [`Spacing`] (meaningful at interior faces;
/// at the two ends the gap runs from the centre to the wall).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtFace {
    /// From the centre below to the centre above.
    pub gap: f64,
    /// The linear interpolation weights of the cell below and the cell above.
    pub lower: f64,
    pub upper: f64,
    /// From the face below to the face above.
    pub span: f64,
}

/// The distances at one cell of a [`Spacing`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtCell {
    /// From its lower face to its upper face.
    pub width: f64,
    /// From the centre below to the centre above, mirrored beyond the walls.
    pub span: f64,
}

/// The per-face and per-cell records of the columns `gaps`, `lower`, `upper`, `face_spans`
/// (n + 1 each) and `widths`, `spans` (n each).
fn records(
    gaps: &[f64],
    lower: &[f64],
    upper: &[f64],
    face_spans: &[f64],
    widths: &[f64],
    spans: &[f64],
) -> (Vec<AtFace>, Vec<AtCell>) {
    let faces = (0..gaps.len())
        .map(|k| AtFace {
            gap: gaps[k],
            lower: lower[k],
            upper: upper[k],
            span: face_spans[k],
        })
        .collect();
    let cells = widths
        .iter()
        .zip(spans)
        .map(|(&width, &span)| AtCell { width, span })
        .collect();
    (faces, cells)
}

impl Spacing {
    /// n cells of width length / n.
    pub fn uniform(n: usize, length: f64) -> Self {
        assert!(n >= 1, "a spacing needs a cell");
        let h = length / n as f64;
        let faces: Vec<f64> = (0..=n).map(|k| k as f64 * h).collect();
        let centres = (0..n).map(|k| (k as f64 + 0.5) * h).collect();
        let mut gaps = vec![h; n + 1];
        gaps[0] = 0.5 * h;
        gaps[n] = 0.5 * h;
        let half = vec![0.5; n + 1];
        let (at_faces, at_cells) = records(
            &gaps,
            &half,
            &half,
            &vec![h * 2.0; n + 1],
            &vec![h; n],
            &vec![h * 2.0; n],
        );
        Spacing {
            n,
            length,
            ratio: 1.0,
            stretch: 0.0,
            uniform: true,
            faces,
            centres,
            at_faces,
            at_cells,
        }
    }

    /// n cells on [0, length] whose last is `ratio` times as wide as the first. A ratio of
    /// exactly 1, or a single cell, is the uniform spacing.
    pub fn geometric(n: usize, length: f64, ratio: f64) -> Self {
        assert!(
            ratio.is_finite() && ratio > 0.0,
            "a spacing's ratio must be positive: {ratio}"
        );
        if n < 2 || ratio == 1.0 {
            return Self::uniform(n, length);
        }
        let mut s = Self::of_stretch(n, length, ratio.ln() / (n - 1) as f64);
        s.ratio = ratio;
        s
    }

    /// n cells with widths growing by the factor e^stretch from one to the next.
    fn of_stretch(n: usize, length: f64, stretch: f64) -> Self {
        if n < 2 || stretch == 0.0 {
            return Self::uniform(n, length);
        }
        let denominator = (n as f64 * stretch).exp_m1();
        let mut faces: Vec<f64> = (0..=n)
            .map(|k| length * ((k as f64 * stretch).exp_m1() / denominator))
            .collect();
        faces[0] = 0.0;
        faces[n] = length;
        let widths: Vec<f64> = faces.windows(2).map(|w| w[1] - w[0]).collect();
        let centres: Vec<f64> = faces.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        let mut gaps = vec![0.0; n + 1];
        let (mut lower, mut upper) = (vec![0.0; n + 1], vec![1.0; n + 1]);
        gaps[0] = centres[0];
        gaps[n] = length - centres[n - 1];
        for k in 1..n {
            gaps[k] = centres[k] - centres[k - 1];
            let pair = widths[k - 1] + widths[k];
            lower[k] = widths[k] / pair;
            upper[k] = widths[k - 1] / pair;
        }
        // the centres beyond the walls, mirrored
        let centre = |k: isize| -> f64 {
            if k < 0 {
                -centres[0]
            } else if k as usize >= n {
                2.0 * length - centres[n - 1]
            } else {
                centres[k as usize]
            }
        };
        let spans: Vec<f64> = (0..n as isize)
            .map(|k| centre(k + 1) - centre(k - 1))
            .collect();
        let mut face_spans = vec![0.0; n + 1];
        for k in 1..n {
            face_spans[k] = faces[k + 1] - faces[k - 1];
        }
        let ratio = (stretch * (n - 1) as f64).exp();
        let (at_faces, at_cells) = records(&gaps, &lower, &upper, &face_spans, &widths, &spans);
        Spacing {
            n,
            length,
            ratio,
            stretch,
            uniform: false,
            faces,
            centres,
            at_faces,
            at_cells,
        }
    }

    /// Pairs of cells merged (n even): every other face of the same mapping, the grid the
    /// error estimate compares with.
    pub fn coarsened(&self) -> Self {
        assert!(
            self.n.is_multiple_of(2),
            "only an even number of cells merges in pairs"
        );
        if self.stretch == 0.0 {
            return Self::uniform(self.n / 2, self.length);
        }
        Self::of_stretch(self.n / 2, self.length, 2.0 * self.stretch)
    }

    /// The end ratio, on m cells, of the mapping whose end ratio on n cells is `ratio`:
    /// grids of one family (nested when m / n is a power of 2) have the same mapping, not
    /// the same ratio. 1 stays 1 exactly, and m = n gives `ratio` back.
    pub fn ratio_on(ratio: f64, n: usize, m: usize) -> f64 {
        if ratio == 1.0 || m == n || n < 2 {
            return ratio;
        }
        (ratio.ln() * (n as f64 / (n - 1) as f64) * ((m - 1) as f64 / m as f64)).exp()
    }

    /// Cells along this direction.
    #[inline]
    pub fn count(&self) -> usize {
        self.n
    }
    /// The extent, from 0.
    #[inline]
    pub fn length(&self) -> f64 {
        self.length
    }
    /// The width of the last cell over the first: 1 for a uniform spacing.
    #[inline]
    pub fn ratio(&self) -> f64 {
        self.ratio
    }
    /// All widths equal, built as a uniform spacing.
    #[inline]
    pub fn is_uniform(&self) -> bool {
        self.uniform
    }
    /// The faces, 0 to the length (n + 1).
    #[inline]
    pub fn faces(&self) -> &[f64] {
        &self.faces
    }
    /// The cell centres, each the midpoint of its faces (n).
    #[inline]
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }
    #[inline]
    pub fn face(&self, k: usize) -> f64 {
        self.faces[k]
    }
    #[inline]
    pub fn centre(&self, k: usize) -> f64 {
        self.centres[k]
    }
    /// The distances and weights at face k.
    #[inline]
    pub fn at_face(&self, k: usize) -> &AtFace {
        &self.at_faces[k]
    }
    /// The distances at cell k.
    #[inline]
    pub fn at_cell(&self, k: usize) -> &AtCell {
        &self.at_cells[k]
    }
    /// The width of cell k.
    #[inline]
    pub fn width(&self, k: usize) -> f64 {
        self.at_cells[k].width
    }
    /// From the centre below face k to the centre above it (interior faces).
    #[inline]
    pub fn gap(&self, k: usize) -> f64 {
        self.at_faces[k].gap
    }
    /// The weights (lower cell, upper cell) that interpolate linearly from the two centres
    /// beside interior face k to the face: each cell's weight is the other's share of the
    /// distance between them. (1/2, 1/2) on a uniform spacing.
    #[inline]
    pub fn weights(&self, k: usize) -> (f64, f64) {
        let f = &self.at_faces[k];
        (f.lower, f.upper)
    }
    /// From centre k - 1 to centre k + 1, the centres beyond the walls mirrored in them.
    #[inline]
    pub fn span(&self, k: usize) -> f64 {
        self.at_cells[k].span
    }
    /// From face k - 1 to face k + 1 (interior faces).
    #[inline]
    pub fn face_span(&self, k: usize) -> f64 {
        self.at_faces[k].span
    }

    /// Where the boundary face at the lower (or upper) end lies from the centre of the cell
    /// next to it, as a fraction of the distance between that centre and the next one in:
    /// w0 / (w0 + w1), 1/2 on a uniform spacing. None with a single cell.
    pub fn boundary_reach(&self, upper: bool) -> Option<f64> {
        if self.n < 2 {
            return None;
        }
        let (w0, w1) = if upper {
            (self.width(self.n - 1), self.width(self.n - 2))
        } else {
            (self.width(0), self.width(1))
        };
        Some(if self.stretch == 0.0 {
            0.5
        } else {
            w0 / (w0 + w1)
        })
    }

    /// The coordinate at the fractional face index `xi` (0 to n) on the grid's mapping:
    /// face k at xi = k, and the same smooth function between them, so that a position
    /// found by interpolating in the index (the roll's eye) keeps its accuracy.
    pub fn position(&self, xi: f64) -> f64 {
        if self.stretch == 0.0 {
            return xi * (self.length / self.n as f64);
        }
        self.length * ((xi * self.stretch).exp_m1() / (self.n as f64 * self.stretch).exp_m1())
    }

    /// The integral over the length of a function whose cell values are `values`, by the
    /// midpoint rule: sum v_k w_k (on a uniform spacing (sum v_k) h, as the uniform code
    /// summed it).
    pub fn integrate(&self, values: &[f64]) -> f64 {
        if self.stretch == 0.0 {
            return values.iter().sum::<f64>() * self.width(0);
        }
        values
            .iter()
            .zip(&self.at_cells)
            .map(|(v, c)| v * c.width)
            .sum()
    }

    /// The fractional centre index of the coordinate x: k + t where x lies between centres
    /// k and k + 1, a fraction t of the way (linear between centres; below the first centre
    /// or above the last it continues the end pair's line).
    pub fn centre_index(&self, x: f64) -> f64 {
        if self.stretch == 0.0 {
            return x / (self.length / self.n as f64) - 0.5;
        }
        if self.n < 2 {
            return 0.0;
        }
        let k = self
            .centres
            .partition_point(|&c| c <= x)
            .clamp(1, self.n - 1)
            - 1;
        k as f64 + (x - self.centres[k]) / (self.centres[k + 1] - self.centres[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
    }

    /// The widths grow geometrically to the asked ratio and fill the length; centres are
    /// midpoints; gaps, spans, weights and the boundary reach follow from them.
    #[test]
    fn geometric_spacing_has_the_ratio_and_fills_the_length() {
        let s = Spacing::geometric(9, 30.0, 4.0);
        assert_eq!(s.count(), 9);
        assert_eq!((s.face(0), s.face(9)), (0.0, 30.0));
        assert!(
            close(s.width(8) / s.width(0), 4.0),
            "{}",
            s.width(8) / s.width(0)
        );
        let q = 4f64.powf(1.0 / 8.0);
        for k in 1..9 {
            assert!(close(s.width(k) / s.width(k - 1), q));
            assert!(close(s.gap(k), 0.5 * (s.width(k - 1) + s.width(k))));
            let (lo, up) = s.weights(k);
            // linear interpolation from the centres reproduces x itself at the face
            assert!(close(lo * s.centre(k - 1) + up * s.centre(k), s.face(k)));
            assert!(close(lo + up, 1.0));
            assert!(close(s.face_span(k), s.width(k - 1) + s.width(k)));
        }
        assert!(close((0..9).map(|k| s.width(k)).sum::<f64>(), 30.0));
        assert!(close(s.integrate(&[1.0; 9]), 30.0));
        for k in 0..9 {
            assert!(close(s.centre(k), 0.5 * (s.face(k) + s.face(k + 1))));
            assert!(close(s.position(k as f64), s.face(k)));
        }
        assert!(close(s.span(0), s.centre(1) + s.centre(0)));
        assert!(close(s.span(8), 60.0 - s.centre(8) - s.centre(7)));
        let reach = s.boundary_reach(false).unwrap();
        assert!(close(reach, s.width(0) / (s.width(0) + s.width(1))));
        assert!(close(s.centre_index(s.centre(3)), 3.0));
        assert!(close(
            s.centre_index(0.5 * (s.centre(3) + s.centre(4))),
            3.5
        ));
        // refined toward the upper end
        let wall = Spacing::geometric(6, 14.5, 0.5);
        assert!(close(wall.width(5) / wall.width(0), 0.5));
        assert!(wall.width(5) < wall.width(4));
    }

    /// A ratio of 1 is the uniform spacing, whose numbers are those of k h exactly.
    #[test]
    fn ratio_one_is_uniform_bit_for_bit() {
        let s = Spacing::geometric(36, 30.0, 1.0);
        assert_eq!(s, Spacing::uniform(36, 30.0));
        let h = 30.0 / 36.0;
        for k in 0..36 {
            assert_eq!(s.face(k), k as f64 * h);
            assert_eq!(s.centre(k), (k as f64 + 0.5) * h);
            assert_eq!(s.width(k), h);
            assert_eq!(s.span(k), h * 2.0);
            assert_eq!(s.position(k as f64 + 0.25), (k as f64 + 0.25) * h);
        }
        for k in 1..36 {
            assert_eq!(
                (s.gap(k), s.weights(k), s.face_span(k)),
                (h, (0.5, 0.5), h * 2.0)
            );
        }
        assert_eq!(s.boundary_reach(true), Some(0.5));
        assert_eq!(s.coarsened(), Spacing::uniform(18, 30.0));
    }

    /// Merging pairs keeps every other face exactly, with ratio q^2; the family's ratio on
    /// another number of cells is that of the same mapping.
    #[test]
    fn merging_pairs_keeps_every_other_face() {
        let fine = Spacing::geometric(36, 30.0, 4.0);
        let coarse = fine.coarsened();
        assert_eq!(coarse.count(), 18);
        for k in 0..=18 {
            assert_eq!(coarse.face(k), fine.face(2 * k), "face {k}");
        }
        let q = fine.width(1) / fine.width(0);
        assert!(close(coarse.width(1) / coarse.width(0), q * q));
        assert!(close(coarse.ratio(), 4f64.powf(34.0 / 35.0)));
        let r18 = Spacing::ratio_on(4.0, 36, 18);
        assert!(close(r18, coarse.ratio()));
        let again = Spacing::geometric(18, 30.0, r18);
        for k in 0..=18 {
            assert!(close(again.face(k), coarse.face(k)));
        }
        assert_eq!(Spacing::ratio_on(1.0, 36, 18), 1.0);
        assert_eq!(Spacing::ratio_on(4.0, 36, 36), 4.0);
    }
}
