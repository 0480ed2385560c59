//! Runs held to particle data (issue #14, README "The rarefied top of the bed"): the
//! steady states of run files averaged onto a particle simulation's ring bins, and the
//! quantities the particle study compares, measured the same way on both.
//!
//! ```text
//! vibrobed band --particles BINS.csv RUN.h5 [RUN.h5 ...] [--z 1.5,10]
//! ```
//!
//! The bins are rings r_lo <= r < r_hi, z_lo <= z < z_hi (z above the base, in the
//! container's frame), as `examples/particles.rs` writes them: a CSV with a header naming
//! at least `r_lo, r_hi, z_lo, z_hi, eta, T, u_z` (u_z the mean vertical velocity
//! relative to the container, T the mean square velocity fluctuation / 3 of the bin's
//! particles). A run's cells are averaged onto the bins as particles average: eta by
//! volume, u_z and T by mass (each cell split 8 x 8, r-weighted). On the bins, for the
//! particles and every run alike:
//!
//! - max |u_z| / sqrt(T) over the bins whose centres lie in the band;
//! - the roll's eye: the extremum of the Stokes stream function of the mass flux, psi =
//!   sum over the rings inside r of n u_z (r_hi^2 - r_lo^2) / 2, at the ring edges of each
//!   row (less the row's net flux, as in [`crate::diagnostics::stream_function`]), refined
//!   by a parabola through the extremum and its neighbours along r and along z;
//! - the rms over the band's bins of u_z / sqrt(T): of the particles' field, and of each
//!   run's less the particles';
//! - for the runs, the medians over the band's bins of T and eta over the particles'.
//!
//! Where the CSV also has the diagonal of the particles' temperature (`T_r, T_theta, T_z`,
//! which the example writes), a line after the table says how anisotropic it is over the
//! band ([`anisotropy`]): a Navier-Stokes model's temperature is isotropic at rest.

use crate::studies::band::{load, median_ratio};
use anyhow::{Context, Result, bail};
use ndarray::Array2;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Fields on ring bins, (z row, ring) like the runs' cell arrays.
#[derive(Clone, Debug)]
pub struct Bins {
    /// The ring edges, r_faces[0] = 0 .. r_faces[nr] = R.
    pub r_faces: Vec<f64>,
    /// The row edges from the base up.
    pub z_faces: Vec<f64>,
    pub eta: Array2<f64>,
    pub temperature: Array2<f64>,
    pub u_z: Array2<f64>,
    /// The diagonal of the particles' temperature, (T_r, T_theta, T_z), where the CSV
    /// gives it (columns `T_r, T_theta, T_z`); None for a run's bins.
    pub axes: Option<[Array2<f64>; 3]>,
}

impl Bins {
    /// The centre of row j.
    fn z_centre(&self, j: usize) -> f64 {
        0.5 * (self.z_faces[j] + self.z_faces[j + 1])
    }

    /// u_z / sqrt(T) of bin (j, i).
    fn speed(&self, j: usize, i: usize) -> f64 {
        self.u_z[[j, i]] / self.temperature[[j, i]].sqrt()
    }

    /// The bins (j, i) whose centres lie in the band (z_low, z_high).
    fn in_band(&self, band: (f64, f64)) -> impl Iterator<Item = (usize, usize)> + '_ {
        let (nz, nr) = self.eta.dim();
        (0..nz)
            .filter(move |&j| (band.0..=band.1).contains(&self.z_centre(j)))
            .flat_map(move |j| (0..nr).map(move |i| (j, i)))
    }
}

/// Sub-samples of a run's cell in each direction when it is averaged onto bins.
const SPLIT: usize = 8;

