//! The result of an average: one row per volume, named and united columns.

use super::accumulator::standard_error;
use super::config::AverageConfig;
use super::fields::{Deriver, VolumeFields};
use super::tensor::{deviator_of, norm_of, orientation_of, ratio, trace, Eigen};
use super::warnings::{volume_list, Warnings};
use granavg_model::{Dimension, Matrix, Real, Vector};
use rayon::prelude::*;

/// Name, unit and meaning of one column.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ColumnSpec {
    pub name: String,
    pub unit: String,
    pub description: String,
}

/// What a table was made from, for provenance.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TableMeta {
    pub snapshots_used: u64,
    /// Time of the first and last snapshot used, where known.
    pub time_window: Option<[Real; 2]>,
    /// The least and greatest TIMESTEP of the snapshots used: known also where their times
    /// are not (no `--dt`, no `ITEM: TIME`).
    pub timestep_window: Option<[u64; 2]>,
    pub dimension: usize,
    pub axis_names: [String; 3],
    pub config: AverageConfig,
    /// Snapshots per block of the standard errors.
    pub block_len: u64,
    /// Number of complete blocks the standard errors come from.
    pub blocks: usize,
}

/// Rows of fields, one per volume: `leading` columns (bin, bounds, centre), then the
/// fields, then a `<field>_sem` column for each field.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FieldTable {
    pub columns: Vec<ColumnSpec>,
    /// Number of leading (geometry) columns.
    pub leading: usize,
    /// Number of field columns (as many `_sem` columns follow them).
    pub fields: usize,
    pub rows: Vec<Vec<Real>>,
    pub warnings: Vec<String>,
    pub meta: TableMeta,
}

type Getter = Box<dyn Fn(&VolumeFields) -> Real + Send + Sync>;

struct Field {
    spec: ColumnSpec,
    get: Getter,
}

fn spec(name: String, unit: &str, description: String) -> ColumnSpec {
    ColumnSpec {
        name,
        unit: unit.to_string(),
        description,
    }
}

