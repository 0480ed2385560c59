//! vibrobed: granular hydrodynamics of convection in vertically vibrated beds, integrated in
//! time to the steady convective state.
//!
//! The model is Navier-Stokes order granular hydrodynamics (mass, momentum and energy
//! balances (2.3)-(2.5) of Viswanathan, Sheikh, Wildman & Huntley, J. Fluid Mech.) with the
//! closures of Jenkins or of Garzo & Dufty, Richman's vibrating-base energy flux and a
//! dissipative sidewall, in dimensionless form (m = d = g = 1).

pub mod boundary;
pub mod case;
pub mod closure;
pub mod convergence;
pub mod diagnostics;
pub mod equations;
pub mod figures;
pub mod grid;
pub mod initial;
pub mod integrate;
pub mod jacobian;
pub mod linear_solver;
pub mod memory;
pub mod newton;
pub mod output;
pub mod plot;
pub mod run;
pub mod scalar;
pub mod sweep;
