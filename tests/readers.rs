//! The files where users take them: VTK's XDMF reader (ParaView's "Xdmf Reader") reads
//! every array of a run's index exactly, xarray (engine h5netcdf) finds every array on its
//! coordinates, and the README's Python examples run as written. Each test skips, saying
//! so plainly, where python3 lacks the modules it needs.

use std::path::{Path, PathBuf};
#[path = "common/run.rs"]
mod runs;

#[path = "common/python.rs"]
mod python;

const CASE: &str = "cases/paper-vb1.14.toml";
const SMALL: [&str; 6] = [
    "--set",
    "grid.nr=6",
    "--set",
    "grid.nz=12",
    "--set",
    "run.error_estimate=false",
];

/// A grid refined toward the base and the sidewall.
const STRETCHED: [&str; 4] = ["--set", "grid.z_ratio=4", "--set", "grid.r_ratio=0.5"];

/// The short Fig. 9 case, run to steady state into `file`.
fn small_run(file: &Path) {
    small_run_with(file, &[]);
}

/// [`small_run`] with more arguments.
fn small_run_with(file: &Path, extra: &[&str]) {
    let args: Vec<&str> = SMALL.iter().chain(extra).copied().collect();
    runs::run_case(CASE, file, &args);
}

fn script(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// Runs the script `name` of `tests/data` on `args` and asserts that it succeeded.
fn check_with(name: &str, args: &[&Path], dir: &Path) -> String {
    let out = python::run(&script(name), args, dir);
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr),
    );
    assert!(out.status.success(), "{name}:\n{stdout}\n{stderr}");
    format!("{stdout}{stderr}")
}

/// On a stretched grid, so that the mesh VTK builds has the cells' real, unequal sizes
/// (the script compares its node coordinates with `/grid/r_faces` and `/grid/z_faces`).
#[test]
fn vtk_reads_every_array_of_the_xdmf_index_exactly() {
    if let Some(why) = python::missing(&["vtk", "h5py", "numpy"]) {
        python::skipped("vtk_reads_every_array_of_the_xdmf_index_exactly", &why);
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let h5 = dir.path().join("run.h5");
    small_run_with(&h5, &STRETCHED);
    let faces: Vec<f64> = hdf5::File::open(&h5)
        .unwrap()
        .dataset("grid/z_faces")
        .unwrap()
        .read_raw()
        .unwrap();
    let (bottom, top) = (faces[1] - faces[0], faces[12] - faces[11]);
    assert!((top / bottom - 4.0).abs() < 1e-12, "{faces:?}");
    let output = check_with(
        "vtk_read.py",
        &[&h5.with_extension("xdmf"), &h5],
        dir.path(),
    );
    // the first, a middle and the last snapshot, and /steady
    assert_eq!(output.matches("snapshot ").count(), 3, "{output}");
    assert!(output.contains("steady: 7 arrays"), "{output}");
    // and VTK's HDF5 said nothing: it printed "selection + offset not within extent"
    // for the index of format 2
    for complaint in ["HDF5-DIAG", "Error", "ERROR"] {
        assert!(!output.contains(complaint), "{output}");
    }
}

#[test]
fn xarray_finds_every_array_on_its_coordinates() {
    if let Some(why) = python::missing(&["xarray", "h5netcdf", "h5py", "numpy"]) {
        python::skipped("xarray_finds_every_array_on_its_coordinates", &why);
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let h5 = dir.path().join("run.h5");
    small_run(&h5);
    let output = check_with("xarray_read.py", &[&h5], dir.path());
    for group in ["grid:", "series:", "snapshots:", "steady:"] {
        assert!(output.contains(group), "{output}");
    }
}

/// The ```python blocks of README.md, in order.
fn readme_examples() -> Vec<String> {
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let mut blocks = Vec::new();
    let mut block: Option<String> = None;
    for line in readme.lines() {
        match (&mut block, line.trim_end()) {
            (None, "```python") => block = Some(String::new()),
            (Some(_), "```") => blocks.extend(block.take()),
            (Some(b), _) => {
                b.push_str(line);
                b.push('\n');
            }
            (None, _) => {}
        }
    }
    blocks
}

#[test]
fn readme_python_examples_run_as_written() {
    if let Some(why) = python::missing(&["h5py", "xarray", "h5netcdf"]) {
        python::skipped("readme_python_examples_run_as_written", &why);
        return;
    }
    let examples = readme_examples();
    // h5py, xarray, and watching a run
    assert!(examples.len() >= 3, "{examples:?}");
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("output")).unwrap();
    small_run(&dir.path().join("output/paper-vb1.14.h5"));
    for (k, example) in examples.iter().enumerate() {
        let file = dir.path().join(format!("example{k}.py"));
        std::fs::write(&file, example).unwrap();
        let out = python::run(&file, &[], dir.path());
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && !stdout.trim().is_empty(),
            "README example {k}:\n{example}\n{stdout}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
