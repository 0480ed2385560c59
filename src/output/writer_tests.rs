//! Tests of the writer.

use super::*;
use crate::output::testing::{NR, NZ, fields, files_shared, meta, row, steady_info, write_run};
use crate::output::{info, read_last_state};

/// A whole f64 dataset of an open file, e.g. `"series/time"`.
fn whole(f: &File, name: &str) -> Vec<f64> {
    f.dataset(name).unwrap().read_raw().unwrap()
}

fn series_len(path: &Path) -> usize {
    let file = File::open(path).unwrap();
    file.dataset("series/time").unwrap().shape()[0]
}

#[test]
fn write_steady_twice_overwrites() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.h5");
    let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
    assert_eq!(w.path(), path);
    w.write_steady(&fields(NR, NZ, 1.0), &steady_info())
        .unwrap();
    let second = fields(NR, NZ, 2.0);
    let failed = SteadyInfo {
        converged: false,
        residual: 0.5,
        time: 3.0,
        steps: 7,
        wall_seconds: 0.5,
        eye_r: 0.0,
        eye_z: 0.0,
        omega: 0.0,
        max_speed_ratio: 0.0,
        formation_time: -1.0,
        reason: "stalled: solver diverged: NaN in T".into(),
        estimate: None,
        newton_finish: None,
        energy: None,
        start: Some(crate::output::layout::StartInfo {
            kind: "rest".into(),
            note: "the column start failed".into(),
        }),
    };
    w.write_steady(&second, &failed).unwrap();
    w.finish().unwrap();

    let state = read_last_state(&path).unwrap();
    assert_eq!(state.time, 3.0);
    assert_eq!(state.fields.pressure, second.pressure);
    assert_eq!(state.fields.u_z_faces, second.u_z_faces);
    let text = info(&path).unwrap();
    assert!(text.contains("converged:    0 (no)"), "{text}");
    assert!(text.contains("solver diverged: NaN in T"), "{text}");
}

#[test]
fn refuses_to_overwrite_without_force() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.h5");
    let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
    w.append_series(&row(0)).unwrap();
    w.finish().unwrap();

    let err = Writer::create(&path, false, &meta(NR, NZ)).err().unwrap();
    assert!(matches!(err, OutputError::Exists { .. }), "{err:?}");
    let msg = err.to_string();
    assert_eq!(
        msg,
        format!(
            "output file {} exists; pass --force to overwrite it",
            path.display()
        )
    );
    // The refused attempt left the file alone.
    assert_eq!(series_len(&path), 1);

    let w = Writer::create(&path, true, &meta(NR, NZ)).unwrap();
    w.finish().unwrap();
    assert_eq!(series_len(&path), 0);
}

#[test]
fn missing_parent_directory_is_a_clear_error() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let parent = dir.path().join("output");
    let path = parent.join("x.h5");
    let err = Writer::create(&path, false, &meta(NR, NZ)).err().unwrap();
    assert!(
        matches!(err, OutputError::MissingDirectory { .. }),
        "{err:?}"
    );
    assert_eq!(
        err.to_string(),
        format!(
            "cannot create {}: directory {} does not exist",
            path.display(),
            parent.display()
        )
    );
    assert!(!parent.exists());
}

