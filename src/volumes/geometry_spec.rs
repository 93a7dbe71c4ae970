//! The user's description of the averaging volumes (`--geometry`, `--bins`, `--box`,
//! `--center`, `--r-min`, `--r-max`), checked once and turned into [`Volumes`] per box.

use super::{CartesianGrid, CylindricalRings, Volumes, VolumesError};
use granavg_model::{Dimension, Real, SimBox};

/// What the command line asked for; [`GeometrySpec::build`] makes the volumes for a
/// snapshot's box (the default region follows the box if it changes).
#[derive(Debug, Clone, PartialEq)]
pub enum GeometrySpec {
    /// `--geometry cartesian`: bins per axis (x, then y, then z; missing counts are 1)
    /// over `region` (`[xlo, xhi, ylo, yhi]` or with `zlo, zhi`) or the box.
    Cartesian {
        bins: Vec<usize>,
        region: Option<Vec<Real>>,
    },
    /// `--geometry cylindrical`: `rings` rings of equal width between `r_min` and `r_max`
    /// about the axis through `center`, along z.
    Cylindrical {
        center: [Real; 2],
        r_min: Real,
        r_max: Real,
        rings: usize,
    },
}

/// Parses `N[,N[,N]]` (`--bins`): one to three positive counts.
pub fn parse_bins(s: &str) -> Result<Vec<usize>, VolumesError> {
    let bad = || VolumesError::BadList {
        flag: "--bins",
        value: s.to_string(),
        expected: "1 to 3 positive integers separated by commas, e.g. 10 or 10,10,10",
    };
    let v: Vec<usize> = s
        .split(',')
        .map(|t| t.trim().parse::<usize>().map_err(|_| bad()))
        .collect::<Result<_, _>>()?;
    if v.is_empty() || v.len() > 3 || v.iter().any(|&n| n == 0 || n > u32::MAX as usize) {
        return Err(bad());
    }
    Ok(v)
}

/// Parses a comma-separated list of finite reals whose length is one of `lens`.
pub fn parse_reals(
    flag: &'static str,
    s: &str,
    lens: &[usize],
    expected: &'static str,
) -> Result<Vec<Real>, VolumesError> {
    let bad = || VolumesError::BadList {
        flag,
        value: s.to_string(),
        expected,
    };
    let v: Vec<Real> = s
        .split(',')
        .map(|t| {
            t.trim()
                .parse::<Real>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(bad)
        })
        .collect::<Result<_, _>>()?;
    if !lens.contains(&v.len()) {
        return Err(bad());
    }
    Ok(v)
}

impl GeometrySpec {
    /// From `--bins` (default 1) and `--box`.
    pub fn cartesian(bins: Option<&str>, region: Option<&str>) -> Result<Self, VolumesError> {
        let bins = match bins {
            Some(b) => parse_bins(b)?,
            None => vec![1],
        };
        let region = match region {
            Some(r) => {
                let v = parse_reals(
                    "--box",
                    r,
                    &[4, 6],
                    "4 or 6 numbers: xlo,xhi,ylo,yhi[,zlo,zhi]",
                )?;
                for (k, axis) in ["x", "y", "z"].iter().enumerate().take(v.len() / 2) {
                    let (lo, hi) = (v[2 * k], v[2 * k + 1]);
                    if !(lo < hi) {
                        return Err(VolumesError::EmptyRange {
                            what: "--box",
                            axis,
                            lo,
                            hi,
                        });
                    }
                }
                Some(v)
            }
            None => None,
        };
        Ok(GeometrySpec::Cartesian { bins, region })
    }

