//! The run file's layout (described in [`crate::output`]) as names, sizes and records: what
//! [`crate::output::Writer`] writes and [`crate::output::reader`] reads back.

use std::fmt::Display;

use crate::diagnostics::estimate::Estimate;
use crate::discretization::balances::{EnergyBudget, EnergyFractions};
pub use crate::solver::march::NewtonFinish;

/// Version of the file layout described in the module documentation of [`crate::output`].
pub const FORMAT_VERSION: &str = "4";

/// Root attributes.
pub mod root {
    /// The resolved case, as TOML text.
    pub const CASE: &str = "case";
    /// The program version that wrote the file.
    pub const VERSION: &str = "version";
    /// The constitutive closure.
    pub const CLOSURE: &str = "closure";
    /// The layout version, [`super::FORMAT_VERSION`].
    pub const FORMAT: &str = "format";
    /// `u8`: 0 while the run is going, 1 once finished.
    pub const COMPLETE: &str = "complete";
}

/// Groups.
pub const GRID: &str = "grid";
pub const SERIES: &str = "series";
pub const SNAPSHOTS: &str = "snapshots";
pub const STEADY: &str = "steady";
/// The rightmost eigenvalues of the Jacobian at `/steady` (`vibrobed stability`).
pub const STABILITY: &str = "stability";

/// The datasets of `/grid`: radial and vertical cell centres, then faces.
pub const GRID_R: &str = "r";
pub const GRID_Z: &str = "z";
pub const GRID_R_FACES: &str = "r_faces";
pub const GRID_Z_FACES: &str = "z_faces";
/// Attributes of `/grid` of a stretched grid (`grid.r_ratio`, `grid.z_ratio`): the width of
/// the last cell over the first, radially and axially. Written only when not 1, so a file
/// without them (every file of a uniform grid, and those written before grids could
/// stretch) has a uniform grid.
pub const GRID_R_RATIO: &str = "r_ratio";
pub const GRID_Z_RATIO: &str = "z_ratio";

/// The time of every row of `/series` and of every snapshot of `/snapshots`.
pub const TIME: &str = "time";

/// Number of `/series` datasets.
pub const N_SERIES: usize = 10;
/// The `/series` datasets, in the order of [`SeriesRow::values`].
pub const SERIES_NAMES: [&str; N_SERIES] = [
    TIME,
    "residual",
    "mass",
    "mean_flow_energy",
    "eye_r",
    "eye_z",
    "omega",
    "eta_contrast_z1",
    "eta_contrast_z3",
    "eta_contrast_z5",
];
/// Number of the energy budget's `/series` datasets.
pub const N_ENERGY_SERIES: usize = 10;
/// The energy budget's `/series` datasets (format 4; a file of format 3 has none, and a
/// run of format 3 resumed by a later version goes on without them), in the order of
/// [`SeriesRow::energy_values`]: E, dE/dt, then the terms of dE/dt
/// (docs/model.md#energy-budget), losses as positive numbers, and dE/dt less their sum.
pub const ENERGY_SERIES_NAMES: [&str; N_ENERGY_SERIES] = [
    "fluctuation_energy",
    "fluctuation_energy_rate",
    "base_input",
    "wall_loss",
    "collisional_dissipation",
    "viscous_heating",
    "pressure_work",
    "advection",
    "inertia_floor",
    "energy_imbalance",
];

/// Number of `/snapshots` fields.
pub const N_SNAPSHOT: usize = 5;
/// The `/snapshots` fields (besides `time`).
pub const SNAPSHOT_FIELDS: [&str; N_SNAPSHOT] = ["eta", "T", "u_r", "u_z", "Kn"];
/// The `/steady` datasets; their shapes are [`steady_shapes`].
pub const STEADY_FIELDS: [&str; 8] = [
    "eta",
    "T",
    "P",
    "u_r",
    "u_z",
    "u_r_faces",
    "u_z_faces",
    "Kn",
];

