//! Bad input, table-driven: each malformed case or flag gives one line on stderr that names
//! the key or path, the value and what is allowed, exits with 2, and leaves no output file.

use std::path::{Path, PathBuf};
use std::process::Command;

const GOOD: &str = r#"
[bed]
particles = 700
radius = 14.5
height = 30

[restitution]
particle = 0.91
base = 0.91
wall = 0.68

[drive]
vb = 1.14

[grid]
nr = 4
nz = 8
"#;

/// One row: a description, the case text, extra arguments, words the message must hold.
struct Row {
    what: &'static str,
    case: String,
    args: Vec<String>,
    words: &'static [&'static str],
}

fn set(kv: &str) -> Vec<String> {
    vec!["--set".into(), kv.into()]
}

fn rows(dir: &Path) -> Vec<Row> {
    let good = || GOOD.to_string();
    let s = |v: &str| v.to_string();
    let corrupt = dir.join("corrupt.h5");
    std::fs::write(&corrupt, b"this is not an HDF5 file").unwrap();
    let foreign = dir.join("foreign.h5");
    {
        let f = hdf5::File::create(&foreign).unwrap();
        f.new_dataset::<f64>().shape(3).create("data").unwrap();
    }
    let existing = dir.join("existing.h5");
    std::fs::write(&existing, b"results of an earlier run").unwrap();
    let init = |p: &PathBuf| set(&format!("run.initial=\"{}\"", p.display()));
    // a run of the good case on its uniform grid, to start a stretched one from
    let uniform = dir.join("uniform.h5");
    let case = dir.join("uniform.toml");
    std::fs::write(&case, GOOD).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_vibrobed"))
        .arg("run")
        .arg(&case)
        .args(["-q", "--set", "run.error_estimate=false", "-o"])
        .arg(&uniform)
        .output()
        .unwrap();
    assert!(
        uniform.is_file(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    vec![
        Row {
            what: "missing key",
            case: good().replace("particles = 700\n", ""),
            args: vec![],
            words: &["particles"],
        },
        Row {
            what: "missing section",
            case: good().replace("[drive]\nvb = 1.14\n", ""),
            args: vec![],
            words: &["drive"],
        },
        Row {
            what: "unknown key",
            case: good(),
            args: set("grid.nx=3"),
            words: &["nx"],
        },
        Row {
            what: "unknown section",
            case: good() + "\n[solver]\nx = 1\n",
            args: vec![],
            words: &["solver"],
        },
        Row {
            what: "wrong type",
            case: good(),
            args: set("bed.radius=\"wide\""),
            words: &["radius"],
        },
        Row {
            what: "wrong type (grid)",
            case: good(),
            args: set("grid.nr=2.5"),
            words: &["nr"],
        },
        Row {
            what: "unknown closure",
            case: good(),
            args: set("model.closure=\"navier\""),
            words: &["navier", "jenkins"],
        },
        Row {
            what: "unknown inelastic losses",
            case: good() + "\n[model]\ninelastic_losses = \"elastic\"\n",
            args: vec![],
            words: &[
                "model.inelastic_losses",
                "elastic",
                "nearly-elastic",
                "exact",
            ],
        },
        Row {
            what: "mean free path limit per layer zero",
            case: good(),
            args: set("model.mean_free_path_limit_per_layer=0"),
            words: &["model.mean_free_path_limit_per_layer", "0", "> 0"],
        },
        Row {
            what: "mean free path limit zero",
            case: good(),
            args: set("model.mean_free_path_limit=0"),
            words: &["model.mean_free_path_limit", "0", "> 0"],
        },
        Row {
            what: "mean free path limit negative",
            case: good() + "\n[model]\nmean_free_path_limit = -2.5\n",
            args: vec![],
            words: &["model.mean_free_path_limit", "-2.5", "> 0"],
        },
        Row {
            what: "mean free path limit infinite",
            case: good(),
            args: set("model.mean_free_path_limit=inf"),
            words: &["model.mean_free_path_limit", "inf", "finite"],
        },
        Row {
            what: "mean free path limit not a number",
            case: good(),
            args: set("model.mean_free_path_limit=\"short\""),
            words: &["mean_free_path_limit"],
        },
        Row {
            what: "restitution above 1",
            case: good(),
            args: set("restitution.wall=1.5"),
            words: &["restitution.wall", "1.5", "(0, 1]"],
        },
        Row {
            what: "restitution zero",
            case: good(),
            args: set("restitution.particle=0"),
            words: &["restitution.particle", "(0, 1]"],
        },
        Row {
            what: "negative base restitution",
            case: good(),
            args: set("restitution.base=-0.2"),
            words: &["restitution.base"],
        },
        Row {
            what: "no particles",
            case: good(),
            args: set("bed.particles=0"),
            words: &["bed.particles", "> 0"],
        },
        Row {
            what: "negative particles",
            case: good(),
            args: set("bed.particles=-5"),
            words: &["bed.particles"],
        },
        Row {
            what: "grid under 2 cells (r)",
            case: good(),
            args: set("grid.nr=1"),
            words: &["grid.nr", ">= 2"],
        },
        Row {
            what: "grid under 2 cells (z)",
            case: good(),
            args: set("grid.nz=0"),
            words: &["grid.nz", ">= 2"],
        },
        Row {
            what: "zero grid ratio",
            case: good(),
            args: set("grid.z_ratio=0"),
            words: &["grid.z_ratio = 0", "from 0.01 to 100"],
        },
        Row {
            what: "negative grid ratio",
            case: good(),
            args: set("grid.r_ratio=-0.5"),
            words: &["grid.r_ratio = -0.5", "from 0.01 to 100"],
        },
        Row {
            what: "infinite grid ratio",
            case: good(),
            args: set("grid.z_ratio=inf"),
            words: &["grid.z_ratio = inf", "from 0.01 to 100"],
        },
        Row {
            what: "grid ratio out of range",
            case: good(),
            args: set("grid.r_ratio=1000"),
            words: &["grid.r_ratio = 1000", "from 0.01 to 100"],
        },
        Row {
            what: "grid ratio not a number",
            case: good(),
            args: set("grid.z_ratio=\"steep\""),
            words: &["z_ratio"],
        },
        Row {
            what: "run.initial on another stretching",
            case: good(),
            args: [init(&uniform), set("grid.z_ratio=3")].concat(),
            words: &["run.initial", "uniform.h5", "faces", "grid.z_ratio"],
        },
        Row {
            what: "more particles than fit",
            case: good(),
            args: set("bed.particles=1e6"),
            words: &["bed.particles", "close packing"],
        },
        Row {
            what: "NaN",
            case: good(),
            args: set("drive.vb=nan"),
            words: &["drive.vb", "NaN"],
        },
        Row {
            what: "infinity",
            case: good(),
            args: set("run.steady_tol=inf"),
            words: &["run.steady_tol", "inf"],
        },
        Row {
            what: "negative snapshots per decade",
            case: good(),
            args: set("run.snapshots_per_decade=-1"),
            words: &[
                "run.snapshots_per_decade",
                "-1",
                "0 (no log-spaced snapshots) to 100",
            ],
        },
        Row {
            what: "too many snapshots per decade",
            case: good(),
            args: set("run.snapshots_per_decade=1000"),
            words: &["run.snapshots_per_decade", "1000", "to 100"],
        },
        Row {
            what: "both drives",
            case: good(),
            args: set("drive.amplitude_mm=1.1"),
            words: &["drive", "exactly one of"],
        },
        Row {
            what: "dimensional drive without diameter",
            case: good().replace("vb = 1.14", "amplitude_mm = 1.14\nfrequency_hz = 50"),
            args: vec![],
            words: &["bed.diameter_mm"],
        },
        Row {
            what: "error estimate on an odd grid",
            case: good(),
            args: vec![
                "--set".into(),
                "run.error_estimate=true".into(),
                "--set".into(),
                "grid.nz=13".into(),
            ],
            words: &["grid.nz", "13", "even"],
        },
        Row {
            what: "malformed TOML",
            case: good().replace("[grid]", "[grid"),
            args: vec![],
            words: &["case.toml"],
        },
        Row {
            what: "malformed --set",
            case: good(),
            args: set("grid.nr"),
            words: &["--set", "KEY=VALUE"],
        },
        Row {
            what: "output directory missing",
            case: good(),
            args: vec![s("-o"), dir.join("absent/x.h5").display().to_string()],
            words: &["absent", "does not exist"],
        },
        Row {
            what: "output path through a file",
            case: good(),
            args: vec![s("-o"), corrupt.join("x.h5").display().to_string()],
            words: &["corrupt.h5"],
        },
        Row {
            what: "existing output without --force",
            case: good(),
            args: vec![s("-o"), existing.display().to_string()],
            words: &["existing.h5", "--force"],
        },
        Row {
            what: "corrupt run.initial",
            case: good(),
            args: init(&corrupt),
            words: &["run.initial", "corrupt.h5"],
        },
        Row {
            what: "foreign run.initial",
            case: good(),
            args: init(&foreign),
            words: &["run.initial", "foreign.h5", "not a vibrobed"],
        },
        Row {
            what: "missing run.initial",
            case: good(),
            args: init(&dir.join("nowhere.h5")),
            words: &["run.initial", "nowhere.h5"],
        },
        Row {
            what: "resume of a foreign file",
            case: good(),
            args: vec![s("--resume"), foreign.display().to_string()],
            words: &["--resume", "foreign.h5"],
        },
    ]
}

#[test]
fn every_bad_input_is_one_clear_line_exit_2_and_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let table = rows(dir.path());
    assert!(table.len() >= 20);
    for (k, row) in table.iter().enumerate() {
        let case = dir.path().join("case.toml");
        std::fs::write(&case, &row.case).unwrap();
        let default_out = dir.path().join("out").join(format!("row{k}.h5"));
        std::fs::create_dir_all(default_out.parent().unwrap()).unwrap();
        let mut cmd = Command::new(env!("CARGO_BIN_EXE_vibrobed"));
        cmd.arg("run").arg("-q");
        if row.args.first().map(String::as_str) != Some("--resume") {
            cmd.arg(&case);
            if !row.args.iter().any(|a| a == "-o") {
                cmd.arg("-o").arg(&default_out);
            }
        }
        let out = cmd.args(&row.args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        eprintln!("{:40} {}", row.what, err.trim());
        assert_eq!(
            out.status.code(),
            Some(2),
            "{}: exit {:?}, {err}",
            row.what,
            out.status.code()
        );
        assert_eq!(
            err.trim().lines().count(),
            1,
            "{}: not one line: {err}",
            row.what
        );
        for w in row.words {
            assert!(err.contains(w), "{}: message lacks {w:?}: {err}", row.what);
        }
        assert!(
            !default_out.exists(),
            "{}: left {}",
            row.what,
            default_out.display()
        );
        let before = std::fs::read(dir.path().join("existing.h5")).unwrap();
        assert_eq!(
            before, b"results of an earlier run",
            "{}: touched an existing file",
            row.what
        );
    }
}
