//! Many runs of a case: parameter sweeps and grid-convergence studies.

pub mod convergence;
pub mod sweep;