/// The shapes (rows, columns) of [`STEADY_FIELDS`] on an nr x nz grid.
pub fn steady_shapes(nz: usize, nr: usize) -> [(usize, usize); 8] {
    [
        (nz, nr),
        (nz, nr),
        (nz, nr),
        (nz, nr),
        (nz, nr),
        (nz, nr + 1),
        (nz + 1, nr),
        (nz, nr),
    ]
}

/// Attributes of `/steady` ([`SteadyInfo`]).
pub mod steady_attr {
    pub const CONVERGED: &str = "converged";
    pub const RESIDUAL: &str = "residual";
    pub const TIME: &str = "time";
    pub const STEPS: &str = "steps";
    pub const WALL_SECONDS: &str = "wall_seconds";
    pub const EYE_R: &str = "eye_r";
    pub const EYE_Z: &str = "eye_z";
    pub const OMEGA: &str = "omega";
    pub const MAX_SPEED_RATIO: &str = "max_speed_ratio";
    pub const FORMATION_TIME: &str = "formation_time";
    /// Written last: its presence marks `/steady` complete.
    pub const REASON: &str = "reason";
    /// With `run.error_estimate`: the coarse grid, e.g. `"5x18"`, then
    /// [`super::ESTIMATE_ATTRS`].
    pub const ESTIMATE_COARSE_GRID: &str = "estimate_coarse_grid";
    /// How the run ended: `"newton"` or `"march"` (absent in files written before the Newton
    /// finish, which all marched).
    pub const FINISH: &str = "finish";
    /// With `finish = "newton"`: the time and residual of the state Newton's method started
    /// from, and its iterations.
    pub const FINISH_FROM_TIME: &str = "finish_from_time";
    pub const FINISH_FROM_RESIDUAL: &str = "finish_from_residual";
    pub const FINISH_ITERATIONS: &str = "finish_iterations";
    /// With a steady state from Newton's method alongside (or, on a large grid, before) the
    /// march, from the initial state:
    /// the march's time and residual where it took that state, and the cosine between the
    /// march's rate there and its way to the state (absent otherwise).
    pub const FINISH_TAKEN_TIME: &str = "finish_taken_time";
    pub const FINISH_TAKEN_RESIDUAL: &str = "finish_taken_residual";
    pub const FINISH_HEADING: &str = "finish_heading";
    /// With those: `"alongside"` when that solve ran beside the march, `"before"` when it
    /// ran first (a grid too large for two factorizations at once; absent in files of
    /// earlier versions, whose solves all ran alongside).
    pub const FINISH_SOLVED: &str = "finish_solved";
    /// The failure's class (the first word of `reason`: `inadmissible`, `unstable`,
    /// `under-resolved`, `stalled`, `interrupted`, `t_end`), or `none` for a run that
    /// reached steady state (absent in files of earlier versions).
    pub const FAILURE: &str = "failure";
    /// Which initial state the run started from: `column`, `rest`, `file` (see
    /// `Start`), and why when it is not the one the case asked for (absent in files of
    /// earlier versions).
    pub const START: &str = "start";
    pub const START_NOTE: &str = "start_note";
}

/// The `failure` attribute of a run whose `reason` is `reason`: `none` when it reached
/// steady state, else the reason's class word.
pub fn failure_class(converged: bool, reason: &str) -> &str {
    if converged {
        "none"
    } else {
        reason.split(':').next().unwrap_or(reason)
    }
}

/// The steady energy budget's attributes of `/steady` (format 4), in the order of
/// [`energy_values`]: the base's input (m g d sqrt(g/d)), then every other term of
/// dE/dt, dE/dt itself and the imbalance as fractions of it.
pub const ENERGY_ATTRS: [&str; 9] = [
    "energy_base_input",
    "energy_wall_loss_fraction",
    "energy_collisional_dissipation_fraction",
    "energy_viscous_heating_fraction",
    "energy_pressure_work_fraction",
    "energy_advection_fraction",
    "energy_inertia_floor_fraction",
    "energy_rate_fraction",
    "energy_imbalance_fraction",
];

