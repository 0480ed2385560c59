//! Numbers as text, for everything printed or tabled outside the figures (whose axis labels
//! have their own rules in the plot module): [`num`] for what people read (`vibrobed info`),
//! [`csv`] for the cells of the sweep's CSV table, [`energy`] for an energy budget.

use crate::discretization::balances::EnergyFractions;

/// Formats a number compactly, like C's `%g` with 6 significant digits.
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    if x == 0.0 {
        return "0".into();
    }
    let exp = x.abs().log10().floor();
    if (-4.0..6.0).contains(&exp) {
        let decimals = (5.0 - exp).max(0.0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{x:.5e}");
        match s.split_once('e') {
            Some((mantissa, exp)) if mantissa.contains('.') => {
                let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
                format!("{mantissa}e{exp}")
            }
            _ => s,
        }
    }
}

/// A CSV cell: 7 significant digits in exponent form (`2.067214e-2`), every row alike; an
/// empty cell for a value that is not there (NaN or infinite).
pub fn csv(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.6e}")
    } else {
        String::new()
    }
}

/// A steady energy budget in one line (`vibrobed info`, the summary of `vibrobed run`): the
/// base's input, where it goes in percent of it (losses positive, the heating and work
/// terms as the rates they add), dE/dt and the imbalance relative to the input.
pub fn energy(e: &EnergyFractions) -> String {
    format!(
        "input {}: wall {}, collisions {}, viscous heating {}, pressure work {}, advection {}, inertia floor {}; dE/dt {:.1e} and imbalance {:.1e} of the input",
        num(e.base_input),
        percent(e.wall_loss),
        percent(e.collisional_dissipation),
        percent(e.viscous_heating),
        percent(e.pressure_work),
        percent(e.advection),
        percent(e.inertia_floor),
        e.rate,
        e.imbalance
    )
}

/// A fraction in percent: three significant digits (one decimal at least 10%), in
/// exponent form below 0.1%.
pub fn percent(x: f64) -> String {
    let p = 100.0 * x;
    if p == 0.0 || !p.is_finite() {
        format!("{p}%")
    } else if p.abs() >= 0.1 {
        let decimals = (2.0 - p.abs().log10().floor()).clamp(1.0, 3.0) as usize;
        format!("{p:.decimals$}%")
    } else {
        format!("{p:.1e}%")
    }
}

/// File-name-safe form of a value.
pub fn slug(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_' | '+') {
                c
            } else {
                '_'
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn number_formatting() {
        assert_eq!(num(0.0), "0");
        assert_eq!(num(1.0), "1");
        assert_eq!(num(0.1 + 0.2), "0.3");
        assert_eq!(num(12.300000000000002), "12.3");
        assert_eq!(num(123456.0), "123456");
        assert_eq!(num(1234567.0), "1.23457e6");
        assert_eq!(num(1e-9), "1e-9");
        assert_eq!(num(-2.5e-7), "-2.5e-7");
        assert_eq!(num(-0.00012), "-0.00012");
        assert_eq!(num(f64::NAN), "NaN");
    }

    #[test]
    fn percents() {
        assert_eq!(percent(0.2955415), "29.6%");
        assert_eq!(percent(1.0), "100.0%");
        assert_eq!(percent(0.0013676), "0.137%");
        assert_eq!(percent(-0.0136), "-1.36%");
        assert_eq!(percent(-3.0e-7), "-3.0e-5%");
        assert_eq!(percent(0.0), "0%");
    }

    #[test]
    fn csv_cells() {
        assert_eq!(csv(0.0206721), "2.067210e-2");
        assert_eq!(csv(10.83591), "1.083591e1");
        assert_eq!(csv(f64::NAN), "");
        assert_eq!(csv(f64::INFINITY), "");
    }
}