fn edges(name: &str, pairs: &[(f64, f64)]) -> Result<Vec<f64>> {
    let mut lo: Vec<(f64, f64)> = pairs.to_vec();
    lo.sort_by(|a, b| a.0.total_cmp(&b.0));
    lo.dedup_by(|a, b| a.0 == b.0 && a.1 == b.1);
    let mut out = vec![lo[0].0];
    for w in lo.windows(2) {
        if w[0].1 != w[1].0 {
            bail!(
                "the bins' {name} edges do not tile: a bin ends at {} and the next starts at {}",
                w[0].1,
                w[1].0
            );
        }
    }
    out.extend(lo.iter().map(|p| p.1));
    Ok(out)
}

/// Read a particle simulation's ring bins (see the module's documentation).
pub fn read_particles(path: &Path) -> Result<Bins> {
    let shown = path.display().to_string();
    let text = std::fs::read_to_string(path).with_context(|| format!("reading {shown}"))?;
    let mut lines = text
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
    let header: Vec<&str> = lines
        .next()
        .with_context(|| format!("{shown}: no header line"))?
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .with_context(|| format!("{shown}: no column '{name}' in the header"))
    };
    let mut names = vec!["r_lo", "r_hi", "z_lo", "z_hi", "eta", "T", "u_z"];
    // the temperature's diagonal: all three columns or none
    let axes = ["T_r", "T_theta", "T_z"];
    let given: Vec<&str> = axes.into_iter().filter(|a| col(a).is_ok()).collect();
    match given.len() {
        0 => {}
        3 => names.extend(axes),
        _ => bail!(
            "{shown}: the header has {} but not all of T_r, T_theta, T_z (give the three or none)",
            given.join(", ")
        ),
    }
    let at: Vec<usize> = names.iter().map(|n| col(n)).collect::<Result<_>>()?;
    let mut rows = Vec::new();
    for (k, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let mut v = [f64::NAN; 10];
        for (slot, (&c, name)) in v.iter_mut().zip(at.iter().zip(&names)) {
            let s = cells
                .get(c)
                .with_context(|| format!("{shown}: data row {} has no '{name}'", k + 1))?;
            *slot = s.parse::<f64>().with_context(|| {
                format!(
                    "{shown}: data row {}: '{name}' = '{s}' is not a number",
                    k + 1
                )
            })?;
        }
        rows.push(v);
    }
    if rows.is_empty() {
        bail!("{shown}: no bins");
    }
    let r_faces = edges("r", &rows.iter().map(|v| (v[0], v[1])).collect::<Vec<_>>())?;
    let z_faces = edges("z", &rows.iter().map(|v| (v[2], v[3])).collect::<Vec<_>>())?;
    let (nr, nz) = (r_faces.len() - 1, z_faces.len() - 1);
    if rows.len() != nr * nz {
        bail!(
            "{shown}: {} bins, where {nr} rings x {nz} rows need {}",
            rows.len(),
            nr * nz
        );
    }
    let index = |faces: &[f64], lo: f64| faces.iter().position(|&f| f == lo).unwrap_or(0);
    let mut bins = Bins {
        eta: Array2::from_elem((nz, nr), f64::NAN),
        temperature: Array2::from_elem((nz, nr), f64::NAN),
        u_z: Array2::from_elem((nz, nr), f64::NAN),
        axes: (names.len() == 10)
            .then(|| std::array::from_fn(|_| Array2::from_elem((nz, nr), f64::NAN))),
        r_faces,
        z_faces,
    };
    for v in rows {
        let (i, j) = (index(&bins.r_faces, v[0]), index(&bins.z_faces, v[2]));
        bins.eta[[j, i]] = v[4];
        bins.temperature[[j, i]] = v[5];
        bins.u_z[[j, i]] = v[6];
        if let Some(axes) = bins.axes.as_mut() {
            for (a, x) in axes.iter_mut().zip(&v[7..]) {
                a[[j, i]] = *x;
            }
        }
    }
    Ok(bins)
}

/// Where x falls among `faces` (clamped to the first and last interval).
fn interval(faces: &[f64], x: f64) -> usize {
    let k = faces.partition_point(|&f| f <= x);
    k.clamp(1, faces.len() - 1) - 1
}