/// [`EnergyFractions`] in the order of [`ENERGY_ATTRS`].
pub fn energy_values(f: &EnergyFractions) -> [f64; 9] {
    [
        f.base_input,
        f.wall_loss,
        f.collisional_dissipation,
        f.viscous_heating,
        f.pressure_work,
        f.advection,
        f.inertia_floor,
        f.rate,
        f.imbalance,
    ]
}

/// The inverse of [`energy_values`].
pub fn energy_fractions(v: [f64; 9]) -> EnergyFractions {
    EnergyFractions {
        base_input: v[0],
        wall_loss: v[1],
        collisional_dissipation: v[2],
        viscous_heating: v[3],
        pressure_work: v[4],
        advection: v[5],
        inertia_floor: v[6],
        rate: v[7],
        imbalance: v[8],
    }
}

/// The attributes every complete `/steady` has, in the order they are written.
pub const STEADY_ATTRS: [&str; 11] = [
    steady_attr::CONVERGED,
    steady_attr::RESIDUAL,
    steady_attr::TIME,
    steady_attr::STEPS,
    steady_attr::WALL_SECONDS,
    steady_attr::EYE_R,
    steady_attr::EYE_Z,
    steady_attr::OMEGA,
    steady_attr::MAX_SPEED_RATIO,
    steady_attr::FORMATION_TIME,
    steady_attr::REASON,
];

/// The f64 attributes of an [`Estimate`], in the order they are written: the extrapolated
/// eye and Omega*, then their estimated errors.
pub const ESTIMATE_ATTRS: [&str; 6] = [
    "eye_r_extrapolated",
    "eye_z_extrapolated",
    "omega_extrapolated",
    "eye_r_error",
    "eye_z_error",
    "omega_error",
];

/// An [`Estimate`]'s values in the order of [`ESTIMATE_ATTRS`].
pub fn estimate_values(e: &Estimate) -> [f64; 6] {
    [
        e.eye_r,
        e.eye_z,
        e.omega,
        e.eye_r_error,
        e.eye_z_error,
        e.omega_error,
    ]
}

