//! Time-weighted statistics of a simulated signal over a time window: the one
//! implementation behind `kirchhoff metrics` and the model tests.
//!
//! A result's rows are not uniform in time: the solver adds event instants to
//! the output grid, and an event gives two rows at one time, its left and its
//! right limit. Event rows cluster at certain phases of a cycle (a contact
//! closing, a stick–slip transition), so the plain average of the rows is
//! biased towards those phases. Here a signal is the piecewise-linear function
//! through its rows, and its statistics are integrals over time.
//!
//! With the window `[a, b]`, `T = b − a`, the rows `t_0 = a < t_1 ≤ … < t_n = b`
//! (the ends added by interpolation, `a` at its right limit and `b` at its left
//! limit) and `h_k = t_{k+1} − t_k`, the trapezoid rule gives
//!
//! - `mean = Σ ½(x_k + x_{k+1}) h_k / T`,
//! - `rms² = Σ ½(x_k² + x_{k+1}²) h_k / T`,
//! - `std² = Σ ½((x_k − mean)² + (x_{k+1} − mean)²) h_k / T`,
//!
//! and `min`, `max` are those of the rows in the window (the extremes of the
//! piecewise-linear function). A pair of rows at one event time spans no time:
//! it adds nothing to the integrals, the interval before it uses the left limit
//! and the interval after it the right limit.

/// Statistics of a signal over `[start, end]`, weighted by time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowStats {
    pub start: f64,
    pub end: f64,
    pub mean: f64,
    pub min: f64,
    pub max: f64,
    /// max − min
    pub p2p: f64,
    /// √(∫x² dt / T)
    pub rms: f64,
    /// √(∫(x − mean)² dt / T): the RMS of the fluctuation.
    pub std: f64,
    /// The rows strictly inside the window (the two interpolated ends not counted).
    pub rows: usize,
}

/// Why statistics over a window cannot be formed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatsError {
    #[error("the signal has {times} time stamps but {values} values")]
    LengthMismatch { times: usize, values: usize },
    #[error("the signal has no rows")]
    NoRows,
    #[error("the time stamps decrease at row {row} ({before:e} s, then {after:e} s)")]
    TimeDecreases { row: usize, before: f64, after: f64 },
    #[error("window {start:e} s to {end:e} s: expected a finite start before the end")]
    EmptyWindow { start: f64, end: f64 },
    #[error(
        "window {start:e} s to {end:e} s lies outside the data ({t_first:e} s to {t_last:e} s)"
    )]
    OutsideData {
        start: f64,
        end: f64,
        t_first: f64,
        t_last: f64,
    },
}

/// The piecewise-linear signal at `t` from the right (the later row where a
/// time repeats); the end values outside the data.
pub fn right_limit(time: &[f64], x: &[f64], t: f64) -> f64 {
    let i = time.partition_point(|&v| v <= t);
    if i == 0 {
        return x[0];
    }
    if i == time.len() {
        return x[x.len() - 1];
    }
    // time[i] > t >= time[i-1], so the interval has a positive length
    let w = (t - time[i - 1]) / (time[i] - time[i - 1]);
    x[i - 1] + w * (x[i] - x[i - 1])
}

/// The piecewise-linear signal at `t` from the left (the earlier row where a
/// time repeats); the end values outside the data.
pub fn left_limit(time: &[f64], x: &[f64], t: f64) -> f64 {
    let j = time.partition_point(|&v| v < t);
    if j == time.len() {
        return x[x.len() - 1];
    }
    if j == 0 || time[j] == t {
        return x[j];
    }
    // time[j] > t > time[j-1]
    let w = (t - time[j - 1]) / (time[j] - time[j - 1]);
    x[j - 1] + w * (x[j] - x[j - 1])
}

fn check(time: &[f64], x: &[f64], start: f64, end: f64) -> Result<(), StatsError> {
    if time.len() != x.len() {
        return Err(StatsError::LengthMismatch {
            times: time.len(),
            values: x.len(),
        });
    }
    if time.is_empty() {
        return Err(StatsError::NoRows);
    }
    if let Some(k) = time.windows(2).position(|w| w[1] < w[0]) {
        return Err(StatsError::TimeDecreases {
            row: k + 1,
            before: time[k],
            after: time[k + 1],
        });
    }
    if !(start.is_finite() && end.is_finite() && start < end) {
        return Err(StatsError::EmptyWindow { start, end });
    }
    let (t_first, t_last) = (time[0], time[time.len() - 1]);
    if start < t_first || end > t_last {
        return Err(StatsError::OutsideData {
            start,
            end,
            t_first,
            t_last,
        });
    }
    Ok(())
}

