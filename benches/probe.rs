//! The random suite of issue #11: seeded random beds over the range users sweep, each run
//! the way `vibrobed run` runs it (column start, march, Newton finish, HDF5 file), on both
//! closures and two grids. Prints one Markdown row per run (outcome, failure class, start,
//! steps, LUs, wall, and what its file holds) and then, per closure and grid, how many
//! reached steady state and how many files were other than readable, complete and finite.
//!
//! The `file` column checks each run's HDF5 file as a user would meet it: it opens, its
//! `/steady` is complete, its `failure` attribute is the reason's class (`none` when
//! converged), and no dataset under `/series`, `/snapshots` or `/steady` holds a NaN or an
//! infinity. `ok` when all hold, else the first that does not; `none` when the run
//! stopped before writing a file (its reason says why).
//!
//! `cargo bench --bench probe` (40 beds x 2 closures x 2 grids); arguments:
//! `--beds N` (default 40), `--seed S` (default 1), `--grid NRxNZ` (repeatable; default
//! 10x36 and 12x24), `--closure jenkins|garzo-dufty` (repeatable; default both),
//! `--jobs J` (runs at once, default the machine's cores: the wall times are then those
//! of runs sharing the machine), `--set KEY=VALUE` (repeatable, added to every run),
//! `--alongside` (the runs one at a time, each with the machine as a lone `vibrobed run`
//! has it: its Jacobians on both cores and Newton's method from the start alongside the
//! march; the outcome then says `steady, alongside` where the run took that solve's state),
//! `--states` (the outcome of a converged run gives its Omega* and eye, to compare the
//! steady states of two suites).
//!
//! The ranges: N 150-3000 (log-uniform), R* 8-25, L* 30-60, e 0.70-0.97, eb = e +- 0.05
//! (at most 1), ew 0.3-1, Vb* 0.6-3.

use rayon::prelude::*;
use std::path::Path;
use std::time::Instant;
use vibrobed::discretization::colouring::serial_jacobians;
use vibrobed::model::case::Case;
use vibrobed::output::reader::{OutputFile, StoredSteady};
use vibrobed::run::{RunOptions, run};

/// splitmix64: a seeded generator good enough for drawing parameters (and no dependency).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [a, b).
    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One random bed.
#[derive(Clone, Debug)]
struct Bed {
    id: usize,
    particles: f64,
    radius: f64,
    height: f64,
    e: f64,
    eb: f64,
    ew: f64,
    vb: f64,
}

fn beds(count: usize, seed: u64) -> Vec<Bed> {
    let mut rng = Rng(seed);
    (0..count)
        .map(|id| {
            let particles = (rng.uniform(150f64.ln(), 3000f64.ln()).exp()).round();
            let radius = rng.uniform(8.0, 25.0);
            let height = rng.uniform(30.0, 60.0);
            let e = rng.uniform(0.70, 0.97);
            let eb = (e + rng.uniform(-0.05, 0.05)).min(1.0);
            let ew = rng.uniform(0.3, 1.0);
            let vb = rng.uniform(0.6, 3.0);
            // rounded, so that a row's parameters rerun it exactly with --set
            let r3 = |x: f64| (x * 1000.0).round() / 1000.0;
            Bed {
                id,
                particles,
                radius: r3(radius),
                height: r3(height),
                e: r3(e),
                eb: r3(eb),
                ew: r3(ew),
                vb: r3(vb),
            }
        })
        .collect()
}

impl Bed {
    fn sets(&self, closure: &str, nr: usize, nz: usize) -> Vec<String> {
        let mut sets = vibrobed::model::case::bed_overrides([
            self.particles,
            self.radius,
            self.height,
            self.e,
            self.eb,
            self.ew,
            self.vb,
        ]);
        sets.extend([
            format!("model.closure=\"{closure}\""),
            format!("grid.nr={nr}"),
            format!("grid.nz={nz}"),
            "run.error_estimate=false".to_string(),
        ]);
        sets
    }
}

/// The result of one run.
struct Row {
    converged: bool,
    /// `ok`, `none` or what is wrong with the run's file.
    file: String,
    line: String,
}

