//! The reproduction of Luding (2001), simulations A, B and C: from the fields that
//! `granavg average` wrote for each run, the fits, the figures, the findings, and
//! `summary.json` / `README.md`.
//!
//! This module only reads `fields.csv` files and one snapshot; the binary's
//! `granavg reproduce` runs `simulate` and `average` to make them.

use super::exp_fit::ExpFit;
use super::finding::{local_extrema, log_log_slope, mean, median, values_in, Finding, BAND, OUTER};
use super::profile::Profile;
use crate::output::figure::{self, Panel, Series, Style};
use crate::output::AtomicFile;
use serde_json::{json, Value};
use std::fmt::Write as _;
use std::path::Path;

/// The paper's numbers, runs A, B, C.
pub const PAPER_NU: [f64; 3] = [0.8084, 0.8149, 0.8194];
pub const PAPER_N_SMALL: [usize; 3] = [2511, 2545, 2555];
pub const PAPER_N_LARGE: [usize; 3] = [400, 394, 399];
pub const PAPER_V0: [f64; 3] = [0.670, 0.756, 0.788];
pub const PAPER_S: [f64; 3] = [1.662, 1.584, 1.191];

/// What is fixed across the runs.
#[derive(Debug, Clone)]
pub struct Setup {
    pub r_inner: f64,
    pub r_outer: f64,
    pub omega: f64,
    /// The paper's typical diameter d̃ (8 mm), the unit of r̃.
    pub d_tilde: f64,
    /// Normal stiffness per unit height k_n' = k_n / h.
    pub k_n_prime: f64,
    pub k_n: f64,
    pub k_t: f64,
    pub mu: f64,
    pub dt: f64,
    pub t_end: f64,
    pub window: (f64, f64),
    pub rings: usize,
    pub fit_range: (f64, f64),
}

/// The state of the packing at one snapshot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackingState {
    pub time: f64,
    /// Particle–particle contacts per particle, 2 · pairs / N.
    pub coordination: f64,
    /// Mean and largest overlap over d̃.
    pub mean_overlap: f64,
    pub max_overlap: f64,
}

/// One run's data.
#[derive(Debug, Clone)]
pub struct RunData {
    /// "A", "B" or "C".
    pub name: String,
    pub scene: String,
    pub n_small: usize,
    pub n_large: usize,
    pub nu_global: f64,
    pub snapshots: usize,
    /// The fields in `Setup::rings` rings.
    pub profile: Profile,
    /// The same fields in other numbers of rings, for the fabric figure.
    pub other_rings: Vec<(usize, Profile)>,
    /// The packing at the first and the last snapshot of the window.
    pub packing: Vec<PackingState>,
    pub sim_seconds: f64,
    pub particle_steps_per_second: f64,
    /// Whether the dumps came from an earlier complete run (the timing is that run's).
    pub reused: bool,
}

/// Everything the report says.
#[derive(Debug, Clone)]
pub struct Reproduction {
    pub setup: Setup,
    pub runs: Vec<RunData>,
    pub fits: Vec<Option<ExpFit>>,
    pub findings: Vec<Finding>,
}

/// A measurement made on one run, given its profile and r̃ of every ring.
type PerRun<'a> = &'a dyn Fn(&RunData, &[f64]) -> Result<f64, String>;

fn paper_index(name: &str) -> Option<usize> {
    ["A", "B", "C"].iter().position(|n| *n == name)
}

impl Reproduction {
    pub fn new(setup: Setup, runs: Vec<RunData>) -> Result<Reproduction, String> {
        let mut fits = Vec::new();
        for r in &runs {
            fits.push(fit_velocity(&setup, &r.profile)?);
        }
        let mut rep = Reproduction {
            setup,
            runs,
            fits,
            findings: Vec::new(),
        };
        rep.findings = rep.evaluate()?;
        Ok(rep)
    }

    /// r̃ of every ring of `p`.
    pub fn r_tilde(&self, p: &Profile) -> Result<Vec<f64>, String> {
        Ok(p.col("r")?
            .iter()
            .map(|r| (r - self.setup.r_inner) / self.setup.d_tilde)
            .collect())
    }

