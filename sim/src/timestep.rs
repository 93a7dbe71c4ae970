//! The time-step criterion, from the stiffest contact of the scene.
//!
//! For a linear spring–dashpot between effective mass m and stiffness k, with
//! LIGGGHTS' dashpot m γ_n, the contact lasts t_c = π / √(k/m − (γ_n/2)²). The
//! tangential spring, acting on translation and rotation together, oscillates with the
//! reduced mass m/(1 + m r²/I) per particle pair: ω_t² = k_t (1 + 1/κ) / m with κ = I/(m r²)
//! (κ = 1/2 for discs, 2/5 for spheres), which is stiffer than the normal mode when
//! k_t > k_n κ/(1+κ). The fastest of these modes over all species pairs and walls,
//! ω_max, sets
//!
//! * the default dt = t_c/50 with t_c = π/ω_max,
//! * a warning above t_c/20 (unsafe: a collision resolved by fewer than 20 steps),
//! * a refusal above 2/ω_max, where velocity Verlet becomes unstable for an undamped
//!   spring.
//!
//! For Hertz the stiffness dF/dδ at an overlap of 5 % of the smallest radius stands for k.

use granavg_model::Real;
use std::f64::consts::PI;

/// The result of the criterion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Criterion {
    /// Fastest contact angular frequency (rad/s).
    pub omega_max: Real,
    /// π / ω_max (s).
    pub t_c: Real,
    /// t_c / 50.
    pub safe: Real,
    /// t_c / 20: above this, a warning.
    pub warn: Real,
    /// 2 / ω_max: above this, refusal.
    pub limit: Real,
}

/// Steps per contact duration of the default time step.
pub const STEPS_PER_CONTACT: Real = 50.0;
/// Fewer steps per contact than this draws a warning.
pub const WARN_STEPS_PER_CONTACT: Real = 20.0;

/// One contact pairing to consider: effective mass, radius of the contact, stiffnesses.
#[derive(Debug, Clone, Copy)]
pub struct Pairing {
    pub meff: Real,
    pub k_n: Real,
    pub gamma_n: Real,
    pub k_t: Real,
    /// κ = I/(m r²) of the particles (0.5 discs, 0.4 spheres); 0 where rotation is off.
    pub kappa: Real,
}

impl Criterion {
    /// The criterion over all pairings; `None` when nothing interacts.
    pub fn from_pairings(pairings: &[Pairing]) -> Option<Criterion> {
        let mut w_max: Real = 0.0;
        for p in pairings {
            let wn2 = p.k_n / p.meff;
            let eta = 0.5 * p.gamma_n;
            let wd2 = (wn2 - eta * eta).max(0.0);
            // The stability of the integrator is set by the undamped frequency, the
            // resolution of a collision by the damped one; take the larger.
            w_max = w_max.max(wn2.sqrt()).max(wd2.sqrt());
            if p.k_t > 0.0 {
                let factor = if p.kappa > 0.0 {
                    1.0 + 1.0 / p.kappa
                } else {
                    1.0
                };
                w_max = w_max.max((p.k_t * factor / p.meff).sqrt());
            }
        }
        if w_max <= 0.0 {
            return None;
        }
        let t_c = PI / w_max;
        Some(Criterion {
            omega_max: w_max,
            t_c,
            safe: t_c / STEPS_PER_CONTACT,
            warn: t_c / WARN_STEPS_PER_CONTACT,
            limit: 2.0 / w_max,
        })
    }
}

/// The analytic linear spring–dashpot collision of effective mass m: contact duration
/// and normal restitution coefficient e = exp(−η t_c), η = γ_n/2.
pub fn linear_collision(k_n: Real, meff: Real, gamma_n: Real) -> (Real, Real) {
    let eta = 0.5 * gamma_n;
    let wd = (k_n / meff - eta * eta).sqrt();
    let t_c = PI / wd;
    (t_c, (-eta * t_c).exp())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_calculation() {
        // k = 1e4, m_eff = 0.01: ω_n = 1000, t_c = π ms; k_t = 5e3 on discs: ω_t² =
        // 5e3·3/0.01 = 1.5e6, so the tangential mode is the faster one.
        let c = Criterion::from_pairings(&[Pairing {
            meff: 0.01,
            k_n: 1e4,
            gamma_n: 0.0,
            k_t: 5e3,
            kappa: 0.5,
        }])
        .unwrap();
        assert!((c.omega_max - 1.5e6f64.sqrt()).abs() < 1e-9);
        assert!((c.limit - 2.0 / 1.5e6f64.sqrt()).abs() < 1e-15);
        let (tc, e) = linear_collision(1e4, 0.01, 0.0);
        assert!((tc - PI / 1000.0).abs() < 1e-15 && e == 1.0);
        let (_, e) = linear_collision(1e4, 0.01, 200.0);
        // η = 100, ω_d = √(1e6 − 1e4) = 994.987…, e = exp(−100π/994.987).
        assert!((e - (-100.0 * PI / 990000f64.sqrt()).exp()).abs() < 1e-15);
    }
}
