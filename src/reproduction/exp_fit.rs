//! The paper's velocity-profile fit, y = v0 · exp(−x/s), by least squares.
//!
//! The paper does not say how it fitted; an unweighted least-squares fit of the profile
//! itself (not of its logarithm) is what a plotting program's `fit` does, and it does not
//! blow up on the noisy, sometimes negative, points at the far end of the range. The
//! uncertainties are the usual asymptotic standard errors, √(χ²/(n−2) · (JᵀJ)⁻¹)
//! at the optimum, which is also what such a program prints.

use nalgebra::{Matrix2, Vector2};

/// A fitted exponential with its standard errors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpFit {
    pub v0: f64,
    pub s: f64,
    pub v0_err: f64,
    pub s_err: f64,
    /// Points used.
    pub n: usize,
    /// Root-mean-square residual.
    pub rms: f64,
    /// Coefficient of determination of the fit on the data.
    pub r2: f64,
}

impl ExpFit {
    /// The fitted curve at `x`.
    pub fn eval(&self, x: f64) -> f64 {
        self.v0 * (-x / self.s).exp()
    }

    /// Fits the points with finite coordinates; `None` when fewer than three remain, or
    /// when the data carry no exponential decay (a start from the log-linear fit of the
    /// positive points is needed, and its slope must be negative).
    pub fn fit(points: &[(f64, f64)]) -> Option<ExpFit> {
        let pts: Vec<(f64, f64)> = points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
            .collect();
        if pts.len() < 3 {
            return None;
        }
        let (mut v0, mut s) = log_linear_start(&pts)?;
        // Gauss–Newton with step halving: two parameters, a smooth model and a good start
        // from the log-linear fit, so a handful of iterations reach machine precision.
        let mut chi2 = chi_squared(&pts, v0, s);
        for _ in 0..200 {
            let (jtj, jtr) = normal_equations(&pts, v0, s);
            let Some(step) = jtj.lu().solve(&jtr) else {
                break;
            };
            let mut lambda = 1.0;
            let mut improved = false;
            while lambda > 1e-12 {
                let (nv0, ns) = (v0 + lambda * step[0], s + lambda * step[1]);
                if ns > 0.0 {
                    let c = chi_squared(&pts, nv0, ns);
                    if c <= chi2 {
                        let converged = (chi2 - c) <= 1e-15 * chi2.max(f64::MIN_POSITIVE)
                            && (lambda * step[0]).abs() <= 1e-14 * v0.abs()
                            && (lambda * step[1]).abs() <= 1e-14 * s.abs();
                        v0 = nv0;
                        s = ns;
                        chi2 = c;
                        improved = !converged;
                        break;
                    }
                }
                lambda *= 0.5;
            }
            if !improved {
                break;
            }
        }
        // Near the optimum χ² is flat to rounding, so the line search can no longer tell
        // a better point; plain Gauss–Newton steps still shrink the gradient there.
        for _ in 0..3 {
            let (jtj, jtr) = normal_equations(&pts, v0, s);
            match jtj.lu().solve(&jtr) {
                Some(step) if step[0].abs() < 1e-6 * v0.abs() && step[1].abs() < 1e-6 * s => {
                    v0 += step[0];
                    s += step[1];
                }
                _ => break,
            }
        }
        let chi2 = chi_squared(&pts, v0, s);
        let n = pts.len();
        let (jtj, _) = normal_equations(&pts, v0, s);
        let cov = jtj.try_inverse()? * (chi2 / (n - 2) as f64);
        let mean = pts.iter().map(|p| p.1).sum::<f64>() / n as f64;
        let total: f64 = pts.iter().map(|p| (p.1 - mean).powi(2)).sum();
        Some(ExpFit {
            v0,
            s,
            v0_err: cov[(0, 0)].max(0.0).sqrt(),
            s_err: cov[(1, 1)].max(0.0).sqrt(),
            n,
            rms: (chi2 / n as f64).sqrt(),
            r2: if total > 0.0 {
                1.0 - chi2 / total
            } else {
                f64::NAN
            },
        })
    }
}

fn chi_squared(pts: &[(f64, f64)], v0: f64, s: f64) -> f64 {
    pts.iter()
        .map(|&(x, y)| (y - v0 * (-x / s).exp()).powi(2))
        .sum()
}

