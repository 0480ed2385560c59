//! Sweeps on a scheduler: `vibrobed sweep CASE --vary ... --plan DIR` run by GNU parallel
//! (and a job by its Slurm script), then `vibrobed sweep --collect DIR`, gives the table a
//! direct `vibrobed sweep` of the same points writes, but for the wall times; points not
//! run or failed are rows with their reason. Coarse grids (4 x 8): each point runs in a
//! fraction of a second.

use std::path::Path;
use std::process::{Command, Output, Stdio};

const CASE: &str = "cases/paper-vb1.14.toml";
const COARSE: [&str; 6] = [
    "--set",
    "grid.nr=4",
    "--set",
    "grid.nz=8",
    "--set",
    "run.error_estimate=false",
];

fn vibrobed(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vibrobed"))
        .args(args)
        .output()
        .expect("vibrobed runs")
}

fn ok(out: &Output) {
    assert!(
        out.status.code().is_some_and(|c| c <= 1),
        "exit {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// GNU parallel on the PATH (not the other `parallel`, of moreutils); if not, the test
/// says it skips.
fn gnu_parallel() -> bool {
    let found = Command::new("parallel")
        .arg("--version")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).contains("GNU parallel"));
    if !found {
        eprintln!("SKIPPED: GNU parallel is not installed (apt-get install parallel)");
    }
    found
}

/// Run `lines` of a plan's jobs with GNU parallel, two at a time.
fn parallel(lines: &str) {
    let mut child = Command::new("parallel")
        .args(["--will-cite", "--jobs", "2"])
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    use std::io::Write;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(lines.as_bytes())
        .unwrap();
    // parallel exits with the number of failed jobs: the failing points are meant to fail
    child.wait().unwrap();
}

/// The cells of a CSV line (quoted cells may hold commas and doubled quotes).
fn cells(line: &str) -> Vec<String> {
    let (mut out, mut cell, mut quoted) = (vec![], String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                cell.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(std::mem::take(&mut cell)),
            _ => cell.push(c),
        }
    }
    out.push(cell);
    out
}

/// A summary.csv as rows of cells, without its wall-time column.
fn table(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    let rows: Vec<Vec<String>> = text.lines().map(cells).collect();
    let wall = rows[0].iter().position(|h| h == "wall_seconds").unwrap();
    rows.into_iter()
        .map(|mut r| {
            r.remove(wall);
            r
        })
        .collect()
}

fn column<'a>(rows: &'a [Vec<String>], name: &str) -> Vec<&'a str> {
    let k = rows[0].iter().position(|h| h == name).unwrap();
    rows[1..].iter().map(|r| r[k].as_str()).collect()
}

/// `vibrobed sweep CASE <args> COARSE`, as a plan in `dir` or run into it.
fn sweep(dir: &Path, args: &[&str], plan: bool) -> Output {
    let d = dir.to_str().unwrap();
    let mut all = vec!["sweep", CASE];
    all.extend(args);
    all.extend(if plan {
        ["--plan", d, "-q"]
    } else {
        ["-o", d, "--force"]
    });
    all.extend(COARSE);
    vibrobed(&all)
}

fn collect(dir: &Path) -> Output {
    vibrobed(&["sweep", "--collect", dir.to_str().unwrap()])
}

#[test]
fn a_plan_run_by_gnu_parallel_and_slurm_collects_to_the_sweeps_table() {
    if !gnu_parallel() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("plan");
    // R* = 4 packs the column above 0.65: that point fails before it writes a file
    let vary = ["--vary", "bed.radius=14.5,12,4"];
    let out = sweep(&dir, &vary, true);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let jobs = std::fs::read_to_string(dir.join("jobs.txt")).unwrap();
    let lines: Vec<&str> = jobs.lines().collect();
    assert_eq!(lines.len(), 3);
    for (line, radius) in lines.iter().zip(["14.5", "12", "4"]) {
        assert!(
            line.contains(&format!("bed.radius={radius}.toml")),
            "{line}"
        );
        assert!(line.contains(" run /") && line.contains(" -o /"), "{line}");
        // one thread each, as the sweep's points: its numbers
        assert!(line.starts_with("RAYON_NUM_THREADS=1 /"), "{line}");
    }
    let slurm = std::fs::read_to_string(dir.join("slurm.sh")).unwrap();
    assert!(slurm.contains("#SBATCH --array=0-2\n"), "{slurm}");

    // nothing run yet: every row says so
    ok(&collect(&dir));
    let rows = table(&dir);
    for reason in column(&rows, "reason") {
        assert!(reason.starts_with("not run: no /"), "{reason}");
    }

    // the first two lines with GNU parallel, the last with the Slurm script as one array
    // task would run it
    parallel(&(lines[..2].join("\n") + "\n"));
    ok(&collect(&dir));
    let partial = table(&dir);
    assert_eq!(column(&partial, "converged")[..2], ["1", "1"]);
    assert!(column(&partial, "reason")[2].starts_with("not run"));
    let status = Command::new("sh")
        .arg(dir.join("slurm.sh"))
        .env("SLURM_ARRAY_TASK_ID", "2")
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(1), "the R* = 4 point fails");
    let out = collect(&dir);
    assert_eq!(out.status.code(), Some(1), "not every point converged");
    let collected = table(&dir);
    let reason = column(&collected, "reason")[2];
    assert!(reason.contains("packing fraction"), "{reason}");

    // the same points by `vibrobed sweep` into the same directory: the same table
    let out = sweep(&dir, &vary, false);
    ok(&out);
    assert_eq!(table(&dir), collected);
    // and the collection of the sweep's own files is that table too
    ok(&collect(&dir));
    assert_eq!(table(&dir), collected);
}

