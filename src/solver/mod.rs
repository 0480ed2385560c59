//! Reaching the steady state: the BDF march, Newton's method and the sparse LU they share.

pub mod linear_solver;
pub mod march;
pub mod newton;
pub mod ordering;
pub mod profile;
pub mod schedule;
pub mod shared;
pub mod sparse_lu;
pub mod stability;
pub mod steady;
pub mod system;