#[test]
fn wrong_shapes_are_errors() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.h5");

    let mut bad = meta(NR, NZ);
    bad.r_faces.pop();
    let e = Writer::create(&path, false, &bad).err().unwrap();
    assert_eq!(
        e.to_string(),
        format!(
            "{}: r_faces has 4 entries, expected nr + 1 = 5",
            path.display()
        )
    );
    let mut bad = meta(NR, NZ);
    bad.z_faces.push(9.0);
    let e = Writer::create(&path, false, &bad).err().unwrap();
    assert!(
        e.to_string()
            .contains("z_faces has 5 entries, expected nz + 1 = 4"),
        "{e}"
    );
    assert!(!path.exists());

    let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
    let mut f = fields(NR, NZ, 0.0);
    f.temperature = Array2::zeros((NR, NZ));
    let e = w.write_snapshot(1.0, &f).unwrap_err();
    assert!(
        e.to_string()
            .contains("snapshot field T has shape (4, 3), expected (3, 4)"),
        "{e}"
    );
    let mut f = fields(NR, NZ, 0.0);
    f.u_r_faces = Array2::zeros((NZ, NR));
    let e = w.write_steady(&f, &steady_info()).unwrap_err();
    assert!(e.to_string().contains("steady field u_r_faces"), "{e}");
    // Nothing was written by the failed calls.
    let f = fields(NR, NZ, 0.0);
    w.write_snapshot(1.0, &f).unwrap();
    w.finish().unwrap();
    let file = File::open(&path).unwrap();
    assert_eq!(file.dataset("snapshots/eta").unwrap().shape(), [1, NZ, NR]);
    assert!(!file.link_exists("steady"));
}

#[test]
fn transposed_input_is_written_in_z_r_order() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.h5");
    let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
    let mut f = fields(NR, NZ, 0.0);
    // Same logical (nz, nr) array, but stored column-major.
    let eta = f.eta.clone();
    f.eta = eta.t().as_standard_layout().into_owned().reversed_axes();
    assert!(!f.eta.is_standard_layout());
    w.write_snapshot(1.0, &f).unwrap();
    drop(w);
    assert_eq!(read_last_state(&path).unwrap().fields.eta, eta);
}

/// A file of format 3 (without the energy budget) resumed: its rows are appended to the
/// series it has, in SWMR mode as before, and /steady gains the budget's attributes.
#[test]
fn a_file_of_format_3_resumes_without_the_budget_series() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.h5");
    let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
    w.append_series(&row(0)).unwrap();
    drop(w);
    {
        let f = File::open_rw(&path).unwrap();
        for name in ENERGY_SERIES_NAMES {
            f.unlink(&format!("series/{name}")).unwrap();
        }
        write_string_attr(&f, &path, root::FORMAT, "3").unwrap();
    }
    let mut w = Writer::open_append(&path).unwrap();
    assert!(w.swmr);
    w.append_series(&row(1)).unwrap();
    assert_eq!(w.read_series("time").unwrap(), [0.0, 0.5]);
    assert!(w.read_series("base_input").is_err());
    w.write_steady(&fields(NR, NZ, 1.0), &steady_info())
        .unwrap();
    w.finish().unwrap();
    let f = crate::output::OutputFile::open(&path).unwrap();
    assert_eq!(f.format().unwrap().as_deref(), Some("3"));
    let s = f.series().unwrap();
    assert_eq!((s.rows(), s.energy), (2, None));
    let steady = f.steady().unwrap();
    assert_eq!(steady.complete().unwrap().energy, steady_info().energy);
}

#[test]
fn reopened_file_appends_after_its_rows() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.h5");
    write_run(&path);
    let mut w = Writer::open_append(&path).unwrap();
    assert_eq!(w.read_series("time").unwrap(), [0.0, 0.5, 1.0]);
    assert_eq!(w.first_snapshot_time(), Some(0.25));
    w.append_series(&row(3)).unwrap();
    w.write_snapshot(2.0, &fields(NR, NZ, 0.0)).unwrap();
    assert_eq!(w.read_series("omega").unwrap(), [0.0, 0.01, 0.02, 0.03]);
    assert_eq!(
        w.read_series("base_input").unwrap(),
        [50.0, 51.0, 52.0, 53.0]
    );
    assert!(w.read_series("nonsense").is_err());
    drop(w);
    let text = info(&path).unwrap();
    assert!(text.contains("complete:    no"), "{text}");
    assert!(text.contains("snapshots:   3, t = 0.25 .. 2"), "{text}");
    let xdmf = std::fs::read_to_string(dir.path().join("run.xdmf")).unwrap();
    assert!(xdmf.contains("snapshot 2") && xdmf.contains("\"steady\""));
}

