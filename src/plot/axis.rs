//! Axes: one coordinate type for linear and logarithmic axes, with our own ticks and tick
//! labels, and the number formatting of labels.

use std::ops::Range;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

/// A linear or logarithmic axis over `lo..hi` (`lo > 0` if logarithmic).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Axis {
    pub(super) lo: f64,
    pub(super) hi: f64,
    pub(super) log: bool,
}

impl Axis {
    pub(super) fn lin(lo: f64, hi: f64) -> Self {
        Axis { lo, hi, log: false }
    }

    /// Position of `v` along the axis, 0 at `lo`, 1 at `hi`.
    pub(super) fn frac(&self, v: f64) -> f64 {
        if self.log {
            (v.ln() - self.lo.ln()) / (self.hi.ln() - self.lo.ln())
        } else {
            (v - self.lo) / (self.hi - self.lo)
        }
    }

    /// The value at fraction `f` of the axis.
    pub(super) fn at(&self, f: f64) -> f64 {
        if self.log {
            (self.lo.ln() + f * (self.hi.ln() - self.lo.ln())).exp()
        } else {
            self.lo + f * (self.hi - self.lo)
        }
    }

    pub(super) fn contains(&self, v: f64) -> bool {
        v.is_finite() && v >= self.lo && v <= self.hi && (!self.log || v > 0.0)
    }

    /// An axis that covers the finite values (positive ones if `log`) with a small margin,
    /// including 0 if `zero` (linear only). `None` if there is no such value.
    pub(super) fn fit(
        values: impl IntoIterator<Item = f64>,
        log: bool,
        zero: bool,
    ) -> Option<Self> {
        let (mut min, mut max) = extent(values, log)?;
        if log {
            let (a, b) = (min.log10(), max.log10());
            let pad = if b - a < 1e-9 { 0.15 } else { 0.04 * (b - a) };
            return Some(Axis {
                lo: 10f64.powf(a - pad),
                hi: 10f64.powf(b + pad),
                log: true,
            });
        }
        if zero {
            min = min.min(0.0);
            max = max.max(0.0);
        }
        let span = max - min;
        if span <= 1e-12 * max.abs().max(min.abs()) || span == 0.0 {
            let half = if max == 0.0 { 1.0 } else { 0.1 * max.abs() };
            return Some(Axis::lin(min - half, max + half));
        }
        let pad = 0.04 * span;
        let lo = if zero && min == 0.0 { 0.0 } else { min - pad };
        let hi = if zero && max == 0.0 { 0.0 } else { max + pad };
        Some(Axis::lin(lo, hi))
    }
}

/// What a logarithmic axis chosen by [`Axis::fit_span`] does with values <= 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum NonPositive {
    /// They are left out (gaps in the lines).
    Skip,
    /// Any finite one keeps the axis linear.
    Linear,
}

impl Axis {
    /// The lin/log choice on the data's span: a logarithmic axis if the positive finite
    /// values span more than a factor `ratio` (10: a decade), subject to `non_positive`;
    /// otherwise a linear one. Fitted as by [`Axis::fit`] without 0; `None` if there is
    /// nothing to fit.
    pub(super) fn fit_span(
        values: impl IntoIterator<Item = f64>,
        ratio: f64,
        non_positive: NonPositive,
    ) -> Option<Self> {
        let values: Vec<f64> = values.into_iter().collect();
        let allowed =
            non_positive == NonPositive::Skip || values.iter().all(|v| !v.is_finite() || *v > 0.0);
        let log = allowed && positive_ratio(values.iter().copied()) > ratio;
        Axis::fit(values, log, false)
    }
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let f = self.frac(*value);
        (f64::from(limit.0) + f64::from(limit.1 - limit.0) * f).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        let major = hint.bold_points().max(2);
        let light = hint.weight().allow_light_points();
        if self.log {
            log_ticks(self.lo, self.hi, major, light)
        } else {
            linear_ticks(self.lo, self.hi, major, light)
        }
    }

    fn range(&self) -> Range<f64> {
        self.lo..self.hi
    }
}

/// The smallest and the largest of the finite values (of the positive ones if `log`);
/// `None` if there are none.
pub(super) fn extent(values: impl IntoIterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    (lo <= hi).then_some((lo, hi))
}

/// The largest over the smallest of the positive finite values (1 if there are none).
pub(super) fn positive_ratio(values: impl IntoIterator<Item = f64>) -> f64 {
    extent(values, true).map_or(1.0, |(lo, hi)| hi / lo)
}

/// A 1-2-5 step giving at most about `n` intervals over `span`.
fn nice_step(span: f64, n: usize) -> f64 {
    let raw = span / n as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let r = raw / mag;
    let m = if r <= 1.0 {
        1.0
    } else if r <= 2.0 {
        2.0
    } else if r <= 5.0 {
        5.0
    } else {
        10.0
    };
    m * mag
}

fn multiples(lo: f64, hi: f64, step: f64) -> Vec<f64> {
    let eps = 1e-9 * step;
    let k0 = ((lo - eps) / step).ceil() as i64;
    let k1 = ((hi + eps) / step).floor() as i64;
    (k0..=k1).map(|k| k as f64 * step).collect()
}

