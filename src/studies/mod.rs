//! Many runs of a case: parameter sweeps and grid-convergence studies, and the Richardson
//! extrapolation they and the error estimate of a run share.

pub mod band;
pub mod convergence;
pub mod particles;
pub mod sweep;
