//! The Newton finish (`run.finish = "newton"`, the default) against the march to the end
//! (`run.finish = "march"`): the same steady state to the steady tolerance, the same
//! start-up in the series up to the roll's formation, in fewer steps and factorizations;
//! and where the tries fail, the march goes on to the same answer it reaches alone.

use std::path::Path;
use vibrobed::discretization::balances::Model;
use vibrobed::model::case::Case;
use vibrobed::output::diff::relative_difference as relative;
use vibrobed::output::layout::ESTIMATE_ATTRS;
use vibrobed::run::{initial_state, model_of, settings};
use vibrobed::solver::march::{
    ALONGSIDE_HEADING, Alongside, Observer, Settings, Silent, StepInfo, heading, integrate,
    integrate_alongside,
};
use vibrobed::solver::newton::{NewtonOptions, NewtonOutcome, solve_steady};

#[path = "common/h5.rs"]
mod h5;
use h5::{attr, attr_str, read};
#[path = "common/run.rs"]
mod runs;

/// Run the Fig. 9 case on its paper grid (no error estimate) with `extra` settings, on one
/// thread (so that the finish is the march's own: no Newton solve alongside it); the
/// summary it printed.
fn fig9(file: &Path, extra: &[&str]) -> String {
    fig9_env(file, extra, ONE_THREAD)
}

/// [`fig9`] with the environment `env`.
fn fig9_env(file: &Path, extra: &[&str], env: &[(&str, &str)]) -> String {
    let sets: Vec<&str> = ["run.error_estimate=false"]
        .into_iter()
        .chain(extra.iter().copied())
        .collect();
    runs::run_case_env("cases/paper-vb1.14.toml", file, &runs::sets(&sets), env)
}

/// A run on one thread: its Jacobians assembled there, and no solve alongside the march.
const ONE_THREAD: &[(&str, &str)] = &[("RAYON_NUM_THREADS", "1")];

/// Two threads, as on the 2-core machines the project runs on: the Newton solve from the
/// initial state runs alongside the march.
const TWO_THREADS: &[(&str, &str)] = &[("RAYON_NUM_THREADS", "2")];

/// With two threads the steady state is that of Newton's method from the initial state,
/// solved alongside the march and taken where the march would try its own finish: the
/// series is the one-thread run's bit for bit (the same march, stopped at the same step),
/// the steady state that of the march alone to the steady tolerance, and the summary and
/// the file say where it came from. On the Garzo-Dufty bed, whose tries from the march's
/// states fail until its late plateau (test below), the solve from the start converges,
/// and the run ends at the hand-over.
#[test]
fn the_solve_alongside_the_march_gives_the_marched_steady_state() {
    let dir = tempfile::tempdir().unwrap();
    for closure in ["jenkins", "garzo-dufty"] {
        let set = format!("model.closure={closure}");
        let (two, one, march) = (
            dir.path().join(format!("two-{closure}.h5")),
            dir.path().join(format!("one-{closure}.h5")),
            dir.path().join(format!("march-{closure}.h5")),
        );
        let summary = fig9_env(&two, &[&set], TWO_THREADS);
        fig9(&one, &[&set]);
        fig9(&march, &[MARCH_ALONE, &[set.as_str()]].concat());
        assert!(
            summary.contains("  finish    Newton's method from the start (t = 0.0000e0"),
            "{summary}"
        );
        assert!(summary.contains("alongside the march"), "{summary}");
        assert_eq!(attr_str(&two, "steady", "finish"), "newton");
        assert_eq!(attr_str(&two, "steady", "finish_solved"), "alongside");
        assert_eq!(attr(&two, "steady", "finish_from_time"), 0.0);
        let taken = attr(&two, "steady", "finish_taken_time");
        assert_eq!(*read(&two, "series/time").last().unwrap(), taken);
        let heading = attr(&two, "steady", "finish_heading");
        assert!((0.5..=1.0).contains(&heading), "{heading}");
        for field in ["eta", "T", "u_r_faces", "u_z_faces"] {
            let path = format!("steady/{field}");
            let d = relative(&read(&march, &path), &read(&two, &path));
            assert!(d < STEADY_AGREEMENT, "{closure} {field}: {d:e}");
        }
        let formation = attr(&two, "steady", "formation_time");
        assert!(formation > 1.0 && formation < taken, "{formation} {taken}");
        if closure == "jenkins" {
            // the same march to the same step as the one-thread run's finish
            assert_eq!(attr(&one, "steady", "finish_from_time"), taken);
            for series in ["time", "omega", "eye_r", "residual"] {
                let path = format!("series/{series}");
                assert_eq!(read(&two, &path), read(&one, &path), "{series}");
            }
        } else {
            // the march's own tries fail until its plateau; the solve from the start does not
            assert!(attr(&one, "steady", "finish_from_time") > 1e3);
            assert!(taken < 20.0, "{taken}");
        }
    }
}

