//! The Newton finish (`run.finish = "newton"`, the default) against the march to the end
//! (`run.finish = "march"`): the same steady state to the steady tolerance, the same
//! start-up in the series up to the roll's formation, in fewer steps and factorizations;
//! and where the tries fail, the march goes on to the same answer it reaches alone.

use std::path::Path;
use vibrobed::output::diff::relative_difference as relative;

#[path = "common/h5.rs"]
mod h5;
use h5::{attr, attr_str, read};
#[path = "common/run.rs"]
mod runs;

/// Run the Fig. 9 case on its paper grid (no error estimate) with `extra` settings; the
/// summary it printed.
fn fig9(file: &Path, extra: &[&str]) -> String {
    let sets: Vec<&str> = ["run.error_estimate=false"]
        .into_iter()
        .chain(extra.iter().copied())
        .collect();
    runs::run_case("cases/paper-vb1.14.toml", file, &runs::sets(&sets))
}

#[test]
fn newton_finish_reaches_the_marched_steady_state_with_its_start_up() {
    let dir = tempfile::tempdir().unwrap();
    let (newton, march) = (dir.path().join("n.h5"), dir.path().join("m.h5"));
    let accurate = dir.path().join("a.h5");
    let summary = fig9(&newton, &[]);
    fig9(&march, MARCH_ALONE);
    fig9(&accurate, &["run.rtol=1e-7"]);
    assert_eq!(attr_str(&newton, "steady", "finish"), "newton");
    assert_eq!(attr_str(&march, "steady", "finish"), "march");
    assert!(summary.contains("  finish    Newton's method from the state at t = "));
    // the steady state, to what the march's stopping residual leaves
    for field in ["eta", "T", "u_r_faces", "u_z_faces"] {
        let (a, b) = (
            read(&march, &format!("steady/{field}")),
            read(&newton, &format!("steady/{field}")),
        );
        let d = relative(&a, &b);
        assert!(d < STEADY_AGREEMENT, "{field}: {d:e}");
    }
    for key in ["eye_r", "eye_z", "omega"] {
        let (a, b) = (attr(&march, "steady", key), attr(&newton, "steady", key));
        assert!((a - b).abs() <= 1e-6 * a.abs(), "{key}: {a} vs {b}");
    }
    // both converged to the tolerance; Newton's state by its own measure
    assert!(attr(&newton, "steady", "residual") < 1e-8);
    // the start-up up to where Newton took over holds the formation, as the march alone
    // records it (issue #12: within 1%)
    let from = attr(&newton, "steady", "finish_from_time");
    let formation = attr(&newton, "steady", "formation_time");
    assert!(formation > 1.0 && formation < from, "{formation} {from}");
    let marched_formation = attr(&march, "steady", "formation_time");
    assert!((formation / marched_formation - 1.0).abs() < 1e-2);
    assert_eq!(*read(&newton, "series/time").last().unwrap(), from);
    // its BDF steps take a loose Newton test (the march's `START_NEWTON_TOLERANCE`): the
    // start-up is still as accurate as the march's own, against a march at rtol 1e-7
    let (err_newton, err_march) = (
        startup_error(&newton, &accurate, from),
        startup_error(&march, &accurate, from),
    );
    assert!(
        err_newton <= 2.0 * err_march && err_newton < 2e-3,
        "start-up {err_newton:.2e} from the accurate one, the march's {err_march:.2e}"
    );
    // in far fewer steps
    let (sn, sm) = (attr_u64(&newton, "steps"), attr_u64(&march, "steps"));
    assert!(2 * sn < sm, "{sn} steps against {sm}");
}

/// The largest difference of `file`'s Omega* series from `reference`'s (linearly
/// interpolated to `file`'s times) up to `until`, over the reference's largest |Omega*|.
fn startup_error(file: &Path, reference: &Path, until: f64) -> f64 {
    let (t, w) = (read(file, "series/time"), read(file, "series/omega"));
    let (tr, wr) = (
        read(reference, "series/time"),
        read(reference, "series/omega"),
    );
    let scale = wr.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let at = |x: f64| {
        let k = tr.partition_point(|&s| s < x).clamp(1, tr.len() - 1);
        let f = (x - tr[k - 1]) / (tr[k] - tr[k - 1]);
        wr[k - 1] + f * (wr[k] - wr[k - 1])
    };
    t.iter()
        .zip(&w)
        .filter(|&(&x, _)| x <= until.min(*tr.last().unwrap()))
        .fold(0.0f64, |m, (&x, &v)| m.max((v - at(x)).abs()))
        / scale
}