/// JᵀJ and Jᵀr of the residuals r = y − f(x) with respect to (v0, s).
fn normal_equations(pts: &[(f64, f64)], v0: f64, s: f64) -> (Matrix2<f64>, Vector2<f64>) {
    let mut jtj = Matrix2::zeros();
    let mut jtr = Vector2::zeros();
    for &(x, y) in pts {
        let e = (-x / s).exp();
        let j = Vector2::new(e, v0 * e * x / (s * s));
        jtj += j * j.transpose();
        jtr += j * (y - v0 * e);
    }
    (jtj, jtr)
}

/// ln y = ln v0 − x/s over the positive points.
fn log_linear_start(pts: &[(f64, f64)]) -> Option<(f64, f64)> {
    let pos: Vec<(f64, f64)> = pts
        .iter()
        .filter(|p| p.1 > 0.0)
        .map(|&(x, y)| (x, y.ln()))
        .collect();
    if pos.len() < 2 {
        return None;
    }
    let n = pos.len() as f64;
    let mx = pos.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pos.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = pos.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pos.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    (slope < 0.0).then(|| ((my - slope * mx).exp(), -1.0 / slope))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_data_give_the_parameters_and_no_error() {
        let pts: Vec<(f64, f64)> = (0..40)
            .map(|i| {
                let x = 0.25 + 0.2 * i as f64;
                (x, 0.67 * (-x / 1.662).exp())
            })
            .collect();
        let f = ExpFit::fit(&pts).unwrap();
        assert!((f.v0 - 0.67).abs() < 1e-13, "{f:?}");
        assert!((f.s - 1.662).abs() < 1e-12, "{f:?}");
        assert!(f.v0_err < 1e-12 && f.s_err < 1e-12, "{f:?}");
        assert!((f.r2 - 1.0).abs() < 1e-14);
    }

    /// Three points, two parameters: one degree of freedom, and the standard errors
    /// follow from a hand calculation of JᵀJ at the optimum.
    #[test]
    fn standard_errors_match_a_hand_calculation() {
        // Data from y = exp(−x) with a residual of ±0.01 that a straight fit cannot
        // remove; check the result against the covariance written out by hand.
        let pts = [
            (0.0, 1.01),
            (1.0, (-1.0f64).exp() - 0.01),
            (2.0, (-2.0f64).exp() + 0.01),
        ];
        let f = ExpFit::fit(&pts).unwrap();
        // At the optimum the gradient Jᵀr vanishes, to rounding of its terms, which are
        // of the size ‖J‖·‖r‖.
        let (jtj, jtr) = normal_equations(&pts, f.v0, f.s);
        let chi2 = chi_squared(&pts, f.v0, f.s);
        let scale = jtj.norm().sqrt() * chi2.sqrt();
        assert!(jtr.norm() < 1e-13 * scale, "{jtr} against {scale}");
        // Hand-inverted 2×2: [a b; b d]⁻¹ = [d −b; −b a]/(ad − b²), times χ²/(n−2).
        let (a, b, d) = (jtj[(0, 0)], jtj[(0, 1)], jtj[(1, 1)]);
        let det = a * d - b * b;
        assert!((f.v0_err / (d / det * chi2).sqrt() - 1.0).abs() < 1e-12);
        assert!((f.s_err / (a / det * chi2).sqrt() - 1.0).abs() < 1e-12);
        assert!(f.v0_err > 0.0 && f.s_err > 0.0);
    }

    #[test]
    fn noise_and_negative_points_are_tolerated() {
        // A deterministic ±3 % wiggle plus a tail that dips below zero.
        let pts: Vec<(f64, f64)> = (0..60)
            .map(|i| {
                let x = 0.25 + 0.13 * i as f64;
                let y = 0.756 * (-x / 1.584).exp() * (1.0 + 0.03 * (7.0 * x).sin())
                    - if i > 55 { 0.002 } else { 0.0 };
                (x, y)
            })
            .collect();
        let f = ExpFit::fit(&pts).unwrap();
        assert!(
            (f.v0 - 0.756).abs() < 0.01 && (f.s - 1.584).abs() < 0.03,
            "{f:?}"
        );
        assert!(f.v0_err > 0.0 && f.v0_err < 0.01 && f.s_err < 0.03, "{f:?}");
    }

    #[test]
    fn no_decay_or_too_few_points_is_no_fit() {
        assert!(ExpFit::fit(&[(0.0, 1.0), (1.0, 2.0), (2.0, 4.0)]).is_none());
        assert!(ExpFit::fit(&[(0.0, 1.0), (1.0, 0.5)]).is_none());
        assert!(ExpFit::fit(&[(0.0, f64::NAN), (1.0, 0.5), (2.0, 0.25)]).is_none());
    }
}
