//! Numbers and grids given on the command line, parsed once for every command: a value is a
//! finite number or a quantity with a unit (converted to SI), never NaN or infinite; a grid
//! `START:STOP:COUNT` has finite ends and a count whose result fits in memory.

use kirchhoff_netlist::Dimension;

use crate::CliError;

/// The most points a `START:STOP:COUNT` grid may have: a million frequencies or sweep values
/// already take hours to evaluate; more is a typo (`1e9` for `1e3`), refused before the
/// allocation rather than aborting on it.
pub const MAX_GRID_POINTS: usize = 1_000_000;

fn flag_error(flag: &str, message: impl Into<String>) -> CliError {
    CliError::Flag {
        flag: flag.into(),
        message: message.into(),
    }
}

/// A finite number, or a quantity (`5 mm`, `2 MPa`) in SI with its dimension (`None` for a
/// plain number).
fn number_with_dimension(flag: &str, text: &str) -> Result<(f64, Option<Dimension>), CliError> {
    let text = text.trim();
    let (value, dim) = match text.parse::<f64>() {
        Ok(v) => (v, None),
        Err(_) => kirchhoff_netlist::parse_quantity(text)
            .map(|(v, d)| (v, Some(d)))
            .map_err(|e| {
                flag_error(flag, format!("`{text}` is not a number or a quantity: {e}"))
            })?,
    };
    if !value.is_finite() {
        return Err(flag_error(
            flag,
            format!("`{text}` is not a finite number (NaN and infinity are not values)"),
        ));
    }
    Ok((value, dim))
}

/// A finite number or a quantity, in SI.
pub fn number(flag: &str, text: &str) -> Result<f64, CliError> {
    number_with_dimension(flag, text).map(|(v, _)| v)
}

/// A finite number (taken as SI) or a quantity of dimension `dim`, in SI; `what` names the
/// dimension for the message ("a time (s, ms)").
pub fn quantity(flag: &str, text: &str, dim: Dimension, what: &str) -> Result<f64, CliError> {
    match number_with_dimension(flag, text)? {
        (_, Some(d)) if d != dim => Err(flag_error(
            flag,
            format!("`{}` has dimension {d}, expected {what}", text.trim()),
        )),
        (v, _) => Ok(v),
    }
}

/// clap's parser of a flag that is a finite number (`--max-freq`, `--rtol`).
pub fn finite(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!(
            "`{text}` is not a finite number (NaN and infinity are not values)"
        )),
        Err(e) => Err(format!("`{text}`: {e}")),
    }
}

/// How the points of a grid are spaced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spacing {
    Linear,
    /// Equal ratios; both ends must be positive.
    Log,
}

/// `START:STOP:COUNT` as a grid of `COUNT` points from START to STOP inclusive; START and
/// STOP are numbers or quantities (in SI).
pub fn grid(flag: &str, text: &str, spacing: Spacing) -> Result<Vec<f64>, CliError> {
    let parts: Vec<&str> = text.split(':').collect();
    let [start, stop, count] = parts[..] else {
        return Err(flag_error(
            flag,
            format!("`{text}`: expected START:STOP:COUNT"),
        ));
    };
    let (a, b) = (number(flag, start)?, number(flag, stop)?);
    let count = grid_count(flag, count)?;
    if spacing == Spacing::Log && !(a > 0.0 && b > 0.0) {
        return Err(flag_error(
            flag,
            format!("`{text}`: logarithmic spacing needs positive START and STOP"),
        ));
    }
    Ok((0..count)
        .map(|i| {
            let u = i as f64 / (count - 1) as f64;
            match spacing {
                Spacing::Linear => a + u * (b - a),
                Spacing::Log => (a.ln() + u * (b.ln() - a.ln())).exp(),
            }
        })
        .collect())
}

/// The COUNT of a grid: a whole number from 2 to [`MAX_GRID_POINTS`].
fn grid_count(flag: &str, text: &str) -> Result<usize, CliError> {
    let text = text.trim();
    let count: f64 = text
        .parse::<usize>()
        .map(|n| n as f64)
        .or_else(|_| match text.parse::<f64>() {
            Ok(v) if v.fract() == 0.0 => Ok(v),
            _ => Err(()),
        })
        .map_err(|_| flag_error(flag, format!("COUNT `{text}` must be a whole number ≥ 2")))?;
    if count < 2.0 {
        return Err(flag_error(
            flag,
            format!("COUNT must be at least 2 (got {text})"),
        ));
    }
    if count > MAX_GRID_POINTS as f64 {
        return Err(flag_error(
            flag,
            format!(
                "COUNT {text} is too large: the grid alone would take {} of memory, and its \
                 results far more; at most {MAX_GRID_POINTS} points",
                bytes(count * 8.0)
            ),
        ));
    }
    Ok(count as usize)
}

/// A byte count as a person reads it (`7.5 GB`).
pub fn bytes(n: f64) -> String {
    match n {
        n if n >= 1e9 => format!("{:.1} GB", n / 1e9),
        n if n >= 1e6 => format!("{:.1} MB", n / 1e6),
        n if n >= 1e3 => format!("{:.1} kB", n / 1e3),
        n => format!("{n:.0} B"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn issue18_non_finite_numbers_are_refused_with_the_flag() {
        for text in ["NaN", "nan", "inf", "-inf", "1e400"] {
            let e = number("--t", text).unwrap_err().to_string();
            assert!(e.starts_with("--t:") && e.contains("finite"), "{text}: {e}");
        }
        assert!(finite("NaN").is_err() && finite("1e400").is_err());
        assert_eq!(finite("2.5"), Ok(2.5));
        assert_eq!(number("--t", "5 ms").unwrap(), 5e-3);
    }

    #[test]
    fn issue18_grids_with_non_finite_ends_or_huge_counts_are_refused_before_allocating() {
        assert!(grid("--freq", "1:NaN:4", Spacing::Log).is_err());
        assert!(grid("--param k", "NaN:2:3", Spacing::Linear).is_err());
        let e = grid("--freq", "1:1000:1e9", Spacing::Log)
            .unwrap_err()
            .to_string();
        assert!(e.contains("too large") && e.contains("8.0 GB"), "{e}");
        assert!(grid("--freq", "1:1000:1000000000", Spacing::Log).is_err());
        assert!(grid("--freq", "1:10:1", Spacing::Log).is_err());
        assert!(grid("--freq", "0:10:3", Spacing::Log).is_err());
    }

    #[test]
    fn grids_include_both_ends_and_space_evenly() {
        assert_eq!(
            grid("-", "0:1:3", Spacing::Linear).unwrap(),
            vec![0.0, 0.5, 1.0]
        );
        let g = grid("-", "1:100:3", Spacing::Log).unwrap();
        assert!((g[1] - 10.0).abs() < 1e-12 && g[0] == 1.0 && (g[2] - 100.0).abs() < 1e-12);
        // quantities are converted to SI
        assert_eq!(grid("-", "1 mm:3 mm:3", Spacing::Linear).unwrap()[2], 3e-3);
    }
}
