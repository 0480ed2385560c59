//! When a run writes its snapshots: log-spaced through the start-up, then at a uniform
//! cadence.
//!
//! Counted from the run's start t0 (the origin), the snapshots are at t0, then at
//! t0 + f 10^(k/m) for k = 0, 1, ..., K (m per decade, from f = [`FIRST`]), as long as
//! they are closer together than the cadence `every`, and from the last of them, L, at
//! L + j `every`. So from the first of them on the gaps grow, and none is longer than
//! `every`: the start-up, whose
//! time scale is far shorter than the steady run's, is resolved without writing more
//! snapshots later. With m = 0 the snapshots are at t0 + j `every` from the start.
//!
//! The times are a function of the origin alone, so a resumed run (whose origin is its
//! file's first snapshot) continues the schedule of the run it resumes.

/// The first log-spaced snapshot after the start: in the Fig. 9 case Omega* has reached 1%
/// of its steady value at t* = 0.1 and 90% at t* = 8.8, so the start-up begins about here.
/// A cadence finer than this starts the logarithmic part at the cadence instead.
pub const FIRST: f64 = 0.1;

/// The default number of snapshots per decade of the start-up: see
/// [`crate::model::case::DEFAULT_SNAPSHOTS_PER_DECADE`].
pub const PER_DECADE: u32 = crate::model::case::DEFAULT_SNAPSHOTS_PER_DECADE as u32;

/// Snapshot times of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SnapshotSchedule {
    /// The uniform cadence (`run.snapshot_every`).
    pub every: f64,
    /// Log-spaced snapshots per decade before it (`run.snapshots_per_decade`); 0: none.
    pub per_decade: u32,
    /// The time the schedule counts from; `None`: the start of the integration.
    pub origin: Option<f64>,
}

impl SnapshotSchedule {
    /// Counted from the start of the integration.
    pub fn new(every: f64, per_decade: u32) -> Self {
        SnapshotSchedule {
            every,
            per_decade,
            origin: None,
        }
    }

    /// Every `every` from the start, nothing log-spaced.
    pub fn uniform(every: f64) -> Self {
        Self::new(every, 0)
    }

    /// The schedule with its origin fixed: its own, or else `t0`.
    pub fn starting_at(self, t0: f64) -> Self {
        SnapshotSchedule {
            origin: Some(self.origin.unwrap_or(t0)),
            ..self
        }
    }

    fn origin(&self) -> f64 {
        self.origin.unwrap_or(0.0)
    }

    /// The first log-spaced time after the origin, the ratio between successive ones, and
    /// K, the index of the last of them (`None`: no logarithmic part).
    fn log_part(&self) -> Option<(f64, f64, u64)> {
        if self.per_decade == 0 {
            return None;
        }
        let first = FIRST.min(self.every);
        let m = f64::from(self.per_decade);
        let at = |k: u64| first * 10f64.powf(k as f64 / m);
        // K: the first k whose gap to the next would reach the cadence
        let ratio = 10f64.powf(1.0 / m);
        let guess = (m * (self.every / (first * (ratio - 1.0))).log10()).ceil();
        let mut k = guess.max(0.0) as u64;
        while k > 0 && at(k) - at(k - 1) >= self.every {
            k -= 1;
        }
        while at(k + 1) - at(k) < self.every {
            k += 1;
        }
        Some((first, m, k))
    }

    /// The n-th snapshot time after the origin (n = 0: the origin itself), relative to it.
    fn offset(&self, n: u64) -> f64 {
        match self.log_part() {
            _ if n == 0 => 0.0,
            Some((first, m, last)) if n <= last + 1 => first * 10f64.powf((n - 1) as f64 / m),
            Some((first, m, last)) => {
                first * 10f64.powf(last as f64 / m) + (n - last - 1) as f64 * self.every
            }
            None => n as f64 * self.every,
        }
    }

    /// The n-th snapshot time.
    pub fn time(&self, n: u64) -> f64 {
        self.origin() + self.offset(n)
    }

    /// The index of the last snapshot time at or before `t` (0 before the origin).
    fn index_until(&self, t: f64) -> u64 {
        let tau = t - self.origin();
        if tau.is_nan() || tau < 0.0 {
            return 0;
        }
        // a guess from the closed form, then corrected on the exact times
        let guess = match self.log_part() {
            Some((first, m, last)) if tau < self.offset(last + 1) => {
                if tau < first {
                    0.0
                } else {
                    1.0 + (m * (tau / first).log10()).floor()
                }
            }
            Some((_, _, last)) => {
                (last + 1) as f64 + ((tau - self.offset(last + 1)) / self.every).floor()
            }
            None => (tau / self.every).floor(),
        };
        let mut n = guess.clamp(0.0, u64::MAX as f64 / 2.0) as u64;
        while n > 0 && self.time(n) > t {
            n -= 1;
        }
        while self.time(n + 1) <= t {
            n += 1;
        }
        n
    }

