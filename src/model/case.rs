//! Case files (TOML): the bed, the restitution coefficients, the drive, the model, the grid
//! and the run. Every key has a documented default except the bed and the drive; an unknown
//! key is an error that names it. `--set section.key=value` overrides any key.

use crate::model::closure::Closure;
use crate::model::{Losses, Physics, WallContact};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::path::Path;

/// Random close packing: the most a bed can hold on average.
pub const RANDOM_CLOSE_PACKING: f64 = 0.64;

/// The most log-spaced snapshots per decade a case may ask for (`run.snapshots_per_decade`):
/// more would write a snapshot per step of the start-up.
pub const MAX_SNAPSHOTS_PER_DECADE: i64 = 100;

/// Default snapshots per decade of the logarithmic part: 10 puts them on the rounded
/// preferred numbers (1, 1.26, 1.58, 2, 2.5, 3.16, 4, 5, 6.3, 7.9, times a power of ten),
/// 19 of them after t* = 0.1 and before the Fig. 9 roll's formation at 8.8; from one to
/// the next its Omega* changes by at most 13% of the steady value.
pub const DEFAULT_SNAPSHOTS_PER_DECADE: i64 = 10;

/// The smallest and largest stretching a case may ask for (`grid.r_ratio`, `grid.z_ratio`,
/// the width of the last cell over the first): beyond them a grid of a few cells has
/// neighbours of very different sizes.
pub const RATIO_RANGE: (f64, f64) = (0.01, 100.0);

/// The least L that `model.mean_free_path_limit_per_layer` gives, one particle diameter
/// (docs/model.md#rarefied-viscosity): below it a sparse, wide bed (F ~ 0.1) loses nearly
/// all its viscosity, and on the random suite 15 such Jenkins beds stalled without a
/// steady state.
pub const MIN_LIMIT_PER_LAYER: f64 = 1.0;

