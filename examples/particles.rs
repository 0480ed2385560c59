//! A soft-sphere (DEM) particle simulation of the vibrated bed: independent particle
//! data to hold the hydrodynamic model to (issue #14, README "The rarefied top of the
//! bed"). It shares no code with vibrobed.
//!
//! ```text
//! cargo run --release --example particles -- --out output/fig9-particles.csv
//! vibrobed band --particles output/fig9-particles.csv RUN.h5 [RUN.h5 ...]
//! ```
//!
//! The defaults are the Fig. 9 bed (N = 700, R* = 14.5, L* = 30, e = eb = 0.91,
//! ew = 0.68, Vb* = 1.14 at 50 Hz for 5 mm beads), averaged over 2650 time units (60 s)
//! after 300; about 13 minutes on one core. `--n`, `--radius`, `--height`, `--e`, `--eb`,
//! `--ew`, `--vb` set the bed.
//!
//! Units: particle diameter d = 1, mass m = 1, gravity g = 1 (along -z); time
//! unit sqrt(d/g).
//!
//! Model
//! -----
//! * N frictionless inelastic spheres (radius 0.5), no rotation.
//! * Container: cylinder of radius R (a centre touches the wall when
//!   r > R - 0.5), base plane at z_b(t) = A sin(w t), lid at z_b(t) + H.  The
//!   cylinder wall is frictionless, so only the planes' motion matters.
//! * Normal contact force: linear spring-dashpot F = k delta + c delta_dot,
//!   clipped to F >= 0 (no attraction).  For each contact type the spring and
//!   dashpot are set from the contact time t_c and the restitution e:
//!   omega_d = pi / t_c,  gamma = x omega_d,
//!   k = m_eff (omega_d^2 + gamma^2),  c = 2 m_eff gamma,
//!   with m_eff = 1/2 (particle-particle) or 1 (particle-wall/base/lid).
//!   The "standard" choice x = -ln(e)/pi gives restitution e for the
//!   unclipped dashpot (contact ending at delta = 0).  With the clip, the
//!   contact ends earlier, when k delta + c delta_dot = 0, at omega_d t* =
//!   pi - 2 atan x; the exit velocity is then exactly
//!   e_eff = exp(-x (pi - 2 atan x))        (> e for the standard x).
//!   By default (`--damping clipped`) we solve this equation for x, so the
//!   clipped model has exactly the requested restitution (up to time-step
//!   error); `--damping standard` uses x = -ln(e)/pi instead.  For e = 0.91
//!   the two differ by 0.2 % in e_eff, for e = 0.68 by 3 %.
//! * Integrator: velocity Verlet (kick-drift-kick); the dashpots use the
//!   predicted full-step velocity v + dt a.  dt is the largest step
//!   <= t_c / steps_per_tc (default 30) that divides the sampling interval.
//!   The dashpot force jumps to c v_n at contact onset, so a single
//!   collision's restitution depends on the onset phase within a step by
//!   O(x pi / steps_per_tc) (about +-1.3 % for ew = 0.68 at 30 steps); the
//!   mean over phases is within 0.3 % of e (`--check restitution`).
//! * Particle-particle contacts: cell list (cells >= 1 in every direction) in
//!   the container frame, rebuilt every step with a counting sort.
//!
//! * Initial state: loose lattice in the lower part, Gaussian velocities with
//!   zero total momentum and zero axial angular momentum (L_z is exactly
//!   conserved by this model, so a random L_z would never decay).
//! * Note: with a frictionless, inelastic (ew < 1) curved wall a particle
//!   grazing the wall collapses onto it after a finite number of bounces and
//!   then slides round it in permanent contact while free-falling
//!   (`--check wallslide`).  Only particles in contact with the wall reach
//!   r > R - 1/2, so the last ring runs from the last whole diameter to R.
//!
//! Output: time-averaged ring-bin fields (see `Bins::write_fields`): rings of width 1
//! from the axis, the last one on to R, and rows of height 1 above the moving base (the
//! container's frame), with u_z the mean vertical velocity relative to the container
//! (the mass flux through the container's bins; u_z_lab is the lab-frame mean), T the
//! lab-frame velocity variance / 3 and T_r, T_theta, T_z its three diagonal components
//! (the variances of v_r, v_theta and the lab-frame v_z; their mean is T); and a time series `<out>.series.csv` (see `run`).  `--check restitution` runs
//! single-collision tests, `--check wallslide` the wall-sliding test.

use std::f64::consts::PI;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::time::Instant;

// ---------------------------------------------------------------------------
// Small RNG (xoshiro256** seeded by splitmix64), no external dependencies.
// ---------------------------------------------------------------------------
struct Rng {
    s: [u64; 4],
}

impl Rng {
    fn new(seed: u64) -> Self {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^ (x >> 31)
        };
        Rng {
            s: [next(), next(), next(), next()],
        }
    }
    fn next_u64(&mut self) -> u64 {
        let r = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        r
    }
    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Standard normal (Box-Muller).
    fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform(); // (0, 1]
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * PI * u2).cos()
    }
}

// ---------------------------------------------------------------------------
// Parameters
// ---------------------------------------------------------------------------
#[derive(Clone, Debug)]
struct Params {
    n: usize,
    radius: f64,
    height: f64,
    e: f64,
    eb: f64,
    ew: f64,
    vb: f64,
    omega: f64,
    tc: f64,
    steps_per_tc: f64,
    t_transient: f64,
    t_average: f64,
    sample_every: f64,
    series_every: f64,
    seed: u64,
    g: f64,
    /// rms speed |v| of the initial random velocities
    v0: f64,
    /// lattice spacing of the initial state
    spacing: f64,
    damping_clipped: bool,
    out: String,
    check: Option<String>,
}

impl Default for Params {
    fn default() -> Self {
        Params {
            n: 700,
            radius: 14.5,
            height: 30.0,
            e: 0.91,
            eb: 0.91,
            ew: 0.68,
            vb: 1.14,
            omega: 7.0946,
            tc: 0.007,
            steps_per_tc: 30.0,
            t_transient: 300.0,
            t_average: 2650.0,
            sample_every: 0.05,
            series_every: 1.0,
            seed: 1,
            g: 1.0,
            v0: 1.0,
            spacing: 1.2,
            damping_clipped: true,
            out: "output/particles.csv".to_string(),
            check: None,
        }
    }
}

const USAGE: &str =
    "usage: particles [--n 700] [--radius 14.5] [--height 30] [--e 0.91] [--eb 0.91] [--ew 0.68]
           [--vb 1.14] [--omega 7.0946] [--tc 0.007] [--steps-per-tc 30]
           [--t-transient 300] [--t-average 2650] [--sample-every 0.05] [--series-every 1]
           [--seed 1] [--g 1] [--v0 1] [--spacing 1.2] [--damping clipped|standard]
           [--out PATH.csv] [--check restitution|wallslide]";