    fn evaluate(&self) -> Result<Vec<Finding>, String> {
        let s = &self.setup;
        let names: Vec<&str> = self.runs.iter().map(|r| r.name.as_str()).collect();
        let list = |v: &[f64], digits: usize| -> String {
            names
                .iter()
                .zip(v)
                .map(|(n, x)| format!("{n}: {x:.digits$}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut out = Vec::new();
        let per_run = |f: PerRun| -> Result<Vec<f64>, String> {
            self.runs
                .iter()
                .map(|r| f(r, &self.r_tilde(&r.profile)?))
                .collect()
        };

        // A dilated shear band, less pronounced at higher density.
        let dnu = per_run(&|r, rt| {
            Ok(mean(&values_in(&r.profile, rt, "nu", OUTER)?)
                - mean(&values_in(&r.profile, rt, "nu", BAND)?))
        })?;
        out.push(Finding {
            claim: "a dilated shear band forms next to the inner wheel".into(),
            measured: format!("ν(outer) − ν(band) = {}", list(&dnu, 4)),
            criterion: format!(
                "mean ν over r̃ ∈ [{}, {}] below the mean over r̃ ∈ [{}, {}] in every run",
                BAND.0, BAND.1, OUTER.0, OUTER.1
            ),
            holds: Some(dnu.iter().all(|d| *d > 0.0)),
        });
        out.push(Finding {
            claim: "the dilation is less pronounced for higher global density".into(),
            measured: format!("ν(outer) − ν(band) = {}", list(&dnu, 4)),
            criterion: "the dilation decreases from A to B to C".into(),
            holds: (dnu.len() == 3).then(|| dnu[0] > dnu[1] && dnu[1] > dnu[2]),
        });

        // An exponential velocity profile.
        let r2: Vec<f64> = self
            .fits
            .iter()
            .map(|f| f.map_or(f64::NAN, |f| f.r2))
            .collect();
        out.push(Finding {
            claim: "the velocity profile is exponential, v_φ/ΩR_i = v0 exp(−r̃/s), in a band a few diameters wide".into(),
            measured: format!(
                "R² of the fit = {}; s = {}",
                list(&r2, 4),
                list(&self.fits.iter().map(|f| f.map_or(f64::NAN, |f| f.s)).collect::<Vec<_>>(), 3)
            ),
            criterion: format!(
                "the fit over r̃ ∈ [{}, {}] has R² ≥ 0.95 and 0.5 ≤ s ≤ 5 in every run",
                s.fit_range.0, s.fit_range.1
            ),
            holds: Some(self.fits.iter().all(|f| f.is_some_and(|f| f.r2 >= 0.95 && (0.5..=5.0).contains(&f.s)))),
        });

        // tr σ constant while the deviator decays; σ_rφ ∝ r⁻².
        const MID: (f64, f64) = (5.0, 10.0);
        let tr_spread = per_run(&|r, rt| {
            let m: Vec<f64> = [BAND, MID, OUTER]
                .iter()
                .map(|reg| values_in(&r.profile, rt, "sigma_tr", *reg).map(|v| mean(&v)))
                .collect::<Result<_, _>>()?;
            let (lo, hi) = m
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(*x), b.max(*x))
                });
            Ok(hi / lo)
        })?;
        out.push(Finding {
            claim: "tr σ is almost constant over the cell".into(),
            measured: format!(
                "max/min of the mean tr σ over the band, middle and outer regions = {}",
                list(&tr_spread, 3)
            ),
            criterion: "max/min ≤ 1.25 in every run".into(),
            holds: Some(tr_spread.iter().all(|x| *x <= 1.25)),
        });
        let dev_decay = per_run(&|r, rt| {
            let ratio = |reg| -> Result<f64, String> {
                let dev = values_in(&r.profile, rt, "sigma_dev", reg)?;
                let tr = values_in(&r.profile, rt, "sigma_tr", reg)?;
                Ok(median(
                    &dev.iter().zip(&tr).map(|(d, t)| d / t).collect::<Vec<_>>(),
                ))
            };
            Ok(ratio(BAND)? / ratio(OUTER)?)
        })?;
        out.push(Finding {
            claim: "the deviatoric fraction σ_D/σ_V decays away from the inner ring".into(),
            measured: format!(
                "median dev σ/tr σ in the band over that in the outer region = {}",
                list(&dev_decay, 2)
            ),
            criterion: "≥ 1.5 in every run".into(),
            holds: Some(dev_decay.iter().all(|x| *x >= 1.5)),
        });
        let slope = per_run(&|r, rt| {
            let rr = r.profile.col("r")?;
            let srp = r.profile.col("sigma_rphi")?;
            Ok(log_log_slope(
                &rt.iter()
                    .zip(rr.iter().zip(srp))
                    .filter(|(t, _)| **t >= BAND.0 && **t <= OUTER.1)
                    .map(|(_, (r, v))| (*r, *v))
                    .collect::<Vec<_>>(),
            ))
        })?;
        out.push(Finding {
            claim: "the off-diagonal stress decays as r⁻² (equilibrium of torques)".into(),
            measured: format!("log-log slope of |σ_rφ| against r = {}", list(&slope, 2)),
            criterion: format!(
                "slope within −2 ± 0.3 over r̃ ∈ [{}, {}] in every run",
                BAND.0, OUTER.1
            ),
            holds: Some(slope.iter().all(|x| (x + 2.0).abs() <= 0.3)),
        });

        // Orientation: fabric tilted more than stress, stress more than ε.
        let tilt = |col: &'static str| {
            per_run(&|r, rt| {
                Ok(mean(
                    &values_in(&r.profile, rt, col, BAND)?
                        .iter()
                        .map(|a| a.abs().to_degrees())
                        .collect::<Vec<_>>(),
                ))
            })
        };
        let (tf, ts, te) = (
            tilt("fabric_angle")?,
            tilt("sigma_angle")?,
            tilt("eps_angle")?,
        );
        out.push(Finding {
            claim: "F, σ and ε are not co-linear: the fabric is tilted more than the stress, the stress more than ε".into(),
            measured: format!(
                "mean |angle| in the band, degrees: F {}; σ {}; ε {}",
                list(&tf, 1),
                list(&ts, 1),
                list(&te, 1)
            ),
            criterion: "|θ_F| > |θ_σ| > |θ_ε| in every run".into(),
            holds: Some((0..tf.len()).all(|i| tf[i] > ts[i] && ts[i] > te[i])),
        });

