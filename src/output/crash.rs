//! The crash safety that [`crate::output`] promises, tested: a file whose writer was
//! dropped, or whose process died (in SWMR writing, or after it while finishing the file),
//! is readable and gives the last state it holds; and no second writer takes a file that a
//! writer holds.

use std::path::Path;

use hdf5::File;
use ndarray::Array2;

use super::reader::{OutputFile, StoredSteady};
use super::testing::{
    NR, NZ, close_inherited_hdf5_files, fields, files_exclusive, files_shared, meta, row,
    steady_info,
};
use super::{Writer, info, read_last_state};

#[test]
fn dropped_writer_leaves_readable_incomplete_file() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.h5");
    let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
    // No state yet: a clear error.
    {
        let e = read_last_state(&path).unwrap_err();
        assert!(e.to_string().contains("no /steady and no snapshots"), "{e}");
    }
    for i in 0..2 {
        w.append_series(&row(i)).unwrap();
    }
    let last = fields(NR, NZ, 5.0);
    w.write_snapshot(0.5, &fields(NR, NZ, 4.0)).unwrap();
    w.write_snapshot(1.5, &last).unwrap();
    drop(w);

    let f = OutputFile::open(&path).unwrap();
    assert!(!f.complete().unwrap());
    assert_eq!(f.series().unwrap().rows(), 2);
    assert_eq!(f.snapshot_times().unwrap(), [0.5, 1.5]);
    assert_eq!(f.steady().unwrap(), StoredSteady::Absent);

    let state = f.last_state().unwrap();
    assert_eq!(state.time, 1.5);
    assert_eq!(state.fields.eta, last.eta);
    assert_eq!(state.fields.temperature, last.temperature);
    assert_eq!(state.fields.u_r, last.u_r);
    assert_eq!(state.fields.u_z, last.u_z);
    assert_eq!(state.fields.pressure, Array2::<f64>::zeros((NZ, NR)));
    assert_eq!(state.fields.u_r_faces, Array2::<f64>::zeros((NZ, NR + 1)));
    assert_eq!(state.fields.u_z_faces, Array2::<f64>::zeros((NZ + 1, NR)));
}

#[test]
fn incomplete_steady_falls_back_to_last_snapshot() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.h5");
    let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
    let snap = fields(NR, NZ, 1.0);
    w.write_snapshot(2.0, &snap).unwrap();
    w.write_steady(&fields(NR, NZ, 9.0), &steady_info())
        .unwrap();
    w.finish().unwrap();
    {
        // As if the run died while writing /steady.
        let f = File::open_rw(&path).unwrap();
        f.group("steady").unwrap().delete_attr("reason").unwrap();
    }
    let state = read_last_state(&path).unwrap();
    assert_eq!(state.time, 2.0);
    assert_eq!(state.fields.eta, snap.eta);
    assert_eq!(
        OutputFile::open(&path).unwrap().steady().unwrap(),
        StoredSteady::Incomplete {
            missing: vec!["reason"]
        }
    );
}

const CRASH_ENV: &str = "VIBROBED_OUTPUT_CRASH_CHILD_FILE";
/// With [`CRASH_ENV`]: the child dies after SWMR writing, with the file open for plain
/// writing (as in [`Writer::write_steady`]).
const FINISHING_ENV: &str = "VIBROBED_OUTPUT_CRASH_CHILD_FINISHING";

/// Child half of `killed_run_leaves_readable_file`: does nothing unless
/// run by it, then writes some rows and aborts without any cleanup.
#[test]
fn crash_child() {
    let Some(path) = std::env::var_os(CRASH_ENV) else {
        return;
    };
    close_inherited_hdf5_files();
    let mut w = Writer::create(Path::new(&path), false, &meta(NR, NZ)).unwrap();
    for i in 0..5 {
        w.append_series(&row(i)).unwrap();
    }
    w.write_snapshot(0.5, &fields(NR, NZ, 1.0)).unwrap();
    w.write_snapshot(1.5, &fields(NR, NZ, 2.0)).unwrap();
    let _file = if std::env::var_os(FINISHING_ENV).is_some() {
        drop(w);
        let mut builder = File::with_options();
        builder.with_fapl(|p| p.libver_v110().file_locking(false));
        Some(builder.open_rw(&path).unwrap())
    } else {
        None
    };
    // No destructors, no atexit handlers: the HDF5 library never closes
    // the file, as after SIGKILL.
    std::process::abort();
}

/// Runs [`crash_child`] on `path` (with `env` set) and checks what the file then holds.
fn killed_child_leaves_readable_file(path: &Path, env: &[(&str, &str)]) {
    let module = module_path!()
        .split_once("::")
        .map_or(module_path!(), |(_, rest)| rest);
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            &format!("{module}::crash_child"),
            "--exact",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CRASH_ENV, path)
        .envs(env.iter().copied())
        .output()
        .unwrap();
    assert!(
        !out.status.success(),
        "child did not abort: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(path.exists());

    let text = info(path).unwrap();
    assert!(text.contains("complete:    no"), "{text}");
    assert!(text.contains("series:      5 rows, t = 0 .. 2"), "{text}");
    assert!(text.contains("snapshots:   2, t = 0.5 .. 1.5"), "{text}");
    let state = read_last_state(path).unwrap();
    assert_eq!(state.time, 1.5);
    assert_eq!(state.fields.eta, fields(NR, NZ, 2.0).eta);
    // and it can be continued
    let mut w = Writer::open_append(path).unwrap();
    w.append_series(&row(5)).unwrap();
    w.finish().unwrap();
    assert!(info(path).unwrap().contains("series:      6 rows"));
}

#[test]
fn killed_run_leaves_readable_file() {
    let _files = files_exclusive();
    let dir = tempfile::tempdir().unwrap();
    killed_child_leaves_readable_file(&dir.path().join("killed.h5"), &[]);
}

#[test]
fn run_killed_while_finishing_leaves_readable_file() {
    let _files = files_exclusive();
    let dir = tempfile::tempdir().unwrap();
    killed_child_leaves_readable_file(&dir.path().join("finishing.h5"), &[(FINISHING_ENV, "1")]);
}

#[test]
fn no_second_writer_takes_a_file_being_written() {
    let _files = files_shared();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.h5");
    let mut w = Writer::create(&path, false, &meta(NR, NZ)).unwrap();
    w.append_series(&row(0)).unwrap();
    let held = format!("{}: a run is still writing it", path.display());
    let e = Writer::create(&path, true, &meta(NR, NZ)).err().unwrap();
    assert_eq!(e.to_string(), held);
    let e = Writer::open_append(&path).err().unwrap();
    assert_eq!(e.to_string(), held);
    // readers are welcome meanwhile
    assert!(info(&path).unwrap().contains("series:      1 rows"));
    w.finish().unwrap();
    Writer::open_append(&path).unwrap().finish().unwrap();
}