/// On a grid too large for two factorizations at once (`RELEASE_FACTORS_ABOVE` unknowns
/// and more: 64 x 200 has 50,936) the same solve from the initial state runs before the
/// march, and the march takes its steady state where it would try its own finish: the
/// steady state is `--method newton`'s to round-off (the same iterations from the same
/// start; 5e-15 apart, the march's symbolic LU being the one they share), the
/// series records the start-up past the roll's formation, and the summary and the file say
/// that the solve ran first. On one thread as on two (no solve alongside there either).
#[test]
fn on_a_large_grid_the_solve_runs_before_the_march() {
    let dir = tempfile::tempdir().unwrap();
    let case = "cases/paper-vb1.14-uniform.toml";
    let sets = runs::sets(&["grid.nr=64", "grid.nz=200", "run.error_estimate=false"]);
    let (first, newton) = (dir.path().join("first.h5"), dir.path().join("newton.h5"));
    let summary = runs::run_case_env(case, &first, &sets, TWO_THREADS);
    runs::run_case(
        case,
        &newton,
        &[&sets[..], &["--method", "newton"]].concat(),
    );
    assert!(summary.contains("50936 unknowns"), "{summary}");
    assert!(
        summary.contains("  finish    Newton's method from the start (t = 0.0000e0"),
        "{summary}"
    );
    assert!(summary.contains("before the march: "), "{summary}");
    assert_eq!(attr_str(&first, "steady", "finish_solved"), "before");
    assert_eq!(attr(&first, "steady", "finish_from_time"), 0.0);
    for field in ["eta", "T", "u_r_faces", "u_z_faces"] {
        let path = format!("steady/{field}");
        let d = relative(&read(&first, &path), &read(&newton, &path));
        assert!(d < 1e-12, "{field}: {d:e}");
    }
    assert_eq!(
        attr(&first, "steady", "finish_iterations"),
        attr(&newton, "steady", "finish_iterations")
    );
    let taken = attr(&first, "steady", "finish_taken_time");
    let formation = attr(&first, "steady", "formation_time");
    let end = *read(&first, "series/time").last().unwrap();
    assert!(taken > 0.0 && taken <= end, "{taken} {end}");
    assert!(formation > 1.0 && formation <= end, "{formation} {end}");
}

/// The error estimate of the steady state of the solve alongside is made on the solve's
/// thread while the march records the start-up, and it is the estimate the finish makes
/// itself of that state: `--method newton` reaches the same steady state to the bit from
/// the same start and makes its estimate after its solve. Where the march refuses the
/// solve's state (`paper-vb1.54-rarefied`, cosine 0.41) and finishes itself, the estimate
/// is that of its own state, made after it, as on one thread.
#[test]
fn the_estimate_made_alongside_is_the_one_made_after() {
    let dir = tempfile::tempdir().unwrap();
    let estimates = |file: &Path| ESTIMATE_ATTRS.map(|key| attr(file, "steady", key));
    let (along, newton) = (dir.path().join("a.h5"), dir.path().join("n.h5"));
    let profiled =
        |case: &str, file: &Path| runs::run_case_env(case, file, &["--profile"], TWO_THREADS);
    let fig9 = "cases/paper-vb1.14.toml";
    let summary = profiled(fig9, &along);
    assert!(
        summary.contains("; the error estimate made alongside the march"),
        "{summary}"
    );
    runs::run_case(fig9, &newton, &["--method", "newton"]);
    for field in ["eta", "T", "u_r_faces", "u_z_faces"] {
        let path = format!("steady/{field}");
        assert_eq!(read(&along, &path), read(&newton, &path), "{field}");
    }
    assert_eq!(estimates(&along), estimates(&newton));

    let (two, one) = (dir.path().join("two.h5"), dir.path().join("one.h5"));
    let refused = "cases/paper-vb1.54-rarefied.toml";
    let summary = profiled(refused, &two);
    assert!(
        summary.contains("  finish    Newton's method from the state at t = "),
        "{summary}"
    );
    assert!(!summary.contains("made alongside"), "{summary}");
    runs::run_case_env(refused, &one, &[], ONE_THREAD);
    assert_eq!(estimates(&two), estimates(&one));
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
    let summary = runs::run_case_env("cases/paper-vb1.14-uniform.toml", &file, &sets, ONE_THREAD);
    assert_eq!(attr_str(&file, "steady", "finish"), "newton");
    assert!(summary.contains(", try 4\n"), "{summary}");
    // the plateau: tries 1 to 3 came before t = 300, the fourth a hundredfold later
    assert!(attr(&file, "steady", "finish_from_time") > 1e4, "{summary}");
}

/// The Fig. 9 case on its paper grid without the error estimate, with `extra` settings:
/// the case, its model and its initial state.
fn fig9_start(extra: &[&str]) -> (Case, Model, Vec<f64>, f64) {
    let sets: Vec<String> = ["run.error_estimate=false"]
        .iter()
        .chain(extra)
        .map(|s| s.to_string())
        .collect();
    let case = Case::load("cases/paper-vb1.14.toml".as_ref(), &sets).unwrap();
    let model = model_of(&case);
    let (y0, t0) = initial_state(&case, &model).unwrap();
    (case, model, y0, t0)
}