/// A run's cell fields averaged onto `like`'s bins: eta by volume, T and u_z by mass.
/// `r_faces`, `z_faces` are the run's cell edges and the arrays (z row, ring) its cells.
pub fn bin_cells(
    r_faces: &[f64],
    z_faces: &[f64],
    eta: &Array2<f64>,
    temperature: &Array2<f64>,
    u_z: &Array2<f64>,
    like: &Bins,
) -> Bins {
    let shape = like.eta.dim();
    let (mut volume, mut mass) = (Array2::<f64>::zeros(shape), Array2::<f64>::zeros(shape));
    let (mut heat, mut momentum) = (Array2::<f64>::zeros(shape), Array2::<f64>::zeros(shape));
    for j in 0..z_faces.len() - 1 {
        let dz = (z_faces[j + 1] - z_faces[j]) / SPLIT as f64;
        for i in 0..r_faces.len() - 1 {
            let dr = (r_faces[i + 1] - r_faces[i]) / SPLIT as f64;
            let e = eta[[j, i]];
            for a in 0..SPLIT {
                let z = z_faces[j] + (a as f64 + 0.5) * dz;
                let bj = interval(&like.z_faces, z);
                for b in 0..SPLIT {
                    let r = r_faces[i] + (b as f64 + 0.5) * dr;
                    let bi = interval(&like.r_faces, r);
                    let dv = r * dr * dz;
                    volume[[bj, bi]] += dv;
                    mass[[bj, bi]] += e * dv;
                    heat[[bj, bi]] += e * dv * temperature[[j, i]];
                    momentum[[bj, bi]] += e * dv * u_z[[j, i]];
                }
            }
        }
    }
    Bins {
        r_faces: like.r_faces.clone(),
        z_faces: like.z_faces.clone(),
        eta: &mass / &volume,
        temperature: &heat / &mass,
        u_z: &momentum / &mass,
        axes: None,
    }
}

/// How anisotropic the particles' temperature is over a band (medians over its bins).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anisotropy {
    /// T_r / T, T_theta / T and T_z / T.
    pub over_t: [f64; 3],
    /// T_r / T_theta in the ring at the sidewall.
    pub wall_r_over_theta: f64,
    /// n (T_z - T) over the weight of the particles above the bin's centre: the share of
    /// the weight that the vertical excess of the temperature carries, which a pressure
    /// isotropic at rest (Navier-Stokes order) does not have.
    pub weight_share: f64,
}

/// The median of the finite values of `q`.
fn median(mut q: Vec<f64>) -> f64 {
    q.retain(|x| x.is_finite());
    crate::studies::band::median(q)
}

/// The anisotropy of the particles' temperature over `band`, where the bins have its
/// diagonal (gravity 1 per particle of unit mass: the weight above the centre of row j
/// in a ring is the sum of n dz over the rows above and half of row j's).
pub fn anisotropy(bins: &Bins, band: (f64, f64)) -> Option<Anisotropy> {
    let axes = bins.axes.as_ref()?;
    let (nz, nr) = bins.eta.dim();
    let n = bins.eta.mapv(|e| e * 6.0 / std::f64::consts::PI);
    let dz: Vec<f64> = bins.z_faces.windows(2).map(|w| w[1] - w[0]).collect();
    let mut weight = Array2::<f64>::zeros((nz, nr));
    for i in 0..nr {
        let mut above = 0.0;
        for j in (0..nz).rev() {
            let w = n[[j, i]] * dz[j];
            weight[[j, i]] = above + 0.5 * w;
            above += w;
        }
    }
    let t = &bins.temperature;
    let band_of = |f: &dyn Fn(usize, usize) -> f64| {
        median(bins.in_band(band).map(|(j, i)| f(j, i)).collect())
    };
    let over_t = std::array::from_fn(|k| band_of(&|j, i| axes[k][[j, i]] / t[[j, i]]));
    let wall = nr - 1;
    let wall_r_over_theta = median(
        bins.in_band(band)
            .filter(|&(_, i)| i == wall)
            .map(|(j, i)| axes[0][[j, i]] / axes[1][[j, i]])
            .collect(),
    );
    let weight_share = band_of(&|j, i| n[[j, i]] * (axes[2][[j, i]] - t[[j, i]]) / weight[[j, i]]);
    Some(Anisotropy {
        over_t,
        wall_r_over_theta,
        weight_share,
    })
}

