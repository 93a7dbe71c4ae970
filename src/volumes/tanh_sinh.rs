//! Tanh–sinh (double exponential) quadrature, refined level by level to a tolerance.
//!
//! The `exact` weights in 3D integrate closed-form cross-sections over z between
//! breakpoints where the cross-section stops being smooth (a plane becoming tangent, a
//! cell corner entering). At those ends the integrand has algebraic singularities in its
//! derivatives, such as (z₀ − z)^{3/2}; tanh–sinh is insensitive to them and still
//! converges doubly exponentially, where Gauss rules would need deep bisection.

use granavg_model::Real;
use std::f64::consts::FRAC_PI_2;
use std::sync::OnceLock;

/// Largest |t|: at 3.5 the abscissae are within 1e-22 of the ends and the weights are
/// below 1e-20, so the truncated tails are negligible.
const T_MAX: Real = 3.5;
/// Deepest level (step 2^-MAX_LEVEL).
const MAX_LEVEL: usize = 8;

/// Per level, the points added at that level: (x ∈ (−1, 1) as |x|'s distance from 1,
/// the sign, and the weight).
struct Table {
    levels: Vec<Vec<(Real, Real)>>,
}

fn table() -> &'static Table {
    static T: OnceLock<Table> = OnceLock::new();
    T.get_or_init(|| {
        let mut levels = Vec::with_capacity(MAX_LEVEL + 1);
        for level in 0..=MAX_LEVEL {
            let h = 0.5f64.powi(level as i32);
            let mut pts = Vec::new();
            let mut k = if level == 0 { 0 } else { 1 };
            loop {
                let t = k as Real * h;
                if t > T_MAX {
                    break;
                }
                let u = FRAC_PI_2 * t.sinh();
                // 1 − tanh u = 2 / (e^{2u} + 1), computed without cancellation.
                let comp = 2.0 / ((2.0 * u).exp() + 1.0);
                let w = FRAC_PI_2 * t.cosh() / (u.cosh() * u.cosh());
                pts.push((comp, w));
                k += if level == 0 { 1 } else { 2 };
            }
            levels.push(pts);
        }
        Table { levels }
    })
}

/// ∫ f over `[lo, hi]`, refining until two successive levels differ by at most `tol`
/// (absolute). The convergence is quadratic in the level, so the returned value is far
/// more accurate than the last difference. `f` is never called at the ends.
pub fn integrate<F: FnMut(Real) -> Real>(mut f: F, lo: Real, hi: Real, tol: Real) -> Real {
    if !(hi > lo) {
        return 0.0;
    }
    let half = 0.5 * (hi - lo);
    let mid = lo + half;
    let tab = table();
    // Both images ±x of a point, placed from the nearer end to keep their precision.
    let mut eval = |comp: Real| -> Real {
        if comp >= 1.0 {
            return f(mid);
        }
        let (zl, zh) = if comp < 0.5 {
            (lo + half * comp, hi - half * comp)
        } else {
            let x = 1.0 - comp;
            (mid - half * x, mid + half * x)
        };
        let mut s = 0.0;
        if zl > lo {
            s += f(zl);
        }
        if zh < hi {
            s += f(zh);
        }
        s
    };
    let mut sum = 0.0;
    for &(comp, w) in &tab.levels[0] {
        sum += w * eval(comp);
    }
    let mut estimate = sum * half;
    let mut h = 1.0;
    for level in 1..=MAX_LEVEL {
        h *= 0.5;
        for &(comp, w) in &tab.levels[level] {
            sum += w * eval(comp);
        }
        let next = sum * h * half;
        let diff = (next - estimate).abs();
        estimate = next;
        if level >= 3 && diff <= tol {
            break;
        }
    }
    estimate
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn integrates_smooth_and_endpoint_singular_functions() {
        // ∫₀¹ x³ dx = 1/4; ∫₀¹ √x dx = 2/3; ∫₀¹ (1 − x)^{3/2} dx = 2/5; ∫₋₁¹ √(1−x²) = π/2.
        type Case = (fn(Real) -> Real, Real, Real, Real);
        let cases: [Case; 4] = [
            (|x| x * x * x, 0.0, 1.0, 0.25),
            (|x| x.sqrt(), 0.0, 1.0, 2.0 / 3.0),
            (|x| (1.0 - x).powf(1.5), 0.0, 1.0, 0.4),
            (|x| (1.0 - x * x).sqrt(), -1.0, 1.0, FRAC_PI_2),
        ];
        for (f, lo, hi, want) in cases {
            let got = integrate(f, lo, hi, 1e-15);
            assert!((got - want).abs() < 1e-14, "{got} vs {want}");
        }
    }
}
