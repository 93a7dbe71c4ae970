//! Contact laws, as types: the pair kernel is monomorphised over them, so an effect the
//! scene does not name is not even compiled into the loop that runs.
//!
//! The formulas follow LIGGGHTS 3.8 `pair_style gran model hooke/stiffness tangential
//! history` (surface model `default`) exactly, so that both engines integrate the same
//! equations: n̂ = (x_i − x_j)/r points from j to i, δ = r_i + r_j − r,
//! v_n = (v_i − v_j)·n̂, F_n = k_n δ − m_eff γ_n v_n, contact radii c_i = r_i − δ/2,
//! relative tangential velocity at the contact v_t + n̂ × (c_i ω_i + c_j ω_j), and the
//! tangential spring ξ (LIGGGHTS `shear`) integrated as ξ ← P_t(ξ + v_tr dt), with the
//! force −k_t ξ − m_eff γ_t v_tr while sticking and ξ rescaled to the Coulomb cone
//! (no dashpot) while sliding.

use granavg_model::math::{Arith, Dim};
use granavg_model::Real;

/// What the kernel knows about one touching pair (or particle–wall contact).
#[derive(Debug, Clone, Copy)]
pub struct ContactInput<D: Dim> {
    /// Unit normal from j (or the wall) to i.
    pub en: D::Vect,
    pub delta: Real,
    /// v_i − v_j (the wall's velocity at the contact for walls).
    pub vr: D::Vect,
    pub wi: D::AngVect,
    pub wj: D::AngVect,
    pub ri: Real,
    /// Radius of j; 0 for a wall.
    pub rj: Real,
    pub meff: Real,
    /// R* = r_i r_j/(r_i + r_j) (r_i for a wall).
    pub reff: Real,
}

/// Force on i and the torques on i and j.
#[derive(Debug, Clone, Copy)]
pub struct ContactOutput<D: Dim> {
    pub force: D::Vect,
    pub torque_i: D::AngVect,
    pub torque_j: D::AngVect,
}

/// A normal force law.
pub trait NormalLaw: Copy + Send + Sync + std::fmt::Debug + 'static {
    /// Whether the law needs R* (so the kernel computes it only then).
    const NEEDS_REFF: bool;
    /// The signed normal force magnitude (positive repulsive) on i along n̂.
    fn normal(&self, delta: Real, vn: Real, meff: Real, reff: Real) -> Real;
    /// Largest stiffness dF/dδ the law reaches at overlap `delta_max` (for the dt criterion).
    fn stiffness(&self, reff: Real, delta_max: Real) -> Real;
    fn gamma_n(&self) -> Real;
}

/// Linear spring–dashpot (LIGGGHTS hooke/stiffness, `absolute_damping off`).
#[derive(Debug, Clone, Copy)]
pub struct Hooke {
    pub k_n: Real,
    pub gamma_n: Real,
}

impl NormalLaw for Hooke {
    const NEEDS_REFF: bool = false;
    #[inline(always)]
    fn normal(&self, delta: Real, vn: Real, meff: Real, _reff: Real) -> Real {
        self.k_n * delta - meff * self.gamma_n * vn
    }
    fn stiffness(&self, _reff: Real, _delta_max: Real) -> Real {
        self.k_n
    }
    fn gamma_n(&self) -> Real {
        self.gamma_n
    }
}

/// Hertz: F = (4/3) E* √(R* δ) δ − m_eff γ_n v_n, with E* = E / (2 (1 − ν²)).
#[derive(Debug, Clone, Copy)]
pub struct Hertz {
    pub e_star: Real,
    pub gamma_n: Real,
}

impl NormalLaw for Hertz {
    const NEEDS_REFF: bool = true;
    #[inline(always)]
    fn normal(&self, delta: Real, vn: Real, meff: Real, reff: Real) -> Real {
        4.0 / 3.0 * self.e_star * (reff * delta).sqrt() * delta - meff * self.gamma_n * vn
    }
    fn stiffness(&self, reff: Real, delta_max: Real) -> Real {
        2.0 * self.e_star * (reff * delta_max).sqrt()
    }
    fn gamma_n(&self) -> Real {
        self.gamma_n
    }
}

/// A tangential law.
pub trait TangentialLaw: Copy + Send + Sync + std::fmt::Debug + 'static {
    /// Whether a contact keeps a tangential spring (history) at all.
    const HISTORY: bool;
    fn k_t(&self) -> Real;
    /// The tangential force on i, updating the spring `xi`.
    fn tangential<D: Dim>(
        &self,
        vtr: D::Vect,
        en: D::Vect,
        fn_mag: Real,
        meff: Real,
        xi: &mut D::Vect,
        dt: Real,
    ) -> D::Vect;
}

/// No tangential force.
#[derive(Debug, Clone, Copy)]
pub struct Frictionless;