/// Time-weighted statistics of the signal `(time, x)` over `[start, end]`
/// (see the module documentation for the formulas).
pub fn window_stats(
    time: &[f64],
    x: &[f64],
    start: f64,
    end: f64,
) -> Result<WindowStats, StatsError> {
    check(time, x, start, end)?;
    let i0 = time.partition_point(|&v| v <= start);
    let i1 = time.partition_point(|&v| v < end);
    let inside = i0..i1.max(i0);
    // the window's samples without a copy: the two ends, then the rows inside
    let samples = || {
        std::iter::once((start, right_limit(time, x, start)))
            .chain(inside.clone().map(|k| (time[k], x[k])))
            .chain(std::iter::once((end, left_limit(time, x, end))))
    };
    let span = end - start;
    let trap = |f: &dyn Fn(f64) -> f64| -> f64 {
        let mut it = samples();
        let (mut tp, mut xp) = it.next().expect("the window has its start");
        let mut sum = 0.0;
        for (t, v) in it {
            sum += 0.5 * (f(xp) + f(v)) * (t - tp);
            (tp, xp) = (t, v);
        }
        sum / span
    };
    let mean = trap(&|v| v);
    let rms = trap(&|v| v * v).sqrt();
    let std = trap(&|v| (v - mean) * (v - mean)).sqrt();
    let (min, max) = samples().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (_, v)| {
        (a.min(v), b.max(v))
    });
    Ok(WindowStats {
        start,
        end,
        mean,
        min,
        max,
        p2p: max - min,
        rms,
        std,
        rows: inside.len(),
    })
}

/// The statistics of one revolution of a rotating part (see [`per_revolution`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Revolution {
    /// 0 for the first whole revolution from the start angle.
    pub index: usize,
    pub t_start: f64,
    pub t_end: f64,
    /// The mean rotation frequency over the revolution, 1/(t_end − t_start) [Hz]: the
    /// abscissa of an order-tracking view (first order = this frequency).
    pub freq_hz: f64,
    pub stats: WindowStats,
}

/// The times at which `angle` (rad, either sense of rotation) has turned by whole
/// revolutions from its value at `start`, up to `end`: linear interpolation between rows,
/// the first row at or beyond each multiple of 2π where it is reached at a row.
pub fn revolution_times(
    time: &[f64],
    angle: &[f64],
    start: f64,
    end: f64,
) -> Result<Vec<f64>, StatsError> {
    check(time, angle, start, end)?;
    let a0 = right_limit(time, angle, start);
    let mut marks = vec![start];
    let mut next = 2.0 * std::f64::consts::PI;
    let i0 = time.partition_point(|&v| v <= start);
    let (mut tp, mut up) = (start, 0.0);
    for k in i0..time.len() {
        let (t, u) = if time[k] > end {
            (end, (left_limit(time, angle, end) - a0).abs())
        } else {
            (time[k], (angle[k] - a0).abs())
        };
        while u >= next && u > up {
            marks.push(tp + (next - up) / (u - up) * (t - tp));
            next += 2.0 * std::f64::consts::PI;
        }
        (tp, up) = (t, u);
        if time[k] >= end {
            break;
        }
    }
    Ok(marks)
}

