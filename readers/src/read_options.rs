//! What the user said about the input files (the shared options of `average` and `info`).

use crate::contact_layout::{ContactFields, ContactLayout, SpecError};
use crate::format::Engine;
use crate::input_script::InputScript;
use granavg_model::Dimension;

/// Options that shape how files are read.
#[derive(Debug, Clone, Default)]
pub struct ReadOptions {
    /// `--format`: only formats of this engine (`None` = auto, decided from content).
    pub engine: Option<Engine>,
    /// `--contact-columns` as given.
    pub contact_columns: Option<String>,
    /// `--liggghts-keywords` as given.
    pub liggghts_keywords: Option<String>,
    /// `--input-script`, read.
    pub input_script: Option<InputScript>,
    /// `--periodic`: axes made periodic where files do not say.
    pub periodic: Option<[bool; 3]>,
    /// `average`'s `--box` (`xlo,xhi,ylo,yhi[,zlo,zhi]`): for files that carry no box of their
    /// own (YADE text exports), the periodic cell along the `--periodic` axes.
    pub region: Option<Vec<f64>>,
    /// Whether such a file must be given its cell where `--periodic` asks for periodic axes
    /// (`average`: its numbers depend on it; `info` only describes).
    pub need_periodic_cell: bool,
    /// `--dimension`: `None` decides per snapshot (2 where every z and vz is 0).
    pub dimension: Option<Dimension>,
    /// The contact fields the caller uses; text readers skip the columns of the others.
    pub contact_fields: ContactFields,
    /// Skip, unparsed, the particle force and torque columns (`fx fy fz`, `tqx tqy tqz`),
    /// which no field of the averaging reads: 3 of the 19 columns of a LIGGGHTS bench
    /// dump, and among its longest numbers. `false` (the default) keeps them.
    pub skip_particle_loads: bool,
    /// The parts of the contact force (`force_normal`, `force_tangential`) are wanted only
    /// to make the total: a `dump local` reader then skips them unparsed where its layout is
    /// given (not inferred, whose confirmation compares force with fn + ft) and has both
    /// the total `force` and the contact point (a wall contact's normal comes from fn only
    /// where its contact point is missing). Six of the 21 numbers of a bench row that the
    /// averaging parses. `average` sets it unless `--kt` asks for ξ = −F_t/k_t; `false`
    /// (the default) leaves them to `contact_fields`.
    pub force_parts_for_total_only: bool,
    /// Map plain files of at least this many bytes into memory instead of reading them
    /// ([`crate::Source::open_mapped`]; the caller then has to expect SIGBUS where another
    /// program truncates an input). `None`: every file is read.
    pub map_files_from: Option<u64>,
}

impl ReadOptions {
    /// Parses `--periodic` (`xyz`, `xy`, `z`, ...).
    pub fn parse_periodic(s: &str) -> Result<[bool; 3], SpecError> {
        let mut p = [false; 3];
        for c in s.chars() {
            match c {
                'x' => p[0] = true,
                'y' => p[1] = true,
                'z' => p[2] = true,
                _ => {
                    return Err(SpecError(format!(
                        "--periodic `{s}`: expected axes among x, y, z (e.g. xy)"
                    )))
                }
            }
        }
        Ok(p)
    }

    /// The layout of a contact file whose header names `header`, from (in this order)
    /// `--contact-columns`, `--liggghts-keywords`, `--input-script`. `Ok(None)` where none
    /// of them applies: the reader then infers or refuses.
    pub fn contact_layout(
        &self,
        header: &[String],
        wall: bool,
    ) -> Result<Option<ContactLayout>, SpecError> {
        if let Some(spec) = &self.contact_columns {
            return ContactLayout::parse_spec(spec, wall)
                .map(Some)
                .map_err(|e| SpecError(format!("--contact-columns: {}", e.0)));
        }
        if let Some(list) = &self.liggghts_keywords {
            return ContactLayout::parse_liggghts_keywords(list, wall)
                .map(Some)
                .map_err(|e| SpecError(format!("--liggghts-keywords: {}", e.0)));
        }
        if let Some(script) = &self.input_script {
            return script.layout_for_header(header);
        }
        Ok(None)
    }
}