impl TangentialLaw for Frictionless {
    const HISTORY: bool = false;
    fn k_t(&self) -> Real {
        0.0
    }
    #[inline(always)]
    fn tangential<D: Dim>(
        &self,
        _vtr: D::Vect,
        _en: D::Vect,
        _fn_mag: Real,
        _meff: Real,
        _xi: &mut D::Vect,
        _dt: Real,
    ) -> D::Vect {
        <D::Vect as Arith>::zero()
    }
}

/// Cundall–Strack spring with Coulomb friction, as LIGGGHTS `tangential history`.
#[derive(Debug, Clone, Copy)]
pub struct CundallStrack {
    pub k_t: Real,
    pub gamma_t: Real,
    pub mu: Real,
}

impl TangentialLaw for CundallStrack {
    const HISTORY: bool = true;
    fn k_t(&self) -> Real {
        self.k_t
    }
    #[inline(always)]
    fn tangential<D: Dim>(
        &self,
        vtr: D::Vect,
        en: D::Vect,
        fn_mag: Real,
        meff: Real,
        xi: &mut D::Vect,
        dt: Real,
    ) -> D::Vect {
        let mut s = *xi + vtr * dt;
        // Keep the spring in the tangent plane as the normal turns (LIGGGHTS "rotate
        // shear displacements": a projection, without rescaling).
        let rsht = s.dot(&en);
        s -= en * rsht;
        let shrmag2 = s.norm_sq();
        let f_spring = s * (-self.k_t);
        let f_friction = self.mu * fn_mag.abs();
        let ft_shear2 = self.k_t * self.k_t * shrmag2;
        if ft_shear2 > f_friction * f_friction {
            if shrmag2 != 0.0 {
                let ratio = f_friction / (self.k_t * shrmag2.sqrt());
                let ft = f_spring * ratio;
                *xi = ft * (-1.0 / self.k_t);
                ft
            } else {
                *xi = s;
                <D::Vect as Arith>::zero()
            }
        } else {
            *xi = s;
            f_spring - vtr * (meff * self.gamma_t)
        }
    }
}

/// Whether particles rotate, and rolling resistance.
pub trait SpinLaw: Copy + Send + Sync + std::fmt::Debug + 'static {
    const ROTATION: bool;
    const ROLLING: bool;
    fn mu_r(&self) -> Real;
}

/// Particles do not rotate.
#[derive(Debug, Clone, Copy)]
pub struct NoSpin;
impl SpinLaw for NoSpin {
    const ROTATION: bool = false;
    const ROLLING: bool = false;
    fn mu_r(&self) -> Real {
        0.0
    }
}

/// Particles rotate.
#[derive(Debug, Clone, Copy)]
pub struct Spin;
impl SpinLaw for Spin {
    const ROTATION: bool = true;
    const ROLLING: bool = false;
    fn mu_r(&self) -> Real {
        0.0
    }
}

/// Particles rotate, with a constant directional rolling torque.
#[derive(Debug, Clone, Copy)]
pub struct SpinRolling {
    pub mu_r: Real,
}
impl SpinLaw for SpinRolling {
    const ROTATION: bool = true;
    const ROLLING: bool = true;
    fn mu_r(&self) -> Real {
        self.mu_r
    }
}

/// A full contact law: normal × tangential × spin.
pub trait ContactLaw<D: Dim>: Copy + Send + Sync + std::fmt::Debug + 'static {
    /// Whether particles interact at all.
    const CONTACTS: bool = true;
    const HISTORY: bool;
    const ROTATION: bool;
    const NEEDS_REFF: bool;
    fn eval(&self, c: &ContactInput<D>, xi: &mut D::Vect, dt: Real) -> ContactOutput<D>;
}

/// The composition of a normal, a tangential and a spin law.
#[derive(Debug, Clone, Copy)]
pub struct Law<N, T, S> {
    pub normal: N,
    pub tangential: T,
    pub spin: S,
}

impl<D: Dim, N: NormalLaw, T: TangentialLaw, S: SpinLaw> ContactLaw<D> for Law<N, T, S> {
    const HISTORY: bool = T::HISTORY;
    const ROTATION: bool = S::ROTATION;
    const NEEDS_REFF: bool = N::NEEDS_REFF || S::ROLLING;