        // Stiffnesses against the mean field.
        let collapse = per_run(&|r, rt| {
            // Ring by ring, so a NaN in either column drops only that ring.
            let e = r.profile.col("bulk_stiffness")?;
            let f = r.profile.col("fabric_tr")?;
            let ratios: Vec<f64> = rt
                .iter()
                .zip(e.iter().zip(f))
                .filter(|(t, (e, f))| {
                    **t >= BAND.0 && **t <= OUTER.1 && e.is_finite() && f.is_finite()
                })
                .map(|(_, (e, f))| 2.0 * std::f64::consts::PI * e / s.k_n_prime / f)
                .collect();
            Ok(median(&ratios))
        })?;
        out.push(Finding {
            claim: "2πĒ/k_n' collapses on a line slightly above the mean field tr F".into(),
            measured: format!("median of (2πĒ/k_n')/tr F = {}", list(&collapse, 3)),
            criterion: "between 1.00 and 1.25 in every run".into(),
            holds: Some(collapse.iter().all(|x| *x > 1.0 && *x <= 1.25)),
        });
        let g_ratio = per_run(&|r, rt| {
            let g = |reg| -> Result<f64, String> {
                let g = values_in(&r.profile, rt, "shear_stiffness", reg)?;
                Ok(median(&g) * std::f64::consts::PI / s.k_n_prime)
            };
            Ok(g(OUTER)? / g(BAND)?)
        })?;
        out.push(Finding {
            claim: "the shear stiffness G grows far above the mean field outside the shear band"
                .into(),
            measured: format!(
                "median πG/k_n' outside over that in the band = {}",
                list(&g_ratio, 2)
            ),
            criterion: "≥ 3 in every run".into(),
            holds: Some(g_ratio.iter().all(|x| *x >= 3.0)),
        });
        let mu_c = per_run(&|r, rt| {
            Ok(median(&values_in(
                &r.profile,
                rt,
                "torque_resistance",
                (BAND.0, OUTER.1),
            )?))
        })?;
        out.push(Finding {
            claim: "the torque resistance μ_c grows with density".into(),
            measured: format!("median μ_c over the cell = {}", list(&mu_c, 4)),
            criterion: "increases from A to B to C".into(),
            holds: (mu_c.len() == 3).then(|| mu_c[0] < mu_c[1] && mu_c[1] < mu_c[2]),
        });

