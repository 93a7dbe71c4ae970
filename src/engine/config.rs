//! What an average is asked to do: everything that is not the data itself.

use crate::volumes::WeightScheme;
use granavg_model::{Dimension, Real};

/// The branch vector l^pc from particle p's centre towards contact c.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Branch {
    /// `x_c − x_p`, with `x_c` the file's contact point, or where it has none the point
    /// that splits the centre distance in proportion to the radii (LIGGGHTS' own
    /// `contactPoint`): `x_c = x_1 + a_1/(a_1 + a_2) (x_2 − x_1)`.
    Contact,
    /// The paper's approximation `a_p n^c`.
    Radius,
}

/// Local coordinates in which volume centroids are measured for the velocity gradient.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "lowercase", tag = "kind")]
pub enum Coordinates {
    /// x, y, z.
    Cartesian,
    /// r, φ, z about the axis through `center` along z.
    Cylindrical { center: [Real; 2] },
}

/// Which snapshots take part (contract `--t-min --t-max --dt --every`).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct TimeWindow {
    /// Inclusive lower end.
    pub t_min: Option<Real>,
    /// Inclusive upper end.
    pub t_max: Option<Real>,
    /// Timestep length, so that time = TIMESTEP × dt where files carry no time.
    pub dt: Option<Real>,
    /// Use every K-th snapshot of the window (K ≥ 1).
    pub every: usize,
    /// (time, TIMESTEP) where the step count last started again while the time went on
    /// (a LAMMPS `reset_timestep`): the time is then t0 + (TIMESTEP − step0) × dt.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub origin: Option<(Real, u64)>,
}

/// How far (relative) a snapshot's time may fall outside an end of the window and still be
/// in it. A time is TIMESTEP × dt in binary, or an engine's own such product printed to 16
/// or 17 digits: 21000 × 2e-6 is 0.041999999999999996 and LAMMPS writes 0.03999999999999999
/// for step 20000 at dt 2e-6, so `--t-min 0.042` (`0.04`) would drop the snapshot that
/// starts the window. Those products are off by a few units in the last place (~1e-16);
/// two snapshots 1e-12 apart in relative time would be a trillion steps apart.
pub const WINDOW_EDGE: Real = 1e-12;

impl TimeWindow {
    /// The time of a snapshot at TIMESTEP `timestep`: its own `time` where the file gives
    /// one, else TIMESTEP × dt (from the `origin`, where there is one).
    pub fn time_of(&self, timestep: u64, time: Option<Real>) -> Option<Real> {
        time.or_else(|| {
            self.dt
                .map(|dt| granavg_model::step_time(timestep, dt, self.origin))
        })
    }

    /// Whether a snapshot at time `t` lies in the window (both ends inclusive, to
    /// [`WINDOW_EDGE`] of the larger of the time and the end); `None` where the window has
    /// an end and the snapshot no time.
    pub fn holds(&self, t: Option<Real>) -> Option<bool> {
        if self.t_min.is_none() && self.t_max.is_none() {
            return Some(true);
        }
        let t = t?;
        let not_below = |a: Real, b: Real| a >= b || b - a <= WINDOW_EDGE * a.abs().max(b.abs());
        Some(
            self.t_min.map_or(true, |lo| not_below(t, lo))
                && self.t_max.map_or(true, |hi| not_below(hi, t)),
        )
    }
}

/// The settings of one average.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AverageConfig {
    pub dimension: Dimension,
    pub weight: WeightScheme,
    pub branch: Branch,
    pub coordinates: Coordinates,
    /// 2D: disk height H; particle volume π a² H and averaging volume area × H.
    pub height: Real,
    /// Material density where files carry no mass.
    pub density: Option<Real>,
    /// Particle radius where files carry none.
    pub radius: Option<Real>,
    /// Tangential stiffness: ξ = −F_t / k_t instead of the files' history.
    pub kt: Option<Real>,
    pub window: TimeWindow,
    /// Number of blocks kept for standard errors (even; see `Accumulator`).
    pub blocks: usize,
    /// Whether particle volume that no volume holds is warned about. `average` turns it off
    /// where the user chose the region (`--box`, rings): what a chosen region leaves out is
    /// the choice, while the snapshot's own box leaving particles out (an open or
    /// shrink-wrapped box) is not.
    #[serde(skip)]
    pub warn_outside: bool,
    /// Whether the `_sem` columns are wanted: `average --series` averages each snapshot on
    /// its own as well, and for those one-snapshot tables the warning that every `_sem` is
    /// NaN would only repeat itself (series.csv leaves those columns out).
    #[serde(skip)]
    pub standard_errors: bool,
    /// Whether contact files were given at all: without any, a snapshot's missing contacts
    /// are the run's, and the warning says so rather than point at one snapshot.
    #[serde(skip)]
    pub contact_files: bool,
}

impl AverageConfig {
    /// Defaults of the contract: slices weights, contact branch, H = 1, all snapshots.
    pub fn new(dimension: Dimension) -> Self {
        AverageConfig {
            dimension,
            weight: WeightScheme::Slices,
            branch: Branch::Contact,
            coordinates: Coordinates::Cartesian,
            height: 1.0,
            density: None,
            radius: None,
            kt: None,
            window: TimeWindow {
                every: 1,
                ..TimeWindow::default()
            },
            blocks: 32,
            warn_outside: true,
            standard_errors: true,
            contact_files: true,
        }
    }

    /// The measure that turns a volume's `Volumes::measure` into a volume: H in 2D.
    pub fn depth(&self) -> Real {
        match self.dimension {
            Dimension::Two => self.height,
            Dimension::Three => 1.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The products of the probe that found the edge case (LAMMPS at dt 2e-6, LIGGGHTS at
    /// 4e-6, and LAMMPS' own `ITEM: TIME`), just below the ends they name, and neighbours
    /// one step away, which stay out.
    #[test]
    fn ends_hold_their_own_binary_products() {
        let w = |lo: f64, hi: f64| TimeWindow {
            t_min: Some(lo),
            t_max: Some(hi),
            dt: None,
            every: 1,
            origin: None,
        };
        let product = |steps: f64, dt: f64| std::hint::black_box(steps) * dt;
        assert!(product(21000.0, 2e-6) < 0.042 && product(17000.0, 4e-6) < 0.068);
        assert_eq!(w(0.042, 0.045).holds(Some(21000.0 * 2e-6)), Some(true));
        assert_eq!(w(0.068, 0.07).holds(Some(17000.0 * 4e-6)), Some(true));
        assert_eq!(w(0.04, 0.05).holds(Some(0.03999999999999999)), Some(true));
        assert_eq!(w(0.0, 0.009).holds(Some(900.0 * 1e-5)), Some(true));
        assert_eq!(w(0.042, 0.045).holds(Some(20999.0 * 2e-6)), Some(false));
        assert_eq!(w(0.0, 0.009).holds(Some(901.0 * 1e-5)), Some(false));
        assert_eq!(w(0.0, 0.0).holds(Some(0.0)), Some(true));
        assert_eq!(w(0.0, 0.0).holds(Some(1e-300)), Some(false));
    }
}
