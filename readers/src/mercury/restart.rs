//! MercuryDPM `.restart` files, read for what the `.data` files leave out: the species'
//! densities (hence the masses) and which axes are periodic.
//!
//! A `.restart` file is MercuryDPM's whole state as `key value` lines. granavg reads its
//! head only, up to the `Particles` line, so that the file's size (the particles and their
//! interactions follow) does not matter:
//! ```text
//! systemDimensions 2 particleDimensions 3 gravity 0 0 0 ...
//! Species 2
//! LinearViscoelasticSpecies id 0 density 8 stiffness ...
//! LinearViscoelasticSpecies id 1 density 1 stiffness ...
//! LinearViscoelasticMixedSpecies idA 1 idB 0 stiffness ...      (pairs: no density)
//! Walls 4
//! ...
//! Boundaries 3
//! TimeDependentPeriodicBoundary id 0 normal 0 1 0 distanceLeft -1 distanceRight 1
//! PeriodicBoundary id 1 normal 1 0 0 scaleFactor 1 distanceLeft 0 distanceRight 3 shift 3 0 0
//! Particles 1
//! ```
//! MercuryDPM gives a particle the mass `density · V`, with V the volume of a ball of
//! `particleDimensions` dimensions (3: 4/3 π r³, also in 2D systems; 2: π r²; 1: 2r).
//! Verified on the 2D self-test `PolydisperseInsertionBoundarySelfTest`: every particle's
//! `invMass` in its `.restart` is 1/(ϱ 4/3 π r³) of its species (tests/it/readers_mercury.rs).

use super::line_source::LineSource;
use crate::error::ReadError;
use std::f64::consts::PI;
use std::io::BufRead;
use std::path::{Path, PathBuf};

/// A periodic boundary of the restart file that granavg cannot image: its axis is left
/// non-periodic.
#[derive(Debug, Clone, PartialEq)]
pub struct UnusedBoundary {
    /// MercuryDPM's class name, `TimeDependentPeriodicBoundary`, `LeesEdwardsBoundary`, ...
    pub kind: String,
    /// Its line in the file.
    pub line: u64,
}

/// What granavg takes from a `.restart` file.
#[derive(Debug, Clone, PartialEq)]
pub struct MercuryRestart {
    /// The file read.
    pub path: PathBuf,
    /// `density[k]` of species `id k` (NaN for an id the file skips).
    pub density: Vec<f64>,
    /// `particleDimensions`: the dimension of the ball a particle's mass is taken from.
    pub particle_dimensions: u8,
    /// The interval `[distanceLeft, distanceRight]` of every axis with a plain
    /// `PeriodicBoundary` normal to it.
    pub periodic: [Option<(f64, f64)>; 3],
    /// Periodic boundaries of other kinds (shifted, angled, time dependent), not imaged.
    pub unused: Vec<UnusedBoundary>,
}

impl MercuryRestart {
    /// The restart file that belongs to the `.data` file `data`, if there is one:
    /// `name.restart` beside `name.data`, or `name.restart.N` beside `name.data.N`
    /// (MercuryDPM's `MULTIPLE_FILES` naming), in that order of preference.
    pub fn beside(data: &Path) -> Option<PathBuf> {
        let full = data.file_name()?.to_str()?;
        // A gzipped `.data.gz` has its restart beside it too, gzipped or not.
        let name = full.strip_suffix(".gz").unwrap_or(full);
        let (stem, tail) = match name.rfind(".data") {
            Some(k) => (&name[..k], &name[k + ".data".len()..]),
            None => return None,
        };
        let numbered = tail.starts_with('.') && tail[1..].bytes().all(|b| b.is_ascii_digit());
        if !(tail.is_empty() || numbered) {
            return None;
        }
        let dir = data.parent().unwrap_or(Path::new(""));
        let mut names = Vec::with_capacity(2);
        if !tail.is_empty() {
            names.push(format!("{stem}.restart{tail}"));
        }
        names.push(format!("{stem}.restart"));
        names
            .into_iter()
            .flat_map(|n| {
                let gz = format!("{n}.gz");
                if full.ends_with(".gz") {
                    [gz, n]
                } else {
                    [n, gz]
                }
            })
            .map(|n| dir.join(n))
            .find(|p| p.is_file())
    }

    /// Reads the head of the restart file at `path`.
    pub fn open(path: &Path) -> Result<Self, ReadError> {
        // Through `Source`, which reads a gzipped restart as its text.
        let src = crate::source::Source::open(path)?;
        Self::read(path, std::io::BufReader::new(src.into_reader()))
    }