/// The first non-finite value in `/series`, `/snapshots` and `/steady`, named.
fn non_finite(path: &Path) -> Result<Option<String>, String> {
    let f = hdf5::File::open(path).map_err(|e| e.to_string())?;
    for group in ["series", "snapshots", "steady"] {
        let Ok(g) = f.group(group) else { continue };
        for name in g.member_names().map_err(|e| e.to_string())? {
            let Ok(ds) = g.dataset(&name) else { continue };
            if ds.dtype().map_err(|e| e.to_string())?.is::<f64>() {
                let v: Vec<f64> = ds.read_raw().map_err(|e| e.to_string())?;
                if let Some(x) = v.iter().find(|x| !x.is_finite()) {
                    return Ok(Some(format!("/{group}/{name} holds {x}")));
                }
            }
        }
    }
    Ok(None)
}

/// What a run's file holds against its outcome: `ok`, `none` (no file) or the first
/// problem (see the module's comment).
fn check_file(path: &Path, class: &str) -> String {
    if !path.exists() {
        return "none".to_string();
    }
    // the reader's handle is closed before the file is opened again below (HDF5 refuses
    // a second handle with other locking flags)
    let steady = match OutputFile::open(path) {
        Ok(f) => f.steady(),
        Err(e) => return format!("unreadable: {e}"),
    };
    match steady {
        Ok(StoredSteady::Complete(_)) => {}
        Ok(StoredSteady::Absent) => return "no /steady".to_string(),
        Ok(StoredSteady::Incomplete { missing }) => {
            return format!("/steady lacks {}", missing.join(", "));
        }
        Err(e) => return format!("/steady unreadable: {e}"),
    }
    let failure = hdf5::File::open(path)
        .and_then(|f| f.group("steady"))
        .and_then(|g| g.attr("failure"))
        .and_then(|a| a.read_scalar::<hdf5::types::VarLenUnicode>());
    match failure {
        Ok(f) if f.as_str() == class => {}
        Ok(f) => return format!("failure attribute `{}` against class `{class}`", f.as_str()),
        Err(e) => return format!("no failure attribute: {e}"),
    }
    match non_finite(path) {
        Ok(None) => "ok".to_string(),
        Ok(Some(what)) => what,
        Err(e) => format!("unreadable: {e}"),
    }
}

/// `steady`, `steady, alongside` when the state is that of the Newton solve alongside the
/// march, and with `states` its Omega* and eye.
fn steady_outcome(r: &vibrobed::run::Report, states: bool) -> String {
    let mut s = "steady".to_string();
    if r.outcome
        .newton_finish
        .is_some_and(|f| f.alongside.is_some())
    {
        s.push_str(", alongside");
    }
    if states {
        let roll = &r.roll;
        s.push_str(&format!(
            " (Omega* {:.6}, eye {:.4}, {:.4})",
            roll.omega, roll.eye_r, roll.eye_z
        ));
    }
    s
}

/// The first word of a failure's reason: its class (issue #11's classes), or the whole
/// reason's first words when it has none.
fn class_of(reason: &str) -> String {
    reason.split([':', ' ']).next().unwrap_or("").to_string()
}

fn short(reason: &str) -> String {
    let r: String = reason.chars().take(110).collect();
    r.replace('|', "/")
}