/// The CF attributes (`units`, `long_name`) of the dataset `name` of the group `group`. The
/// units are the dimensionless ones of the model: lengths in particle diameters d, time in
/// sqrt(d/g), velocities in sqrt(g d), T in m g d (m a particle's mass), P in m g / d^2, and
/// "1" for pure numbers (eta, Kn, N). `None` for a dataset the layout does not have.
pub fn cf(group: &str, name: &str) -> Option<(&'static str, &'static str)> {
    const LENGTH: &str = "d";
    const TIME_UNIT: &str = "sqrt(d/g)";
    const RATE: &str = "sqrt(g/d)";
    const VELOCITY: &str = "sqrt(g d)";
    const ENERGY: &str = "m g d";
    const POWER: &str = "m g d sqrt(g/d)";
    Some(match (group, name) {
        (GRID, GRID_R) => (LENGTH, "radius of the cell centres"),
        (GRID, GRID_Z) => (LENGTH, "height of the cell centres"),
        (GRID, GRID_R_FACES) => (LENGTH, "radius of the radial cell faces"),
        (GRID, GRID_Z_FACES) => (LENGTH, "height of the vertical cell faces"),
        (SERIES | SNAPSHOTS, TIME) => (TIME_UNIT, "time"),
        (SERIES, "residual") => (
            RATE,
            "scaled residual: root mean square of dy/dt over each unknown's scale",
        ),
        (SERIES, "mass") => ("1", "number of particles N"),
        (SERIES, "mean_flow_energy") => ("m g d", "kinetic energy of the mean flow"),
        (SERIES, "eye_r") => (LENGTH, "radius of the roll's eye"),
        (SERIES, "eye_z") => (LENGTH, "height of the roll's eye"),
        (SERIES, "omega") => (
            RATE,
            "Omega*, half the azimuthal vorticity at the roll's eye",
        ),
        (SERIES, "eta_contrast_z1") => ("1", "eta at the wall minus eta on the axis at z* = 1"),
        (SERIES, "eta_contrast_z3") => ("1", "eta at the wall minus eta on the axis at z* = 3"),
        (SERIES, "eta_contrast_z5") => ("1", "eta at the wall minus eta on the axis at z* = 5"),
        (SERIES, "fluctuation_energy") => {
            (ENERGY, "total fluctuation energy E = 2 pi sum V (3/2) n T")
        }
        (SERIES, "fluctuation_energy_rate") => (POWER, "dE/dt from the right-hand side"),
        (SERIES, "base_input") => (POWER, "energy flux into the bed through the base"),
        (SERIES, "wall_loss") => (POWER, "energy flux out of the bed through the sidewall"),
        (SERIES, "collisional_dissipation") => (
            POWER,
            "collisional loss of fluctuation energy, integral of gamma",
        ),
        (SERIES, "viscous_heating") => (POWER, "viscous part of the stress work, sigma:E"),
        (SERIES, "pressure_work") => (POWER, "pressure work on the fluctuations, -P div u"),
        (SERIES, "advection") => (
            POWER,
            "energy the discrete transport of n and T does not conserve (donor cap, flux floor)",
        ),
        (SERIES, "inertia_floor") => (
            POWER,
            "heating the near-vacuum inertia floor does not store",
        ),
        (SERIES, "energy_imbalance") => (
            POWER,
            "dE/dt less base_input - wall_loss - collisional_dissipation + viscous_heating + pressure_work + advection + inertia_floor",
        ),
        (SNAPSHOTS | STEADY, "eta") => ("1", "packing fraction eta = pi n / 6"),
        (SNAPSHOTS | STEADY, "T") => ("m g d", "granular temperature"),
        (SNAPSHOTS | STEADY, "u_r") => (VELOCITY, "radial mean velocity at the cell centres"),
        (SNAPSHOTS | STEADY, "u_z") => (VELOCITY, "vertical mean velocity at the cell centres"),
        (SNAPSHOTS | STEADY, "Kn") => ("1", "local Knudsen number"),
        (STEADY, "P") => ("m g/d^2", "pressure"),
        (STEADY, "u_r_faces") => (VELOCITY, "radial mean velocity on the radial cell faces"),
        (STEADY, "u_z_faces") => (
            VELOCITY,
            "vertical mean velocity on the vertical cell faces",
        ),
        (STABILITY, "mode") => ("1", "index of the eigenvalue, rightmost first"),
        (STABILITY, "eigenvalues_re") => (
            RATE,
            "real part of the eigenvalue of the Jacobian at /steady: the growth rate",
        ),
        (STABILITY, "eigenvalues_im") => (
            RATE,
            "imaginary part of the eigenvalue: the angular frequency",
        ),
        (STABILITY, "mode_field") => (
            "1",
            "field where the mode's relative amplitude peaks (density, temperature, u_r, u_z)",
        ),
        (STABILITY, "mode_z") => (LENGTH, "height where the mode's relative amplitude peaks"),
        (STABILITY, "mode_r") => (LENGTH, "radius where the mode's relative amplitude peaks"),
        (STABILITY, "residual") => (RATE, "||J v - lambda v|| / ||v|| of the eigenpair"),
        _ => return None,
    })
}

/// The dimension scales (datasets of `/grid`) of the dimensions (z, r) of a `/steady`
/// field of shape `shape` on an nr x nz grid: faces where the shape says so.
pub fn steady_scales(shape: (usize, usize), nz: usize, nr: usize) -> [&'static str; 2] {
    [
        if shape.0 == nz + 1 {
            GRID_Z_FACES
        } else {
            GRID_Z
        },
        if shape.1 == nr + 1 {
            GRID_R_FACES
        } else {
            GRID_R
        },
    ]
}

/// Rows per chunk of the `/series` datasets (4 KiB chunks).
pub const SERIES_CHUNK: usize = 512;
/// Entries per chunk of `/snapshots/time`.
pub const SNAPSHOT_TIME_CHUNK: usize = 64;

/// The `reason` of a run that reached steady state.
pub const STEADY_REACHED: &str = "steady state reached";