/// A new file is built under its partial name and has its own name only in SWMR write
/// mode: once `create` returns, `path` opens for a SWMR reader while the writer lives, no
/// partial file is left, and a stale partial file of a killed run is left alone. With
/// `force` it replaces the file at `path` (whose old contents are gone).
#[test]
fn create_gives_the_file_its_name_in_swmr_mode() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.h5");
    let stale = dir.path().join("run.h5.partial.1");
    std::fs::write(&stale, b"left by a killed run").unwrap();
    let names = || {
        let mut v: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
    assert_eq!(names(), ["run.h5", "run.h5.partial.1"]);
    assert!(partial_path(&path).ends_with(format!("run.h5.partial.{}", std::process::id())));
    w.append_series(&row(0)).unwrap();
    // the library's reader, as `vibrobed info` reads a running file (SWMR)
    let reader = crate::output::reader::OutputFile::open(&path).unwrap();
    assert_eq!(reader.series().unwrap().rows(), 1);
    drop(reader);
    drop(w);
    let mut again = Writer::create(&path, true, &meta(NR, NZ)).unwrap();
    again.append_series(&row(1)).unwrap();
    drop(again);
    assert_eq!(series_len(&path), 1);
    assert_eq!(names(), ["run.h5", "run.h5.partial.1"]);
    assert_eq!(std::fs::read(&stale).unwrap(), b"left by a killed run");
}

/// The XDMF index lists each of the first `XDMF_LAG` snapshots as it is written,
/// later never lags by more than 1 / XDMF_LAG of those it lists (and is not rewritten at
/// every snapshot), and lists them all once `/steady` is written (snapshots written
/// further apart than `XDMF_INTERVAL`: here without that interval).
#[test]
fn the_xdmf_index_lags_by_at_most_a_sixteenth() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.h5");
    let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
    w.set_xdmf_interval(Duration::ZERO);
    let listed = || {
        std::fs::read_to_string(dir.path().join("run.xdmf"))
            .map(|t| t.matches("<Time Value=").count())
            .unwrap_or(0)
    };
    let mut rewrites = 0;
    let mut last = 0;
    for k in 1..=400 {
        w.write_snapshot(k as f64, &fields(NR, NZ, 1.0)).unwrap();
        let l = listed();
        if k <= XDMF_LAG {
            assert_eq!(l, k);
        }
        assert!(l <= k && k - l <= l / XDMF_LAG, "{k} snapshots, {l} listed");
        if l != last {
            rewrites += 1;
            last = l;
        }
    }
    // every snapshot up to 2 XDMF_LAG, then geometrically: 2 XDMF_LAG + XDMF_LAG ln(400 /
    // (2 XDMF_LAG)) ~ 72
    assert!(rewrites < 100, "{rewrites} rewrites for 400 snapshots");
    w.write_steady(&fields(NR, NZ, 2.0), &steady_info())
        .unwrap();
    assert_eq!(listed(), 400);
}

/// Rows appended in batches (as the writer thread takes them) make the same `/series` as
/// the same rows appended one at a time: every column, every row, in order, after rows
/// already in the file.
#[test]
fn rows_appended_at_once_are_the_rows_appended_one_by_one() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let (one, batched) = (dir.path().join("one.h5"), dir.path().join("batched.h5"));
    let rows: Vec<SeriesRow> = (0..7).map(row).collect();
    let mut w = Writer::create(&one, false, &meta(NR, NZ)).unwrap();
    for r in &rows {
        w.append_series(r).unwrap();
    }
    drop(w);
    let mut w = Writer::create(&batched, false, &meta(NR, NZ)).unwrap();
    w.append_series(&rows[0]).unwrap();
    w.append_series_rows(&rows[1..4]).unwrap();
    w.append_series_rows(&[]).unwrap();
    w.append_series_rows(&rows[4..]).unwrap();
    drop(w);
    let (a, b) = (File::open(&one).unwrap(), File::open(&batched).unwrap());
    for name in series_names() {
        let path = format!("{SERIES}/{name}");
        assert_eq!(whole(&a, &path), whole(&b, &path), "/{path}");
        assert_eq!(whole(&b, &path).len(), rows.len(), "/{path}");
    }
    let time: Vec<f64> = rows.iter().map(|r| r.time).collect();
    assert_eq!(whole(&b, "series/time"), time);
}