        // ω*: oscillation from one layer to the next near the wheel.
        let wavelength = per_run(&|r, rt| {
            let w = r.profile.col("omega_star_z")?;
            let pts: Vec<(f64, f64)> = rt
                .iter()
                .zip(w)
                .filter(|(t, v)| **t >= BAND.0 && **t <= 6.0 && v.is_finite())
                .map(|(t, v)| (*t, *v))
                .collect();
            Ok(dominant_wavelength(&pts))
        })?;
        let extrema = per_run(&|r, rt| {
            Ok(local_extrema(&values_in(&r.profile, rt, "omega_star_z", (BAND.0, 6.0))?) as f64)
        })?;
        out.push(Finding {
            claim: "ω* oscillates from one disk layer to the next near the inner wheel".into(),
            measured: format!(
                "dominant wavelength of ω*(r̃) over r̃ ∈ [{}, 6], in d̃ = {} ({} local extrema)",
                BAND.0,
                list(&wavelength, 2),
                list(&extrema, 0)
            ),
            criterion:
                "a sign that alternates from layer to layer has a wavelength of two layers: \
                        1.2–2.4 d̃ (layers √3/2 d to d apart, d ≈ 1.03 d̃), in every run"
                    .into(),
            holds: Some(wavelength.iter().all(|x| (1.2..=2.4).contains(x))),
        });
        Ok(out)
    }

    /// Writes every figure into `dir`; returns their file names with captions.
    pub fn figures(&self, dir: &Path) -> Result<Vec<(String, String)>, String> {
        let s = &self.setup;
        let mut out = Vec::new();
        let mut put =
            |name: &str, caption: &str, panels: &[Panel], size: (u32, u32)| -> Result<(), String> {
                figure::write(&dir.join(name), panels, size)?;
                out.push((name.to_string(), caption.to_string()));
                Ok(())
            };
        let rt_col =
            |p: &Profile, col: &str, f: &dyn Fn(f64) -> f64| -> Result<Vec<(f64, f64)>, String> {
                Ok(self
                    .r_tilde(p)?
                    .into_iter()
                    .zip(p.col(col)?.iter().map(|v| f(*v)))
                    .collect())
            };
        let label = |r: &RunData| format!("{} (ν̄ = {:.4})", r.name, r.nu_global);
        let id = |v: f64| v;
        // One series per run: profile column `col` through `f` against r̃.
        let per_run = |p: &mut Panel,
                       col: &str,
                       f: &dyn Fn(f64) -> f64,
                       style: Style|
         -> Result<(), String> {
            for (i, r) in self.runs.iter().enumerate() {
                p.series
                    .push(Series::new(label(r), rt_col(&r.profile, col, f)?, style, i));
            }
            Ok(())
        };

        // Fig. 2: ν(r̃).
        let mut p = Panel::new("volume fraction", "r̃ = (r − R_i)/d̃", "ν");
        per_run(&mut p, "nu", &id, Style::LinePoints)?;
        put(
            "fig2_volume_fraction.svg",
            "ν against r̃ for A, B, C (paper Fig. 2)",
            &[p],
            (720, 460),
        )?;

        // Fig. 3: v_φ/ΩR_i with fits, log scale.
        let scale = 1.0 / (s.omega * s.r_inner);
        let mut p = Panel::new("tangential velocity", "r̃", "v_φ / Ω R_i");
        p.y_log = true;
        p.y_range = Some((1e-4, 1.5));
        for (i, (r, f)) in self.runs.iter().zip(&self.fits).enumerate() {
            let err: Vec<f64> = r
                .profile
                .col("v_phi_sem")?
                .iter()
                .map(|e| e * scale)
                .collect();
            p.series.push(
                Series::new(
                    label(r),
                    rt_col(&r.profile, "v_phi", &|v| v * scale)?,
                    Style::Points,
                    i,
                )
                .with_errors(err),
            );
            if let Some(f) = f {
                let line: Vec<(f64, f64)> = (0..=60)
                    .map(|k| {
                        let x = s.fit_range.0 + (s.fit_range.1 - s.fit_range.0) * k as f64 / 60.0;
                        (x, f.eval(x))
                    })
                    .collect();
                p.series.push(Series::new(
                    format!("fit {}: v0 = {:.3}, s = {:.3}", r.name, f.v0, f.s),
                    line,
                    Style::Line,
                    i,
                ));
            }
        }
        put(
            "fig3_velocity.svg",
            "v_φ/ΩR_i against r̃ with the exponential fits over r̃ ∈ [0.25, 8.1] (paper Fig. 3)",
            &[p],
            (720, 480),
        )?;

        // Fig. 4: tr F and dev F/tr F for several numbers of rings (run B, or the first).
        let b = self
            .runs
            .iter()
            .find(|r| r.name == "B")
            .unwrap_or(&self.runs[0]);
        let mut sets: Vec<(usize, &Profile)> = b.other_rings.iter().map(|(n, p)| (*n, p)).collect();
        sets.push((s.rings, &b.profile));
        sets.sort_by_key(|x| x.0);
        let mut p1 = Panel::new(&format!("tr F (run {})", b.name), "r (m)", "tr F");
        let mut p2 = Panel::new(
            &format!("dev F / tr F (run {})", b.name),
            "r (m)",
            "dev F / tr F",
        );
        for (i, (n, prof)) in sets.iter().enumerate() {
            let r = prof.col("r")?;
            let tr = prof.col("fabric_tr")?;
            let dev = prof.col("fabric_dev")?;
            p1.series.push(Series::new(
                format!("{n} rings"),
                r.iter().copied().zip(tr.iter().copied()).collect(),
                Style::Line,
                i,
            ));
            p2.series.push(Series::new(
                format!("{n} rings"),
                r.iter()
                    .copied()
                    .zip(dev.iter().zip(tr).map(|(d, t)| d / t))
                    .collect(),
                Style::Line,
                i,
            ));
        }
        put(
            "fig4_fabric.svg",
            "tr F and dev F/tr F against r for several numbers of rings (paper Fig. 4)",
            &[p1, p2],
            (520, 420),
        )?;

        // Fig. 5: stress components, log-log, with the r⁻² line.
        let mut p = Panel::new(
            &format!("static stress (run {})", b.name),
            "r (m)",
            "σ (N/m², h = 1 m)",
        );
        p.x_log = true;
        p.y_log = true;
        let r = b.profile.col("r")?;
        for (i, (col, name, sign)) in [
            ("sigma_rr", "σ_rr", 1.0),
            ("sigma_phiphi", "σ_φφ", 1.0),
            ("sigma_rphi", "|σ_rφ|", -1.0),
            ("sigma_phir", "|σ_φr|", -1.0),
        ]
        .iter()
        .enumerate()
        {
            let v = b.profile.col(col)?;
            let pts = r
                .iter()
                .copied()
                .zip(v.iter().map(|x| if *sign < 0.0 { x.abs() } else { *x }))
                .collect();
            p.series.push(Series::new(*name, pts, Style::Points, i));
        }
        // The r⁻² line through |σ_rφ| (least squares of ln|σ_rφ| + 2 ln r).
        let rt = self.r_tilde(&b.profile)?;
        let c: Vec<f64> = rt
            .iter()
            .zip(r.iter().zip(b.profile.col("sigma_rphi")?))
            .filter(|(t, (_, v))| **t >= BAND.0 && **t <= OUTER.1 && v.is_finite() && **v != 0.0)
            .map(|(_, (r, v))| v.abs().ln() + 2.0 * r.ln())
            .collect();
        let c = mean(&c).exp();
        let line: Vec<(f64, f64)> = (0..=40)
            .map(|k| {
                let x = s.r_inner + (s.r_outer - s.r_inner) * k as f64 / 40.0;
                (x, c / (x * x))
            })
            .collect();
        p.series
            .push(Series::new(format!("{c:.3e} / r²"), line, Style::Line, 5));
        put("fig5_stress.svg", "static stress components against r, log-log, with the r⁻² line for the off-diagonal terms (paper Fig. 5)", &[p], (720, 480))?;

        // Orientations of F, σ, ε.
        let mut p = Panel::new(
            &format!("tensor orientations (run {})", b.name),
            "r̃",
            "angle of the major eigenvector from radial (deg)",
        );
        for (i, (col, name)) in [
            ("fabric_angle", "F"),
            ("sigma_angle", "σ"),
            ("eps_angle", "ε"),
        ]
        .iter()
        .enumerate()
        {
            p.series.push(Series::new(
                *name,
                rt_col(&b.profile, col, &|a: f64| a.to_degrees())?,
                Style::LinePoints,
                i,
            ));
        }
        put(
            "fig_orientation.svg",
            "orientation angles of F, σ and ε against r̃ (paper §4.5, data not shown there)",
            &[p],
            (720, 460),
        )?;

        // Fig. 6: −ω, −ω_c, the fit's −ω_c; and ω* for all runs.
        let mut p1 = Panel::new(&format!("angular velocities (run {})", b.name), "r̃", "1/s");
        p1.series.push(Series::new(
            "−ω",
            rt_col(&b.profile, "omega_z", &|v| -v)?,
            Style::Line,
            0,
        ));
        p1.series.push(Series::new(
            "−ω_c",
            rt_col(&b.profile, "omega_c_z", &|v| -v)?,
            Style::Points,
            1,
        ));
        if let Some(f) = self
            .runs
            .iter()
            .position(|r| std::ptr::eq(r, b))
            .and_then(|i| self.fits[i])
        {
            let line: Vec<(f64, f64)> = (0..=80)
                .map(|k| {
                    let x = 0.25 + 12.0 * k as f64 / 80.0;
                    let rr = s.r_inner + x * s.d_tilde;
                    let v = s.omega * s.r_inner * f.eval(x);
                    (x, -0.5 * v * (1.0 / rr - 1.0 / (f.s * s.d_tilde)))
                })
                .collect();
            p1.series.push(Series::new(
                "−ω_c from the fit of v_φ",
                line,
                Style::Line,
                2,
            ));
        }
        let mut p2 = Panel::new("excess rotation", "r̃", "−ω* (1/s)");
        p2.x_range = Some((0.0, 8.0));
        per_run(&mut p2, "omega_star_z", &|v| -v, Style::Line)?;
        put("fig6_spin.svg", "−ω, −ω_c and −ω_c from the velocity fit (run B), and −ω* near the wheel for all runs (paper Fig. 6 and its inset)", &[p1, p2], (560, 440))?;

        // Fig. 7 and 8: stiffnesses against tr F.
        let two_pi = 2.0 * std::f64::consts::PI;
        let mut p7 = Panel::new("bulk stiffness", "tr F", "2π Ē / k_n'");
        let mut p8 = Panel::new("shear stiffness", "tr F", "π G / k_n'");
        p8.y_log = true;
        let (mut f_lo, mut f_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for (i, r) in self.runs.iter().enumerate() {
            let tr = r.profile.col("fabric_tr")?;
            for v in tr.iter().filter(|v| v.is_finite()) {
                f_lo = f_lo.min(*v);
                f_hi = f_hi.max(*v);
            }
            let e = r.profile.col("bulk_stiffness")?;
            let g = r.profile.col("shear_stiffness")?;
            p7.series.push(Series::new(
                label(r),
                tr.iter()
                    .copied()
                    .zip(e.iter().map(|e| two_pi * e / s.k_n_prime))
                    .collect(),
                Style::Points,
                i,
            ));
            p8.series.push(Series::new(
                label(r),
                tr.iter()
                    .copied()
                    .zip(g.iter().map(|g| std::f64::consts::PI * g / s.k_n_prime))
                    .collect(),
                Style::Points,
                i,
            ));
        }
        if f_lo.is_finite() {
            let line = vec![(f_lo, f_lo), (f_hi, f_hi)];
            p7.series.push(Series::new(
                "mean field 2πĒ/k_n' = tr F",
                line.clone(),
                Style::Line,
                5,
            ));
            p8.series
                .push(Series::new("identity", line, Style::Line, 5));
        }
        put(
            "fig7_bulk_stiffness.svg",
            "2πĒ/k_n' against tr F, one point per ring, with the mean-field line (paper Fig. 7)",
            &[p7],
            (720, 480),
        )?;
        put(
            "fig8_shear_stiffness.svg",
            "πG/k_n' against tr F, one point per ring, with the identity (paper Fig. 8)",
            &[p8],
            (720, 480),
        )?;

        // Fig. 9: μ_c(r̃).
        let mut p = Panel::new("torque resistance", "r̃", "μ_c = |M|/|κ|");
        p.y_log = true;
        per_run(&mut p, "torque_resistance", &id, Style::LinePoints)?;
        put(
            "fig9_torque_resistance.svg",
            "μ_c against r̃ (paper Fig. 9)",
            &[p],
            (720, 460),
        )?;
        Ok(out)
    }

    /// `summary.json`: one object per run with the paper's keys.
    pub fn summary_json(&self) -> Value {
        let mut m = serde_json::Map::new();
        for (r, f) in self.runs.iter().zip(&self.fits) {
            let num = |x: Option<f64>| {
                x.filter(|v| v.is_finite())
                    .map_or(Value::Null, |v| json!(v))
            };
            m.insert(
                r.name.clone(),
                json!({
                    "n_small": r.n_small,
                    "n_large": r.n_large,
                    "nu_global": num(Some(r.nu_global)),
                    "v0": num(f.map(|f| f.v0)),
                    "s": num(f.map(|f| f.s)),
                    "v0_err": num(f.map(|f| f.v0_err)),
                    "s_err": num(f.map(|f| f.s_err)),
                }),
            );
        }
        Value::Object(m)
    }

    /// The comparison table, paper beside ours, in markdown.
    pub fn table_markdown(&self) -> String {
        let mut t = String::from(
            "| run | N_small paper / ours | N_large paper / ours | ν̄ paper / ours | v0 paper / ours | s paper / ours |\n|---|---|---|---|---|---|\n",
        );
        for (r, f) in self.runs.iter().zip(&self.fits) {
            let Some(i) = paper_index(&r.name) else {
                continue;
            };
            let fit = |g: fn(&ExpFit) -> (f64, f64)| {
                f.map_or("no fit".to_string(), |f| {
                    let (v, e) = g(&f);
                    format!("{v:.3} ± {e:.3}")
                })
            };
            let _ = writeln!(
                t,
                "| {} | {} / {} | {} / {} | {:.4} / {:.4} | {:.3} / {} | {:.3} / {} |",
                r.name,
                PAPER_N_SMALL[i],
                r.n_small,
                PAPER_N_LARGE[i],
                r.n_large,
                PAPER_NU[i],
                r.nu_global,
                PAPER_V0[i],
                fit(|f| (f.v0, f.v0_err)),
                PAPER_S[i],
                fit(|f| (f.s, f.s_err)),
            );
        }
        t
    }

    pub fn findings_markdown(&self) -> String {
        let mut t = String::from(
            "| the paper finds | ours shows it? | measured | criterion |\n|---|---|---|---|\n",
        );
        for f in &self.findings {
            let _ = writeln!(
                t,
                "| {} | {} | {} | {} |",
                f.claim,
                match f.holds {
                    Some(true) => "yes",
                    Some(false) => "**no**",
                    None => "not tested (needs runs A, B and C)",
                },
                f.measured,
                f.criterion
            );
        }
        t
    }
}