    /// Reads restart text from `src`, naming it `path` in errors.
    pub fn read(path: &Path, src: impl BufRead) -> Result<Self, ReadError> {
        let mut src = LineSource::new(path, src);
        let mut out = MercuryRestart {
            path: path.to_path_buf(),
            density: Vec::new(),
            particle_dimensions: 0,
            periodic: [None; 3],
            unused: Vec::new(),
        };
        let mut first = true;
        let mut section = "";
        while src.advance()? {
            let line = src.buf.trim();
            let mut words = line.split_ascii_whitespace();
            let Some(head) = words.next() else { continue };
            if first {
                first = false;
                if head != "MercuryDPM" && head != "restart_version" {
                    return Err(src.err(format!(
                        "'{}' is not the first line of a MercuryDPM restart file (expected 'MercuryDPM ...')",
                        shorten(line)
                    )));
                }
                continue;
            }
            match head {
                "Particles" => break,
                "Species" | "Walls" | "Boundaries" | "Interactions" => {
                    section = ["Species", "Walls", "Boundaries", "Interactions"]
                        .into_iter()
                        .find(|s| *s == head)
                        .unwrap_or("");
                    continue;
                }
                _ => {}
            }
            if let Some(d) = value_of(line, "particleDimensions") {
                out.particle_dimensions = match d {
                    "1" => 1,
                    "2" => 2,
                    "3" => 3,
                    _ => {
                        return Err(src.err(format!(
                            "particleDimensions is '{}', expected 1, 2 or 3",
                            shorten(d)
                        )))
                    }
                };
            }
            match section {
                "Species" if head.ends_with("Species") && value_of(line, "idA").is_none() => {
                    let id = number(&src, line, "id")?;
                    let rho = number(&src, line, "density")?;
                    if !(id >= 0.0 && id.fract() == 0.0 && id < 1e6) {
                        return Err(src.err(format!(
                            "species id {id} is not a small non-negative integer"
                        )));
                    }
                    if !(rho.is_finite() && rho > 0.0) {
                        return Err(src.err(format!("species {id}: density {rho} is not positive")));
                    }
                    let k = id as usize;
                    if out.density.len() <= k {
                        out.density.resize(k + 1, f64::NAN);
                    }
                    out.density[k] = rho;
                }
                "Boundaries" if head == "PeriodicBoundary" => {
                    let normal = vector(&src, line, "normal")?;
                    let lo = number(&src, line, "distanceLeft")?;
                    let hi = number(&src, line, "distanceRight")?;
                    let axis = (0..3).find(|&a| {
                        (normal[a].abs() - 1.0).abs() < 1e-12
                            && (0..3).all(|b| b == a || normal[b] == 0.0)
                    });
                    match axis {
                        // The distances are of x·n, n a unit normal: n = −e_a mirrors them.
                        Some(a) if hi > lo && normal[a] > 0.0 => {
                            out.periodic[a] = Some((lo / normal[a], hi / normal[a]))
                        }
                        Some(a) if hi > lo => {
                            out.periodic[a] = Some((hi / normal[a], lo / normal[a]))
                        }
                        _ => out.unused.push(UnusedBoundary {
                            kind: format!(
                                "{head} (normal {} {} {})",
                                normal[0], normal[1], normal[2]
                            ),
                            line: src.line,
                        }),
                    }
                }
                "Boundaries"
                    if head.contains("Periodic")
                        || head.contains("LeesEdwards")
                        || head.contains("ShearBox") =>
                {
                    out.unused.push(UnusedBoundary {
                        kind: head.to_string(),
                        line: src.line,
                    });
                }
                _ => {}
            }
        }
        if first {
            return Err(ReadError::in_file(
                path,
                "empty file, expected a MercuryDPM restart file",
            ));
        }
        if out.particle_dimensions == 0 {
            return Err(ReadError::in_file(path, "no 'particleDimensions' before the 'Particles' line: not a MercuryDPM restart file granavg knows"));
        }
        if out.density.is_empty() {
            return Err(ReadError::in_file(
                path,
                "no species with a density before the 'Particles' line",
            ));
        }
        Ok(out)
    }

    /// The mass MercuryDPM gives a particle of species `species` and radius `r`; `None`
    /// for a species the file does not define.
    pub fn mass(&self, species: u32, r: f64) -> Option<f64> {
        let rho = *self.density.get(species as usize)?;
        if rho.is_nan() {
            return None;
        }
        let v = match self.particle_dimensions {
            1 => 2.0 * r,
            2 => PI * r * r,
            _ => 4.0 / 3.0 * PI * r * r * r,
        };
        Some(rho * v)
    }

    /// The species ids the file defines, for messages: `0, 1`.
    pub fn species_list(&self) -> String {
        let ids: Vec<String> = (0..self.density.len())
            .filter(|&k| !self.density[k].is_nan())
            .map(|k| k.to_string())
            .collect();
        ids.join(", ")
    }
}

/// The word after `key` in `line`.
fn value_of<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    let mut words = line.split_ascii_whitespace();
    while let Some(w) = words.next() {
        if w == key {
            return words.next();
        }
    }
    None
}