/// The field columns for dimension `dim` and axis names `an`, in contract order.
fn field_columns(dim: Dimension, an: [&'static str; 3]) -> Vec<Field> {
    let d = dim.count();
    let comps: Vec<usize> = (0..d).collect();
    let ang: Vec<usize> = if d == 2 { vec![2] } else { vec![0, 1, 2] };
    let mut out: Vec<Field> = Vec::new();
    let scalar =
        |out: &mut Vec<Field>, name: &str, unit: &str, desc: &str, f: fn(&VolumeFields) -> Real| {
            out.push(Field {
                spec: spec(name.to_string(), unit, desc.to_string()),
                get: Box::new(f),
            });
        };
    let vector = |out: &mut Vec<Field>,
                  name: &str,
                  unit: &str,
                  desc: &str,
                  which: &[usize],
                  f: fn(&VolumeFields) -> Vector| {
        for &a in which {
            out.push(Field {
                spec: spec(
                    format!("{name}_{}", an[a]),
                    unit,
                    format!("{desc}, {} component", an[a]),
                ),
                get: Box::new(move |vf| f(vf)[a]),
            });
        }
    };
    let tensor = |out: &mut Vec<Field>,
                  name: &str,
                  unit: &str,
                  desc: &str,
                  rows: &[usize],
                  cols: &[usize],
                  f: fn(&VolumeFields) -> Matrix| {
        for &a in rows {
            for &b in cols {
                out.push(Field {
                    spec: spec(
                        format!("{name}_{}{}", an[a], an[b]),
                        unit,
                        format!(
                            "{desc}, component {}{} (row {}, column {})",
                            an[a], an[b], an[a], an[b]
                        ),
                    ),
                    get: Box::new(move |vf| f(vf)[(a, b)]),
                });
            }
        }
    };
    scalar(&mut out, "nu", "1", "volume fraction", |f| f.nu);
    scalar(
        &mut out,
        "rho",
        "kg/m^3",
        "density (sum of w m over the volume)",
        |f| f.rho,
    );
    vector(&mut out, "flux", "m/s", "flux density nu v", &comps, |f| {
        f.flux
    });
    vector(&mut out, "v", "m/s", "velocity flux/nu", &comps, |f| f.v);
    vector(
        &mut out,
        "mom",
        "kg/(m^2 s)",
        "momentum density rho v",
        &comps,
        |f| f.mom,
    );
    scalar(
        &mut out,
        "ekin",
        "J/m^3",
        "kinetic energy density 1/2 rho v^2",
        |f| f.ekin,
    );
    tensor(
        &mut out,
        "sigdyn",
        "Pa",
        "dynamic stress rho v v",
        &comps,
        &comps,
        |f| f.sigdyn,
    );
    tensor(
        &mut out,
        "sigma",
        "Pa",
        "static stress -(1/V) sum w sum f l, compression positive, force index first",
        &comps,
        &comps,
        |f| f.sigma,
    );
    tensor(
        &mut out,
        "fabric",
        "1",
        "fabric tensor (1/V) sum w V^p sum n n",
        &comps,
        &comps,
        |f| f.fabric,
    );
    tensor(&mut out, "eps", "1", "elastic deformation gradient [(1/V) sum w V^p/a^2 sum Delta l] . F^-1, compression positive", &comps, &comps, |f| f.eps);
    vector(
        &mut out,
        "spin",
        "rad/s",
        "spin density nu omega",
        &ang,
        |f| f.spin,
    );
    vector(
        &mut out,
        "omega",
        "rad/s",
        "mean particle spin spin/nu",
        &ang,
        |f| f.omega,
    );
    tensor(
        &mut out,
        "couple",
        "N/m",
        "couple stress -(1/V) sum w sum (l x f) l",
        &ang,
        &comps,
        |f| f.couple,
    );
    tensor(
        &mut out,
        "kappa",
        "m",
        "elastic curvature [(1/V) sum w V^p/a^2 sum (l x Delta) l] . F^-1",
        &ang,
        &comps,
        |f| f.kappa,
    );
    tensor(
        &mut out,
        "gradv",
        "1/s",
        "velocity gradient d v_B / d x_A (physical components)",
        &comps,
        &comps,
        |f| f.gradv,
    );
    tensor(
        &mut out,
        "D",
        "1/s",
        "deformation rate (gradv + gradv^T)/2",
        &comps,
        &comps,
        |f| f.d,
    );
    tensor(
        &mut out,
        "W",
        "1/s",
        "continuum rotation rate (gradv_AB - gradv_BA)/2",
        &comps,
        &comps,
        |f| f.w,
    );
    vector(
        &mut out,
        "omega_c",
        "rad/s",
        "continuum rotation (W_yz, W_zx, W_xy)",
        &ang,
        |f| f.omega_c,
    );
    vector(
        &mut out,
        "omega_star",
        "rad/s",
        "excess rotation omega - omega_c",
        &ang,
        |f| f.omega_star,
    );
    type TensorOf = fn(&VolumeFields) -> Matrix;
    type EigenOf = fn(&VolumeFields) -> &Eigen;
    let invariants: [(&str, &str, TensorOf, EigenOf); 3] = [
        ("fabric", "1", |f| f.fabric, |f| &f.fabric_eigen),
        ("sigma", "Pa", |f| f.sigma, |f| &f.sigma_eigen),
        ("eps", "1", |f| f.eps, |f| &f.eps_eigen),
    ];
    for (name, unit, f, e) in invariants {
        out.push(Field {
            spec: spec(format!("{name}_tr"), unit, format!("trace of {name}")),
            get: Box::new(move |vf| trace(&f(vf), d)),
        });
        out.push(Field {
            spec: spec(
                format!("{name}_dev"),
                unit,
                format!("deviator of {name}: lambda_max - lambda_min of its symmetric part"),
            ),
            get: Box::new(move |vf| deviator_of(e(vf), d)),
        });
        out.push(Field {
            spec: spec(
                format!("{name}_angle"),
                "rad",
                match d {
                    2 => format!(
                        "angle of the major eigenvector of {name} from the {} axis, in (-pi/2, pi/2]",
                        an[0]
                    ),
                    _ => format!(
                        "angle from the {} axis of the projection of the major eigenvector of {name} on the {}{} plane, in (-pi/2, pi/2]",
                        an[0], an[0], an[1]
                    ),
                },
            ),
            get: Box::new(move |vf| orientation_of(e(vf), d)),
        });
    }
    out.push(Field {
        spec: spec("bulk_stiffness".into(), "Pa", "tr sigma / tr eps".into()),
        get: Box::new(move |vf| {
            stiffness(trace(&vf.sigma, d), trace(&vf.eps, d), &vf.eps_eigen, d)
        }),
    });
    out.push(Field {
        spec: spec("shear_stiffness".into(), "Pa", "dev sigma / dev eps".into()),
        get: Box::new(move |vf| {
            stiffness(
                deviator_of(&vf.sigma_eigen, d),
                deviator_of(&vf.eps_eigen, d),
                &vf.eps_eigen,
                d,
            )
        }),
    });
    let (ang2, comps2) = (ang.clone(), comps.clone());
    out.push(Field {
        spec: spec(
            "torque_resistance".into(),
            "Pa",
            "|couple| / |kappa| (Frobenius norms of the written components)".into(),
        ),
        get: Box::new(move |vf| {
            ratio(
                norm_of(&vf.couple, &ang2, &comps2),
                norm_of(&vf.kappa, &ang2, &comps2),
            )
        }),
    });
    scalar(
        &mut out,
        "contacts",
        "1",
        "contacts counted in the volume (sum over its particles of w times their contacts)",
        |f| f.contacts,
    );
    out
}

/// `num / den` where `den` is more than rounding noise of ε's own size: an isotropic ε
/// has a deviator of 1e-17 or so, and dividing by it would make up a huge stiffness.
fn stiffness(num: Real, den: Real, (l, _): &Eigen, d: usize) -> Real {
    let scale = l[..d].iter().map(|x| x.abs()).fold(0.0, Real::max);
    if den.abs() > STIFFNESS_NOISE * scale {
        ratio(num, den)
    } else {
        Real::NAN
    }
}

/// Relative size below which a trace or deviator of ε counts as zero.
pub const STIFFNESS_NOISE: Real = 1e-9;

impl FieldTable {
    /// The table from mean sums and block-mean sums (each volumes × `layout::WIDTH`;
    /// with fewer than two blocks only their number is read).
    pub fn build(
        deriver: &Deriver,
        mean: &[Real],
        blocks: &[Vec<Real>],
        warnings: &mut Warnings,
    ) -> FieldTable {
        let volumes = deriver.volumes;
        let config = deriver.config;
        let n = volumes.len();
        let an = volumes.axis_names();
        let fields = field_columns(config.dimension, an);
        let mut columns = vec![spec(
            "bin".into(),
            "1",
            "index of the averaging volume".into(),
        )];
        if n > 0 {
            for (name, _) in volumes.describe(0) {
                let unit = if name.starts_with("phi") { "rad" } else { "m" };
                let description = format!("volume geometry: {name}");
                columns.push(spec(name, unit, description));
            }
        }
        let leading = columns.len();
        columns.extend(fields.iter().map(|f| f.spec.clone()));
        columns.extend(fields.iter().map(|f| {
            spec(
                format!("{}_sem", f.spec.name),
                &f.spec.unit,
                format!("standard error of {} from block averages", f.spec.name),
            )
        }));
        let vf = deriver.derive(mean);
        // One flat volumes × fields table per block, not a vector per volume. A standard
        // error needs two blocks: with fewer, every `_sem` is NaN whatever the block
        // values, so they are not derived (for a one-snapshot run that was half of
        // `finish`).
        let nf = fields.len();
        let sem_blocks = if blocks.len() < 2 { &[][..] } else { blocks };
        let block_values: Vec<Vec<Real>> = sem_blocks
            .par_iter()
            .map(|b| {
                let mut values = Vec::with_capacity(n * nf);
                for f in &deriver.derive(b) {
                    values.extend(fields.iter().map(|c| (c.get)(f)));
                }
                values
            })
            .collect();
        if blocks.len() < 2 && config.standard_errors {
            warnings.push(format!(
                "only {} complete block(s) of snapshots: every _sem column is NaN (standard errors need at least 2)",
                blocks.len()
            ));
        }
        // Rows on their own, in parallel, collected in volume order.
        let width = columns.len();
        let rows: Vec<Vec<Real>> = vf
            .par_iter()
            .enumerate()
            .map_init(
                || Vec::with_capacity(blocks.len()),
                |scratch, (v, f)| {
                    let mut row = Vec::with_capacity(width);
                    row.push(v as Real);
                    row.extend(volumes.describe(v).into_iter().map(|(_, x)| x));
                    row.extend(fields.iter().map(|c| (c.get)(f)));
                    for c in 0..nf {
                        scratch.clear();
                        scratch.extend(block_values.iter().map(|b| b[v * nf + c]));
                        row.push(standard_error(scratch));
                    }
                    row
                },
            )
            .collect();
        volume_warnings(&vf, config, volumes.binned_axes().is_empty(), warnings);
        let mut rows = rows;
        overflow_to_nan(&columns, &mut rows, warnings);
        FieldTable {
            columns,
            leading,
            fields: fields.len(),
            rows,
            warnings: Vec::new(),
            meta: TableMeta {
                snapshots_used: 0,
                time_window: None,
                timestep_window: None,
                dimension: config.dimension.count(),
                axis_names: an.map(String::from),
                config: config.clone(),
                block_len: 0,
                blocks: blocks.len(),
            },
        }
    }

    /// Index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }

    /// Value of column `name` in row `row`.
    pub fn get(&self, row: usize, name: &str) -> Option<Real> {
        self.column(name).map(|c| self.rows[row][c])
    }

    /// Column names in order.
    pub fn names(&self) -> Vec<&str> {
        self.columns.iter().map(|c| c.name.as_str()).collect()
    }
}

/// Fields beyond the range of a double. The readers refuse non-finite numbers, so an
/// infinite field can only come from an overflow (a spring displacement of 1e200 in ε's
/// deviator): it is then undefined, written NaN and said so, never written as infinity
/// (contract).
fn overflow_to_nan(columns: &[ColumnSpec], rows: &mut [Vec<Real>], warnings: &mut Warnings) {
    let mut hit: Vec<(usize, usize, usize)> = Vec::new(); // column, count, first volume
    for (v, row) in rows.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            if x.is_infinite() {
                *x = Real::NAN;
                match hit.iter_mut().find(|h| h.0 == c) {
                    Some(h) => h.1 += 1,
                    None => hit.push((c, 1, v)),
                }
            }
        }
    }
    if !hit.is_empty() {
        hit.sort_unstable();
        let names: Vec<String> = hit
            .iter()
            .take(8)
            .map(|&(c, k, v)| format!("{} ({k} volume(s), first volume {v})", columns[c].name))
            .collect();
        let more = if hit.len() > 8 {
            format!(" and {} more columns", hit.len() - 8)
        } else {
            String::new()
        };
        warnings.push(format!(
            "{}{more}: beyond the range of a double (an overflow: the particle or contact values are too large), written NaN",
            names.join(", ")
        ));
    }
}