fn parse_args() -> Params {
    let mut p = Params::default();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i < args.len() {
        let key = args[i].as_str();
        if key == "-h" || key == "--help" {
            println!("{USAGE}");
            std::process::exit(0);
        }
        let val = args.get(i + 1).unwrap_or_else(|| {
            eprintln!("missing value for {key}\n{USAGE}");
            std::process::exit(2)
        });
        let f = || -> f64 {
            val.parse().unwrap_or_else(|_| {
                eprintln!("bad number for {key}: {val}");
                std::process::exit(2)
            })
        };
        match key {
            "--n" => p.n = f() as usize,
            "--radius" => p.radius = f(),
            "--height" => p.height = f(),
            "--e" => p.e = f(),
            "--eb" => p.eb = f(),
            "--ew" => p.ew = f(),
            "--vb" => p.vb = f(),
            "--omega" => p.omega = f(),
            "--tc" => p.tc = f(),
            "--steps-per-tc" => p.steps_per_tc = f(),
            "--t-transient" => p.t_transient = f(),
            "--t-average" => p.t_average = f(),
            "--sample-every" => p.sample_every = f(),
            "--series-every" => p.series_every = f(),
            "--seed" => p.seed = f() as u64,
            "--g" => p.g = f(),
            "--v0" => p.v0 = f(),
            "--spacing" => p.spacing = f(),
            "--damping" => {
                p.damping_clipped = match val.as_str() {
                    "clipped" => true,
                    "standard" => false,
                    _ => {
                        eprintln!("--damping must be clipped or standard");
                        std::process::exit(2)
                    }
                }
            }
            "--out" => p.out = val.clone(),
            "--check" => p.check = Some(val.clone()),
            _ => {
                eprintln!("unknown option {key}\n{USAGE}");
                std::process::exit(2)
            }
        }
        i += 2;
    }
    p
}

// ---------------------------------------------------------------------------
// Contact law
// ---------------------------------------------------------------------------

/// Spring and dashpot constants of one contact type.
#[derive(Clone, Copy, Debug)]
struct Law {
    k: f64,
    c: f64,
}

impl Law {
    /// From contact time `tc`, restitution `e` and effective mass `m_eff`.
    fn new(tc: f64, e: f64, m_eff: f64, clipped: bool) -> Law {
        assert!(e > 0.0 && e <= 1.0, "restitution must be in (0, 1]");
        let wd = PI / tc;
        let x = if clipped {
            clipped_damping_ratio(e)
        } else {
            -e.ln() / PI
        };
        let gamma = x * wd;
        Law {
            k: m_eff * (wd * wd + gamma * gamma),
            c: 2.0 * m_eff * gamma,
        }
    }
    /// Normal force magnitude (repulsive, clipped at 0) for overlap `d` > 0
    /// and overlap rate `ddot`.
    #[inline(always)]
    fn force(&self, d: f64, ddot: f64) -> f64 {
        (self.k * d + self.c * ddot).max(0.0)
    }
}

/// Solve x (pi - 2 atan x) = -ln e for x = gamma / omega_d: the damping ratio
/// for which the *clipped* linear spring-dashpot has restitution exactly e.
/// The left side rises monotonically from 0 to 2, so e >= exp(-2) is needed.
fn clipped_damping_ratio(e: f64) -> f64 {
    let target = -e.ln();
    if target <= 0.0 {
        return 0.0;
    }
    assert!(
        target < 2.0,
        "clipped linear dashpot cannot reach e < exp(-2)"
    );
    let f = |x: f64| x * (PI - 2.0 * x.atan());
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while f(hi) < target {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) < target { lo = mid } else { hi = mid }
    }
    0.5 * (lo + hi)
}

/// Restitution of the clipped linear spring-dashpot for damping ratio x.
fn clipped_restitution(x: f64) -> f64 {
    (-x * (PI - 2.0 * x.atan())).exp()
}

// ---------------------------------------------------------------------------
// Simulation state
// ---------------------------------------------------------------------------

/// Which kind of contact an overlap belongs to (for the overlap statistics).
const PP: usize = 0;
const BASE: usize = 1;
const LID: usize = 2;
const WALL: usize = 3;

struct Sim {
    p: Params,
    amp: f64, // base amplitude A
    dt: f64,
    law: [Law; 4], // indexed by PP, BASE, LID, WALL
    pos: Vec<[f64; 3]>,
    vel: Vec<[f64; 3]>,
    acc: Vec<[f64; 3]>,
    /// velocity estimate at the force-evaluation time used by the dashpots
    vpred: Vec<[f64; 3]>,
    t: f64,
    steps: u64,
    // cell list (container frame; x, y in [-R, R], z' in [0, H])
    ncx: usize,
    ncz: usize,
    csx: f64,
    csz: f64,
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    fill: Vec<u32>,
    sorted: Vec<u32>,
    // diagnostics of the last force evaluation / since last reset
    spring_energy: f64,
    contacts_last: usize,
    contacts_sum: u64,
    contact_steps: u64,
    max_overlap: [f64; 4],     // since last reset
    max_overlap_all: [f64; 4], // whole run
}

impl Sim {
    fn new(p: Params) -> Sim {
        let amp = 2f64.sqrt() * p.vb / p.omega;
        // dt <= tc / steps_per_tc, chosen so that the sampling interval is a
        // whole number of steps
        let per_sample = (p.sample_every / (p.tc / p.steps_per_tc) - 1e-9)
            .ceil()
            .max(1.0);
        let dt = p.sample_every / per_sample;
        let cl = p.damping_clipped;
        let law = [
            Law::new(p.tc, p.e, 0.5, cl),
            Law::new(p.tc, p.eb, 1.0, cl),
            Law::new(p.tc, p.eb, 1.0, cl),
            Law::new(p.tc, p.ew, 1.0, cl),
        ];
        let ncx = ((2.0 * p.radius).floor() as usize).max(1);
        let ncz = (p.height.floor() as usize).max(1);
        let csx = 2.0 * p.radius / ncx as f64;
        let csz = p.height / ncz as f64;
        Sim {
            amp,
            dt,
            law,
            pos: Vec::new(),
            vel: Vec::new(),
            acc: Vec::new(),
            vpred: Vec::new(),
            t: 0.0,
            steps: 0,
            ncx,
            ncz,
            csx,
            csz,
            cell_of: Vec::new(),
            cell_start: vec![0; ncx * ncx * ncz + 1],
            fill: vec![0; ncx * ncx * ncz],
            sorted: Vec::new(),
            spring_energy: 0.0,
            contacts_last: 0,
            contacts_sum: 0,
            contact_steps: 0,
            max_overlap: [0.0; 4],
            max_overlap_all: [0.0; 4],
            p,
        }
    }