/// Why a run stopped, as `/steady`'s `reason`, the sweep summary and the run's last lines
/// say it: [`STEADY_REACHED`], or the failure.
pub fn reason(failure: Option<&impl Display>) -> String {
    match failure {
        None => STEADY_REACHED.to_string(),
        Some(f) => f.to_string(),
    }
}

/// Run metadata written once, when the file is created.
#[derive(Clone, Debug)]
pub struct Meta {
    /// The resolved case as TOML text.
    pub case_toml: String,
    /// Program version.
    pub version: String,
    /// Name of the closure.
    pub closure: String,
    /// Radial cell centres (nr).
    pub r: Vec<f64>,
    /// Vertical cell centres (nz).
    pub z: Vec<f64>,
    /// Radial faces (nr+1).
    pub r_faces: Vec<f64>,
    /// Vertical faces (nz+1).
    pub z_faces: Vec<f64>,
    /// The widths of the wall column over the axis column and of the top row over the
    /// bottom row (1, 1: uniform).
    pub r_ratio: f64,
    pub z_ratio: f64,
}

/// One row of the `/series` datasets.
#[derive(Clone, Copy, Debug)]
pub struct SeriesRow {
    pub time: f64,
    pub residual: f64,
    pub mass: f64,
    pub mean_flow_energy: f64,
    /// Roll eye position (r*, z*) and angular velocity Omega* there (NaN-free: 0 at rest).
    pub eye_r: f64,
    pub eye_z: f64,
    pub omega: f64,
    /// eta_wall - eta_axis at z* = 1, 3, 5 ([`crate::diagnostics::CONTRAST_HEIGHTS`]).
    pub eta_contrast: [f64; 3],
    /// The energy budget of the row's state.
    pub energy: EnergyBudget,
}

impl SeriesRow {
    /// The row's values in the order of [`SERIES_NAMES`].
    pub fn values(&self) -> [f64; N_SERIES] {
        [
            self.time,
            self.residual,
            self.mass,
            self.mean_flow_energy,
            self.eye_r,
            self.eye_z,
            self.omega,
            self.eta_contrast[0],
            self.eta_contrast[1],
            self.eta_contrast[2],
        ]
    }

    /// The row's energy budget in the order of [`ENERGY_SERIES_NAMES`].
    pub fn energy_values(&self) -> [f64; N_ENERGY_SERIES] {
        let e = &self.energy;
        [
            e.energy,
            e.rate,
            e.base_input,
            e.wall_loss,
            e.collisional_dissipation,
            e.viscous_heating,
            e.pressure_work,
            e.advection,
            e.inertia_floor,
            e.imbalance(),
        ]
    }
}

/// How a run ended; stored as attributes of `/steady`.
#[derive(Clone, Debug, PartialEq)]
pub struct SteadyInfo {
    pub converged: bool,
    pub residual: f64,
    pub time: f64,
    pub steps: u64,
    pub wall_seconds: f64,
    /// Roll eye (r*, z*) and angular velocity Omega* at it.
    pub eye_r: f64,
    pub eye_z: f64,
    pub omega: f64,
    /// max |u| / sqrt(T) of the final state.
    pub max_speed_ratio: f64,
    /// When Omega* first reached 90% of its steady value, or -1 (no roll, or not
    /// converged).
    pub formation_time: f64,
    /// Why the run stopped: [`STEADY_REACHED`], or the failure ([`reason`]).
    pub reason: String,
    /// The grid-error estimate (`run.error_estimate`), when one was made.
    pub estimate: Option<Estimate>,
    /// How a converged run ended: `Some` when Newton's method found the steady state (a
    /// Newton finish of the march, or `--method newton`), `None` when the march reached
    /// the steady tolerance itself (or the run did not converge).
    pub newton_finish: Option<NewtonFinish>,
    /// The energy budget of the final state as fractions of the base's input (none in a
    /// file of format 3).
    pub energy: Option<EnergyFractions>,
    /// The initial state the run started from, and why when it is not the one the case
    /// asked for (none in files of earlier versions).
    pub start: Option<StartInfo>,
}

