//! The paper's qualitative findings, each turned into a number and a test stated before
//! the data are seen, so that the README can say "ours shows it" or "ours does not".

use super::profile::Profile;

/// One finding of the paper and what our data say about it.
#[derive(Debug, Clone)]
pub struct Finding {
    /// The paper's claim, in words.
    pub claim: String,
    /// The number(s) we measured, in words.
    pub measured: String,
    /// The criterion, in words, fixed in the code before the runs.
    pub criterion: String,
    /// `None`: not tested, as the criterion compares runs this reproduction did not make
    /// (probe 15: one run's README said "no" to the trends from A to B to C).
    pub holds: Option<bool>,
}

/// The radial regions the findings compare, in r̃ = (r − R_i)/d̃: the shear band next to
/// the inner wheel, and the frozen outer part (short of the outer wall's own layer).
pub const BAND: (f64, f64) = (0.5, 5.0);
pub const OUTER: (f64, f64) = (10.0, 17.0);

/// The values of `col` on rings whose r̃ lies in `range` (finite ones only).
pub fn values_in(
    p: &Profile,
    rt: &[f64],
    col: &str,
    range: (f64, f64),
) -> Result<Vec<f64>, String> {
    let c = p.col(col)?;
    Ok(rt
        .iter()
        .zip(c)
        .filter(|(r, v)| **r >= range.0 && **r <= range.1 && v.is_finite())
        .map(|(_, v)| *v)
        .collect())
}

pub fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

pub fn median(v: &[f64]) -> f64 {
    let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Least-squares slope of log|y| against log x over the points with x, y ≠ 0.
pub fn log_log_slope(points: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && y.is_finite() && *y != 0.0)
        .map(|(x, y)| (x.ln(), y.abs().ln()))
        .collect();
    if pts.len() < 2 {
        return f64::NAN;
    }
    let n = pts.len() as f64;
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    sxy / sxx
}

/// The number of local extrema of a sequence (NaNs skipped): points where the first
/// difference changes sign.
pub fn local_extrema(v: &[f64]) -> usize {
    let v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    v.windows(3)
        .filter(|w| (w[1] - w[0]) * (w[2] - w[1]) < 0.0)
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helpers_on_hand_checked_data() {
        assert_eq!(median(&[3.0, 1.0, f64::NAN, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(mean(&[]).is_nan());
        // y = 5 x⁻², negative sign ignored: slope −2 exactly.
        let pts: Vec<(f64, f64)> = (1..10).map(|i| (i as f64, -5.0 / (i * i) as f64)).collect();
        assert!((log_log_slope(&pts) + 2.0).abs() < 1e-12);
        assert_eq!(local_extrema(&[0.0, 1.0, 0.0, 1.0, 0.0]), 3);
        assert_eq!(local_extrema(&[0.0, 1.0, 2.0, 3.0]), 0);
        let p = Profile::from_columns(vec![("nu", vec![0.7, 0.8, f64::NAN, 0.9])]);
        let rt = [0.0, 1.0, 2.0, 12.0];
        assert_eq!(values_in(&p, &rt, "nu", BAND).unwrap(), vec![0.8]);
        assert_eq!(values_in(&p, &rt, "nu", OUTER).unwrap(), vec![0.9]);
    }
}