/// A user-facing error in a case: it names the key, the value and what is allowed.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    #[error("cannot read case file {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("case file {path}: {message}")]
    Parse { path: String, message: String },
    #[error("--set {arg}: expected KEY=VALUE with KEY like `bed.particles`")]
    SetSyntax { arg: String },
    #[error("--set {key}: `{section}` is not a table of the case")]
    SetPath { key: String, section: String },
    #[error("{key} = {value}: {allowed}")]
    Invalid {
        key: &'static str,
        value: String,
        allowed: String,
    },
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Name of the case; defaults to the file stem. Names the output file.
    #[serde(default)]
    pub name: String,
    pub bed: Bed,
    pub restitution: Restitution,
    pub drive: Drive,
    #[serde(default)]
    pub model: ModelOptions,
    #[serde(default)]
    pub grid: GridOptions,
    #[serde(default)]
    pub run: RunSection,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bed {
    /// Number of particles N.
    pub particles: f64,
    /// Cell radius R* in particle diameters.
    pub radius: f64,
    /// Height L* of the domain in particle diameters.
    pub height: f64,
    /// Particle diameter d in mm: needed only with a dimensional drive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diameter_mm: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Restitution {
    /// Particle-particle e.
    pub particle: f64,
    /// Particle-base eb (default: e).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<f64>,
    /// Particle-sidewall ew (default 1: elastic).
    #[serde(default = "one")]
    pub wall: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drive {
    /// Root-mean-square base velocity Vb* = A0 omega / sqrt(2 g d).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vb: Option<f64>,
    /// Amplitude A0 in mm (with `frequency_hz` and `bed.diameter_mm`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub amplitude_mm: Option<f64>,
    /// Frequency f in Hz.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frequency_hz: Option<f64>,
    /// Dimensionless amplitude A0* = A0 / d (with `frequency_hz` and `bed.diameter_mm`),
    /// the paper's parameter in Figs 13-15.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub a0: Option<f64>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelOptions {
    /// `jenkins` (default) or `garzo-dufty`.
    #[serde(default = "default_closure")]
    pub closure: Closure,
    /// F in the boundary energy fluxes: 1 (default, kinetic theory) or 2 (the paper's text).
    #[serde(default = "one")]
    pub boundary_flux_factor: f64,
    /// L in particle diameters: the shear and bulk viscosities carry the factor
    /// 1 / (1 + lambda / L), lambda the mean free path (docs/model.md#rarefied-viscosity).
    /// Absent (default): the paper's closures unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_free_path_limit: Option<f64>,
    /// a: the same limit with L = a F, F the bed's depth in close-packed layers
    /// ([`Case::layers`]) (docs/model.md#rarefied-viscosity). A `mean_free_path_limit`
    /// given as well takes precedence (so `--set model.mean_free_path_limit=L` on a case
    /// with a fixes L).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean_free_path_limit_per_layer: Option<f64>,
    /// `nearly-elastic` (default, the paper's: 1 - e) or `exact` (frictionless spheres'
    /// (1 - e^2) / 2) in the base flux, the sidewall loss and Jenkins' cooling
    /// (docs/model.md#exact-losses).
    #[serde(default, skip_serializing_if = "is_nearly_elastic")]
    pub inelastic_losses: Losses,
    /// `enskog` (default, the paper's n g0) or `contact-theorem` (n (1 + 4 eta g0)): the
    /// density at contact in the base flux and the sidewall loss
    /// (docs/model.md#wall-contact).
    #[serde(default, skip_serializing_if = "is_enskog")]
    pub wall_contact: WallContact,
    /// k: the vertical heat flux carries 1 / (1 + lambda / (k L)), L the viscosities'
    /// limit, which must be given (docs/model.md#vertical-conduction). Absent (default):
    /// the closures' conduction unchanged.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vertical_conduction_limit_ratio: Option<f64>,
}

fn is_enskog(c: &WallContact) -> bool {
    *c == WallContact::Enskog
}

fn is_nearly_elastic(l: &Losses) -> bool {
    *l == Losses::NearlyElastic
}

fn default_closure() -> Closure {
    Closure::Jenkins
}

impl Default for ModelOptions {
    fn default() -> Self {
        Self {
            closure: default_closure(),
            boundary_flux_factor: 1.0,
            mean_free_path_limit: None,
            mean_free_path_limit_per_layer: None,
            inelastic_losses: Losses::NearlyElastic,
            wall_contact: WallContact::Enskog,
            vertical_conduction_limit_ratio: None,
        }
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GridOptions {
    /// Radial cells (default 12).
    #[serde(default = "default_nr")]
    pub nr: i64,
    /// Axial cells (default 24).
    #[serde(default = "default_nz")]
    pub nz: i64,
    /// Width of the wall column over the axis column, the widths in geometric progression
    /// (default 1: uniform; below 1 refines toward the wall). Left out of the stored case
    /// when 1.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub r_ratio: f64,
    /// Height of the top row over the bottom row, in geometric progression (default 1:
    /// uniform; above 1 refines toward the base). Left out of the stored case when 1.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub z_ratio: f64,
}

fn default_nr() -> i64 {
    12
}
fn default_nz() -> i64 {
    24
}
fn is_one(v: &f64) -> bool {
    *v == 1.0
}

impl Default for GridOptions {
    fn default() -> Self {
        Self {
            nr: default_nr(),
            nz: default_nz(),
            r_ratio: 1.0,
            z_ratio: 1.0,
        }
    }
}

/// The `[run]` table of a case file: how the run is integrated and when it stops.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    /// Simulated time at which a run that has not reached steady state stops (default 1e7).
    #[serde(default = "default_t_end")]
    pub t_end: f64,
    /// Steady state: scaled residual below this (default 1e-8).
    #[serde(default = "default_steady_tol")]
    pub steady_tol: f64,
    /// Interval of simulated time between snapshots (default 10). Once the integrator's steps
    /// grow longer than this, one snapshot per step is written.
    #[serde(default = "default_snapshot_every")]
    pub snapshot_every: f64,
    /// Log-spaced snapshots per decade of time through the start-up (default 10), from
    /// t* = 0.1 after the start until they are `snapshot_every` apart; 0: none, every
    /// `snapshot_every` from the start (the schedule of the solver's snapshots).
    #[serde(default = "default_snapshots_per_decade")]
    pub snapshots_per_decade: i64,
    /// `column` (default), `rest`, or the path of an earlier output file.
    #[serde(default = "default_initial")]
    pub initial: String,
    /// Relative tolerance of the BDF integrator (default 1e-5).
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    /// Solve an elastic-wall bed that starts radially uniform on one radial cell (default
    /// true): exact, since such a bed stays uniform and at rest in r.
    #[serde(default = "yes")]
    pub reduce: bool,
    /// Most integrator steps a run may take before it stops as failed (default 20000): a
    /// run whose steps stay small crawls instead of relaxing.
    #[serde(default = "default_max_steps")]
    pub max_steps: i64,
    /// Estimate the grid error of the roll's eye and Omega* (default false): the case is
    /// solved again on the grid half as fine (nr/2 x nz/2), and the two answers give the
    /// Richardson estimate of the error and the extrapolated values. Needs even nr and nz.
    #[serde(default)]
    pub error_estimate: bool,
    /// How the run reaches steady state once the roll's start-up is recorded: `newton`
    /// (default) or `march` (see [`Finish`]).
    #[serde(default)]
    pub finish: Finish,
}

/// How a run ends its approach to steady state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Finish {
    /// Once the residual has fallen a decade below its peak, try Newton's method from the
    /// march's state; when it converges, march on only until the series holds the roll's
    /// formation, then stop at Newton's steady state. A Newton attempt that fails leaves the
    /// march to go on (and try again a decade lower).
    #[default]
    Newton,
    /// March in time all the way to the steady tolerance.
    March,
}

impl Finish {
    pub fn name(self) -> &'static str {
        match self {
            Finish::Newton => "newton",
            Finish::March => "march",
        }
    }
}