/// Newton's method from `y0` to the case's steady tolerance.
fn newton_from(case: &Case, model: &Model, y0: &[f64]) -> NewtonOutcome {
    let mut opts = NewtonOptions::new(case.bed.particles);
    opts.tol = case.run.steady_tol;
    solve_steady(model, y0, &opts)
}

/// The heading is a cosine in the steady measure's weights: 1 toward y + c f(y), -1 toward
/// y - c f(y), 0 toward a direction weighted-orthogonal to f (f on the first half of the
/// unknowns that carry weight, -a f on the second, a chosen to cancel the weighted product),
/// whatever c.
#[test]
fn heading_is_the_cosine_between_the_rate_and_the_way() {
    let (_, model, y, _) = fig9_start(&[]);
    let mut f = vec![0.0; y.len()];
    model.rhs(&y, &mut f);
    let shifted =
        |c: f64, g: &[f64]| -> Vec<f64> { y.iter().zip(g).map(|(a, d)| a + c * d).collect() };
    for c in [1e-6, 1e-3, 0.1] {
        assert!((heading(&model, &y, &f, &shifted(c, &f)) - 1.0).abs() < 1e-12);
        assert!((heading(&model, &y, &f, &shifted(-c, &f)) + 1.0).abs() < 1e-12);
    }
    let (scales, masses) = (model.scales(&y), model.masses(&y));
    let w: Vec<f64> = (0..y.len())
        .map(|k| masses[k] / (scales[k] * scales[k]) * f[k] * f[k])
        .collect();
    let half = y.len() / 2;
    let (first, second): (f64, f64) = (w[..half].iter().sum(), w[half..].iter().sum());
    assert!(first > 0.0 && second > 0.0);
    let a = first / second;
    let g: Vec<f64> = (0..y.len())
        .map(|k| if k < half { f[k] } else { -a * f[k] })
        .collect();
    assert!(heading(&model, &y, &f, &shifted(1e-3, &g)).abs() < 1e-9);
}

/// The march takes the state of the solve alongside it when it is heading toward it, and
/// refuses one it is not heading toward: handed the steady state of the same bed with a
/// more elastic wall (ew = 0.8 instead of 0.68, heading cosine 0.28 at the hand-over), it
/// tries its own finish, which converges to the state the solve from the start finds; a
/// failed solve is refused too.
#[test]
fn the_march_takes_the_state_alongside_only_when_heading_toward_it() {
    let (case, model, y0, t0) = fig9_start(&[]);
    let settings = settings(&case);
    let right = newton_from(&case, &model, &y0);
    assert!(right.converged());
    let march = |given: NewtonOutcome| {
        let a = Alongside::given(given);
        integrate_alongside(&model, y0.clone(), t0, &settings, &mut Silent, Some(&a))
    };
    let taken = march(right.clone());
    assert!(taken.converged());
    let how = taken.newton_finish.expect("a Newton finish");
    let check = how.alongside.expect("the state alongside taken");
    assert!(check.heading >= ALONGSIDE_HEADING, "{}", check.heading);
    assert_eq!((how.from_time, how.tries), (t0, 0));
    assert_eq!(taken.y, right.y);

    let (other_case, other_model, other_y0, _) = fig9_start(&["restitution.wall=0.8"]);
    let other = newton_from(&other_case, &other_model, &other_y0);
    assert!(other.converged());
    let there = march_state_at_handover(&model, &y0, t0, &settings);
    let mut rates = vec![0.0; there.len()];
    model.rhs(&there, &mut rates);
    let heading_there = heading(&model, &there, &rates, &other.y);
    assert!(heading_there < ALONGSIDE_HEADING, "{heading_there}");
    let refused = march(other);
    assert!(refused.converged());
    let how = refused.newton_finish.expect("its own finish");
    assert!(how.alongside.is_none() && how.tries >= 1);
    let d = relative(&refused.y, &right.y);
    assert!(d < STEADY_AGREEMENT, "{d:e}");

    let mut failed = right.clone();
    failed.failure = Some("iteration limit".into());
    let own = march(failed);
    assert!(own.converged());
    assert!(
        own.newton_finish
            .expect("its own finish")
            .alongside
            .is_none()
    );
}

/// The march's state where it hands over to a Newton finish (its own finish's start).
fn march_state_at_handover(model: &Model, y0: &[f64], t0: f64, settings: &Settings) -> Vec<f64> {
    struct Last(Vec<f64>);
    impl Observer for Last {
        fn step(&mut self, _: &StepInfo, y: &[f64]) -> anyhow::Result<()> {
            self.0 = y.to_vec();
            Ok(())
        }
    }
    let mut last = Last(Vec::new());
    let out = integrate(model, y0.to_vec(), t0, settings, &mut last);
    let from = out.newton_finish.expect("a Newton finish").from_time;
    assert!(from > t0);
    last.0
}