fn one(
    bed: &Bed,
    closure: &str,
    nr: usize,
    nz: usize,
    extra: &[String],
    dir: &Path,
    states: bool,
) -> Row {
    let mut sets = bed.sets(closure, nr, nz);
    sets.extend(extra.iter().cloned());
    let case =
        Case::load(Path::new("cases/paper-vb1.14-uniform.toml"), &sets).expect("probe case loads");
    let out = dir.join(format!("bed{}-{closure}-{nr}x{nz}.h5", bed.id));
    let opts = RunOptions {
        force: true,
        ..RunOptions::new(out.clone())
    };
    let start = Instant::now();
    let result = std::panic::catch_unwind(|| run(&case, &opts));
    let wall = start.elapsed().as_secs_f64();
    let params = format!(
        "{} | {} | {} | {} | {} | {} | {} | {}",
        bed.particles, bed.radius, bed.height, bed.e, bed.eb, bed.ew, bed.vb, closure
    );
    let (converged, outcome, class, steps, lus, start) = match result {
        Err(_) => (
            false,
            "PANIC".to_string(),
            "panic".to_string(),
            0,
            0,
            String::new(),
        ),
        Ok(Err(e)) => {
            let r = e.to_string();
            (false, short(&r), class_of(&r), 0, 0, String::new())
        }
        Ok(Ok(r)) => {
            let o = &r.outcome;
            match &o.failure {
                None => (
                    true,
                    steady_outcome(&r, states),
                    String::new(),
                    o.steps,
                    o.profile.factorizations,
                    r.start.kind.clone(),
                ),
                Some(f) => {
                    let s = f.to_string();
                    (
                        false,
                        short(&s),
                        class_of(&s),
                        o.steps,
                        o.profile.factorizations,
                        r.start.kind.clone(),
                    )
                }
            }
        }
    };
    let file = check_file(&out, if converged { "none" } else { &class });
    Row {
        converged,
        line: format!(
            "| {} | {params} | {nr}x{nz} | {outcome} | {class} | {start} | {steps} | {lus} | {wall:.2} | {file} |",
            bed.id
        ),
        file,
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let (mut count, mut seed, mut jobs) = (40usize, 1u64, 0usize);
    let (mut grids, mut closures, mut extra) = (Vec::new(), Vec::new(), Vec::new());
    let (mut alongside, mut states) = (false, false);
    while let Some(a) = args.next() {
        let mut value = |name: &str| {
            args.next()
                .unwrap_or_else(|| panic!("{name} needs a value"))
        };
        match a.as_str() {
            "--beds" => count = value("--beds").parse().expect("--beds N"),
            "--seed" => seed = value("--seed").parse().expect("--seed S"),
            "--jobs" => jobs = value("--jobs").parse().expect("--jobs J"),
            "--grid" => {
                let g = value("--grid");
                let (r, z) = g.split_once('x').expect("--grid NRxNZ");
                grids.push((r.parse().expect("nr"), z.parse().expect("nz")));
            }
            "--closure" => closures.push(value("--closure")),
            "--set" => extra.push(value("--set")),
            "--alongside" => alongside = true,
            "--states" => states = true,
            _ => {}
        }
    }
    if grids.is_empty() {
        grids = vec![(10, 36), (12, 24)];
    }
    if closures.is_empty() {
        closures = vec!["jenkins".to_string(), "garzo-dufty".to_string()];
    }
    if jobs > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(jobs)
            .build_global()
            .expect("thread pool");
    }
    let beds = beds(count, seed);
    let dir = tempfile::tempdir().expect("temporary directory");
    let mut runs = Vec::new();
    for &(nr, nz) in &grids {
        for c in &closures {
            for b in &beds {
                runs.push((b.clone(), c.clone(), nr, nz));
            }
        }
    }
    println!(
        "| bed | N | R* | L* | e | eb | ew | Vb* | closure | grid | outcome | class | start | steps | LUs | wall s | file |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let start = Instant::now();
    let each = |(b, c, nr, nz): &(Bed, String, usize, usize)| {
        let row = if alongside {
            one(b, c, *nr, *nz, &extra, dir.path(), states)
        } else {
            // the beds share the machine: each assembles its Jacobians on its own thread
            serial_jacobians(|| one(b, c, *nr, *nz, &extra, dir.path(), states))
        };
        println!("{}", row.line);
        // the run's file is not needed once its row is out
        let _ = std::fs::remove_file(dir.path().join(format!("bed{}-{c}-{nr}x{nz}.h5", b.id)));
        (c.clone(), *nr, *nz, row)
    };
    let rows: Vec<(String, usize, usize, Row)> = if alongside {
        runs.iter().map(each).collect()
    } else {
        runs.par_iter().map(each).collect()
    };
    println!();
    println!("| closure | grid | steady | of | files not ok |");
    println!("|---|---|---|---|---|");
    for &(nr, nz) in &grids {
        for c in &closures {
            let these: Vec<&Row> = rows
                .iter()
                .filter(|(rc, r, z, _)| rc == c && *r == nr && *z == nz)
                .map(|t| &t.3)
                .collect();
            let ok = these.iter().filter(|r| r.converged).count();
            let bad = these.iter().filter(|r| r.file != "ok").count();
            println!("| {c} | {nr}x{nz} | {ok} | {} | {bad} |", these.len());
        }
    }
    println!(
        "\n{} runs in {:.0} s (seed {seed})",
        rows.len(),
        start.elapsed().as_secs_f64()
    );
}