/// The measures of one set of bins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measures {
    /// max |u_z| / sqrt(T) over the band's bins.
    pub max_uz_ratio: f64,
    /// The roll's eye (r*, z*).
    pub eye: (f64, f64),
}

/// The abscissa of the peak of the parabola through (x[k-1..=k+1], y[k-1..=k+1]); x[k]
/// where there is no interior peak.
fn parabola_peak(x: [f64; 3], y: [f64; 3]) -> f64 {
    let (h0, h1) = (x[1] - x[0], x[2] - x[1]);
    let (s0, s1) = ((y[1] - y[0]) / h0, (y[2] - y[1]) / h1);
    let curvature = (s1 - s0) / (h0 + h1);
    if curvature.is_nan() || curvature >= 0.0 {
        return x[1];
    }
    // y' = s0 + curvature (2 x - x0 - x1) = 0
    (0.5 * (x[0] + x[1]) - s0 / (2.0 * curvature)).clamp(x[0], x[2])
}

/// Measure `bins` over the band (z_low, z_high).
pub fn measure(bins: &Bins, band: (f64, f64)) -> Measures {
    let (nz, nr) = bins.eta.dim();
    let zc: Vec<f64> = (0..nz).map(|j| bins.z_centre(j)).collect();
    let max_uz_ratio = bins
        .in_band(band)
        .map(|(j, i)| bins.speed(j, i).abs())
        .filter(|q| q.is_finite())
        .fold(0.0, f64::max);
    let rf = &bins.r_faces;
    let mut psi = Array2::<f64>::zeros((nz, nr + 1));
    for j in 0..nz {
        let mut acc = 0.0;
        for i in 0..nr {
            let n_uz = bins.eta[[j, i]] * 6.0 / std::f64::consts::PI * bins.u_z[[j, i]];
            if n_uz.is_finite() {
                acc += n_uz * 0.5 * (rf[i + 1].powi(2) - rf[i].powi(2));
            }
            psi[[j, i + 1]] = acc;
        }
        for f in 1..=nr {
            psi[[j, f]] -= acc * (rf[f] / rf[nr]).powi(2);
        }
    }
    let (mut jm, mut fm) = (0, 1);
    for j in 0..nz {
        for f in 1..nr {
            if psi[[j, f]] > psi[[jm, fm]] {
                (jm, fm) = (j, f);
            }
        }
    }
    let eye_r = parabola_peak(
        [rf[fm - 1], rf[fm], rf[fm + 1]],
        [psi[[jm, fm - 1]], psi[[jm, fm]], psi[[jm, fm + 1]]],
    );
    let eye_z = if jm > 0 && jm + 1 < nz {
        parabola_peak(
            [zc[jm - 1], zc[jm], zc[jm + 1]],
            [psi[[jm - 1, fm]], psi[[jm, fm]], psi[[jm + 1, fm]]],
        )
    } else {
        zc[jm]
    };
    Measures {
        max_uz_ratio,
        eye: (eye_r, eye_z),
    }
}

/// The values of `a` over `b` in the band's bins where both are finite and positive.
fn band_values(
    a: &Array2<f64>,
    b: &Array2<f64>,
    bins: &Bins,
    band: (f64, f64),
) -> (Vec<f64>, Vec<f64>) {
    bins.in_band(band)
        .map(|(j, i)| (a[[j, i]], b[[j, i]]))
        .filter(|&(v, w)| v > 0.0 && w > 0.0 && v.is_finite() && w.is_finite())
        .unzip()
}

