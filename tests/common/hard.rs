//! The hard-case list of issue #5, shared by `tests/hard_cases.rs` (which checks each
//! outcome) and `benches/hard_cases.rs` (which times each), both including it with
//! `#[path = "..."] mod hard;`.

// each including file uses what it needs
#![allow(dead_code)]

/// The case file every hard case starts from.
pub const CASE: &str = "cases/paper-vb1.14-uniform.toml";

/// Settings common to every hard case: the grid they were tuned on, without the
/// grid-error companion solve, and a budget of 3000 steps: the weak drive takes ~1350, the
/// others < 600.
pub const BASE: &[&str] = &[
    "run.max_steps=3000",
    "grid.nr=12",
    "grid.nz=24",
    "run.error_estimate=false",
];

pub struct Hard {
    pub name: &'static str,
    /// `--set` overrides on top of [`BASE`].
    pub sets: &'static [&'static str],
    /// What the case does today; `tests/hard_cases.rs` holds it to that both ways.
    pub expect: Expect,
    /// What it does with the rarefied-viscosity limit on top ([`RAREFIED`]), held the
    /// same way.
    pub rarefied: Expect,
}

/// The overrides of the hard cases run with the correction of the shipped
/// `cases/paper-vb*-rarefied.toml`: the rarefied-viscosity limit at its value
/// (docs/model.md#rarefied-viscosity), the vertical conduction's limit, the contact
/// theorem at the walls and exact inelastic losses. With them
/// every case but the narrow cell converges, Garzo-Dufty at N = 2100 included; the dense
/// bed on 12 x 24 converges only because an emptied cell has no weight with the limit (its
/// column start crawled to the step budget with the vacuum above the bed in free fall).
pub const RAREFIED: &[&str] = &[
    "model.mean_free_path_limit_per_layer=2.2",
    "model.vertical_conduction_limit_ratio=5",
    "model.wall_contact=contact-theorem",
    "model.inelastic_losses=exact",
];

/// The outcome a hard case is pinned to.
pub enum Expect {
    /// Reaches steady state with the invariants held (a regression if it stops doing so).
    Converges,
    /// Stops without a steady state, for this cause (if it starts to converge, or fails
    /// for another reason, the list needs updating).
    Fails(Cause),
}

/// Why a failing case stops, as its run records it: the `/steady` `reason` attribute of
/// the file (which the summary's first line repeats after the case name), or, for a run
/// that stops before it writes a file, the `error:` line on stderr.
pub struct Cause {
    pub stage: Stage,
    /// The reason begins with this,
    pub begins: &'static str,
    /// and names each of these, in this order, after it.
    pub names: &'static [&'static str],
}

/// Where a failing run stops.
pub enum Stage {
    /// In the initial elastic-wall column: the file's `/steady` has `converged = 0`,
    /// `steps = 0`, `start = "column"`, and the reason is the class, [`COLUMN_START`], then
    /// what happened (compared without [`COLUMN_START`]).
    ColumnStart,
    /// In the march: the file's `/steady` has `converged = 0`, the reason, and a `time`
    /// of at least `after` (the run got that far before it failed).
    March { after: f64 },
}

/// What follows the class in the reason of a failed column start (`vibrobed::run::start`).
pub const COLUMN_START: &str = "in the elastic-wall column (initial state): ";