fn number<R: BufRead>(src: &LineSource<R>, line: &str, key: &str) -> Result<f64, ReadError> {
    let v = value_of(line, key).ok_or_else(|| src.err(format!("no '{key}' on this line")))?;
    fast_float2::parse::<f64, _>(v)
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| {
            src.err(format!(
                "{key} is '{}', expected a finite number",
                shorten(v)
            ))
        })
}

fn vector<R: BufRead>(src: &LineSource<R>, line: &str, key: &str) -> Result<[f64; 3], ReadError> {
    let mut words = line.split_ascii_whitespace();
    words
        .by_ref()
        .find(|w| *w == key)
        .ok_or_else(|| src.err(format!("no '{key}' on this line")))?;
    let mut v = [0.0; 3];
    for c in &mut v {
        let w = words.next().unwrap_or("");
        *c = fast_float2::parse::<f64, _>(w)
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| {
                src.err(format!(
                    "{key} needs three finite numbers, found '{}'",
                    shorten(w)
                ))
            })?;
    }
    Ok(v)
}

fn shorten(s: &str) -> String {
    s.chars().take(40).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEAD: &str = "MercuryDPM 1.0 name t\nsystemDimensions 2 particleDimensions 3 gravity 0 0 0\nSpecies 2\nLinearViscoelasticSpecies id 0 density 8 stiffness 1\nLinearViscoelasticSpecies id 1 density 1 stiffness 2\nLinearViscoelasticMixedSpecies idA 1 idB 0 stiffness 3\nWalls 0\nBoundaries 2\nPeriodicBoundary id 0 normal 1 0 0 scaleFactor 1 distanceLeft 0 distanceRight 3 shift 3 0 0\nLeesEdwardsBoundary id 1 left 0 right 1\nParticles 1\nBaseParticle id 0 indSpecies 9 density oops\n";

    fn read(text: &str) -> Result<MercuryRestart, ReadError> {
        MercuryRestart::read(Path::new("x.restart"), text.as_bytes())
    }

    #[test]
    fn species_boundaries_and_masses() {
        let r = read(HEAD).unwrap();
        assert_eq!(r.density, vec![8.0, 1.0]);
        assert_eq!(r.particle_dimensions, 3);
        assert_eq!(r.periodic, [Some((0.0, 3.0)), None, None]);
        assert_eq!(
            r.unused,
            vec![UnusedBoundary {
                kind: "LeesEdwardsBoundary".into(),
                line: 10
            }]
        );
        // 8 · 4/3 π 0.5³ = 4π/3 · 1 … by hand: 8 · 0.125 = 1, so 4/3 π.
        assert_eq!(r.mass(0, 0.5), Some(4.0 / 3.0 * PI));
        assert_eq!(r.mass(2, 0.5), None);
        let flat = read(&HEAD.replace("particleDimensions 3", "particleDimensions 2")).unwrap();
        assert_eq!(flat.mass(1, 0.5), Some(PI * 0.25));
        // A boundary normal to −x counts its distances along −x.
        let m = read(&HEAD.replace("normal 1 0 0", "normal -1 0 0")).unwrap();
        assert_eq!(m.periodic[0], Some((-3.0, 0.0)));
    }

    #[test]
    fn errors_name_the_line() {
        let e = read(&HEAD.replace("density 1 ", "density x "))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "x.restart:5: density is 'x', expected a finite number");
        let e = read(&HEAD.replace("density 8", "density -8"))
            .unwrap_err()
            .to_string();
        assert_eq!(e, "x.restart:4: species 0: density -8 is not positive");
        let e = read("0 0 0 1 1\n").unwrap_err().to_string();
        assert!(
            e.starts_with(
                "x.restart:1: '0 0 0 1 1' is not the first line of a MercuryDPM restart file"
            ),
            "{e}"
        );
        let e = read(&HEAD.replace(" particleDimensions 3", ""))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("x.restart: no 'particleDimensions'"), "{e}");
    }

    #[test]
    fn the_restart_beside_a_data_file() {
        let dir = std::env::temp_dir().join(format!("granavg-restart-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        assert_eq!(MercuryRestart::beside(&dir.join("a.data")), None);
        std::fs::write(dir.join("a.restart"), HEAD).unwrap();
        assert_eq!(
            MercuryRestart::beside(&dir.join("a.data")),
            Some(dir.join("a.restart"))
        );
        assert_eq!(
            MercuryRestart::beside(&dir.join("a.data.7")),
            Some(dir.join("a.restart"))
        );
        // A gzipped data file has its restart beside it too, plain or gzipped.
        assert_eq!(
            MercuryRestart::beside(&dir.join("a.data.gz")),
            Some(dir.join("a.restart"))
        );
        std::fs::write(dir.join("a.restart.7"), HEAD).unwrap();
        assert_eq!(
            MercuryRestart::beside(&dir.join("a.data.7")),
            Some(dir.join("a.restart.7"))
        );
        assert_eq!(MercuryRestart::beside(&dir.join("a.datax")), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
