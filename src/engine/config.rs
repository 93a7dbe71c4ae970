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
}

impl TimeWindow {
    /// The time of a snapshot at TIMESTEP `timestep`: its own `time` where the file gives
    /// one, else TIMESTEP × dt.
    pub fn time_of(&self, timestep: u64, time: Option<Real>) -> Option<Real> {
        time.or_else(|| self.dt.map(|dt| timestep as Real * dt))
    }

    /// Whether a snapshot at time `t` lies in the window (both ends inclusive); `None`
    /// where the window has an end and the snapshot no time.
    pub fn holds(&self, t: Option<Real>) -> Option<bool> {
        if self.t_min.is_none() && self.t_max.is_none() {
            return Some(true);
        }
        let t = t?;
        Some(self.t_min.map_or(true, |lo| t >= lo) && self.t_max.map_or(true, |hi| t <= hi))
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