/// Ticks of a linear axis: 1-2-5 steps, at most about `major` of them; with `light`, the
/// minor ticks too (a fifth or a quarter of a step).
fn linear_ticks(lo: f64, hi: f64, major: usize, light: bool) -> Vec<f64> {
    if lo.is_nan() || hi.is_nan() || hi <= lo {
        return vec![];
    }
    let step = nice_step(hi - lo, major);
    if !light {
        return multiples(lo, hi, step);
    }
    let mantissa = step / 10f64.powf(step.log10().floor());
    let sub = if (mantissa - 2.0).abs() < 1e-6 {
        4.0
    } else {
        5.0
    };
    multiples(lo, hi, step / sub)
}

/// Ticks of a logarithmic axis: decades if at least two fall in the range, otherwise
/// 1-2-5 or 1..9 multiples of decades, otherwise linear ticks.
fn log_ticks(lo: f64, hi: f64, major: usize, light: bool) -> Vec<f64> {
    if lo.is_nan() || hi.is_nan() || hi <= lo || lo <= 0.0 {
        return vec![];
    }
    let inside = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
    let with_mantissas = |ms: &[f64]| -> Vec<f64> {
        (d0..=d1)
            .flat_map(|d| ms.iter().map(move |m| m * 10f64.powi(d)))
            .filter(|v| inside(*v))
            .collect()
    };
    let decades = with_mantissas(&[1.0]);
    let all: Vec<f64> = with_mantissas(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0]);
    let one_two_five = with_mantissas(&[1.0, 2.0, 5.0]);
    if decades.len() >= 3 || (decades.len() == 2 && one_two_five.len() > major) {
        if light {
            return if decades.len() <= 8 { all } else { decades };
        }
        let stride = decades.len().div_ceil(major);
        return decades.into_iter().step_by(stride).collect();
    }
    if one_two_five.len() >= 3 && one_two_five.len() <= major + 1 {
        return if light { all } else { one_two_five };
    }
    if all.len() >= 3 {
        return all;
    }
    linear_ticks(lo, hi, major, light)
}

/// How [`fmt_num`] writes a number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Num {
    /// A tick label: up to 6 significant digits without trailing zeros ("0.6", "25", "1e-4"),
    /// so that neighbouring ticks stay apart and float noise does not show.
    Tick,
    /// A measured value in a label: 3 significant digits, trailing zeros kept ("0.0199",
    /// "3.40", "1.23e-4"), which is the precision of what is shown.
    Value,
}

/// The one number formatter of the plots: fixed notation for magnitudes in [1e-3, 1e5),
/// exponent notation (3 significant digits) outside, as `style` says.
pub(super) fn fmt_num(v: f64, style: Num) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let (digits, trim) = match style {
        Num::Tick => (6, true),
        Num::Value => (3, false),
    };
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let s = format!("{v:.2e}");
        return match s.split_once('e') {
            Some((m, e)) if trim => format!("{}e{e}", trim_zeros(m)),
            _ => s,
        };
    }
    let decimals = (digits - 1 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if trim { trim_zeros(&s) } else { s }
}

/// `s` without the trailing zeros of its fraction (and without the point if nothing is left).
fn trim_zeros(s: &str) -> String {
    if s.contains('.') {
        let t = s.trim_end_matches('0').trim_end_matches('.');
        if t == "-0" { "0".into() } else { t.into() }
    } else {
        s.into()
    }
}

/// [`fmt_num`] as plotters' tick label formatter.
#[allow(clippy::ptr_arg)]
pub(super) fn tick_label(v: &f64) -> String {
    fmt_num(*v, Num::Tick)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_and_labels() {
        assert_eq!(
            linear_ticks(0.0, 1.0, 5, false),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
        assert_eq!(linear_ticks(0.0, 25.0, 8, false).len(), 6);
        let d = log_ticks(1e-4, 0.5, 8, false);
        assert_eq!(d.len(), 4);
        assert!((d[0] - 1e-4).abs() < 1e-12 && (d[3] - 0.1).abs() < 1e-12);
        // Less than a decade still gets ticks.
        assert!(log_ticks(2.1, 2.9, 8, false).len() >= 2);
        assert!(log_ticks(0.9, 8.0, 8, false).len() >= 3);
        assert_eq!(fmt_num(0.6000000000000001, Num::Tick), "0.6");
        assert_eq!(fmt_num(25.0, Num::Tick), "25");
        assert_eq!(fmt_num(1e-4, Num::Tick), "1e-4");
        assert_eq!(fmt_num(2e5, Num::Tick), "2e5");
        assert_eq!(fmt_num(0.001, Num::Tick), "0.001");
        // A mantissa that rounds up to 10 moves to the next power of ten.
        assert_eq!(fmt_num(9.9999e-5, Num::Tick), "1e-4");
        assert_eq!(fmt_num(3.4, Num::Value), "3.40");
        assert_eq!(fmt_num(1.234e-4, Num::Value), "1.23e-4");
        assert_eq!(fmt_num(0.019908, Num::Value), "0.0199");
        assert_eq!(fmt_num(412.3, Num::Value), "412");
        assert_eq!(positive_ratio([0.0, 2.0, f64::NAN, 50.0, -3.0]), 25.0);
        assert_eq!(positive_ratio([f64::NAN, 0.0]), 1.0);
    }
}
