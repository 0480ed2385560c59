//! Numbers as text, for everything printed or tabled outside the figures (whose axis labels
//! have their own rules in the plot module): [`num`] for what people read (`vibrobed info`),
//! [`csv`] for the cells of the sweep's CSV table.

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
    fn csv_cells() {
        assert_eq!(csv(0.0206721), "2.067210e-2");
        assert_eq!(csv(10.83591), "1.083591e1");
        assert_eq!(csv(f64::NAN), "");
        assert_eq!(csv(f64::INFINITY), "");
    }
}