#[test]
fn continuation_chains_are_one_job_each_and_collect_like_the_sweep() {
    if !gnu_parallel() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("chains");
    // two chains along ew: R* = 14.5 continues from ew = 1, R* = 4 fails at its first point
    // and its second starts from its own initial state (and fails too)
    let args = [
        "--vary",
        "restitution.wall=1.0,0.8",
        "--vary",
        "bed.radius=14.5,4",
        "--continuation",
    ];
    let out = sweep(&dir, &args, true);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let jobs = std::fs::read_to_string(dir.join("jobs.txt")).unwrap();
    assert_eq!(jobs.lines().count(), 2, "{jobs}");
    for line in jobs.lines() {
        let runs: Vec<&str> = line.split(" ; ").collect();
        assert_eq!(runs.len(), 2, "{line}");
        assert!(runs[1].contains("--continue-from"), "{line}");
        assert!(runs[1].contains("restitution.wall=0.8"), "{line}");
    }
    parallel(&jobs);
    ok(&collect(&dir));
    let collected = table(&dir);
    let from = column(&collected, "started_from");
    let files = column(&collected, "file");
    assert_eq!(from[1], files[0], "ew = 0.8 starts from ew = 1");
    assert_eq!((from[0], from[2], from[3]), ("", "", ""));
    assert_eq!(column(&collected, "converged"), ["1", "1", "0", "0"]);

    let out = sweep(&dir, &args, false);
    ok(&out);
    assert_eq!(table(&dir), collected);
}

#[test]
fn bad_plan_and_collect_input_is_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("p");
    let vary = ["--vary", "restitution.wall=0.9,0.7"];
    assert!(sweep(&dir, &vary, true).status.success());
    let before = std::fs::read(dir.join("jobs.txt")).unwrap();
    let names = |d: &Path| {
        let mut n: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        n.sort();
        n
    };
    let listing = names(&dir);
    let empty = tmp.path().join("empty");
    std::fs::create_dir(&empty).unwrap();
    let d = dir.to_str().unwrap();
    let checks: [(Vec<&str>, &[&str]); 4] = [
        // a second plan over the first
        (
            vec![
                "sweep",
                CASE,
                "--vary",
                "restitution.wall=0.9,0.7",
                "--plan",
                d,
            ],
            &["exists", "--force"],
        ),
        // a bad value is refused before anything is written
        (
            vec![
                "sweep",
                CASE,
                "--vary",
                "restitution.wall=0.9,1.5",
                "--plan",
                d,
                "--force",
            ],
            &["restitution.wall", "1.5"],
        ),
        (
            vec!["sweep", "--collect", empty.to_str().unwrap()],
            &["--collect", "plan.toml", "--plan DIR"],
        ),
        (
            vec![
                "sweep",
                CASE,
                "--vary",
                "restitution.wall=0.9",
                "--plan",
                d,
                "-o",
                d,
            ],
            &["--plan", "--output"],
        ),
    ];
    for (args, words) in checks {
        let out = vibrobed(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        for w in words {
            assert!(err.contains(w), "{args:?}: lacks {w:?}: {err}");
        }
    }
    assert_eq!(std::fs::read(dir.join("jobs.txt")).unwrap(), before);
    assert_eq!(names(&dir), listing);
    assert_eq!(names(&empty), Vec::<String>::new());
}