    /// From `--bins` (the number of rings, default 1), `--center`, `--r-min`, `--r-max`.
    pub fn cylindrical(
        bins: Option<&str>,
        center: Option<&str>,
        r_min: Option<Real>,
        r_max: Option<Real>,
    ) -> Result<Self, VolumesError> {
        let rings = match bins {
            Some(b) => {
                let v = parse_bins(b)?;
                if v.len() != 1 {
                    return Err(VolumesError::BadList {
                        flag: "--bins",
                        value: b.to_string(),
                        expected:
                            "one positive integer (the number of rings) with --geometry cylindrical",
                    });
                }
                v[0]
            }
            None => 1,
        };
        let missing = |flag| VolumesError::Missing {
            flag,
            geometry: "cylindrical",
        };
        let c = parse_reals(
            "--center",
            center.ok_or_else(|| missing("--center"))?,
            &[2],
            "2 numbers: X,Y",
        )?;
        let r_min = r_min.unwrap_or(0.0);
        let r_max = r_max.ok_or_else(|| missing("--r-max"))?;
        if !(r_min >= 0.0 && r_min < r_max && r_max.is_finite()) {
            return Err(VolumesError::EmptyRange {
                what: "--r-min/--r-max",
                axis: "r",
                lo: r_min,
                hi: r_max,
            });
        }
        Ok(GeometrySpec::Cylindrical {
            center: [c[0], c[1]],
            r_min,
            r_max,
            rings,
        })
    }

    /// How many volumes the spec makes (in 2D the z count of `--bins`, if given, is
    /// dropped later; counted here all the same); `None` beyond `u64`.
    pub fn volume_count(&self) -> Option<u64> {
        match self {
            GeometrySpec::Cartesian { bins, .. } => {
                bins.iter().try_fold(1u64, |n, &b| n.checked_mul(b as u64))
            }
            GeometrySpec::Cylindrical { rings, .. } => Some(*rings as u64),
        }
    }

    /// The volumes for a snapshot with box `sim_box` and dimension `dim`.
    pub fn build(
        &self,
        sim_box: &SimBox,
        dim: Dimension,
    ) -> Result<Box<dyn Volumes>, VolumesError> {
        Ok(match self {
            GeometrySpec::Cartesian { bins, region } => {
                Box::new(CartesianGrid::new(sim_box, dim, bins, region.as_deref())?)
            }
            GeometrySpec::Cylindrical {
                center,
                r_min,
                r_max,
                rings,
            } => Box::new(CylindricalRings::new(
                sim_box, dim, *center, *r_min, *r_max, *rings,
            )?),
        })
    }

    /// The `"geometry"` object of `fields.json`.
    pub fn to_json(&self) -> serde_json::Value {
        match self {
            GeometrySpec::Cartesian { bins, region } => serde_json::json!({
                "kind": "cartesian", "bins": bins, "box": region,
            }),
            GeometrySpec::Cylindrical {
                center,
                r_min,
                r_max,
                rings,
            } => serde_json::json!({
                "kind": "cylindrical", "center": center, "r_min": r_min, "r_max": r_max,
                "rings": rings, "axis": "z",
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_refuses() {
        assert_eq!(parse_bins("10,5").unwrap(), vec![10, 5]);
        assert!(parse_bins("0").is_err());
        assert!(parse_bins("1,2,3,4").is_err());
        assert!(parse_bins("x").is_err());
        let e = GeometrySpec::cartesian(None, Some("0,1,2")).unwrap_err();
        assert!(e
            .to_string()
            .starts_with("--box \"0,1,2\": expected 4 or 6"));
        let e = GeometrySpec::cartesian(None, Some("0,1,2,2")).unwrap_err();
        assert!(e.to_string().contains("along y"));
        assert!(GeometrySpec::cylindrical(Some("5"), None, None, Some(1.0)).is_err());
        assert!(GeometrySpec::cylindrical(Some("5"), Some("0,0"), Some(1.0), Some(0.5)).is_err());
        let g = GeometrySpec::cylindrical(Some("5"), Some("0,-1e-3"), None, Some(1.0)).unwrap();
        assert_eq!(
            g,
            GeometrySpec::Cylindrical {
                center: [0.0, -1e-3],
                r_min: 0.0,
                r_max: 1.0,
                rings: 5
            }
        );
    }
}