/// Snapshots written in batches make the same `/snapshots` (fields and times, in order,
/// after a snapshot already there) and XDMF index as the same snapshots written one at a
/// time.
#[test]
fn snapshots_written_at_once_are_the_snapshots_written_one_by_one() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let (one, batched) = (dir.path().join("one.h5"), dir.path().join("batched.h5"));
    let snaps: Vec<(f64, FieldSet)> = (0..6)
        .map(|i| (0.5 * i as f64, fields(NR, NZ, 1.0 + i as f64)))
        .collect();
    let mut w = Writer::create(&one, false, &meta(NR, NZ)).unwrap();
    for (t, f) in &snaps {
        w.write_snapshot(*t, f).unwrap();
    }
    drop(w);
    let refs: Vec<(f64, &FieldSet)> = snaps.iter().map(|(t, f)| (*t, f)).collect();
    let mut w = Writer::create(&batched, false, &meta(NR, NZ)).unwrap();
    w.write_snapshot(refs[0].0, refs[0].1).unwrap();
    w.write_snapshots(&refs[1..4]).unwrap();
    w.write_snapshots(&[]).unwrap();
    w.write_snapshots(&refs[4..]).unwrap();
    drop(w);
    let (a, b) = (File::open(&one).unwrap(), File::open(&batched).unwrap());
    for name in SNAPSHOT_FIELDS.into_iter().chain([TIME]) {
        let path = format!("{SNAPSHOTS}/{name}");
        assert_eq!(whole(&a, &path), whole(&b, &path), "/{path}");
    }
    let times: Vec<f64> = snaps.iter().map(|(t, _)| *t).collect();
    assert_eq!(whole(&b, "snapshots/time"), times);
    let eta = whole(&b, "snapshots/eta");
    assert_eq!(eta.len(), snaps.len() * NR * NZ);
    assert_eq!(eta[3 * NR * NZ], snaps[3].1.eta[[0, 0]]);
    assert_eq!(
        std::fs::read_to_string(xdmf::path_of(&one)).unwrap(),
        std::fs::read_to_string(xdmf::path_of(&batched))
            .unwrap()
            .replace("batched.h5", "one.h5")
    );
}

/// Snapshots written in quick succession are listed in the XDMF index once the interval
/// since its last rewrite has passed (the first one at once), and all of them with
/// `/steady`.
#[test]
fn the_xdmf_index_is_rewritten_at_most_once_an_interval() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.h5");
    let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
    let interval = Duration::from_millis(300);
    w.set_xdmf_interval(interval);
    let listed = || {
        std::fs::read_to_string(dir.path().join("run.xdmf"))
            .map(|t| t.matches("<Time Value=").count())
            .unwrap_or(0)
    };
    let start = std::time::Instant::now();
    for k in 1..=5 {
        w.write_snapshot(k as f64, &fields(NR, NZ, 1.0)).unwrap();
    }
    if start.elapsed() < interval {
        assert_eq!(listed(), 1);
    }
    std::thread::sleep(interval);
    w.write_snapshot(6.0, &fields(NR, NZ, 1.0)).unwrap();
    let rewritten = std::time::Instant::now();
    assert_eq!(listed(), 6);
    w.write_snapshot(7.0, &fields(NR, NZ, 1.0)).unwrap();
    if rewritten.elapsed() < interval {
        assert_eq!(listed(), 6);
    }
    w.write_steady(&fields(NR, NZ, 2.0), &steady_info())
        .unwrap();
    assert_eq!(listed(), 7);
}