fn default_max_steps() -> i64 {
    20_000
}

fn yes() -> bool {
    true
}

fn default_t_end() -> f64 {
    1e7
}
fn default_steady_tol() -> f64 {
    1e-8
}
fn default_snapshot_every() -> f64 {
    10.0
}
fn default_snapshots_per_decade() -> i64 {
    DEFAULT_SNAPSHOTS_PER_DECADE
}
fn default_initial() -> String {
    "column".into()
}
fn default_rtol() -> f64 {
    1e-5
}

impl Default for RunSection {
    fn default() -> Self {
        Self {
            t_end: default_t_end(),
            steady_tol: default_steady_tol(),
            snapshot_every: default_snapshot_every(),
            snapshots_per_decade: default_snapshots_per_decade(),
            initial: default_initial(),
            rtol: default_rtol(),
            reduce: true,
            max_steps: default_max_steps(),
            error_estimate: false,
            finish: Finish::default(),
        }
    }
}

/// How the run starts.
#[derive(Clone, Debug, PartialEq)]
pub enum Initial {
    /// The quiescent elastic-wall column of the same case.
    Column,
    /// Isothermal barometric state.
    Rest,
    /// The last state of an earlier output file.
    File(std::path::PathBuf),
}

/// Apply `KEY=VALUE` overrides to a parsed TOML table. VALUE is read as TOML (a number,
/// boolean, quoted string...) and, failing that, as a bare string.
/// A bed as `--set` overrides, from (N, R*, L*, e, eb, ew, Vb*) in the order the random
/// suite's table prints them (`cargo bench --bench probe`), so that a row reruns as
/// `vibrobed run CASE` with these.
pub fn bed_overrides(bed: [f64; 7]) -> Vec<String> {
    [
        "bed.particles",
        "bed.radius",
        "bed.height",
        "restitution.particle",
        "restitution.base",
        "restitution.wall",
        "drive.vb",
    ]
    .iter()
    .zip(bed)
    .map(|(k, v)| format!("{k}={v}"))
    .collect()
}

pub fn apply_overrides(table: &mut toml::Table, sets: &[String]) -> Result<(), CaseError> {
    for arg in sets {
        let (key, value) = arg
            .split_once('=')
            .ok_or_else(|| CaseError::SetSyntax { arg: arg.clone() })?;
        let key = key.trim();
        let parts: Vec<&str> = key.split('.').collect();
        if parts.iter().any(|p| p.is_empty()) {
            return Err(CaseError::SetSyntax { arg: arg.clone() });
        }
        let value: toml::Value = format!("v = {value}")
            .parse::<toml::Table>()
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.trim().to_string()));
        let mut node = &mut *table;
        for section in &parts[..parts.len() - 1] {
            let entry = node
                .entry(section.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            node = entry.as_table_mut().ok_or_else(|| CaseError::SetPath {
                key: key.to_string(),
                section: section.to_string(),
            })?;
        }
        node.insert(parts[parts.len() - 1].to_string(), value);
    }
    Ok(())
}

