//! How far two output files are apart: every dataset and attribute of one against the
//! other, as the largest relative difference (`vibrobed diff A.h5 B.h5`). Did a change of
//! the code or of a case move the answer, and by how much?

use std::path::Path;

use hdf5::types::{TypeDescriptor, VarLenAscii, VarLenUnicode};
use hdf5::{Container, Group, LocationType};

use super::h5::open_existing;
use super::{Context, OutputError};

/// One dataset or attribute compared.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// e.g. `/steady/eta` or `/steady@omega`.
    pub path: String,
    /// max |a - b| / max(|a|, |b|) over the values (0 for equal text; infinite where the
    /// two cannot be compared: text differs, shapes differ, one side is missing, NaN
    /// against a number).
    pub relative: f64,
    /// Why it is infinite, or empty.
    pub note: String,
}

/// Names (of datasets or attributes) that differ between any two runs: wall time.
pub const ALWAYS_IGNORED: &[&str] = &["wall_seconds"];

/// Compare every dataset and attribute of `a` and `b`, except those named in `ignore` or
/// [`ALWAYS_IGNORED`]. Types other than numbers and text (references) are not compared.
pub fn diff(a: &Path, b: &Path, ignore: &[String]) -> Result<Vec<Entry>, OutputError> {
    let (fa, fb) = (open_existing(a)?, open_existing(b)?);
    let skip = |name: &str| ALWAYS_IGNORED.contains(&name) || ignore.iter().any(|i| i == name);
    let mut out = Vec::new();
    walk(&fa, &fb, "", a, &skip, &mut out)?;
    Ok(out)
}

/// The largest relative difference of `entries` (0 when there are none).
pub fn largest(entries: &[Entry]) -> f64 {
    entries.iter().map(|e| e.relative).fold(0.0, f64::max)
}

fn missing(path: String, side: &str) -> Entry {
    Entry {
        path,
        relative: f64::INFINITY,
        note: format!("only in {side}"),
    }
}

fn walk(
    a: &Group,
    b: &Group,
    prefix: &str,
    file: &Path,
    skip: &dyn Fn(&str) -> bool,
    out: &mut Vec<Entry>,
) -> Result<(), OutputError> {
    compare_attrs(a, b, prefix, file, skip, out)?;
    let names = |g: &Group| {
        g.member_names()
            .ctx(file, || format!("members of {prefix}/"))
    };
    let (na, nb) = (names(a)?, names(b)?);
    for n in na.iter().filter(|n| !nb.contains(n) && !skip(n)) {
        out.push(missing(format!("{prefix}/{n}"), "the first file"));
    }
    for n in nb.iter().filter(|n| !na.contains(n) && !skip(n)) {
        out.push(missing(format!("{prefix}/{n}"), "the second file"));
    }
    for n in na.iter().filter(|n| nb.contains(n) && !skip(n)) {
        let path = format!("{prefix}/{n}");
        let kind = |g: &Group| {
            g.loc_type_by_name(n)
                .ctx(file, || format!("type of {path}"))
        };
        match (kind(a)?, kind(b)?) {
            (LocationType::Group, LocationType::Group) => {
                let ga = a.group(n).ctx(file, || format!("open {path}"))?;
                let gb = b.group(n).ctx(file, || format!("open {path}"))?;
                walk(&ga, &gb, &path, file, skip, out)?;
            }
            (LocationType::Dataset, LocationType::Dataset) => {
                let da = a.dataset(n).ctx(file, || format!("open {path}"))?;
                let db = b.dataset(n).ctx(file, || format!("open {path}"))?;
                compare_attrs(&da, &db, &path, file, skip, out)?;
                if let Some(e) = compare(&da, &db, path) {
                    out.push(e);
                }
            }
            _ => out.push(Entry {
                path,
                relative: f64::INFINITY,
                note: "a group in one file, a dataset in the other".into(),
            }),
        }
    }
    Ok(())
}