fn volume_warnings(
    vf: &[VolumeFields],
    config: &AverageConfig,
    no_binned_axis: bool,
    warnings: &mut Warnings,
) {
    let unmeasured: Vec<usize> = (0..vf.len()).filter(|&v| vf[v].nu.is_nan()).collect();
    if !unmeasured.is_empty() {
        warnings.push(format!(
            "{}: zero measure (or no snapshot averaged): every field there is NaN",
            volume_list(&unmeasured)
        ));
    }
    let empty: Vec<usize> = (0..vf.len()).filter(|&v| vf[v].nu <= 0.0).collect();
    if !empty.is_empty() {
        // The densities of an empty volume are 0; only the ratios are undefined.
        let all = if empty.len() == vf.len() {
            " (no volume holds any particle: does the averaging region, --box or \
             --center/--r-min/--r-max, lie where the particles are?)"
        } else {
            ""
        };
        warnings.push(format!(
            "{}: no particle in any snapshot: the densities there (nu, rho, flux, mom, ekin, \
             sigdyn, sigma, fabric, spin, couple, contacts) are 0, the ratios (v, omega, eps, \
             kappa, the angles, the stiffnesses, the velocity gradient) NaN{all}",
            volume_list(&empty)
        ));
    }
    let singular: Vec<usize> = (0..vf.len())
        .filter(|&v| {
            vf[v].nu > 0.0 && !vf[v].fabric_invertible && vf[v].fabric.iter().all(|x| x.is_finite())
        })
        .collect();
    if !singular.is_empty() {
        let need = if config.dimension == Dimension::Two {
            2
        } else {
            3
        };
        warnings.push(format!(
            "{}: fabric singular or ill-conditioned (condition number above {:.0e}; fewer than {need} independent contact directions): eps, kappa, bulk_stiffness, shear_stiffness, torque_resistance are NaN",
            volume_list(&singular),
            super::tensor::MAX_FABRIC_CONDITION
        ));
    }
    if no_binned_axis {
        warnings.push("no axis has more than one volume: the velocity gradient (gradv, D, W, omega_c, omega_star) is NaN".to_string());
    } else {
        // A volume with particles whose fit over its neighbours is undetermined: a neighbour
        // without a velocity (empty), or neighbours that do not span the binned axes.
        let no_gradient: Vec<usize> = (0..vf.len())
            .filter(|&v| vf[v].nu > 0.0 && vf[v].gradv.iter().any(|x| x.is_nan()))
            .collect();
        if !no_gradient.is_empty() {
            warnings.push(format!(
                "{}: a neighbour along a binned axis holds no particle (or the neighbours do not span the binned axes): the velocity gradient there (gradv, D, W, omega_c, omega_star) is NaN",
                volume_list(&no_gradient)
            ));
        }
    }
}
