//! Solver options.

use std::fmt;
use std::str::FromStr;

/// Largest system solved with dense LU under [`LinearAlgebra::Auto`]. The prototype measured the
/// dense (nalgebra) / sparse (faer) crossover at about 40 states (ESDIRK34: 0.034 s vs 0.035 s at
/// n = 44; sparse twice as fast at n = 104).
pub const DENSE_MAX_STATES: usize = 40;

/// Largest system solved with dense LU under [`LinearAlgebra::Auto`] when its Newton matrix is
/// filled to at least [`DENSE_MIN_FILL`]: sparse LU then fills in anyway and pays for its
/// indirection (the 153-state chevillot brake, whose modal damping couples all 76 velocities:
/// dense 3.5 s against sparse 4.9 s over 0.15 s of its transient).
pub const DENSE_MAX_STATES_FILLED: usize = 400;

/// Fraction of nonzero entries of the Newton matrix above which [`DENSE_MAX_STATES_FILLED`]
/// applies.
pub const DENSE_MIN_FILL: f64 = 0.125;

/// Integration method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// ESDIRK34 (L-stable, order 4 with an embedded order-3 error estimate). The default: its
    /// step count does not grow with the lightly damped high-frequency modes of hydraulic lines.
    #[default]
    Esdirk34,
    /// TR-BDF2 (L-stable, order 2); good for loose tolerances.
    TrBdf2,
    /// Variable-order BDF (orders 1-5). Orders 3-5 are not A-stable; prefer it only for
    /// well-damped models.
    Bdf,
    /// Tsitouras 5(4), explicit: no Jacobian, no LU, no Newton. Only for ODEs (no algebraic
    /// states) whose fastest eigenvalue the step resolves anyway (|h·λ| below about 3.5).
    Tsit45,
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Method::Esdirk34 => "esdirk34",
            Method::TrBdf2 => "trbdf2",
            Method::Bdf => "bdf",
            Method::Tsit45 => "tsit45",
        })
    }
}

/// An unrecognised method or linear-algebra name.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {kind} `{input}`; expected one of {expected}")]
pub struct ParseOptionError {
    pub kind: &'static str,
    pub input: String,
    pub expected: &'static str,
}

impl FromStr for Method {
    type Err = ParseOptionError;

    /// `"esdirk34"`, `"trbdf2"` (also `"tr-bdf2"`, `"tr_bdf2"`) or `"bdf"`, case-insensitive.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "esdirk34" => Ok(Method::Esdirk34),
            "trbdf2" | "tr-bdf2" | "tr_bdf2" => Ok(Method::TrBdf2),
            "bdf" => Ok(Method::Bdf),
            "tsit45" => Ok(Method::Tsit45),
            _ => Err(ParseOptionError {
                kind: "method",
                input: s.to_string(),
                expected: "esdirk34, trbdf2, bdf, tsit45",
            }),
        }
    }
}

/// Linear algebra used for the Newton matrix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinearAlgebra {
    /// Dense for `size <= DENSE_MAX_STATES`, or up to `DENSE_MAX_STATES_FILLED` states when at
    /// least `DENSE_MIN_FILL` of the Newton matrix is nonzero; sparse otherwise.
    #[default]
    Auto,
    /// Dense nalgebra matrices with partial-pivoting LU.
    Dense,
    /// faer sparse matrices with sparse LU, using the system's Jacobian pattern.
    Sparse,
}

impl LinearAlgebra {
    /// Whether a system of `n` states whose Newton matrix has `nonzeros` structural entries is
    /// solved with dense linear algebra.
    pub fn is_dense_for(self, n: usize, nonzeros: usize) -> bool {
        match self {
            LinearAlgebra::Auto => {
                n <= DENSE_MAX_STATES
                    || (n <= DENSE_MAX_STATES_FILLED
                        && nonzeros as f64 >= DENSE_MIN_FILL * (n * n) as f64)
            }
            LinearAlgebra::Dense => true,
            LinearAlgebra::Sparse => false,
        }
    }
}

impl fmt::Display for LinearAlgebra {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            LinearAlgebra::Auto => "auto",
            LinearAlgebra::Dense => "dense",
            LinearAlgebra::Sparse => "sparse",
        })
    }
}

impl FromStr for LinearAlgebra {
    type Err = ParseOptionError;

    /// `"auto"`, `"dense"` or `"sparse"`, case-insensitive.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s.trim().to_ascii_lowercase().as_str() {
            "auto" => Ok(LinearAlgebra::Auto),
            "dense" => Ok(LinearAlgebra::Dense),
            "sparse" => Ok(LinearAlgebra::Sparse),
            _ => Err(ParseOptionError {
                kind: "linear algebra",
                input: s.to_string(),
                expected: "auto, dense, sparse",
            }),
        }
    }
}

/// Options of [`simulate`](crate::simulate).
#[derive(Debug, Clone, PartialEq)]
pub struct SolverOptions {
    pub method: Method,
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance in units of each state's nominal magnitude:
    /// `atol_i = atol * nominal_i`.
    pub atol: f64,
    pub t_start: f64,
    pub t_end: f64,
    /// Output rows at `t_start + k * output_interval`, and exactly at `t_end`. Zero means one
    /// row per accepted internal step instead.
    pub output_interval: f64,
    /// Limit on accepted steps over the whole run, summed over restarts.
    pub max_steps: usize,
    pub linear_algebra: LinearAlgebra,
    /// Initial step size; `None` lets the solver estimate it. Used for the first segment only;
    /// after an event the step size is estimated afresh.
    pub h0: Option<f64>,
    /// Add rows at event instants: the left limit, then the right limit (as Modelica results do).
    pub record_events: bool,
}

impl Default for SolverOptions {
    fn default() -> Self {
        Self {
            method: Method::Esdirk34,
            rtol: 1e-6,
            atol: 1e-6,
            t_start: 0.0,
            t_end: 1.0,
            output_interval: 1e-2,
            max_steps: 1_000_000,
            linear_algebra: LinearAlgebra::Auto,
            h0: None,
            record_events: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn auto_takes_dense_for_small_or_well_filled_newton_matrices() {
        let auto = LinearAlgebra::Auto;
        // small: dense whatever the pattern
        assert!(auto.is_dense_for(40, 40));
        // a tridiagonal 100-state chain: sparse
        assert!(!auto.is_dense_for(100, 298));
        // 153 states, half full (modal damping): dense
        assert!(auto.is_dense_for(153, 153 * 153 / 2));
        // just under 1/8 full: sparse
        assert!(!auto.is_dense_for(200, 200 * 200 / 8 - 1));
        // above the filled limit: sparse even when full
        assert!(!auto.is_dense_for(401, 401 * 401));
        assert!(LinearAlgebra::Dense.is_dense_for(10_000, 1));
        assert!(!LinearAlgebra::Sparse.is_dense_for(2, 4));
    }
}