fn compare_attrs(
    a: &hdf5::Location,
    b: &hdf5::Location,
    prefix: &str,
    file: &Path,
    skip: &dyn Fn(&str) -> bool,
    out: &mut Vec<Entry>,
) -> Result<(), OutputError> {
    let names = |l: &hdf5::Location| {
        l.attr_names()
            .ctx(file, || format!("attributes of {prefix}"))
    };
    let (na, nb) = (names(a)?, names(b)?);
    for n in na.iter().filter(|n| !nb.contains(n) && !skip(n)) {
        out.push(missing(format!("{prefix}@{n}"), "the first file"));
    }
    for n in nb.iter().filter(|n| !na.contains(n) && !skip(n)) {
        out.push(missing(format!("{prefix}@{n}"), "the second file"));
    }
    for n in na.iter().filter(|n| nb.contains(n) && !skip(n)) {
        let path = format!("{prefix}@{n}");
        let (xa, xb) = (
            a.attr(n).ctx(file, || format!("open {path}"))?,
            b.attr(n).ctx(file, || format!("open {path}"))?,
        );
        if let Some(e) = compare(&xa, &xb, path) {
            out.push(e);
        }
    }
    Ok(())
}

/// The values of a dataset or attribute: numbers, text, or something not compared.
enum Values {
    Numbers(Vec<usize>, Vec<f64>),
    Text(String),
    Other,
}

fn values(c: &Container) -> Values {
    let Ok(descriptor) = c.dtype().and_then(|t| t.to_descriptor()) else {
        return Values::Other;
    };
    match descriptor {
        TypeDescriptor::Integer(_)
        | TypeDescriptor::Unsigned(_)
        | TypeDescriptor::Float(_)
        | TypeDescriptor::Boolean => match c.read_raw::<f64>() {
            Ok(v) => Values::Numbers(c.shape(), v),
            Err(_) => Values::Other,
        },
        TypeDescriptor::VarLenUnicode => c
            .read_scalar::<VarLenUnicode>()
            .map(|s| Values::Text(s.to_string()))
            .unwrap_or(Values::Other),
        TypeDescriptor::VarLenAscii => c
            .read_scalar::<VarLenAscii>()
            .map(|s| Values::Text(s.to_string()))
            .unwrap_or(Values::Other),
        _ => Values::Other,
    }
}

fn compare(a: &Container, b: &Container, path: String) -> Option<Entry> {
    let entry = |relative: f64, note: &str| {
        Some(Entry {
            path: path.clone(),
            relative,
            note: note.to_string(),
        })
    };
    match (values(a), values(b)) {
        (Values::Numbers(sa, va), Values::Numbers(sb, vb)) => {
            if sa != sb {
                return entry(f64::INFINITY, &format!("shape {sa:?} against {sb:?}"));
            }
            entry(relative_difference(&va, &vb), "")
        }
        (Values::Text(ta), Values::Text(tb)) => {
            if ta == tb {
                entry(0.0, "")
            } else {
                entry(f64::INFINITY, "text differs")
            }
        }
        (Values::Other, Values::Other) => None,
        _ => entry(f64::INFINITY, "types differ"),
    }
}

/// max |a - b| / max(|a|, |b|) over all values: relative to the array's scale, so that a
/// field's zeros do not make a round-off difference look large; NaN against a number is
/// infinite, NaN against NaN equal.
pub fn relative_difference(a: &[f64], b: &[f64]) -> f64 {
    let scale = a
        .iter()
        .chain(b)
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        if x.is_nan() != y.is_nan() || (x.is_infinite() || y.is_infinite()) && x != y {
            return f64::INFINITY;
        }
        if x.is_finite() && y.is_finite() && x != y {
            worst = worst.max((x - y).abs() / scale);
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_difference_is_scaled_and_strict_about_nan() {
        assert_eq!(relative_difference(&[1.0, 0.0], &[1.0, 0.0]), 0.0);
        assert!((relative_difference(&[2.0, 0.0], &[2.0, 1e-6]) - 5e-7).abs() < 1e-20);
        assert_eq!(relative_difference(&[f64::NAN], &[f64::NAN]), 0.0);
        assert_eq!(relative_difference(&[f64::NAN], &[1.0]), f64::INFINITY);
        assert_eq!(relative_difference(&[f64::INFINITY], &[1.0]), f64::INFINITY);
    }
}