/// The initial state of a run, as `/steady`'s `start` and `start_note` record it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StartInfo {
    /// `column`, `rest` or `file`.
    pub kind: String,
    /// Why this start (empty when it is the case's own `run.initial`).
    pub note: String,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnostics::FieldSet;
    use crate::output::testing::{
        NR, NZ, files_shared, meta, row, run_fields, steady_info, write_run,
    };
    use crate::output::writer::steady_arrays;
    use hdf5::types::VarLenUnicode;
    use hdf5::{File, H5Type, Location};
    use ndarray::{Array2, Array3};

    fn attr<T: H5Type>(loc: &Location, name: &str) -> T {
        loc.attr(name).unwrap().read_scalar().unwrap()
    }

    fn str_attr(loc: &Location, name: &str) -> String {
        attr::<VarLenUnicode>(loc, name).as_str().to_string()
    }

    #[test]
    fn reason_of_a_run() {
        assert_eq!(reason(None::<&String>), "steady state reached");
        assert_eq!(reason(Some(&"step size collapsed")), "step size collapsed");
    }

    /// A written file holds the layout of the module documentation of [`crate::output`],
    /// read with plain HDF5 calls.
    #[test]
    fn writes_the_layout() {
        let _files = files_shared();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.h5");
        write_run(&path);
        let m = meta(NR, NZ);
        let [s1, s2, steady] = run_fields();

        let file = File::open(&path).unwrap();
        assert_eq!(str_attr(&file, "case"), m.case_toml);
        assert_eq!(str_attr(&file, "version"), "0.1.0");
        assert_eq!(str_attr(&file, "closure"), "garzo-dufty");
        assert_eq!(str_attr(&file, "format"), FORMAT_VERSION);
        assert_eq!(attr::<u8>(&file, "complete"), 1);

        for (name, data) in [
            ("r", &m.r),
            ("z", &m.z),
            ("r_faces", &m.r_faces),
            ("z_faces", &m.z_faces),
        ] {
            let ds = file.dataset(&format!("grid/{name}")).unwrap();
            assert_eq!(ds.shape(), [data.len()]);
            assert_eq!(&ds.read_raw::<f64>().unwrap(), data);
        }

        let rows: Vec<SeriesRow> = (0..3).map(row).collect();
        for name in SERIES_NAMES {
            let ds = file.dataset(&format!("series/{name}")).unwrap();
            assert!(ds.is_chunked() && ds.is_resizable(), "{name}");
            assert_eq!(ds.space().unwrap().maxdims(), [None], "{name}");
            let expected: Vec<f64> = rows
                .iter()
                .map(|r| match name {
                    "time" => r.time,
                    "residual" => r.residual,
                    "mass" => r.mass,
                    "mean_flow_energy" => r.mean_flow_energy,
                    "eye_r" => r.eye_r,
                    "eye_z" => r.eye_z,
                    "omega" => r.omega,
                    "eta_contrast_z1" => r.eta_contrast[0],
                    "eta_contrast_z3" => r.eta_contrast[1],
                    "eta_contrast_z5" => r.eta_contrast[2],
                    other => panic!("series {other} not checked"),
                })
                .collect();
            assert_eq!(ds.read_raw::<f64>().unwrap(), expected, "{name}");
        }
        for (k, name) in ENERGY_SERIES_NAMES.into_iter().enumerate() {
            let ds = file.dataset(&format!("series/{name}")).unwrap();
            assert!(ds.is_chunked() && ds.is_resizable(), "{name}");
            let expected: Vec<f64> = rows.iter().map(|r| r.energy_values()[k]).collect();
            assert_eq!(ds.read_raw::<f64>().unwrap(), expected, "{name}");
        }
        let b = rows[1].energy;
        assert_eq!(
            rows[1].energy_values(),
            [
                b.energy,
                b.rate,
                b.base_input,
                b.wall_loss,
                b.collisional_dissipation,
                b.viscous_heating,
                b.pressure_work,
                b.advection,
                b.inertia_floor,
                0.5
            ]
        );

        let st = file.dataset("snapshots/time").unwrap();
        assert!(st.is_resizable());
        assert_eq!(st.read_raw::<f64>().unwrap(), [0.25, 0.75]);
        for (name, get) in [
            (
                "eta",
                (|f: &FieldSet| f.eta.clone()) as fn(&FieldSet) -> Array2<f64>,
            ),
            ("T", |f| f.temperature.clone()),
            ("u_r", |f| f.u_r.clone()),
            ("u_z", |f| f.u_z.clone()),
        ] {
            let ds = file.dataset(&format!("snapshots/{name}")).unwrap();
            assert!(ds.is_resizable());
            assert_eq!(ds.shape(), [2, NZ, NR], "{name}");
            let a: Array3<f64> = ds.read().unwrap();
            assert_eq!(a.index_axis(ndarray::Axis(0), 0), get(&s1), "{name}");
            assert_eq!(a.index_axis(ndarray::Axis(0), 1), get(&s2), "{name}");
        }

        let g = file.group("steady").unwrap();
        for (name, arr) in STEADY_FIELDS.into_iter().zip(steady_arrays(&steady)) {
            let ds = g.dataset(name).unwrap();
            assert_eq!(ds.shape(), arr.shape(), "{name}");
            assert_eq!(&ds.read_2d::<f64>().unwrap(), arr, "{name}");
        }
        assert_eq!(g.dataset("u_r_faces").unwrap().shape(), [NZ, NR + 1]);
        assert_eq!(g.dataset("u_z_faces").unwrap().shape(), [NZ + 1, NR]);
        assert_eq!(attr::<u8>(&g, "converged"), 1);
        assert_eq!(attr::<f64>(&g, "residual"), 1e-9);
        assert_eq!(attr::<f64>(&g, "time"), 12.5);
        assert_eq!(attr::<u64>(&g, "steps"), 1234);
        assert_eq!(attr::<f64>(&g, "wall_seconds"), 3.25);
        let e = steady_info().estimate.unwrap();
        assert_eq!(attr::<f64>(&g, "omega_error"), e.omega_error);
        assert_eq!(str_attr(&g, "estimate_coarse_grid"), "2x3");
        let fractions = steady_info().energy.unwrap();
        assert_eq!(attr::<f64>(&g, "energy_base_input"), 52.0);
        assert_eq!(attr::<f64>(&g, "energy_wall_loss_fraction"), 20.0 / 52.0);
        for (name, v) in ENERGY_ATTRS.into_iter().zip(energy_values(&fractions)) {
            assert_eq!(attr::<f64>(&g, name), v, "{name}");
        }
        assert_eq!(str_attr(&g, "reason"), "steady state reached");

        // coordinates: every array has units and a long name; the scales are marked, and
        // the groups link to the scales of /grid
        let has = |loc: &Location, name: &str| loc.attr_names().unwrap().iter().any(|n| n == name);
        for group in [GRID, SERIES, SNAPSHOTS, STEADY] {
            let g = file.group(group).unwrap();
            for name in g.member_names().unwrap() {
                let ds = g.dataset(&name).unwrap();
                let (units, long_name) = cf(group, &name)
                    .or_else(|| cf(GRID, &name))
                    .unwrap_or_else(|| panic!("/{group}/{name} has no CF attributes"));
                assert_eq!(str_attr(&ds, "units"), units, "/{group}/{name}");
                assert_eq!(str_attr(&ds, "long_name"), long_name, "/{group}/{name}");
                let scale = [GRID_R, GRID_Z, GRID_R_FACES, GRID_Z_FACES, TIME].contains(&&*name);
                assert_eq!(has(&ds, "CLASS"), scale, "/{group}/{name}");
                assert_eq!(has(&ds, "DIMENSION_LIST"), !scale, "/{group}/{name}");
            }
        }
        let linked = |path: &str| file.dataset(path).unwrap().read_raw::<f64>().unwrap();
        assert_eq!(linked("snapshots/r"), m.r);
        assert_eq!(linked("steady/z_faces"), m.z_faces);
    }
}
