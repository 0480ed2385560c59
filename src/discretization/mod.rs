//! The semi-discrete system dy/dt = f(y) on the staggered r-z grid.

pub mod balances;
pub mod colouring;
pub mod grid;
pub mod jacobian;
pub mod metric;
pub mod operators;
pub mod restrict;
pub mod spacing;
