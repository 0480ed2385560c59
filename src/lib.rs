//! vibrobed: granular hydrodynamics of convection in vertically vibrated beds, integrated in
//! time to the steady convective state.
//!
//! The model is Navier-Stokes order granular hydrodynamics (mass, momentum and energy
//! balances (2.3)-(2.5) of Viswanathan, Sheikh, Wildman & Huntley, J. Fluid Mech.) with the
//! closures of Jenkins or of Garzo & Dufty, Richman's vibrating-base energy flux and a
//! dissipative sidewall, in dimensionless form (m = d = g = 1); `docs/model.md` states it.
//!
//! The folders are the architecture, each depending only on those above it:
//!
//! - [`model`]: what is solved: the case file, the physics parameters, the closures and
//!   the boundary energy fluxes;
//! - [`discretization`]: how it becomes dy/dt = f(y): the staggered grid, its operators,
//!   the balances and their exact sparse Jacobian;
//! - [`solver`]: how f(y) = 0 is reached: the BDF march (diffsol), Newton, the sparse LU,
//!   the steady-state measure and the run's profile;
//! - [`diagnostics`]: what a state means: the roll, its eye and Omega*, the Knudsen number,
//!   the Richardson estimate of their grid error;
//! - [`output`]: the HDF5 file and its XDMF index, written and read back;
//! - [`run`]: one case end to end (start, march, output, progress);
//! - [`plot`]: PNG figures of the files;
//! - [`studies`]: many runs: sweeps and grid convergence.
//!
//! [`scalar`] is the number type everything from the closures to the balances is written
//! over (f64, or dual numbers for the Jacobian); [`memory`] counts heap bytes.

pub mod diagnostics;
pub mod discretization;
pub mod memory;
pub mod model;
pub mod output;
pub mod plot;
pub mod run;
pub mod scalar;
pub mod solver;
pub mod studies;