/// Where the tries fail (the Garzo-Dufty Fig. 9 bed: Newton's steps from the march's
/// states in its start-up must be damped), the march goes on to reach the steady state
/// itself: from the second failed try with the tight Newton test of the march alone. Its
/// series is the march's alone to the start-up's accuracy (test above), and it ends at the
/// same steady state, by the march or by a try on its late plateau (`STALL_TIME_FACTOR`
/// after the last).
#[test]
fn failed_tries_leave_the_march_to_finish() {
    let dir = tempfile::tempdir().unwrap();
    let (tried, march) = (dir.path().join("t.h5"), dir.path().join("m.h5"));
    fig9(&tried, &["model.closure=garzo-dufty"]);
    fig9(
        &march,
        &[MARCH_ALONE, &["model.closure=garzo-dufty"]].concat(),
    );
    assert_eq!(attr(&tried, "steady", "converged"), 1.0);
    if attr_str(&tried, "steady", "finish") == "newton" {
        // not at the hand-over (residual 0.1 of its peak, t* ~ 10): on the plateau
        let from = attr(&tried, "steady", "finish_from_time");
        assert!(from > 1e3, "a try at t = {from} converged");
    }
    let formation = attr(&tried, "steady", "formation_time");
    let marched_formation = attr(&march, "steady", "formation_time");
    assert!((formation / marched_formation - 1.0).abs() < 1e-2);
    let err = startup_error(&tried, &march, 2.0 * formation);
    assert!(err < 2e-3, "start-up {err:.2e} from the march's");
    let d = relative(&read(&march, "steady/eta"), &read(&tried, "steady/eta"));
    assert!(d < STEADY_AGREEMENT, "{d:e}");
}

/// The march to the end, to a residual of 1e-10 per unit time: its fields are then within
/// about that over the slowest decay rate of the Fig. 9 state (2.3e-4, `vibrobed stability`
/// in the README) of the exact steady state, 4e-7. At the default 1e-8 the march stops
/// 4e-5 to 6e-5 (u_r, u_z) from the state Newton's method converges to.
const MARCH_ALONE: &[&str] = &["run.finish=march", "run.steady_tol=1e-10"];

/// How closely the march's steady state (`MARCH_ALONE`) and Newton's agree.
const STEADY_AGREEMENT: f64 = 1e-5;

fn attr_u64(file: &Path, name: &str) -> u64 {
    hdf5::File::open(file)
        .unwrap()
        .group("steady")
        .unwrap()
        .attr(name)
        .unwrap()
        .read_scalar()
        .unwrap()
}

/// A march whose residual plateaus above the steady tolerance (steps growing to t = 1e7:
/// the BDF's Newton tolerance leaves a floor) after three failed tries gets another once
/// its time has grown a hundredfold: it converges by Newton's method, in one more try,
/// where without it (`STALL_TRIES = 0`) the run ends at t_end with a residual of 1.4e-7. A
/// Garzo-Dufty bed of the random suite (`cargo bench --bench probe -- --seed 4`, bed 3, on
/// its base case, the uniform file). Until 2026-12-22 it was seed 1's bed 17, which the
/// finish's give-up fraction of 0.6 now takes at its second try.
#[test]
fn a_stalled_march_gets_a_later_try() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("plateau.h5");
    let sets = runs::sets(&[
        "run.error_estimate=false",
        "model.closure=\"garzo-dufty\"",
        "bed.particles=155",
        "bed.radius=18.433",
        "bed.height=33.981",
        "restitution.particle=0.845",
        "restitution.base=0.886",
        "restitution.wall=0.695",
        "drive.vb=2.687",
    ]);
    let summary = runs::run_case("cases/paper-vb1.14-uniform.toml", &file, &sets);
    assert_eq!(attr_str(&file, "steady", "finish"), "newton");
    assert!(summary.contains(", try 4\n"), "{summary}");
    // the plateau: tries 1 to 3 came before t = 300, the fourth a hundredfold later
    assert!(attr(&file, "steady", "finish_from_time") > 1e4, "{summary}");
}