/// The velocity fit of one run over the setup's r̃ range.
fn fit_velocity(s: &Setup, p: &Profile) -> Result<Option<ExpFit>, String> {
    let r = p.col("r")?;
    let v = p.col("v_phi")?;
    let pts: Vec<(f64, f64)> = r
        .iter()
        .zip(v)
        .map(|(r, v)| ((r - s.r_inner) / s.d_tilde, v / (s.omega * s.r_inner)))
        .filter(|(x, _)| *x >= s.fit_range.0 && *x <= s.fit_range.1)
        .collect();
    Ok(ExpFit::fit(&pts))
}

/// The wavelength (in units of x) of the strongest Fourier component of y(x) after its
/// mean and linear trend are removed; the points are assumed evenly spaced.
pub fn dominant_wavelength(pts: &[(f64, f64)]) -> f64 {
    let n = pts.len();
    if n < 8 {
        return f64::NAN;
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n as f64;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n as f64;
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let slope = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / sxx;
    let y: Vec<f64> = pts.iter().map(|p| p.1 - my - slope * (p.0 - mx)).collect();
    let length = (pts[n - 1].0 - pts[0].0) * n as f64 / (n - 1) as f64;
    let mut best = (0.0, f64::NAN);
    // Periods from half the range down to two samples, on a finer grid of frequencies
    // than the DFT's own, so the peak is not quantised to length/k.
    let (k_lo, k_hi) = (2.0, n as f64 / 2.0);
    let steps = 400;
    for i in 0..=steps {
        let k = k_lo + (k_hi - k_lo) * i as f64 / steps as f64;
        let w = 2.0 * std::f64::consts::PI * k / length;
        let (c, sn) = pts.iter().zip(&y).fold((0.0, 0.0), |(c, sn), (p, y)| {
            (c + y * (w * p.0).cos(), sn + y * (w * p.0).sin())
        });
        let power = c * c + sn * sn;
        if power > best.0 {
            best = (power, length / k);
        }
    }
    best.1
}

/// Writes `summary.json`.
pub fn write_json(path: &Path, v: &Value) -> Result<(), String> {
    let text = serde_json::to_string_pretty(v).map_err(|e| e.to_string())? + "\n";
    AtomicFile::write_all(path, text.as_bytes()).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dominant_wavelength_of_a_known_wave() {
        let pts: Vec<(f64, f64)> = (0..60)
            .map(|i| {
                let x = 0.5 + 0.125 * i as f64;
                (x, 0.3 * x + (2.0 * std::f64::consts::PI * x / 1.1).sin())
            })
            .collect();
        let l = dominant_wavelength(&pts);
        assert!((l - 1.1).abs() < 0.02, "{l}");
    }

    fn synthetic(name: &str, v0: f64, s: f64, setup: &Setup) -> RunData {
        let n = 150;
        let dr = (setup.r_outer - setup.r_inner) / n as f64;
        let r: Vec<f64> = (0..n)
            .map(|i| setup.r_inner + (i as f64 + 0.5) * dr)
            .collect();
        let rt: Vec<f64> = r
            .iter()
            .map(|r| (r - setup.r_inner) / setup.d_tilde)
            .collect();
        let v: Vec<f64> = rt
            .iter()
            .map(|x| setup.omega * setup.r_inner * v0 * (-x / s).exp())
            .collect();
        let cols = vec![
            ("r", r.clone()),
            ("v_phi", v),
            ("v_phi_sem", vec![0.0; n]),
            (
                "nu",
                rt.iter().map(|x| 0.8 - 0.05 * (-x / 3.0).exp()).collect(),
            ),
            ("sigma_tr", vec![100.0; n]),
            (
                "sigma_dev",
                rt.iter().map(|x| 50.0 * (-x / 4.0).exp()).collect(),
            ),
            ("sigma_rr", vec![50.0; n]),
            ("sigma_phiphi", vec![50.0; n]),
            ("sigma_rphi", r.iter().map(|r| -0.1 / (r * r)).collect()),
            ("sigma_phir", r.iter().map(|r| -0.1 / (r * r)).collect()),
            ("fabric_tr", vec![3.0; n]),
            ("fabric_dev", vec![0.3; n]),
            ("fabric_angle", vec![0.5; n]),
            ("sigma_angle", vec![0.4; n]),
            ("eps_angle", vec![0.3; n]),
            ("omega_z", vec![-0.01; n]),
            ("omega_c_z", vec![-0.01; n]),
            (
                "omega_star_z",
                rt.iter()
                    // The sign alternates from one layer (0.85 d̃) to the next.
                    .map(|x| 0.01 * (std::f64::consts::PI * x / 0.85).sin())
                    .collect(),
            ),
            (
                "bulk_stiffness",
                vec![1.1 * 3.0 * setup.k_n_prime / (2.0 * std::f64::consts::PI); n],
            ),
            (
                "shear_stiffness",
                rt.iter().map(|x| 1e3 * (1.0 + x * x)).collect(),
            ),
            ("torque_resistance", vec![1.0; n]),
        ];
        RunData {
            name: name.into(),
            scene: format!("couette-{name}"),
            n_small: 1,
            n_large: 1,
            nu_global: 0.8,
            snapshots: 1,
            profile: Profile::from_columns(cols),
            other_rings: Vec::new(),
            packing: Vec::new(),
            sim_seconds: 0.0,
            particle_steps_per_second: 0.0,
            reused: false,
        }
    }

    fn setup() -> Setup {
        Setup {
            r_inner: 0.1,
            r_outer: 0.251115,
            omega: 0.1,
            d_tilde: 0.008,
            k_n_prime: 1e4,
            k_n: 1e4,
            k_t: 5e3,
            mu: 0.45,
            dt: 1e-4,
            t_end: 240.0,
            window: (180.0, 239.0),
            rings: 150,
            fit_range: (0.25, 8.1),
        }
    }

    /// Synthetic profiles built to have (or lack) each property: the fits return the
    /// parameters they were made with, and every finding is judged as constructed.
    #[test]
    fn fits_and_findings_on_synthetic_profiles() {
        let s = setup();
        let runs = vec![
            synthetic("A", 0.67, 1.662, &s),
            synthetic("B", 0.756, 1.584, &s),
            synthetic("C", 0.788, 1.191, &s),
        ];
        let rep = Reproduction::new(s, runs).unwrap();
        for (f, (v0, sv)) in rep.fits.iter().zip(PAPER_V0.iter().zip(PAPER_S)) {
            let f = f.unwrap();
            assert!(
                (f.v0 - v0).abs() < 1e-10 && (f.s - sv).abs() < 1e-10,
                "{f:?}"
            );
        }
        let holds = |claim: &str| {
            rep.findings
                .iter()
                .find(|f| f.claim.contains(claim))
                .unwrap()
                .holds
                .expect("tested with three runs")
        };
        assert!(holds("dilated shear band"));
        assert!(
            !holds("less pronounced"),
            "all three synthetic runs dilate equally"
        );
        assert!(holds("exponential"));
        assert!(holds("tr σ is almost constant"));
        assert!(holds("deviatoric fraction"));
        assert!(holds("r⁻²"));
        assert!(holds("not co-linear"));
        assert!(holds("slightly above the mean field"));
        assert!(holds("shear stiffness G"));
        assert!(!holds("torque resistance"), "μ_c is the same in all three");
        assert!(holds("oscillates"));
        // With one run the trends from A to B to C are not tested (probe 15: they said no).
        let one = Reproduction::new(
            rep.setup.clone(),
            vec![synthetic("A", 0.67, 1.662, &rep.setup)],
        )
        .unwrap();
        for f in &one.findings {
            let across = f.criterion.contains("from A to B to C");
            assert_eq!(f.holds.is_none(), across, "{}", f.claim);
        }
        assert!(one
            .findings_markdown()
            .contains("| not tested (needs runs A, B and C) |"));
        let j = rep.summary_json();
        assert_eq!(j["B"]["n_small"], 1);
        assert!((j["C"]["s"].as_f64().unwrap() - 1.191).abs() < 1e-10);
        assert!(j["A"]["v0_err"].as_f64().unwrap() < 1e-10);
    }
}