/// Statistics of `x` over each whole revolution of `angle` inside `[start, end]`
/// (time-weighted, [`window_stats`]): brake-torque or pressure variation per disc
/// revolution against the rotation frequency over a stop.
pub fn per_revolution(
    time: &[f64],
    angle: &[f64],
    x: &[f64],
    start: f64,
    end: f64,
) -> Result<Vec<Revolution>, StatsError> {
    let marks = revolution_times(time, angle, start, end)?;
    marks
        .windows(2)
        .enumerate()
        .filter(|(_, w)| w[1] > w[0])
        .map(|(index, w)| {
            Ok(Revolution {
                index,
                t_start: w[0],
                t_end: w[1],
                freq_hz: 1.0 / (w[1] - w[0]),
                stats: window_stats(time, x, w[0], w[1])?,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// x = 1 + sin(2πt) over one period: mean 1, rms² = 1 + ½, std = 1/√2.
    /// Rows every 1 ms plus 400 extra rows crowded into the crest
    /// (0.2–0.3 s), as events crowd into one phase of a cycle.
    fn uneven_sine() -> (Vec<f64>, Vec<f64>) {
        let mut t: Vec<f64> = (0..=1000).map(|k| k as f64 * 1e-3).collect();
        t.extend((0..400).map(|k| 0.2 + 0.1 * (k as f64 + 0.5) / 400.0));
        t.sort_by(f64::total_cmp);
        let x = t.iter().map(|&t| 1.0 + (2.0 * PI * t).sin()).collect();
        (t, x)
    }

    #[test]
    fn issue19_the_time_weighted_mean_of_an_unevenly_sampled_sine_is_its_offset() {
        let (t, x) = uneven_sine();
        let s = window_stats(&t, &x, 0.0, 1.0).unwrap();
        // trapezoid error on 1 ms steps: ~h²/12·|x''| ≈ 3e-6
        assert!((s.mean - 1.0).abs() < 1e-5, "mean {}", s.mean);
        assert!((s.rms - 1.5f64.sqrt()).abs() < 1e-5, "rms {}", s.rms);
        assert!((s.std - 0.5f64.sqrt()).abs() < 1e-5, "std {}", s.std);
        assert!((s.p2p - 2.0).abs() < 1e-4, "p2p {}", s.p2p);
        // the row average is pulled towards the crest: ~1.28, not 1
        let rows = x.iter().sum::<f64>() / x.len() as f64;
        assert!(rows > 1.2, "the crowded crest biases a row average: {rows}");
    }

    #[test]
    fn an_event_pair_spans_no_time_and_the_window_ends_take_the_inner_limits() {
        // a unit step at t = 1 written as two rows: 0 on the left, 1 on the right
        let t = [0.0, 1.0, 1.0, 2.0];
        let x = [0.0, 0.0, 1.0, 1.0];
        let whole = window_stats(&t, &x, 0.0, 2.0).unwrap();
        assert_eq!(whole.mean, 0.5);
        assert_eq!(whole.rms, 0.5f64.sqrt());
        let before = window_stats(&t, &x, 0.0, 1.0).unwrap();
        assert_eq!(
            (before.mean, before.max),
            (0.0, 0.0),
            "the left limit at the end"
        );
        let after = window_stats(&t, &x, 1.0, 2.0).unwrap();
        assert_eq!(
            (after.mean, after.min),
            (1.0, 1.0),
            "the right limit at the start"
        );
        let part = window_stats(&t, &x, 0.5, 1.5).unwrap();
        assert_eq!((part.mean, part.p2p, part.rows), (0.5, 1.0, 2));
    }

    #[test]
    fn windows_outside_the_data_or_empty_are_refused() {
        let t = [0.0, 1.0];
        let x = [0.0, 1.0];
        assert!(matches!(
            window_stats(&t, &x, -1.0, 0.5),
            Err(StatsError::OutsideData { .. })
        ));
        assert!(matches!(
            window_stats(&t, &x, 0.5, 0.5),
            Err(StatsError::EmptyWindow { .. })
        ));
        assert!(matches!(
            window_stats(&t, &x[..1], 0.0, 1.0),
            Err(StatsError::LengthMismatch { .. })
        ));
        assert!(matches!(
            window_stats(&[1.0, 0.0], &x, 0.0, 1.0),
            Err(StatsError::TimeDecreases { row: 1, .. })
        ));
    }

    #[test]
    fn issue19_per_revolution_statistics_follow_a_decelerating_disc() {
        // a disc decelerating uniformly from 25 rev/s: φ = 2π(25 t − 2.5 t²), to rest at 5 s;
        // a signal of 2nd order, x = 3 + 2·sin(2φ), has p2p 4 and mean 3 in every revolution
        let t: Vec<f64> = (0..=50_000).map(|k| k as f64 * 1e-4).collect();
        let phi: Vec<f64> = t
            .iter()
            .map(|&t| 2.0 * PI * (25.0 * t - 2.5 * t * t))
            .collect();
        let x: Vec<f64> = phi.iter().map(|&p| 3.0 + 2.0 * (2.0 * p).sin()).collect();
        let revs = per_revolution(&t, &phi, &x, 0.0, 5.0).unwrap();
        // 62.5 turns in all: 62 whole revolutions
        assert_eq!(revs.len(), 62);
        for r in &revs {
            // revolution k starts where 25 t − 2.5 t² = k
            let k = r.index as f64;
            let t0 = (25.0 - (625.0 - 10.0 * k).sqrt()) / 5.0;
            let t1 = (25.0 - (625.0 - 10.0 * (k + 1.0)).sqrt()) / 5.0;
            assert!((r.t_start - t0).abs() < 1e-6 && (r.t_end - t1).abs() < 1e-6);
            assert!((r.freq_hz - 1.0 / (t1 - t0)).abs() < 1e-6 * r.freq_hz);
            // the time mean of sin(2φ) over a revolution is not 0 while the disc slows (the
            // later half-turns take longer): the reference is the exact signal's time mean by a
            // fine midpoint rule; the trapezoid on 0.1 ms rows errs by ~h²/12·|x''| < 1e-4
            let n = 20_000;
            let h = (t1 - t0) / n as f64;
            let exact = (0..n)
                .map(|i| {
                    let t = t0 + (i as f64 + 0.5) * h;
                    3.0 + 2.0 * (4.0 * PI * (25.0 * t - 2.5 * t * t)).sin()
                })
                .sum::<f64>()
                / n as f64;
            assert!(
                (r.stats.mean - exact).abs() < 2e-4,
                "{r:?}, exact mean {exact}"
            );
            assert!((r.stats.p2p - 4.0).abs() < 2e-3, "{r:?}");
        }
        assert!(revs[0].freq_hz > 24.5 && revs[61].freq_hz < 3.5);
    }
}