/// The rms over the band's bins of u_z / sqrt(T) of `bins` less that of `minus` (or of
/// `bins` alone), over the bins where both are finite.
fn speed_rms(bins: &Bins, minus: Option<&Bins>, band: (f64, f64)) -> f64 {
    let (sum, count) = bins
        .in_band(band)
        .map(|(j, i)| bins.speed(j, i) - minus.map_or(0.0, |m| m.speed(j, i)))
        .filter(|d| d.is_finite())
        .fold((0.0, 0usize), |(s, c), d| (s + d * d, c + 1));
    (sum / count.max(1) as f64).sqrt()
}

/// The comparison table (Markdown) of the runs `files` with the particle bins in
/// `particles`, over `band` = (z_low, z_high), with the runs' z = 0 at the particles'
/// z = `base_offset` (0: the same base; 0.5: the plane of the centres of spheres touching
/// it).
pub fn compare_with_particles(
    particles: &Path,
    files: &[PathBuf],
    band: (f64, f64),
    base_offset: f64,
) -> Result<String> {
    let reference = read_particles(particles)?;
    let measured = measure(&reference, band);
    let mut out = String::new();
    writeln!(
        out,
        "over {} <= z* <= {} on the {} x {} bins of {}; ratios are each run's over the particles' bin by bin{}",
        band.0,
        band.1,
        reference.r_faces.len() - 1,
        reference.z_faces.len() - 1,
        particles.display(),
        if base_offset == 0.0 {
            String::new()
        } else {
            format!("; the runs' z = 0 at the particles' z = {base_offset}")
        }
    )?;
    writeln!(
        out,
        "| run | steady | max abs(u_z)/sqrt(T) | rms of u_z/sqrt(T), runs: less the particles' | eye (r*, z*) | eye to the particles' | median T / T_particles | median eta / eta_particles |"
    )?;
    writeln!(out, "|---|---|---|---|---|---|---|---|")?;
    writeln!(
        out,
        "| particles | | {:.3} | {:.3} | ({:.2}, {:.2}) | 0 | 1 | 1 |",
        measured.max_uz_ratio,
        speed_rms(&reference, None, band),
        measured.eye.0,
        measured.eye.1
    )?;
    for path in files {
        let run = load(path)?;
        let (grid, f) = (&run.stored.grid, &run.stored.fields);
        // the run's cells in the particles' coordinates
        let z_faces: Vec<f64> = grid.z_faces.iter().map(|z| z + base_offset).collect();
        let binned = bin_cells(
            &grid.r_faces,
            &z_faces,
            &f.eta,
            &f.temperature,
            &f.u_z,
            &reference,
        );
        let m = measure(&binned, band);
        let (t, tp) = band_values(
            &binned.temperature,
            &reference.temperature,
            &reference,
            band,
        );
        let (e, ep) = band_values(&binned.eta, &reference.eta, &reference, band);
        writeln!(
            out,
            "| {} | {} | {:.3} | {:.3} | ({:.2}, {:.2}) | {:.2} | {:.3} | {:.3} |",
            run.name,
            if run.converged { "yes" } else { "no" },
            m.max_uz_ratio,
            speed_rms(&binned, Some(&reference), band),
            m.eye.0,
            m.eye.1,
            (m.eye.0 - measured.eye.0).hypot(m.eye.1 - measured.eye.1),
            median_ratio(&t, &tp),
            median_ratio(&e, &ep),
        )?;
    }
    if let Some(a) = anisotropy(&reference, band) {
        let [r, theta, z] = a.over_t;
        writeln!(
            out,
            "particles' temperature, medians over the band's bins: T_z / T = {z:.3}, T_r / T = {r:.3}, T_theta / T = {theta:.3}; T_r / T_theta = {:.3} in the ring at the sidewall; n (T_z - T), which an isotropic pressure lacks, carries {:.3} of the weight above",
            a.wall_r_over_theta, a.weight_share
        )?;
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bins(nr: usize, nz: usize, radius: f64, height: f64) -> Bins {
        Bins {
            r_faces: (0..=nr).map(|k| radius * k as f64 / nr as f64).collect(),
            z_faces: (0..=nz).map(|k| height * k as f64 / nz as f64).collect(),
            eta: Array2::zeros((nz, nr)),
            temperature: Array2::zeros((nz, nr)),
            u_z: Array2::zeros((nz, nr)),
            axes: None,
        }
    }

    /// Cells that tile the bins two by two: each bin is the exact volume (r dr dz) mean of
    /// its cells' eta and the mass mean of their T and u_z.
    #[test]
    fn cells_average_onto_bins_by_volume_and_mass() {
        let like = bins(3, 2, 3.0, 2.0);
        let rf: Vec<f64> = (0..=6).map(|k| 0.5 * k as f64).collect();
        let zf: Vec<f64> = (0..=4).map(|k| 0.5 * k as f64).collect();
        let eta = Array2::from_shape_fn((4, 6), |(j, i)| 0.01 * (1 + i + 7 * j) as f64);
        let t = Array2::from_shape_fn((4, 6), |(j, i)| 1.0 + ((i * 3 + j) % 5) as f64);
        let u = Array2::from_shape_fn((4, 6), |(j, i)| (i as f64 - j as f64) * 0.1);
        let b = bin_cells(&rf, &zf, &eta, &t, &u, &like);
        for bj in 0..2 {
            for bi in 0..3 {
                let (mut v, mut m, mut mt, mut mu) = (0.0, 0.0, 0.0, 0.0);
                for j in 2 * bj..2 * bj + 2 {
                    for i in 2 * bi..2 * bi + 2 {
                        let dv = 0.5 * (rf[i + 1].powi(2) - rf[i].powi(2)) * 0.5;
                        v += dv;
                        m += eta[[j, i]] * dv;
                        mt += eta[[j, i]] * dv * t[[j, i]];
                        mu += eta[[j, i]] * dv * u[[j, i]];
                    }
                }
                assert!((b.eta[[bj, bi]] - m / v).abs() < 1e-14);
                assert!((b.temperature[[bj, bi]] - mt / m).abs() < 1e-13);
                assert!((b.u_z[[bj, bi]] - mu / m).abs() < 1e-14);
            }
        }
    }

    /// An isothermal atmosphere held up by its vertical temperature: n ~ exp(-z / T_z)
    /// with T = 2, T_z = 2.4 and T_r = T_theta = 1.8 (T_r = 1.2, T_theta = 2.4 in the
    /// sidewall's ring), so d(n T_z)/dz = -n. On bins of height 1 the weight above a row's
    /// centre is n0 T_z (q^j + q^(j+1)) / 2 with q = exp(-1 / T_z), and the row's mean n is
    /// n0 T_z (q^j - q^(j+1)): the share n (T_z - T) / weight is (T_z - T) 2 (1 - q) /
    /// (1 + q) in every row.
    #[test]
    fn anisotropy_of_a_manufactured_atmosphere() {
        let (t, tz): (f64, f64) = (2.0, 2.4);
        let mut b = bins(5, 80, 5.0, 80.0);
        let q = (-1.0 / tz).exp();
        let mut axes: [Array2<f64>; 3] = std::array::from_fn(|_| Array2::zeros((80, 5)));
        for j in 0..80 {
            let n = tz * (q.powi(j as i32) - q.powi(j as i32 + 1));
            for i in 0..5 {
                b.eta[[j, i]] = n * std::f64::consts::PI / 6.0;
                b.temperature[[j, i]] = t;
                let (tr, tt) = if i == 4 { (1.2, 2.4) } else { (1.8, 1.8) };
                axes[0][[j, i]] = tr;
                axes[1][[j, i]] = tt;
                axes[2][[j, i]] = tz;
            }
        }
        assert!(anisotropy(&b, (1.5, 10.0)).is_none());
        b.axes = Some(axes);
        let a = anisotropy(&b, (1.5, 10.0)).unwrap();
        let close = |x: f64, y: f64| (x - y).abs() < 1e-12;
        assert!(close(a.over_t[0], 0.9) && close(a.over_t[1], 0.9), "{a:?}");
        assert!(close(a.over_t[2], 1.2), "{a:?}");
        assert!(close(a.wall_r_over_theta, 0.5), "{a:?}");
        let share = (tz - t) * 2.0 * (1.0 - q) / (1.0 + q);
        assert!(
            close(a.weight_share, share),
            "{} against {share}",
            a.weight_share
        );
    }

    /// The CSV's T_r, T_theta, T_z are read when all three are there, and a header with
    /// only some of them is refused, naming them.
    #[test]
    fn the_temperature_diagonal_is_read_whole_or_not_at_all() {
        let dir = tempfile::tempdir().unwrap();
        let rows = |extra: &str, values: &str| {
            let mut text = format!("r_lo,r_hi,z_lo,z_hi,eta,T,u_z{extra}\n");
            for (r, z) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                let (r1, z1) = (r + 1, z + 1);
                text += &format!("{r},{r1},{z},{z1},0.05,2,0.1{values}\n");
            }
            text
        };
        let path = dir.path().join("b.csv");
        std::fs::write(&path, rows(",T_theta,T_z,T_r", ",1.25,3,1.75")).unwrap();
        let b = read_particles(&path).unwrap();
        let axes = b.axes.expect("the diagonal");
        assert_eq!(
            [axes[0][[1, 1]], axes[1][[1, 1]], axes[2][[1, 1]]],
            [1.75, 1.25, 3.0]
        );
        std::fs::write(&path, rows("", "")).unwrap();
        assert!(read_particles(&path).unwrap().axes.is_none());
        std::fs::write(&path, rows(",T_r,T_z", ",1,4")).unwrap();
        let err = format!("{:#}", read_particles(&path).unwrap_err());
        assert!(
            err.contains("has T_r, T_z but not all of T_r, T_theta, T_z"),
            "{err}"
        );
    }

    /// A roll manufactured from the stream function psi = r^2 (R - r) exp(-(z - z0)^2 / 8)
    /// (no net flux through any row; its peak at r = 2R/3 = 7.6, between the edges of 13
    /// rings, and
    /// z0 = 5.6, between row centres): the eye lies within a tenth of a bin of the peak, and
    /// the velocity measure is the largest |u_z| / sqrt(T) of the band's bins.
    #[test]
    fn eye_of_a_manufactured_roll() {
        let (radius, height) = (11.4, 16.0);
        let mut b = bins(13, 16, radius, height);
        let (r0, z0) = (2.0 * radius / 3.0, 5.6);
        let psi = |r: f64, z: f64| r * r * (radius - r) * (-(z - z0).powi(2) / 8.0).exp();
        let n = 0.05 * 6.0 / std::f64::consts::PI;
        for j in 0..16 {
            let z = j as f64 + 0.5;
            for i in 0..13 {
                let (lo, hi) = (b.r_faces[i], b.r_faces[i + 1]);
                b.eta[[j, i]] = 0.05;
                b.temperature[[j, i]] = 2.0;
                // n u_z = (1/r) dpsi/dr, its ring mean [psi] / ((hi^2 - lo^2) / 2)
                b.u_z[[j, i]] = (psi(hi, z) - psi(lo, z)) / (0.5 * (hi * hi - lo * lo)) / n;
            }
        }
        let m = measure(&b, (1.5, 10.0));
        assert!((m.eye.0 - r0).abs() < 0.1, "eye r {}", m.eye.0);
        assert!((m.eye.1 - z0).abs() < 0.1, "eye z {}", m.eye.1);
        let expect = (0..16)
            .filter(|&j| (1.5..=10.0).contains(&(j as f64 + 0.5)))
            .flat_map(|j| (0..13).map(move |i| (j, i)))
            .map(|(j, i)| b.u_z[[j, i]].abs() / 2f64.sqrt())
            .fold(0.0, f64::max);
        assert_eq!(m.max_uz_ratio, expect);
    }
}