    /// Base position and velocity at time t.
    #[inline]
    fn base(&self, t: f64) -> (f64, f64) {
        let w = self.p.omega;
        (self.amp * (w * t).sin(), self.amp * w * (w * t).cos())
    }

    /// Set particles explicitly (used by the checks) and evaluate forces.
    fn set_particles(&mut self, pos: Vec<[f64; 3]>, vel: Vec<[f64; 3]>) {
        self.p.n = pos.len();
        self.pos = pos;
        self.vel = vel;
        self.acc = vec![[0.0; 3]; self.p.n];
        self.vpred = self.vel.clone();
        self.cell_of = vec![0; self.p.n];
        self.sorted = vec![0; self.p.n];
        self.compute_forces();
    }

    /// Initial state: a loose square lattice (spacing `p.spacing`, small
    /// jitter) filling the lower part of the cylinder layer by layer, with
    /// Gaussian random velocities of rms speed ~`p.v0` (zero total momentum
    /// and zero axial angular momentum).
    fn init_lattice(&mut self) {
        let mut rng = Rng::new(self.p.seed);
        let s = self.p.spacing;
        let rmax = self.p.radius - 0.5 - 0.05;
        let m = (rmax / s).floor() as i64;
        let mut layer = Vec::new();
        for i in -m..=m {
            for j in -m..=m {
                let (x, y) = (i as f64 * s, j as f64 * s);
                if x * x + y * y <= rmax * rmax {
                    layer.push((x, y));
                }
            }
        }
        let mut pos = Vec::with_capacity(self.p.n);
        let mut z = 0.5 + 0.5 * (s - 1.0).max(0.05);
        'outer: loop {
            if z > self.p.height - 0.55 {
                panic!("initial lattice does not fit: reduce --n or --spacing");
            }
            for &(x, y) in &layer {
                if pos.len() == self.p.n {
                    break 'outer;
                }
                let jit = 0.02 * (s - 1.0).max(0.0);
                pos.push([
                    x + jit * (rng.uniform() - 0.5),
                    y + jit * (rng.uniform() - 0.5),
                    z + jit * (rng.uniform() - 0.5),
                ]);
            }
            z += s;
        }
        let sig = self.p.v0 / 3f64.sqrt();
        let mut vel: Vec<[f64; 3]> = (0..self.p.n)
            .map(|_| [sig * rng.normal(), sig * rng.normal(), sig * rng.normal()])
            .collect();
        // Remove the mean velocity and the rigid rotation about the axis: all
        // forces are central, radial (frictionless wall) or vertical, so the
        // axial angular momentum L_z is exactly conserved and a random initial
        // L_z would make the bed rotate forever (u_theta ~ 0.015 for N = 700).
        let nf = self.p.n as f64;
        let mean: [f64; 3] = std::array::from_fn(|k| vel.iter().map(|v| v[k]).sum::<f64>() / nf);
        let (mut lz, mut iz) = (0.0, 0.0);
        for (x, v) in pos.iter().zip(vel.iter_mut()) {
            for k in 0..3 {
                v[k] -= mean[k];
            }
            lz += x[0] * v[1] - x[1] * v[0];
            iz += x[0] * x[0] + x[1] * x[1];
        }
        let om = if iz > 0.0 { lz / iz } else { 0.0 };
        for (x, v) in pos.iter().zip(vel.iter_mut()) {
            v[0] += om * x[1];
            v[1] -= om * x[0];
        }
        self.set_particles(pos, vel);
    }

    /// Record an overlap of kind `kind`.
    #[inline(always)]
    fn note_overlap(&mut self, kind: usize, d: f64) {
        if d > self.max_overlap[kind] {
            self.max_overlap[kind] = d;
        }
    }

    /// Accelerations (= forces, m = 1) at the current positions/velocities
    /// and time `self.t`.  Also updates spring energy and contact counts.
    fn compute_forces(&mut self) {
        let n = self.p.n;
        let (zb, vbz) = self.base(self.t);
        let g = self.p.g;
        let big_r = self.p.radius;
        let h = self.p.height;
        let rw = big_r - 0.5; // centre radius at which the wall is touched
        let [lpp, lb, ll, lw] = self.law;
        let mut espring = 0.0;
        let mut ncont = 0usize;

        // --- external: gravity, base, lid, sidewall ---
        for i in 0..n {
            let [x, y, z] = self.pos[i];
            let [vx, vy, vz] = self.vpred[i];
            let mut a = [0.0, 0.0, -g];
            // base (plane moving with velocity vbz)
            let d = 0.5 - (z - zb);
            if d > 0.0 {
                a[2] += lb.force(d, vbz - vz);
                espring += 0.5 * lb.k * d * d;
                ncont += 1;
                self.note_overlap(BASE, d);
            }
            // lid
            let d = z + 0.5 - (zb + h);
            if d > 0.0 {
                a[2] -= ll.force(d, vz - vbz);
                espring += 0.5 * ll.k * d * d;
                ncont += 1;
                self.note_overlap(LID, d);
            }
            // cylinder wall
            let r2 = x * x + y * y;
            if r2 > rw * rw {
                let r = r2.sqrt();
                let (nx, ny) = (x / r, y / r);
                let d = r - rw;
                let f = lw.force(d, vx * nx + vy * ny);
                a[0] -= f * nx;
                a[1] -= f * ny;
                espring += 0.5 * lw.k * d * d;
                ncont += 1;
                self.note_overlap(WALL, d);
            }
            self.acc[i] = a;
        }

        // --- cell list (counting sort by cell, container frame) ---
        let (ncx, ncz) = (self.ncx, self.ncz);
        let ncell = ncx * ncx * ncz;
        self.cell_start.iter_mut().for_each(|c| *c = 0);
        let (icsx, icsz) = (1.0 / self.csx, 1.0 / self.csz);
        for i in 0..n {
            let [x, y, z] = self.pos[i];
            // clamping out-of-range coordinates into boundary cells is safe:
            // a partner within distance 1 is then still in a neighbour cell
            let cx = (((x + big_r) * icsx) as isize).clamp(0, ncx as isize - 1) as usize;
            let cy = (((y + big_r) * icsx) as isize).clamp(0, ncx as isize - 1) as usize;
            let cz = (((z - zb) * icsz).floor() as isize).clamp(0, ncz as isize - 1) as usize;
            let c = (cz * ncx + cy) * ncx + cx;
            self.cell_of[i] = c as u32;
            self.cell_start[c + 1] += 1;
        }
        for c in 0..ncell {
            self.cell_start[c + 1] += self.cell_start[c];
        }
        // place particle indices into `sorted`, cell by cell
        self.fill.copy_from_slice(&self.cell_start[..ncell]);
        for i in 0..n {
            let c = self.cell_of[i] as usize;
            self.sorted[self.fill[c] as usize] = i as u32;
            self.fill[c] += 1;
        }

        // --- particle-particle contacts: own cell (later entries) + 13
        // forward neighbour cells ---
        const OFFS: [(isize, isize, isize); 13] = [
            (1, 0, 0),
            (-1, 1, 0),
            (0, 1, 0),
            (1, 1, 0),
            (-1, -1, 1),
            (0, -1, 1),
            (1, -1, 1),
            (-1, 0, 1),
            (0, 0, 1),
            (1, 0, 1),
            (-1, 1, 1),
            (0, 1, 1),
            (1, 1, 1),
        ];
        let mut maxd_pp = self.max_overlap[PP];
        for idx in 0..n {
            let i = self.sorted[idx] as usize;
            let c = self.cell_of[i] as usize;
            let cx = (c % ncx) as isize;
            let cy = ((c / ncx) % ncx) as isize;
            let cz = (c / (ncx * ncx)) as isize;
            let pi_ = self.pos[i];
            let vi = self.vpred[i];
            let mut ai = [0.0; 3];
            // iterate over candidate ranges in `sorted`
            let own_end = self.cell_start[c + 1] as usize;
            let mut ranges: [(usize, usize); 14] = [(0, 0); 14];
            ranges[0] = (idx + 1, own_end);
            let mut nr = 1;
            for &(dx, dy, dz) in OFFS.iter() {
                let (x2, y2, z2) = (cx + dx, cy + dy, cz + dz);
                if x2 < 0
                    || y2 < 0
                    || x2 >= ncx as isize
                    || y2 >= ncx as isize
                    || z2 >= ncz as isize
                {
                    continue;
                }
                let c2 = ((z2 as usize) * ncx + y2 as usize) * ncx + x2 as usize;
                let (s, e) = (
                    self.cell_start[c2] as usize,
                    self.cell_start[c2 + 1] as usize,
                );
                if e > s {
                    ranges[nr] = (s, e);
                    nr += 1;
                }
            }
            for &(s, e) in &ranges[..nr] {
                for jdx in s..e {
                    let j = self.sorted[jdx] as usize;
                    let pj = self.pos[j];
                    let dx = pi_[0] - pj[0];
                    let dy = pi_[1] - pj[1];
                    let dz = pi_[2] - pj[2];
                    let r2 = dx * dx + dy * dy + dz * dz;
                    if r2 >= 1.0 {
                        continue;
                    }
                    let r = r2.sqrt();
                    let inv = 1.0 / r;
                    let (nx, ny, nz) = (dx * inv, dy * inv, dz * inv);
                    let d = 1.0 - r;
                    let vj = self.vpred[j];
                    // overlap rate = approach speed along n (n points j -> i)
                    let ddot =
                        -((vi[0] - vj[0]) * nx + (vi[1] - vj[1]) * ny + (vi[2] - vj[2]) * nz);
                    let f = lpp.force(d, ddot);
                    ai[0] += f * nx;
                    ai[1] += f * ny;
                    ai[2] += f * nz;
                    let aj = &mut self.acc[j];
                    aj[0] -= f * nx;
                    aj[1] -= f * ny;
                    aj[2] -= f * nz;
                    espring += 0.5 * lpp.k * d * d;
                    ncont += 1;
                    if d > maxd_pp {
                        maxd_pp = d;
                    }
                }
            }
            let a = &mut self.acc[i];
            a[0] += ai[0];
            a[1] += ai[1];
            a[2] += ai[2];
        }
        self.max_overlap[PP] = maxd_pp;
        self.spring_energy = espring;
        self.contacts_last = ncont;
        self.contacts_sum += ncont as u64;
        self.contact_steps += 1;
    }

    /// One velocity-Verlet step (kick, drift, force, kick).  The dashpots
    /// see the predicted full-step velocity v(t+dt) ~ v(t) + dt a(t) rather
    /// than the half-step velocity, which removes the O(dt) lag of the
    /// damping force (restitution error 1.5 % -> see the checks).
    fn step(&mut self) {
        let dt = self.dt;
        let h = 0.5 * dt;
        for i in 0..self.p.n {
            let (v, a, x) = (&mut self.vel[i], &self.acc[i], &mut self.pos[i]);
            let vp = &mut self.vpred[i];
            for k in 0..3 {
                v[k] += h * a[k];
                x[k] += dt * v[k];
                vp[k] = v[k] + h * a[k];
            }
        }
        self.steps += 1;
        self.t = self.steps as f64 * dt;
        self.compute_forces();
        for i in 0..self.p.n {
            let (v, a) = (&mut self.vel[i], &self.acc[i]);
            for k in 0..3 {
                v[k] += h * a[k];
            }
        }
    }

    /// Kinetic energy, potential energy (lab frame) per particle, and the
    /// centre-of-mass height above the base.
    fn energies(&self) -> (f64, f64, f64) {
        let n = self.p.n as f64;
        let ke: f64 = self
            .vel
            .iter()
            .map(|v| 0.5 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
            .sum();
        let zsum: f64 = self.pos.iter().map(|x| x[2]).sum();
        let (zb, _) = self.base(self.t);
        (ke / n, self.p.g * zsum / n, zsum / n - zb)
    }

    fn reset_overlap(&mut self) {
        for k in 0..4 {
            self.max_overlap_all[k] = self.max_overlap_all[k].max(self.max_overlap[k]);
            self.max_overlap[k] = 0.0;
        }
    }
}