    /// The first snapshot time after `t`.
    pub fn next_after(&self, t: f64) -> f64 {
        if t < self.origin() {
            return self.origin();
        }
        self.time(self.index_until(t) + 1)
    }

    /// The last snapshot time at or before `t`.
    pub fn last_until(&self, t: f64) -> f64 {
        self.time(self.index_until(t))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The times up to `t_max`, walked with `next_after`.
    fn times(s: &SnapshotSchedule, t_max: f64) -> Vec<f64> {
        let mut t = vec![s.time(0)];
        while *t.last().unwrap() < t_max {
            t.push(s.next_after(*t.last().unwrap()));
        }
        t
    }

    #[test]
    fn log_spaced_through_the_start_up_then_uniform() {
        let s = SnapshotSchedule::new(10.0, 10).starting_at(0.0);
        let t = times(&s, 200.0);
        assert_eq!(t[0], 0.0);
        assert_eq!(t[1], FIRST);
        // ten per decade: the decades fall on snapshots
        for (k, decade) in [(11, 1.0), (21, 10.0)] {
            assert!((t[k] - decade).abs() < 1e-12, "{} vs {decade}", t[k]);
        }
        // 19 snapshots in (0.1, 8.8), the Fig. 9 start-up
        assert_eq!(t.iter().filter(|&&x| x > 0.1 && x < 8.8).count(), 19);
        // from the first log-spaced time on, the gaps never shrink; none exceeds the cadence
        let gaps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(
            gaps[1..].windows(2).all(|g| g[1] >= g[0] * (1.0 - 1e-12)),
            "{gaps:?}"
        );
        assert!(gaps.iter().all(|&g| g <= 10.0 * (1.0 + 1e-12)), "{gaps:?}");
        // the last log-spaced time is 0.1 x 10^2.6 = 39.8 (its next gap, 10.3, would
        // exceed 10); then every 10 from it
        let last = 0.1 * 10f64.powf(2.6);
        let k = t.iter().position(|&x| (x - last).abs() < 1e-9).unwrap();
        assert!((t[k] - t[k - 1]) < 10.0);
        for j in 1..5 {
            assert!(
                (t[k + j] - (last + 10.0 * j as f64)).abs() < 1e-9,
                "{}",
                t[k + j]
            );
        }
    }

    #[test]
    fn off_is_the_uniform_cadence_and_a_fine_cadence_starts_the_log_part_at_it() {
        let s = SnapshotSchedule::new(10.0, 0).starting_at(5.0);
        assert_eq!(times(&s, 40.0), [5.0, 15.0, 25.0, 35.0, 45.0]);
        assert_eq!(s, SnapshotSchedule::uniform(10.0).starting_at(5.0));
        // every = 0.01: log-spaced from 0.01 while denser than the cadence, then uniform
        let fine = SnapshotSchedule::new(0.01, 10).starting_at(0.0);
        let t = times(&fine, 0.2);
        assert_eq!(t[1], 0.01);
        let gaps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
        assert!(gaps.iter().all(|&g| g <= 0.01 * (1.0 + 1e-9)), "{gaps:?}");
        assert!((gaps.last().unwrap() - 0.01).abs() < 1e-12);
    }

    #[test]
    fn next_after_and_last_until_agree_with_the_times_and_a_resume_continues_them() {
        let s = SnapshotSchedule::new(2.0, 8).starting_at(0.0);
        for n in 0..80 {
            let t = s.time(n);
            assert_eq!(s.next_after(t), s.time(n + 1), "n = {n}");
            assert_eq!(s.last_until(t), t, "n = {n}");
            let mid = 0.5 * (t + s.time(n + 1));
            assert_eq!(s.last_until(mid), t, "n = {n}");
            assert_eq!(s.next_after(mid), s.time(n + 1), "n = {n}");
        }
        assert_eq!(s.next_after(-1.0), 0.0);
        assert_eq!(s.last_until(-1.0), 0.0);
        // a resumed run keeps its origin: the schedule from the resume time is the same one
        let resumed = SnapshotSchedule::new(2.0, 8)
            .starting_at(0.0)
            .starting_at(37.3);
        assert_eq!(resumed, s);
        // a continuation from a file starts its own start-up at its own t0
        let c = SnapshotSchedule::new(2.0, 8).starting_at(4.8e4);
        assert_eq!(c.next_after(4.8e4), 4.8e4 + FIRST);
        // far out, the closed form still lands on the exact times
        let t = s.time(1_000_000);
        assert_eq!(s.last_until(t), t);
        assert_eq!(s.next_after(t), s.time(1_000_001));
    }
}
