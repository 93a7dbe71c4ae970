//! The input options shared by `average` and `info`, turned into the readers' options.

use crate::cli::{usage_error, FormatArg, InputArgs};
use anyhow::Result;
use granavg_readers::{ContactFields, ContactLayout, Engine, InputScript, ReadOptions};

/// The readers' options for `args`; a malformed option is an error naming it.
pub fn read_options(args: &InputArgs) -> Result<ReadOptions> {
    let engine = match args.format {
        FormatArg::Auto => None,
        FormatArg::Liggghts => Some(Engine::Liggghts),
        FormatArg::Lammps => Some(Engine::Lammps),
        FormatArg::Yade => Some(Engine::Yade),
        FormatArg::Mercury => Some(Engine::Mercury),
    };
    // Check the specs once up front, so a typo is reported before any file is read.
    // Values that are names (`fn=normalForce`) name VTK data arrays, which only the VTK
    // contact readers know: those check them against the file's arrays.
    if let Some(spec) = &args.contact_columns {
        if ContactLayout::names_arrays(spec) {
            ContactLayout::check_array_spec(spec)
                .map_err(|e| usage_error(format!("--contact-columns: {}", e.0)))?;
        } else {
            ContactLayout::parse_spec(spec, false)
                .map_err(|e| usage_error(format!("--contact-columns: {}", e.0)))?;
        }
    }
    if let Some(list) = &args.liggghts_keywords {
        ContactLayout::parse_liggghts_keywords(list, false)
            .map_err(|e| usage_error(format!("--liggghts-keywords: {}", e.0)))?;
    }
    let input_script = match &args.input_script {
        Some(p) => Some(InputScript::read(p)?),
        None => None,
    };
    let periodic = match &args.periodic {
        Some(s) => Some(ReadOptions::parse_periodic(s).map_err(|e| usage_error(e.0))?),
        None => None,
    };
    Ok(ReadOptions {
        engine,
        contact_columns: args.contact_columns.clone(),
        liggghts_keywords: args.liggghts_keywords.clone(),
        input_script,
        periodic,
        region: None,
        need_periodic_cell: false,
        dimension: None,
        contact_fields: ContactFields::ALL,
        skip_particle_loads: false,
        force_parts_for_total_only: false,
        map_files_from: None,
    })
}