// ---------------------------------------------------------------------------
// Ring-bin accumulators
// ---------------------------------------------------------------------------
struct Bins {
    nr: usize,
    nz: usize,
    radius: f64,
    height: f64,
    count: Vec<u64>,
    s_vr: Vec<f64>,
    s_vt: Vec<f64>,
    s_vz: Vec<f64>,
    /// Sum of v_z relative to the moving container (v_z - z_b'(t)).
    s_vzc: Vec<f64>,
    s_v2: Vec<f64>,
    /// Sums of v_r^2, v_theta^2 and v_z^2 (lab frame): the temperature's diagonal.
    s_v2_axes: [Vec<f64>; 3],
    samples: u64,
    outside: u64, // particle-samples clamped into the range (should be 0)
}

impl Bins {
    fn new(radius: f64, height: f64) -> Bins {
        // Rings of width 1 from the axis; particle centres stay within R - 1/2 (but for
        // overlaps), so the last ring runs on to R and holds the particles at the wall.
        let nr = ((radius - 0.5).ceil() as usize).max(1);
        let nz = height.ceil() as usize;
        let m = nr * nz;
        Bins {
            nr,
            nz,
            radius,
            height,
            count: vec![0; m],
            s_vr: vec![0.0; m],
            s_vt: vec![0.0; m],
            s_vz: vec![0.0; m],
            s_vzc: vec![0.0; m],
            s_v2: vec![0.0; m],
            s_v2_axes: std::array::from_fn(|_| vec![0.0; m]),
            samples: 0,
            outside: 0,
        }
    }

