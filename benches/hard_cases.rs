//! The hard-case list of issue #5 (`tests/common/hard.rs`), timed: each case run once
//! the way `vibrobed run` runs it (column start, march, HDF5 file), on its own thread and
//! in a memory account of its own, so that the counting allocator's peak is that run's
//! heap, the Newton solve's alongside its march included (`vibrobed::memory::Account`;
//! each thread's share includes a 64 MiB gemm scratch buffer that is mostly never
//! touched, see `vibrobed::memory`). Prints a Markdown
//! table of outcome, steps, factorizations, wall time, peak heap and the roll, then the
//! fine grid 96 x 192 that CI does not run.
//!
//! `cargo bench --bench hard_cases` (~3 min on 2 cores, the fine grid ~2.2 min of it);
//! `cargo bench --bench hard_cases -- TEXT` runs only the rows whose name contains TEXT
//! (e.g. `-- 96`), `-- quick` all but the fine grid, `-- grids` adds the physics cases on
//! 10 x 36 and 16 x 32 (the README's count of converging runs). `--set KEY=VALUE`
//! (or `--set=KEY=VALUE`, repeatable) adds an override to every row, after the row's own,
//! e.g. `-- quick --set model.mean_free_path_limit=2.5` (the README's hard cases with the
//! rarefied-viscosity limit).

#[path = "../tests/common/hard.rs"]
mod hard;

use std::path::Path;
use std::time::Instant;
use vibrobed::model::case::Case;
use vibrobed::run::{RunOptions, run};

#[global_allocator]
static ALLOCATOR: vibrobed::memory::Tracking = vibrobed::memory::Tracking;

/// One row of the table.
fn row(name: &str, sets: &[&str], dir: &Path) -> String {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let case = Case::load(Path::new(hard::CASE), &sets).expect("hard case loads");
    let grid = format!("{} x {}", case.grid.nr, case.grid.nz);
    let opts = RunOptions {
        force: true,
        ..RunOptions::new(dir.join(format!("{}.h5", name.replace([' ', '=', '.'], "_"))))
    };
    // a fresh thread and an account of its own: the peak counts this run's allocations
    // only, those of the Newton solve alongside its march included
    let (result, wall, peak) = std::thread::spawn(move || {
        let account = std::sync::Arc::new(vibrobed::memory::Account::default());
        let start = Instant::now();
        let result = vibrobed::memory::joined(&account, || run(&case, &opts));
        let wall = start.elapsed().as_secs_f64();
        let peak = account.peak().unwrap_or(0);
        (result, wall, peak as f64 / (1024.0 * 1024.0))
    })
    .join()
    .expect("run thread");
    let mib = format!("{peak:.1}");
    match result {
        Ok(r) => {
            let o = &r.outcome;
            let outcome = match &o.failure {
                None => "steady state".to_string(),
                Some(f) => format!("fails: {}", short(&f.to_string())),
            };
            let roll = if r.roll.omega.is_finite() {
                format!(
                    "({:.2}, {:.2}), {:.4}",
                    r.roll.eye_r, r.roll.eye_z, r.roll.omega
                )
            } else {
                "-".to_string()
            };
            format!(
                "| {name} | {grid} | {} | {outcome} | {} | {} | {wall:.2} | {mib} | {roll} |",
                r.model.grid.unknowns(),
                o.steps,
                o.profile.factorizations,
            )
        }
        Err(e) => format!(
            "| {name} | {grid} | | fails: {} | | | {wall:.2} | {mib} | |",
            short(&e.to_string())
        ),
    }
}

/// A failure's message without its trailing detail: up to the diffsol message's own "at
/// time", the fastest unknown or the step budget's advice.
fn short(message: &str) -> String {
    let m = message
        .replace(
            "in the elastic-wall column (initial state): ",
            "column start: ",
        )
        .replace("ODE solver error: ", "");
    let cut = [
        " at time =",
        "; fastest",
        " (the steps stay small",
        " in cell (",
    ]
    .iter()
    .filter_map(|p| m.find(p))
    .min()
    .unwrap_or(m.len());
    m[..cut].replace('|', "/")
}

/// The arguments: the filters and `quick`/`grids` (cargo's own `--bench` and any other
/// `--flag` dropped), and the values of `--set KEY=VALUE` / `--set=KEY=VALUE`.
fn split_sets(mut args: impl Iterator<Item = String>) -> (Vec<String>, Vec<String>) {
    let (mut words, mut sets) = (Vec::new(), Vec::new());
    while let Some(a) = args.next() {
        if let Some(set) = a.strip_prefix("--set=") {
            sets.push(set.to_string());
        } else if a == "--set" {
            sets.extend(args.next());
        } else if !a.starts_with("--") {
            words.push(a);
        }
    }
    (words, sets)
}

fn main() {
    // cargo bench passes `--bench`; any other argument filters the rows by name
    ALLOCATOR.installed();
    let (args, extra) = split_sets(std::env::args().skip(1));
    // `quick`: the hard cases without the fine grid
    let quick = args.iter().any(|a| a == "quick");
    let filters: Vec<&String> = args
        .iter()
        .filter(|a| *a != "quick" && *a != "grids")
        .collect();
    let keep = |name: &str| filters.is_empty() || filters.iter().any(|f| name.contains(f.as_str()));
    let dir = tempfile::tempdir().expect("temporary directory");
    println!(
        "| case | grid | unknowns | outcome | steps | LUs | wall s | peak heap MiB | eye (r*, z*), Omega* |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    for case in hard::CASES.iter().filter(|c| keep(c.name)) {
        let sets: Vec<&str> = hard::BASE
            .iter()
            .chain(case.sets)
            .copied()
            .chain(extra.iter().map(String::as_str))
            .collect();
        println!("{}", row(case.name, &sets, dir.path()));
    }
    // `grids`: the physics cases again on two other grids, to see how much converging is
    // a property of the grid
    if args.iter().any(|a| a == "grids") {
        for (nr, nz) in [(10, 36), (16, 32)] {
            let grid = [format!("grid.nr={nr}"), format!("grid.nz={nz}")];
            for case in hard::CASES
                .iter()
                .filter(|c| !c.sets.iter().any(|s| s.starts_with("grid.")))
            {
                let sets: Vec<&str> = hard::BASE
                    .iter()
                    .copied()
                    .chain(grid.iter().map(String::as_str))
                    .chain(case.sets.iter().copied())
                    .chain(extra.iter().map(String::as_str))
                    .collect();
                let name = format!("{} ({nr} x {nz})", case.name);
                println!("{}", row(&name, &sets, dir.path()));
            }
        }
    }
    let fine = "Fig. 9 on the fine grid 96 x 192";
    if keep(fine) && !quick {
        let sets: Vec<&str> = hard::FINE
            .iter()
            .copied()
            .chain(extra.iter().map(String::as_str))
            .collect();
        println!("{}", row(fine, &sets, dir.path()));
    }
}