    #[inline(always)]
    fn eval(&self, c: &ContactInput<D>, xi: &mut D::Vect, dt: Real) -> ContactOutput<D> {
        let vn = c.vr.dot(&c.en);
        let fn_mag = self.normal.normal(c.delta, vn, c.meff, c.reff);
        let mut force = c.en * fn_mag;
        let mut torque_i = <D::AngVect as Arith>::zero();
        let mut torque_j = <D::AngVect as Arith>::zero();
        if T::HISTORY {
            let vt = c.vr - c.en * vn;
            let (vtr, cri, crj) = if S::ROTATION {
                let cri = c.ri - 0.5 * c.delta;
                let crj = if c.rj > 0.0 {
                    c.rj - 0.5 * c.delta
                } else {
                    0.0
                };
                let w = c.wi * cri + c.wj * crj;
                // n̂ × w = −(w × n̂)
                (vt - D::ang_cross(&w, &c.en), cri, crj)
            } else {
                (vt, 0.0, 0.0)
            };
            let ft = self
                .tangential
                .tangential::<D>(vtr, c.en, fn_mag, c.meff, xi, dt);
            force += ft;
            if S::ROTATION {
                let tor = D::cross(&c.en, &ft);
                torque_i = tor * (-cri);
                torque_j = tor * (-crj);
            }
        }
        if S::ROLLING {
            let wr = c.wi - c.wj;
            let mag2 = wr.norm_sq();
            if mag2 > 0.0 {
                let t = wr * (-self.spin.mu_r() * c.reff * fn_mag.abs() / mag2.sqrt());
                torque_i += t;
                torque_j -= t;
            }
        }
        ContactOutput {
            force,
            torque_i,
            torque_j,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use granavg_model::math::{Dim2, Dim3};
    use nalgebra::{Vector2, Vector3};

    #[test]
    fn sticking_force_is_spring_plus_dashpot_and_sliding_is_on_the_cone() {
        let cs = CundallStrack {
            k_t: 100.0,
            gamma_t: 2.0,
            mu: 0.5,
        };
        let en = Vector3::new(1.0, 0.0, 0.0);
        let mut xi = Vector3::new(0.0, 0.01, 0.0);
        let vtr = Vector3::new(0.0, 1.0, 0.0);
        // Sticking: |k_t ξ| = 100·0.011 = 1.1 < 0.5·10.
        let ft = cs.tangential::<Dim3>(vtr, en, 10.0, 0.5, &mut xi, 1e-3);
        assert!((xi.y - 0.011).abs() < 1e-15);
        assert!((ft.y - (-1.1 - 0.5 * 2.0 * 1.0)).abs() < 1e-12);
        // Sliding: the spring is cut back to μ|F_n|/k_t and the dashpot is off.
        let ft = cs.tangential::<Dim3>(vtr, en, 1.0, 0.5, &mut xi, 1e-3);
        assert!((ft.y + 0.5).abs() < 1e-12);
        assert!((xi.y - 0.005).abs() < 1e-15);
    }

    #[test]
    fn two_d_and_three_d_laws_agree_in_plane() {
        let law = Law {
            normal: Hooke {
                k_n: 1e4,
                gamma_n: 10.0,
            },
            tangential: CundallStrack {
                k_t: 5e3,
                gamma_t: 5.0,
                mu: 0.3,
            },
            spin: Spin,
        };
        let c3 = ContactInput::<Dim3> {
            en: Vector3::new(0.6, 0.8, 0.0),
            delta: 1e-4,
            vr: Vector3::new(-0.1, 0.3, 0.0),
            wi: Vector3::new(0.0, 0.0, 2.0),
            wj: Vector3::new(0.0, 0.0, -1.0),
            ri: 0.004,
            rj: 0.005,
            meff: 0.01,
            reff: 0.002,
        };
        let c2 = ContactInput::<Dim2> {
            en: Vector2::new(0.6, 0.8),
            delta: 1e-4,
            vr: Vector2::new(-0.1, 0.3),
            wi: 2.0,
            wj: -1.0,
            ri: 0.004,
            rj: 0.005,
            meff: 0.01,
            reff: 0.002,
        };
        let mut x3 = Vector3::zeros();
        let mut x2 = Vector2::zeros();
        let o3 = ContactLaw::<Dim3>::eval(&law, &c3, &mut x3, 1e-5);
        let o2 = ContactLaw::<Dim2>::eval(&law, &c2, &mut x2, 1e-5);
        assert!((o3.force.x - o2.force.x).abs() < 1e-14);
        assert!((o3.force.y - o2.force.y).abs() < 1e-14);
        assert!((o3.torque_i.z - o2.torque_i).abs() < 1e-16);
        assert!((x3.x - x2.x).abs() < 1e-18 && (x3.y - x2.y).abs() < 1e-18);
        // Hand calculation of the normal part: k_n δ − m_eff γ_n v_n.
        let vn = -0.1 * 0.6 + 0.3 * 0.8;
        let fnm = 1e4 * 1e-4 - 0.01 * 10.0 * vn;
        assert!((o2.force.dot(&Vector2::new(0.6, 0.8)) - fnm).abs() < 1e-12);
    }
}

/// No contacts at all: no neighbour list is built and no pair is looked at.
#[derive(Debug, Clone, Copy)]
pub struct NoContact;

impl<D: Dim> ContactLaw<D> for NoContact {
    const CONTACTS: bool = false;
    const HISTORY: bool = false;
    const ROTATION: bool = false;
    const NEEDS_REFF: bool = false;
    fn eval(&self, _c: &ContactInput<D>, _xi: &mut D::Vect, _dt: Real) -> ContactOutput<D> {
        ContactOutput {
            force: <D::Vect as Arith>::zero(),
            torque_i: <D::AngVect as Arith>::zero(),
            torque_j: <D::AngVect as Arith>::zero(),
        }
    }
}
