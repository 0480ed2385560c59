//! PNG plots of vibrobed results: field maps of the r-z plane, vertical profiles, the start-up
//! of the roll, parameter sweeps and work-precision diagrams; and movies of field maps
//! (animated GIFs).
//!
//! The module is self-contained: it takes plain data (slices and `ndarray` arrays) and writes
//! PNG (and GIF) files; it knows nothing of HDF5 or of the solver.
//!
//! Text is rendered with `ab_glyph` from the DejaVu Sans font embedded in the binary
//! (`assets/DejaVuSans.ttf`, licence in `assets/DejaVuSans-LICENSE.txt`), so plotting needs
//! neither fontconfig nor freetype nor any system font.
//!
//! Every PNG and GIF is drawn to a temporary file in the target's directory and renamed into place,
//! so a crash never leaves a half-written file under the final name.
//!
//! Conventions: lengths are in particle diameters (r* = r / d, z* = z / d), time in
//! sqrt(d / g), temperature in g d, as in the rest of the crate.
//!
//! Layout: `axis` (ticks, tick labels, linear and logarithmic axes), `canvas` (font,
//! colours, PNG writing, charts, lines and legends), one file per figure, `movie` (GIFs of
//! field maps), and `figures`
//! (the figures of a run or sweep file).

mod axis;
mod canvas;
mod field_map;
pub mod figures;
mod movie;
mod profiles;
mod startup;
mod sweep;
#[cfg(test)]
mod testing;
mod work_precision;

pub use canvas::PlotError;
pub use field_map::{ARROW_CUTOFF, FieldMap, NO_FLOW_SPEED, field_map};
pub use movie::movie;
pub use profiles::{Profile, Profiles, profiles};
pub use startup::{Startup, startup};
pub use sweep::{SweepPlot, sweep};
pub use work_precision::{WorkPrecision, WorkSeries, work_precision};