    fn sample(&mut self, sim: &Sim) {
        let (zb, vbase) = sim.base(sim.t);
        for (x, v) in sim.pos.iter().zip(sim.vel.iter()) {
            let zp = x[2] - zb;
            let r = (x[0] * x[0] + x[1] * x[1]).sqrt();
            let mut iz = zp.floor() as isize;
            let ir = (r.floor() as isize).min(self.nr as isize - 1);
            if iz < 0 || iz >= self.nz as isize || r > self.radius {
                self.outside += 1;
                iz = iz.clamp(0, self.nz as isize - 1);
            }
            let b = ir as usize * self.nz + iz as usize;
            let (vr, vt) = if r > 0.0 {
                (
                    (x[0] * v[0] + x[1] * v[1]) / r,
                    (x[0] * v[1] - x[1] * v[0]) / r,
                )
            } else {
                (0.0, 0.0)
            };
            self.count[b] += 1;
            self.s_vr[b] += vr;
            self.s_vt[b] += vt;
            self.s_vz[b] += v[2];
            self.s_vzc[b] += v[2] - vbase;
            self.s_v2[b] += v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
            for (s, c) in self.s_v2_axes.iter_mut().zip([vr, vt, v[2]]) {
                s[b] += c * c;
            }
        }
        self.samples += 1;
    }

    /// Bin b's mean velocity (v_r, v_theta, lab-frame v_z), its T and the diagonal of its
    /// temperature (T_r, T_theta, T_z, whose mean is T); None when it is empty.
    fn moments(&self, b: usize) -> Option<([f64; 3], f64, [f64; 3])> {
        let c = match self.count[b] {
            0 => return None,
            c => c as f64,
        };
        let u = [self.s_vr[b] / c, self.s_vt[b] / c, self.s_vz[b] / c];
        let axes = std::array::from_fn(|k| self.s_v2_axes[k][b] / c - u[k] * u[k]);
        let t = (self.s_v2[b] / c - u.iter().map(|x| x * x).sum::<f64>()) / 3.0;
        Some((u, t, axes))
    }

    /// Write the per-bin CSV (one row per (ir, iz); empty bins get n = eta = 0
    /// and nan velocities/temperature).
    fn write_fields(&self, path: &str) -> std::io::Result<()> {
        let mut w = BufWriter::new(File::create(path)?);
        writeln!(
            w,
            "ir,iz,r_lo,r_hi,z_lo,z_hi,samples,n,eta,u_r,u_theta,u_z,T,u_z_lab,T_r,T_theta,T_z"
        )?;
        let ns = self.samples.max(1) as f64;
        for ir in 0..self.nr {
            let r_lo = ir as f64;
            let r_hi = if ir + 1 == self.nr {
                self.radius
            } else {
                (ir + 1) as f64
            };
            for iz in 0..self.nz {
                let z_lo = iz as f64;
                let z_hi = ((iz + 1) as f64).min(self.height);
                let b = ir * self.nz + iz;
                let cnt = self.count[b];
                let vol = PI * (r_hi * r_hi - r_lo * r_lo) * (z_hi - z_lo);
                let n = cnt as f64 / (ns * vol);
                let eta = n * PI / 6.0;
                let uzc = if cnt > 0 {
                    self.s_vzc[b] / cnt as f64
                } else {
                    f64::NAN
                };
                let ([ur, ut, uz], t, [tr, tt, tz]) =
                    self.moments(b)
                        .unwrap_or(([f64::NAN; 3], f64::NAN, [f64::NAN; 3]));
                writeln!(
                    w,
                    "{ir},{iz},{r_lo},{r_hi},{z_lo},{z_hi},{cnt},{n:.8e},{eta:.8e},{ur:.8e},{ut:.8e},{uzc:.8e},{t:.8e},{uz:.8e},{tr:.8e},{tt:.8e},{tz:.8e}"
                )?;
            }
        }
        Ok(())
    }

    /// <|v|^2>/3 over all particle-samples (mean velocity not subtracted).
    fn global_temperature(&self) -> f64 {
        let c: f64 = self.count.iter().sum::<u64>() as f64;
        let v2: f64 = self.s_v2.iter().sum();
        v2 / c / 3.0
    }
}