impl Case {
    /// Read a case file, apply overrides, check every value.
    pub fn load(path: &Path, sets: &[String]) -> Result<Case, CaseError> {
        let shown = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| CaseError::Read {
            path: shown.clone(),
            source,
        })?;
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        Self::from_toml(&text, &shown, &stem, sets)
    }

    /// Parse case text; `origin` names it in errors, `stem` is the default name.
    pub fn from_toml(
        text: &str,
        origin: &str,
        stem: &str,
        sets: &[String],
    ) -> Result<Case, CaseError> {
        let parse_err = |e: &dyn std::fmt::Display| CaseError::Parse {
            path: origin.to_string(),
            message: e.to_string().trim().replace('\n', " "),
        };
        let mut table: toml::Table = text.parse().map_err(|e| parse_err(&e))?;
        apply_overrides(&mut table, sets)?;
        let mut case: Case = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| parse_err(&e))?;
        if case.name.is_empty() {
            case.name = stem.to_string();
        }
        case.validate()?;
        Ok(case)
    }

    /// The resolved case as TOML text (stored in every output file).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    fn validate(&self) -> Result<(), CaseError> {
        fn invalid(key: &'static str, value: impl std::fmt::Display, allowed: &str) -> CaseError {
            CaseError::Invalid {
                key,
                value: value.to_string(),
                allowed: allowed.to_string(),
            }
        }
        let finite_positive = |key: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid(key, v, "a finite number > 0"))
            }
        };
        let restitution = |key: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 && v <= 1.0 {
                Ok(())
            } else {
                Err(invalid(key, v, "a restitution coefficient in (0, 1]"))
            }
        };
        if self.name.is_empty() || self.name.contains(['/', '\\']) || self.name.starts_with('.') {
            return Err(invalid(
                "name",
                &self.name,
                "a non-empty file name without '/'",
            ));
        }
        finite_positive("bed.particles", self.bed.particles)?;
        finite_positive("bed.radius", self.bed.radius)?;
        finite_positive("bed.height", self.bed.height)?;
        restitution("restitution.particle", self.restitution.particle)?;
        if let Some(b) = self.restitution.base {
            restitution("restitution.base", b)?;
        }
        restitution("restitution.wall", self.restitution.wall)?;
        let m = &self.model;
        if !(m.boundary_flux_factor.is_finite() && m.boundary_flux_factor > 0.0) {
            return Err(invalid(
                "model.boundary_flux_factor",
                m.boundary_flux_factor,
                "a finite number > 0 (1 = kinetic theory, 2 = the paper's text)",
            ));
        }
        if let Some(l) = m.mean_free_path_limit
            && !(l.is_finite() && l > 0.0)
        {
            return Err(invalid(
                "model.mean_free_path_limit",
                l,
                "a finite length > 0 in particle diameters (or no key: no limit)",
            ));
        }
        if let Some(a) = m.mean_free_path_limit_per_layer
            && !(a.is_finite() && a > 0.0)
        {
            return Err(invalid(
                "model.mean_free_path_limit_per_layer",
                a,
                "a finite number > 0 of particle diameters per layer (or no key: no limit)",
            ));
        }
        if let Some(k) = m.vertical_conduction_limit_ratio {
            if !(k.is_finite() && k > 0.0) {
                return Err(invalid(
                    "model.vertical_conduction_limit_ratio",
                    k,
                    "a finite number > 0, in units of the viscosities' limit L (or no key: \
                     no limit)",
                ));
            }
            if self.mean_free_path_limit().is_none() {
                return Err(invalid(
                    "model.vertical_conduction_limit_ratio",
                    k,
                    "a ratio to L, with model.mean_free_path_limit or \
                     model.mean_free_path_limit_per_layer given",
                ));
            }
        }
        self.vb()?;
        if self.grid.nr < 2 {
            return Err(invalid("grid.nr", self.grid.nr, "an integer >= 2"));
        }
        if self.grid.nz < 2 {
            return Err(invalid("grid.nz", self.grid.nz, "an integer >= 2"));
        }
        if self.grid.nr * self.grid.nz > 4_000_000 {
            return Err(invalid("grid.nr", self.grid.nr, "nr * nz <= 4,000,000"));
        }
        let (lo, hi) = RATIO_RANGE;
        for (key, ratio, what) in [
            (
                "grid.r_ratio",
                self.grid.r_ratio,
                "the wall column's width over the axis column's",
            ),
            (
                "grid.z_ratio",
                self.grid.z_ratio,
                "the top row's height over the bottom row's",
            ),
        ] {
            if !(ratio.is_finite() && (lo..=hi).contains(&ratio)) {
                return Err(invalid(
                    key,
                    ratio,
                    &format!("a number from {lo} to {hi}, {what} (1 = uniform)"),
                ));
            }
        }
        let capacity =
            RANDOM_CLOSE_PACKING * PI * self.bed.radius.powi(2) * self.bed.height / (PI / 6.0);
        if self.bed.particles > capacity {
            return Err(invalid(
                "bed.particles",
                self.bed.particles,
                &format!(
                    "at most {capacity:.0}, the number that fits in the cell at random close packing ({RANDOM_CLOSE_PACKING})"
                ),
            ));
        }
        let r = &self.run;
        finite_positive("run.t_end", r.t_end)?;
        finite_positive("run.steady_tol", r.steady_tol)?;
        finite_positive("run.snapshot_every", r.snapshot_every)?;
        if !(0..=MAX_SNAPSHOTS_PER_DECADE).contains(&r.snapshots_per_decade) {
            return Err(invalid(
                "run.snapshots_per_decade",
                r.snapshots_per_decade,
                &format!(
                    "an integer from 0 (no log-spaced snapshots) to {MAX_SNAPSHOTS_PER_DECADE}"
                ),
            ));
        }
        if !(r.rtol.is_finite() && r.rtol > 0.0 && r.rtol < 0.1) {
            return Err(invalid("run.rtol", r.rtol, "a number in (0, 0.1)"));
        }
        if r.max_steps < 1 {
            return Err(invalid("run.max_steps", r.max_steps, "an integer >= 1"));
        }
        if r.error_estimate {
            for (key, n) in [("grid.nr", self.grid.nr), ("grid.nz", self.grid.nz)] {
                if n % 2 != 0 || n < 4 {
                    return Err(invalid(
                        key,
                        n,
                        "an even number >= 4 with run.error_estimate = true (the estimate solves the case again on the grid half as fine)",
                    ));
                }
            }
        }
        if r.initial.is_empty() {
            return Err(invalid(
                "run.initial",
                "\"\"",
                "`column`, `rest` or the path of an output file",
            ));
        }
        Ok(())
    }

    /// Vb*, from `drive.vb` or from the dimensional drive.
    pub fn vb(&self) -> Result<f64, CaseError> {
        let d = &self.drive;
        let allowed = "exactly one of drive.vb, drive.amplitude_mm or drive.a0 (A0/d), either of the last two with drive.frequency_hz and bed.diameter_mm";
        let given = || {
            let keys = [
                ("vb", d.vb),
                ("amplitude_mm", d.amplitude_mm),
                ("a0", d.a0),
                ("frequency_hz", d.frequency_hz),
            ];
            let set: Vec<String> = keys
                .iter()
                .filter_map(|(k, v)| v.map(|v| format!("{k} = {v}")))
                .collect();
            if set.is_empty() {
                "(none given)".to_string()
            } else {
                set.join(", ")
            }
        };
        // A0 in mm, from amplitude_mm or from a0 = A0 / d
        let amplitude = match (d.amplitude_mm, d.a0) {
            (Some(a), None) => Some(("drive.amplitude_mm", a, a)),
            (None, Some(a0)) => Some((
                "drive.a0",
                a0,
                a0 * self.bed.diameter_mm.unwrap_or(f64::NAN),
            )),
            (None, None) => None,
            (Some(_), Some(_)) => {
                return Err(CaseError::Invalid {
                    key: "drive",
                    value: given(),
                    allowed: allowed.into(),
                });
            }
        };
        match (d.vb, amplitude, d.frequency_hz) {
            (Some(vb), None, None) => {
                if vb.is_finite() && vb > 0.0 {
                    Ok(vb)
                } else {
                    Err(CaseError::Invalid {
                        key: "drive.vb",
                        value: vb.to_string(),
                        allowed: "a finite number > 0".into(),
                    })
                }
            }
            (None, Some((amplitude_key, given, a)), Some(f)) => {
                let dmm = self.bed.diameter_mm.ok_or_else(|| CaseError::Invalid {
                    key: "bed.diameter_mm",
                    value: "(missing)".into(),
                    allowed: format!("the particle diameter in mm, needed with {amplitude_key}"),
                })?;
                for (key, v) in [
                    (amplitude_key, given),
                    ("drive.frequency_hz", f),
                    ("bed.diameter_mm", dmm),
                ] {
                    if !(v.is_finite() && v > 0.0) {
                        return Err(CaseError::Invalid {
                            key,
                            value: v.to_string(),
                            allowed: "a finite number > 0".into(),
                        });
                    }
                }
                // Vb = A0 omega / sqrt(2), made dimensionless with sqrt(g d)
                let omega = 2.0 * PI * f;
                let vb = a * 1e-3 * omega / 2f64.sqrt() / (9.81 * dmm * 1e-3).sqrt();
                Ok(vb)
            }
            _ => Err(CaseError::Invalid {
                key: "drive",
                value: given(),
                allowed: allowed.into(),
            }),
        }
    }

    pub fn initial(&self) -> Initial {
        match self.run.initial.as_str() {
            "column" => Initial::Column,
            "rest" => Initial::Rest,
            path => Initial::File(path.into()),
        }
    }

    /// F, the bed's depth in close-packed layers: N over the number of spheres a
    /// hexagonally packed monolayer puts on the base, (2 / sqrt(3)) pi R^2 (0.918 for the
    /// paper's N = 700 in R* = 14.5, "one layer of particles").
    pub fn layers(&self) -> f64 {
        self.bed.particles / (2.0 / 3f64.sqrt() * PI * self.bed.radius.powi(2))
    }

    /// L of the rarefied-viscosity limit: `model.mean_free_path_limit`, or else
    /// max(a F, 1) from `model.mean_free_path_limit_per_layer` = a (never under one
    /// diameter, [`MIN_LIMIT_PER_LAYER`]); None without either.
    pub fn mean_free_path_limit(&self) -> Option<f64> {
        let m = &self.model;
        m.mean_free_path_limit.or(m
            .mean_free_path_limit_per_layer
            .map(|a| (a * self.layers()).max(MIN_LIMIT_PER_LAYER)))
    }

    /// L_z of the vertical conduction's limit: k L, with k
    /// `model.vertical_conduction_limit_ratio` and L [`Case::mean_free_path_limit`]'s.
    pub fn vertical_conduction_limit(&self) -> Option<f64> {
        let k = self.model.vertical_conduction_limit_ratio?;
        Some(k * self.mean_free_path_limit()?)
    }

    pub fn physics(&self) -> Physics {
        Physics {
            closure: self.model.closure,
            restitution: self.restitution.particle,
            restitution_base: self.restitution.base.unwrap_or(self.restitution.particle),
            restitution_wall: self.restitution.wall,
            vb: self.vb().expect("validated"),
            flux_factor: self.model.boundary_flux_factor,
            particles: self.bed.particles,
            mean_free_path_limit: self.mean_free_path_limit(),
            losses: self.model.inelastic_losses,
            wall_contact: self.model.wall_contact,
            vertical_conduction_limit: self.vertical_conduction_limit(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = r#"
        [bed]
        particles = 700
        radius = 14.5
        height = 30
        [restitution]
        particle = 0.91
        wall = 0.68
        [drive]
        vb = 1.14
    "#;

    #[test]
    fn defaults_and_overrides() {
        let c = Case::from_toml(
            BASE,
            "t",
            "stem",
            &["grid.nr=5".into(), "model.closure=garzo-dufty".into()],
        )
        .unwrap();
        assert_eq!(c.name, "stem");
        assert_eq!(c.grid.nr, 5);
        assert_eq!(c.model.closure, Closure::GarzoDufty);
        assert_eq!(c.physics().restitution_base, 0.91);
        assert_eq!(c.run.steady_tol, 1e-8);
    }

    /// The rarefied-viscosity limit is absent unless given (and then absent from the stored
    /// case too, so a file of the paper's model is what it was); given, it reaches the
    /// physics and survives the round trip through the stored TOML.
    #[test]
    fn mean_free_path_limit_is_opt_in() {
        let c = Case::from_toml(BASE, "t", "s", &[]).unwrap();
        assert_eq!(c.physics().mean_free_path_limit, None);
        assert!(!c.to_toml().contains("mean_free_path_limit"));
        let sets = ["model.mean_free_path_limit=2.5".to_string()];
        let c = Case::from_toml(BASE, "t", "s", &sets).unwrap();
        assert_eq!(c.physics().mean_free_path_limit, Some(2.5));
        let again = Case::from_toml(&c.to_toml(), "t", "s", &[]).unwrap();
        assert_eq!(again.physics().mean_free_path_limit, Some(2.5));
    }

    /// The limit per layer: L = a F with F = N / ((2 / sqrt 3) pi R^2), the paper's bed one
    /// layer deep (0.918); a fixed L takes precedence; a bad a is named.
    #[test]
    fn mean_free_path_limit_per_layer_scales_with_the_bed() {
        let sets = |s: &[&str]| s.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let c = Case::from_toml(BASE, "t", "s", &[]).unwrap();
        assert!(!c.to_toml().contains("per_layer"));
        let monolayer = 2.0 / 3f64.sqrt() * PI * c.bed.radius * c.bed.radius;
        let c = Case::from_toml(
            BASE,
            "t",
            "s",
            &sets(&["model.mean_free_path_limit_per_layer=1.6"]),
        )
        .unwrap();
        let want = 1.6 * c.bed.particles / monolayer;
        assert!((c.physics().mean_free_path_limit.unwrap() / want - 1.0).abs() < 1e-14);
        let again = Case::from_toml(&c.to_toml(), "t", "s", &[]).unwrap();
        assert_eq!(
            again.physics().mean_free_path_limit,
            c.physics().mean_free_path_limit
        );
        let double = Case::from_toml(
            BASE,
            "t",
            "s",
            &sets(&[
                "model.mean_free_path_limit_per_layer=1.6",
                "bed.particles=1400",
            ]),
        )
        .unwrap();
        let (l, l_double) = (
            c.physics().mean_free_path_limit.unwrap(),
            double.physics().mean_free_path_limit.unwrap(),
        );
        assert!((l_double / l - 1400.0 / c.bed.particles).abs() < 1e-14);
        let fixed = Case::from_toml(
            BASE,
            "t",
            "s",
            &sets(&[
                "model.mean_free_path_limit_per_layer=1.6",
                "model.mean_free_path_limit=2",
            ]),
        )
        .unwrap();
        assert_eq!(fixed.physics().mean_free_path_limit, Some(2.0));
        // a sparse, wide bed (F = 0.08) gets the floor of one diameter
        let sparse = Case::from_toml(
            BASE,
            "t",
            "s",
            &sets(&[
                "model.mean_free_path_limit_per_layer=1.6",
                "bed.particles=180",
                "bed.radius=24",
                "bed.height=50",
            ]),
        )
        .unwrap();
        assert!(sparse.layers() < 0.1);
        assert_eq!(
            sparse.physics().mean_free_path_limit,
            Some(MIN_LIMIT_PER_LAYER)
        );
        let err = Case::from_toml(
            BASE,
            "t",
            "s",
            &sets(&["model.mean_free_path_limit_per_layer=-1"]),
        )
        .unwrap_err()
        .to_string();
        assert!(
            err.contains("mean_free_path_limit_per_layer") && err.contains("-1"),
            "{err}"
        );
    }

    /// Exact inelastic losses are opt-in too: absent from a default case's stored TOML,
    /// kept through the round trip, and a value outside the two named in the error.
    #[test]
    fn inelastic_losses_are_opt_in() {
        let c = Case::from_toml(BASE, "t", "s", &[]).unwrap();
        assert_eq!(c.physics().losses, Losses::NearlyElastic);
        assert!(!c.to_toml().contains("inelastic_losses"));
        let sets = ["model.inelastic_losses=exact".to_string()];
        let c = Case::from_toml(BASE, "t", "s", &sets).unwrap();
        let again = Case::from_toml(&c.to_toml(), "t", "s", &[]).unwrap();
        assert_eq!(again.physics().losses, Losses::Exact);
        let sets = ["model.inelastic_losses=exactly".to_string()];
        let err = Case::from_toml(BASE, "t", "s", &sets)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("inelastic_losses")
                && err.contains("exactly")
                && err.contains("nearly-elastic"),
            "{err}"
        );
    }

    /// The contact theorem at the walls and the vertical conduction's limit are opt-in:
    /// absent from a default case's stored TOML and from its physics; given, they survive
    /// the round trip, L_z is k times the viscosities' L, and a ratio without an L, or
    /// outside (0, inf), is refused by name.
    #[test]
    fn wall_contact_and_vertical_conduction_are_opt_in() {
        let c = Case::from_toml(BASE, "t", "s", &[]).unwrap();
        assert_eq!(c.physics().wall_contact, WallContact::Enskog);
        assert_eq!(c.physics().vertical_conduction_limit, None);
        let toml = c.to_toml();
        assert!(!toml.contains("wall_contact") && !toml.contains("vertical_conduction"));
        let sets: Vec<String> = [
            "model.wall_contact=contact-theorem",
            "model.mean_free_path_limit_per_layer=2",
            "model.vertical_conduction_limit_ratio=5",
        ]
        .map(String::from)
        .to_vec();
        let c = Case::from_toml(BASE, "t", "s", &sets).unwrap();
        let again = Case::from_toml(&c.to_toml(), "t", "s", &[]).unwrap();
        for p in [c.physics(), again.physics()] {
            assert_eq!(p.wall_contact, WallContact::ContactTheorem);
            let want = 5.0 * 2.0 * c.layers();
            assert!((p.vertical_conduction_limit.unwrap() / want - 1.0).abs() < 1e-14);
        }
        let refused = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            Case::from_toml(BASE, "t", "s", &sets)
                .unwrap_err()
                .to_string()
        };
        let err = refused(&["model.vertical_conduction_limit_ratio=5"]);
        assert!(
            err.contains("vertical_conduction_limit_ratio")
                && err.contains('5')
                && err.contains("mean_free_path_limit"),
            "{err}"
        );
        let err = refused(&[
            "model.mean_free_path_limit=2",
            "model.vertical_conduction_limit_ratio=-1",
        ]);
        assert!(
            err.contains("vertical_conduction_limit_ratio") && err.contains("-1"),
            "{err}"
        );
        let err = refused(&["model.wall_contact=theorem"]);
        assert!(
            err.contains("wall_contact") && err.contains("theorem") && err.contains("enskog"),
            "{err}"
        );
    }

    /// A random-suite row's overrides give the case that row's bed, every key read back.
    #[test]
    fn bed_overrides_set_the_row_s_bed() {
        let row = [160.0, 15.657, 48.539, 0.706, 0.678, 0.354, 0.99];
        let c = Case::from_toml(BASE, "t", "s", &bed_overrides(row)).unwrap();
        let got = [
            c.bed.particles,
            c.bed.radius,
            c.bed.height,
            c.restitution.particle,
            c.restitution.base.unwrap(),
            c.restitution.wall,
            c.vb().unwrap(),
        ];
        assert_eq!(got, row);
    }

    /// The grid's ratios default to 1 and are then left out of the stored case (a uniform
    /// run's file is what it was); given, they reach the grid and survive the round trip.
    #[test]
    fn grid_ratios_are_opt_in() {
        let c = Case::from_toml(BASE, "t", "s", &[]).unwrap();
        assert_eq!((c.grid.r_ratio, c.grid.z_ratio), (1.0, 1.0));
        assert!(!c.to_toml().contains("ratio"));
        let sets = ["grid.z_ratio=4".to_string(), "grid.r_ratio=0.5".to_string()];
        let c = Case::from_toml(BASE, "t", "s", &sets).unwrap();
        let again = Case::from_toml(&c.to_toml(), "t", "s", &[]).unwrap();
        assert_eq!((again.grid.r_ratio, again.grid.z_ratio), (0.5, 4.0));
        let g = crate::discretization::grid::Grid::for_case(&again);
        let w = |k| g.width(crate::discretization::grid::Dir::Z, k);
        assert!((w(23) / w(0) - 4.0).abs() < 1e-12);
    }

    #[test]
    fn unknown_key_is_named() {
        let e = Case::from_toml(BASE, "t", "s", &["grid.nx=3".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("nx"), "{e}");
    }

    #[test]
    fn dimensional_drive_matches_paper() {
        // d = 5 mm, f = 50 Hz, A0* = 0.228 -> A0 = 1.14 mm; Vb* = 1.14 (paper Table 1)
        let text = BASE
            .replace("vb = 1.14", "amplitude_mm = 1.14\nfrequency_hz = 50")
            .replace("height = 30", "height = 30\ndiameter_mm = 5");
        let c = Case::from_toml(&text, "t", "s", &[]).unwrap();
        assert!((c.vb().unwrap() - 1.14).abs() < 0.02, "{}", c.vb().unwrap());
    }

    #[test]
    fn dimensionless_amplitude_matches_paper() {
        // A0* = 0.228 at f = 50 Hz with d = 5 mm is the same drive as A0 = 1.14 mm
        let text = BASE
            .replace("vb = 1.14", "a0 = 0.228\nfrequency_hz = 50")
            .replace("height = 30", "height = 30\ndiameter_mm = 5");
        let c = Case::from_toml(&text, "t", "s", &[]).unwrap();
        assert!((c.vb().unwrap() - 1.14).abs() < 0.02, "{}", c.vb().unwrap());
        // both amplitudes at once is refused, naming the keys
        let both = text.replace("a0 = 0.228", "a0 = 0.228\namplitude_mm = 1.14");
        let e = Case::from_toml(&both, "t", "s", &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("a0") && e.contains("amplitude_mm"), "{e}");
    }

    #[test]
    fn overfull_bed_is_refused() {
        let e = Case::from_toml(BASE, "t", "s", &["bed.particles=1e6".into()]).unwrap_err();
        assert!(e.to_string().contains("bed.particles"), "{e}");
    }
}