pub const CASES: &[Hard] = &[
    // Both used to fail in the near-vacuum above the bed, and converge since the inertia
    // floor and the positive part of the carried densities (docs/model.md#near-vacuum):
    // the dense bed's column start had Newton failures where its dilute top is colder than
    // half a cell (T ~ 0.4 < dz / 2), and the weak drive crawled with a layer of gas
    // hanging from the lid above a nearly empty cell. The weak drive still crawls on
    // 10 x 36 and 16 x 32 (see the README's hard-case table)
    Hard {
        name: "dense bed N = 2800",
        sets: &["bed.particles=2800"],
        expect: Expect::Converges,
        rarefied: Expect::Converges,
    },
    Hard {
        name: "weak drive Vb = 0.6",
        sets: &["drive.vb=0.6"],
        expect: Expect::Converges,
        rarefied: Expect::Converges,
    },
    // the same two on the paper cases' grid, where the dense bed converges too (the weak
    // drive does not: see the README's hard-case table)
    Hard {
        name: "dense bed N = 2800 on 10 x 36",
        sets: &["bed.particles=2800", "grid.nr=10", "grid.nz=36"],
        expect: Expect::Converges,
        rarefied: Expect::Converges,
    },
    Hard {
        name: "strong drive Vb = 4",
        sets: &["drive.vb=4"],
        expect: Expect::Converges,
        rarefied: Expect::Converges,
    },
    Hard {
        name: "strong dissipation e = 0.7",
        sets: &["restitution.particle=0.7"],
        expect: Expect::Converges,
        rarefied: Expect::Converges,
    },
    Hard {
        name: "strong dissipation e = eb = 0.7",
        sets: &["restitution.particle=0.7", "restitution.base=0.7"],
        expect: Expect::Converges,
        rarefied: Expect::Converges,
    },
    Hard {
        name: "strong dissipation e = eb = 0.7 on 10 x 36",
        sets: &[
            "restitution.particle=0.7",
            "restitution.base=0.7",
            "grid.nr=10",
            "grid.nz=36",
        ],
        expect: Expect::Converges,
        rarefied: Expect::Converges,
    },
    Hard {
        name: "very lossy wall ew = 0.2",
        sets: &["restitution.wall=0.2"],
        expect: Expect::Converges,
        rarefied: Expect::Converges,
    },
    Hard {
        name: "elastic particles e = 1",
        sets: &["restitution.particle=1"],
        expect: Expect::Converges,
        rarefied: Expect::Converges,
    },
    Hard {
        name: "tall box L = 60",
        sets: &["bed.height=60"],
        expect: Expect::Converges,
        rarefied: Expect::Converges,
    },
    // N = 700 in R = 4 is 13.9 particles per unit base area: the steady elastic-wall column
    // of the independent 1-D solver (tests/common/column1d.rs) packs to eta = 0.76 at
    // z ~ 8, above the closures' limit, so there is no admissible steady state; the run
    // stops with the packing fraction named
    Hard {
        name: "narrow cell R = 4",
        sets: &["bed.radius=4"],
        expect: Expect::Fails(Cause {
            stage: Stage::ColumnStart,
            begins: "inadmissible: packing fraction ",
            names: &["above the maximum 0.65"],
        }),
        // the column at rest: the limit cannot change it
        rarefied: Expect::Fails(Cause {
            stage: Stage::ColumnStart,
            begins: "inadmissible: packing fraction ",
            names: &["above the maximum 0.65"],
        }),
    },
    Hard {
        name: "coarse grid 4 x 8",
        sets: &["grid.nr=4", "grid.nz=8"],
        expect: Expect::Converges,
        rarefied: Expect::Converges,
    },
    // Garzo-Dufty at N = 2100: the axis cell at the top of the dense layer (z ~ 8.75) cooled
    // towards T = 0 while the dilute gas above it heated to T ~ 5, and the steps collapsed
    // (t ~ 1290). mu_e has the Garzo-Dufty sign and size (see the closure's tests); halving
    // it made the collapse come earlier. With mu_e grad n written as the face mean of mu_e
    // times grad n (the mean of mu_e ~ 1/n is the dilute side's: unbounded at a sharp
    // surface) the collapse came at t ~ 314 (448 on 10 x 36, 491 on 16 x 32); as
    // (n mu_e) grad ln n at t ~ 1290. Since that flux needs particles on both sides of a
    // face (docs/model.md#near-vacuum) the steps no longer collapse, but the residual
    // settles (at ~7e-7, since the harmonic face mean of 2026-12-21 at ~2e-7; steady_tol
    // 1e-8) and the run reaches t_end = 1e7: a wisp of gas at 1e-6 of the mean density
    // hangs under the lid at the sidewall, held up by the dilute viscosity, and its
    // temperature keeps swinging (the reason says where: "... of it from T at ...")
    Hard {
        name: "Garzo-Dufty N = 2100",
        sets: &["model.closure=garzo-dufty", "bed.particles=2100"],
        expect: Expect::Fails(Cause {
            stage: Stage::March { after: 1e6 },
            begins: "t_end: not converged: reached t_end = ",
            names: &["with residual ", "% of it from "],
        }),
        rarefied: Expect::Converges,
    },
    // A dense Garzo-Dufty bed of the random suite (seed 2, bed 36) with a sharp surface
    // (density scale height ~0.1 d) and vacuum above: the density-gradient heat flux
    // through the surface heated the empty cells above to T ~ 2.4, ten times the surface's,
    // and the march stalled (no progress, 2000 steps; plain and with the limit). Since that
    // flux needs particles on both sides of a face, the empty top keeps the surface's
    // temperature and the bed converges in ~100 steps
    Hard {
        name: "dense Garzo-Dufty bed with a sharp surface",
        sets: &[
            "model.closure=garzo-dufty",
            "bed.particles=1667",
            "bed.radius=9.527",
            "bed.height=41.209",
            "restitution.particle=0.94",
            "restitution.base=0.901",
            "restitution.wall=0.777",
            "drive.vb=0.856",
        ],
        expect: Expect::Converges,
        rarefied: Expect::Converges,
    },
];

/// The fine grid of the list: the Fig. 9 case itself on 96 x 192 (73k unknowns), too slow
/// for CI (~2 min); `cargo test --release -- --ignored` checks it, the bench times it.
pub const FINE: &[&str] = &["grid.nr=96", "grid.nz=192", "run.error_estimate=false"];