// ---------------------------------------------------------------------------
// Production / general run
// ---------------------------------------------------------------------------
fn run(p: Params) -> std::io::Result<()> {
    let wall0 = Instant::now();
    if let Some(dir) = std::path::Path::new(&p.out).parent()
        && !dir.as_os_str().is_empty()
    {
        std::fs::create_dir_all(dir)?;
    }
    let mut sim = Sim::new(p.clone());
    sim.init_lattice();
    let dt = sim.dt;
    println!("# particles: {:?}", p);
    println!(
        "# A = {:.6}, dt = {:.6e}, laws (k, c): pp {:?}, base/lid {:?}, wall {:?}",
        sim.amp, dt, sim.law[PP], sim.law[BASE], sim.law[WALL]
    );
    let n_trans = (p.t_transient / dt).round() as u64;
    let n_avg = (p.t_average / dt).round() as u64;
    let sample_int = ((p.sample_every / dt).round() as u64).max(1);
    let series_int = ((p.series_every / dt).round() as u64).max(1);
    let total = n_trans + n_avg;

    let series_path = match p.out.strip_suffix(".csv") {
        Some(stem) => format!("{stem}.series.csv"),
        None => format!("{}.series.csv", p.out),
    };
    let mut ser = BufWriter::new(File::create(&series_path)?);
    writeln!(ser, "t,ke,zcom,max_overlap,e_tot,contacts")?;
    let write_series = |sim: &mut Sim, ser: &mut BufWriter<File>| -> std::io::Result<()> {
        let (ke, pe, zcom) = sim.energies();
        let mo = sim.max_overlap.iter().cloned().fold(0.0, f64::max);
        let etot = ke + pe + sim.spring_energy / sim.p.n as f64;
        let cpp = if sim.contact_steps > 0 {
            sim.contacts_sum as f64 / sim.contact_steps as f64
        } else {
            0.0
        };
        writeln!(
            ser,
            "{:.4},{:.10e},{:.8e},{:.6e},{:.12e},{:.4}",
            sim.t, ke, zcom, mo, etot, cpp
        )?;
        Ok(())
    };
    write_series(&mut sim, &mut ser)?;
    let mut contacts_total = 0u64;
    let mut steps_total = 0u64;
    let collect = |sim: &mut Sim, ct: &mut u64, st: &mut u64| {
        *ct += sim.contacts_sum;
        *st += sim.contact_steps;
        sim.contacts_sum = 0;
        sim.contact_steps = 0;
    };
    sim.reset_overlap();

    let mut bins = Bins::new(p.radius, p.height);
    let report_every = (total / 20).max(1);
    for s in 1..=total {
        sim.step();
        if s > n_trans && (s - n_trans).is_multiple_of(sample_int) {
            bins.sample(&sim);
        }
        if s % series_int == 0 {
            write_series(&mut sim, &mut ser)?;
            collect(&mut sim, &mut contacts_total, &mut steps_total);
            sim.reset_overlap();
        }
        if s % report_every == 0 {
            let el = wall0.elapsed().as_secs_f64();
            eprintln!(
                "t = {:9.2} ({:3.0}%), {:.0} steps/s, eta {:.0} s",
                sim.t,
                100.0 * s as f64 / total as f64,
                s as f64 / el,
                el * (total - s) as f64 / s as f64
            );
        }
    }
    collect(&mut sim, &mut contacts_total, &mut steps_total);
    sim.reset_overlap();
    ser.flush()?;
    bins.write_fields(&p.out)?;
    let wall = wall0.elapsed().as_secs_f64();
    println!("wrote {} and {}", p.out, series_path);
    println!("wall time: {:.1} s", wall);
    println!(
        "steps: {} ({:.0} steps/s, dt = {:.4e})",
        total,
        total as f64 / wall,
        dt
    );
    println!(
        "sample times: {}, particle-samples outside bins: {}",
        bins.samples, bins.outside
    );
    println!(
        "contacts per step (avg): {:.2}",
        contacts_total as f64 / steps_total.max(1) as f64
    );
    let mo = &sim.max_overlap_all;
    println!(
        "max overlap: {:.5} (pp {:.5}, base {:.5}, lid {:.5}, sidewall {:.5})",
        mo.iter().cloned().fold(0.0, f64::max),
        mo[PP],
        mo[BASE],
        mo[LID],
        mo[WALL]
    );
    if bins.samples > 0 {
        println!(
            "global <|v|^2>/3 over samples: {:.5}",
            bins.global_temperature()
        );
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Restitution checks
// ---------------------------------------------------------------------------

/// Run a collision and return (normal velocity before, after).  `overlap`
/// gives the current overlap (> 0 in contact); `vn` the normal approach
/// velocity.  Velocities are taken at the last step before the first overlap
/// and at the first step after the overlap has ended.
/// Run one collision; `overlap` gives the current overlap (> 0 in contact)
/// and `vv` the (normal approach, tangential) velocities, taken at the last
/// step before the first overlap and the first step after it ended.  Returns
/// ((vn before, vn after, duration of overlap), (vt before, vt after)).
fn collide2(
    sim: &mut Sim,
    overlap: &dyn Fn(&Sim) -> f64,
    vv: &dyn Fn(&Sim) -> (f64, f64),
) -> ((f64, f64, f64), (f64, f64)) {
    let mut before = vv(sim);
    let mut started = false;
    let mut t_start = 0.0;
    for _ in 0..10_000_000 {
        let v_prev = vv(sim);
        sim.step();
        let d = overlap(sim);
        if !started && d > 0.0 {
            started = true;
            before = v_prev;
            t_start = sim.t;
        } else if started && d <= 0.0 {
            let after = vv(sim);
            return ((before.0, after.0, sim.t - t_start), (before.1, after.1));
        }
    }
    panic!("collision did not finish");
}

/// Single-collision restitution tests.  The phase of the impact relative to
/// the time grid matters at O(dt/tc) (the dashpot force jumps to c v at
/// contact onset), so each case is repeated `TRIALS` times with the start
/// position shifted by a random fraction of a step's travel (plus a bit), and
/// the mean, spread and range of the velocity ratio are reported.
fn check_restitution(p: Params) {
    const TRIALS: usize = 64;
    println!(
        "# restitution checks: tc = {}, dt = tc/{}, damping = {}",
        p.tc,
        p.steps_per_tc,
        if p.damping_clipped {
            "clipped (calibrated)"
        } else {
            "standard x = -ln(e)/pi"
        }
    );
    for (name, e) in [("e", p.e), ("eb", p.eb), ("ew", p.ew)] {
        let xs = -e.ln() / PI;
        let xc = clipped_damping_ratio(e);
        println!(
            "#   {name} = {e}: standard x = {xs:.5} -> clipped-model e_eff = {:.5}; calibrated x = {xc:.5} -> e_eff = {:.5}",
            clipped_restitution(xs),
            clipped_restitution(xc)
        );
    }
    let mid = 0.5 * p.height;
    let mut rng = Rng::new(p.seed);
    println!(
        "case,target,v_in,mean_ratio,mean/target-1,std,min,max,max_overlap,contact_duration/tc"
    );
    // `setup(shift)` returns a ready Sim; `over` the overlap, `vv` (vn, vt)
    let mut run_case = |name: &str,
                        target: f64,
                        setup: &dyn Fn(f64) -> Sim,
                        over: &dyn Fn(&Sim) -> f64,
                        vv: &dyn Fn(&Sim) -> (f64, f64)| {
        let mut ratios = Vec::new();
        let (mut vin, mut dur, mut mo, mut dvt) = (0.0, 0.0, 0.0f64, 0.0f64);
        for _ in 0..TRIALS {
            let mut sim = setup(rng.uniform());
            let ((vi, vo, d), (t0, t1)) = collide2(&mut sim, over, vv);
            ratios.push(-vo / vi);
            vin = vi;
            dur += d / TRIALS as f64;
            mo = mo.max(sim.max_overlap.iter().cloned().fold(0.0, f64::max));
            dvt = dvt.max((t1 - t0).abs());
        }
        let m = ratios.iter().sum::<f64>() / TRIALS as f64;
        let sd =
            (ratios.iter().map(|r| (r - m) * (r - m)).sum::<f64>() / (TRIALS - 1) as f64).sqrt();
        let mn = ratios.iter().cloned().fold(f64::INFINITY, f64::min);
        let mx = ratios.iter().cloned().fold(0.0, f64::max);
        println!(
            "{name},{target},{vin:.4},{m:.5},{:+.3}%,{sd:.5},{mn:.5},{mx:.5},{mo:.5},{:.3}",
            100.0 * (m / target - 1.0),
            dur / p.tc
        );
        if dvt > 0.0 {
            println!("#   max |change of tangential velocity| = {dvt:.2e}");
        }
    };
    let quiet = |q: &mut Params, g: f64| {
        q.vb = 0.0;
        q.g = g;
    };

    // 1. particle dropped on the static base (gravity on, Vb = 0)
    for h0 in [1.5, 5.0, 20.0] {
        let mut q = p.clone();
        quiet(&mut q, p.g);
        q.height = h0 + 5.0;
        let setup = |u: f64| {
            let mut sim = Sim::new(q.clone());
            sim.set_particles(vec![[0.0, 0.0, h0 + 0.05 * u]], vec![[0.0, 0.0, 0.0]]);
            sim
        };
        run_case(
            &format!("base drop from z~{h0}"),
            p.eb,
            &setup,
            &|s| 0.5 - s.pos[0][2],
            &|s| (-s.vel[0][2], 0.0),
        );
    }
    // lid: gravity off, particle thrown up
    {
        let mut q = p.clone();
        quiet(&mut q, 0.0);
        let h = q.height;
        let setup = |u: f64| {
            let mut sim = Sim::new(q.clone());
            sim.set_particles(vec![[0.0, 0.0, h - 2.0 - 0.05 * u]], vec![[0.0, 0.0, 2.0]]);
            sim
        };
        run_case(
            "lid g=0 v=2",
            p.eb,
            &setup,
            &|s| s.pos[0][2] + 0.5 - h,
            &|s| (s.vel[0][2], 0.0),
        );
    }
    // 2. sidewall: gravity off, radial and oblique throws
    for (vx, vy) in [(1.0, 0.0), (3.0, 0.0), (2.0, 1.5)] {
        let mut q = p.clone();
        quiet(&mut q, 0.0);
        let rw = q.radius - 0.5;
        let setup = |u: f64| {
            let mut sim = Sim::new(q.clone());
            sim.set_particles(vec![[rw - 1.0 - 0.05 * u, 0.0, mid]], vec![[vx, vy, 0.0]]);
            sim
        };
        run_case(
            &format!("sidewall g=0 v=({vx} {vy})"),
            p.ew,
            &setup,
            &|s| (s.pos[0][0].powi(2) + s.pos[0][1].powi(2)).sqrt() - rw,
            &|s| {
                let [x, y, _] = s.pos[0];
                let [vx, vy, _] = s.vel[0];
                let r = (x * x + y * y).sqrt();
                ((x * vx + y * vy) / r, (x * vy - y * vx) / r)
            },
        );
    }
    // 3. head-on particle-particle collision, gravity off
    for v in [0.5, 2.0] {
        let mut q = p.clone();
        quiet(&mut q, 0.0);
        let setup = |u: f64| {
            let mut sim = Sim::new(q.clone());
            let x0 = 1.0 + 0.05 * u;
            sim.set_particles(
                vec![[-x0, 0.0, mid], [x0, 0.0, mid]],
                vec![[v, 0.0, 0.0], [-v, 0.0, 0.0]],
            );
            sim
        };
        run_case(
            &format!("particle-particle head-on g=0 v_rel={}", 2.0 * v),
            p.e,
            &setup,
            &|s| 1.0 - (s.pos[1][0] - s.pos[0][0]),
            &|s| (s.vel[0][0] - s.vel[1][0], s.vel[0][0] + s.vel[1][0]),
        );
    }
    println!("# (for particle-particle the 'tangential' line is the total momentum change)");
}

/// Wall-sliding test: one particle thrown nearly tangentially at the
/// frictionless, inelastic (ew) cylinder wall, with gravity, in a tall static
/// container.  The normal velocity decays by ew per bounce while the bounces
/// get ever more frequent (inelastic collapse onto the wall), after which the
/// particle slides round the wall in permanent contact while free-falling.
fn check_wallslide(p: Params) {
    let mut q = p.clone();
    q.vb = 0.0;
    let rw = q.radius - 0.5;
    let z0 = q.height - 5.0;
    let mut sim = Sim::new(q);
    let (vr0, vt0) = (0.3, 2.0);
    sim.set_particles(vec![[rw - 0.5, 0.0, z0]], vec![[vr0, vt0, 0.0]]);
    println!(
        "# wall-slide test: start r = {}, v_r = {vr0}, v_theta = {vt0}, z = {z0}, g = {}, ew = {}",
        rw - 0.5,
        p.g,
        p.ew
    );
    println!("t,bounces,in_contact_fraction_last_unit,z,v_z,v_theta,overlap");
    let per_unit = (1.0 / sim.dt).round() as u64;
    let (mut bounces, mut was_in, mut in_steps) = (0u64, false, 0u64);
    while sim.pos[0][2] > 1.0 && sim.t < 30.0 {
        sim.step();
        let [x, y, z] = sim.pos[0];
        let r = (x * x + y * y).sqrt();
        let inside = r > rw;
        if inside && !was_in {
            bounces += 1;
        }
        was_in = inside;
        in_steps += inside as u64;
        if sim.steps.is_multiple_of(per_unit) {
            let [vx, vy, vz] = sim.vel[0];
            println!(
                "{:.2},{bounces},{:.3},{z:.3},{vz:.4},{:.4},{:.2e}",
                sim.t,
                in_steps as f64 / per_unit as f64,
                (x * vy - y * vx) / r,
                (r - rw).max(0.0)
            );
            in_steps = 0;
        }
    }
}

fn main() {
    let p = parse_args();
    match p.check.as_deref() {
        Some("restitution") => check_restitution(p),
        Some("wallslide") => check_wallslide(p),
        Some(other) => {
            eprintln!("unknown check {other}");
            std::process::exit(2)
        }
        None => {
            if let Err(e) = run(p) {
                eprintln!("error: {e}");
                std::process::exit(1)
            }
        }
    }
}

/// Run by `cargo test` (`test = true` for this example in Cargo.toml): the contact laws
/// against the restitution they are set to, and an elastic bed against energy
/// conservation.
#[cfg(test)]
mod tests {
    use super::*;

    /// The mean rebound ratio of `TRIALS` collisions at random phases of the time step.
    fn mean_ratio(
        setup: &dyn Fn(f64) -> Sim,
        overlap: &dyn Fn(&Sim) -> f64,
        vv: &dyn Fn(&Sim) -> (f64, f64),
    ) -> f64 {
        const TRIALS: usize = 16;
        let mut rng = Rng::new(7);
        (0..TRIALS)
            .map(|_| {
                let mut sim = setup(rng.uniform());
                let ((vi, vo, _), _) = collide2(&mut sim, overlap, vv);
                -vo / vi
            })
            .sum::<f64>()
            / TRIALS as f64
    }

    fn quiet(g: f64) -> Params {
        Params {
            vb: 0.0,
            g,
            ..Params::default()
        }
    }

    /// Each contact type returns the normal velocity times its restitution (to 1%, the
    /// phase-averaged time-step error being ~0.3%); the clipped dashpot's own closed form
    /// gives the requested e exactly.
    #[test]
    fn contacts_rebound_with_their_restitution() {
        for e in [0.5, 0.68, 0.91] {
            let x = clipped_damping_ratio(e);
            assert!((clipped_restitution(x) - e).abs() < 1e-9, "e = {e}");
        }
        // base: dropped from rest under gravity
        let q = Params {
            height: 10.0,
            ..quiet(1.0)
        };
        let base = mean_ratio(
            &|u| {
                let mut s = Sim::new(q.clone());
                s.set_particles(vec![[0.0, 0.0, 5.0 + 0.05 * u]], vec![[0.0; 3]]);
                s
            },
            &|s| 0.5 - s.pos[0][2],
            &|s| (-s.vel[0][2], 0.0),
        );
        assert!((base / q.eb - 1.0).abs() < 0.01, "base {base} for {}", q.eb);
        // sidewall: thrown radially without gravity
        let q = quiet(0.0);
        let rw = q.radius - 0.5;
        let wall = mean_ratio(
            &|u| {
                let mut s = Sim::new(q.clone());
                s.set_particles(
                    vec![[rw - 1.0 - 0.05 * u, 0.0, 15.0]],
                    vec![[2.0, 0.0, 0.0]],
                );
                s
            },
            &|s| s.pos[0][0].hypot(s.pos[0][1]) - rw,
            &|s| {
                let [x, y, _] = s.pos[0];
                ((x * s.vel[0][0] + y * s.vel[0][1]) / x.hypot(y), 0.0)
            },
        );
        assert!((wall / q.ew - 1.0).abs() < 0.01, "wall {wall} for {}", q.ew);
        // two particles head-on: the relative normal velocity
        let pair = mean_ratio(
            &|u| {
                let mut s = Sim::new(q.clone());
                let x0 = 1.0 + 0.05 * u;
                s.set_particles(
                    vec![[-x0, 0.0, 15.0], [x0, 0.0, 15.0]],
                    vec![[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]],
                );
                s
            },
            &|s| 1.0 - (s.pos[1][0] - s.pos[0][0]),
            &|s| (s.vel[0][0] - s.vel[1][0], 0.0),
        );
        assert!((pair / q.e - 1.0).abs() < 0.01, "pair {pair} for {}", q.e);
    }

    /// The bins' temperature components. A gas started with every velocity along z has
    /// T_z = 3 T and nothing across; elastic collisions, in a box at rest without gravity,
    /// then share the energy out equally among the three (equipartition: each within 5% of
    /// T over 5 time units, after 15 in which each has ~60 collisions: the excess of T_z
    /// decays on ~2 time units); in every bin the components' mean is T.
    #[test]
    fn elastic_collisions_share_the_temperature_among_its_components() {
        let p = Params {
            g: 0.0,
            ..elastic_box(400)
        };
        let mut sim = Sim::new(p.clone());
        sim.init_lattice();
        let mut rng = Rng::new(3);
        let vel: Vec<[f64; 3]> = (0..p.n).map(|_| [0.0, 0.0, 3.0 * rng.normal()]).collect();
        let pos = sim.pos.clone();
        sim.set_particles(pos, vel);
        // the temperatures over all bins (count-weighted), and the worst bin's
        // |mean of the components / T - 1|
        let global = |bins: &Bins| {
            let (mut c, mut t, mut axes, mut worst) = (0.0, 0.0, [0.0; 3], 0.0f64);
            for b in 0..bins.count.len() {
                if let Some((_, tb, ab)) = bins.moments(b) {
                    let w = bins.count[b] as f64;
                    c += w;
                    t += w * tb;
                    for k in 0..3 {
                        axes[k] += w * ab[k];
                    }
                    worst = worst.max(((ab[0] + ab[1] + ab[2]) / (3.0 * tb) - 1.0).abs());
                }
            }
            (t / c, axes.map(|a| a / c), worst)
        };
        let mut start = Bins::new(p.radius, p.height);
        start.sample(&sim);
        let (t, [tr, tt, tz], worst) = global(&start);
        assert!(tr < 1e-3 * t && tt < 1e-3 * t, "across {tr}, {tt} of T {t}");
        assert!(
            (tz / (3.0 * t) - 1.0).abs() < 0.05,
            "T_z {tz} of 3 T = {}",
            3.0 * t
        );
        assert!(worst < 1e-9, "components' mean off T by {worst:.1e}");
        while sim.t < 15.0 {
            sim.step();
        }
        let mut bins = Bins::new(p.radius, p.height);
        let mut next = sim.t;
        while sim.t < 20.0 {
            sim.step();
            if sim.t >= next {
                bins.sample(&sim);
                next += 0.05;
            }
        }
        let (t, axes, worst) = global(&bins);
        for (name, a) in ["T_r", "T_theta", "T_z"].iter().zip(axes) {
            assert!((a / t - 1.0).abs() < 0.05, "{name} = {a} against T = {t}");
        }
        assert!(worst < 1e-9, "components' mean off T by {worst:.1e}");
    }

    /// N spheres in a container of R* = 5, L* = 20 at rest, every contact elastic.
    fn elastic_box(n: usize) -> Params {
        Params {
            n,
            radius: 5.0,
            height: 20.0,
            e: 1.0,
            eb: 1.0,
            ew: 1.0,
            vb: 0.0,
            ..Params::default()
        }
    }

    /// With every contact elastic and the container at rest, kinetic + potential + spring
    /// energy is conserved (velocity Verlet: to ~1e-4 over 20 time units).
    #[test]
    fn an_elastic_bed_conserves_energy() {
        let p = elastic_box(150);
        let mut sim = Sim::new(p);
        sim.init_lattice();
        let total = |s: &Sim| {
            let (ke, pe, _) = s.energies();
            ke + pe + s.spring_energy / s.p.n as f64
        };
        sim.step();
        let e0 = total(&sim);
        let mut worst = 0.0f64;
        while sim.t < 20.0 {
            sim.step();
            worst = worst.max((total(&sim) / e0 - 1.0).abs());
        }
        assert!(worst < 2e-3, "energy drift {worst:.2e}");
        assert!(sim.contacts_sum > 0, "no contacts in 20 time units");
    }
}
