//! YADE's formats in the format table.
//!
//! YADE's VTK files carry no TIMESTEP inside: it is the last number in the file name
//! (`exp-spheres-00033076.vtk`, `rec-spheres.33076.vtu`: VTKExporter's `numLabel`,
//! VTKRecorder's iteration). The periodic cell is a file of its own, found next to the spheres
//! file by YADE's naming (`-spheres-` → `-periCell-`, `spheres.` → `pericell.`); without
//! one the box is the spheres' bounding box, periodic only along `--periodic` axes.

use super::{
    cell_from_vtk, interactions_from_exporter, interactions_from_recorder, read_text,
    spheres_from_vtk, ImageMatcher, YadeNames,
};
use crate::error::ReadError;
use crate::format::{Engine, Format, Head, Kind, Open};
use crate::read_options::ReadOptions;
use crate::reader::{ColumnInfo, ContactReader, ContactSnapshot, ParticleReader};
use crate::source::Source;
use crate::vtk::{parse_vtk, read_vtk, VtkData};
use granavg_model::{SimBox, Snapshot, Vector};
use std::io::Read;
use std::path::{Path, PathBuf};

fn contains(h: &[u8], s: &str) -> bool {
    h.windows(s.len()).any(|w| w == s.as_bytes())
}

fn name_has(p: &Path, s: &str) -> bool {
    p.file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.contains(s))
}

fn legacy_polydata(h: &[u8]) -> bool {
    h.starts_with(b"# vtk DataFile") && contains(h, "DATASET POLYDATA")
}

fn sniff_spheres(h: &Head) -> bool {
    let b = h.bytes;
    (legacy_polydata(b)
        && (contains(b, "SCALARS radius")
            || (!contains(b, "\nLINES ") && name_has(h.path, "sphere"))))
        || (contains(b, "<VTKFile")
            && contains(b, "type=\"UnstructuredGrid\"")
            && contains(b, "Name=\"radii\""))
}

fn sniff_intrs(h: &Head) -> bool {
    let b = h.bytes;
    (legacy_polydata(b)
        && (contains(b, "\nLINES ")
            || (!contains(b, "SCALARS radius") && name_has(h.path, "intr"))))
        || (contains(b, "<VTKFile")
            && contains(b, "type=\"PolyData\"")
            && contains(b, "Name=\"forceN\""))
}

fn sniff_text(h: &Head) -> bool {
    h.bytes.starts_with(b"#format ")
}

/// The last run of digits in the file name.
pub fn timestep_from_name(p: &Path) -> Option<u64> {
    let name = p.file_name()?.to_str()?;
    let bytes = name.as_bytes();
    let end = bytes.iter().rposition(|b| b.is_ascii_digit())? + 1;
    let start = bytes[..end]
        .iter()
        .rposition(|b| !b.is_ascii_digit())
        .map_or(0, |i| i + 1);
    name[start..end].parse().ok()
}

fn name_timestep(h: &Head) -> Option<u64> {
    timestep_from_name(h.path)
}

/// YADE spheres: VTKExporter legacy `.vtk` or VTKRecorder `.vtu`.
pub const VTK_SPHERES: Format = Format {
    name: "yade-vtk-spheres",
    engines: &[Engine::Yade],
    kind: Kind::Particles,
    description: "YADE spheres: VTKExporter legacy .vtk (radius) or VTKRecorder .vtu (radii); the cell from the periCell/pericell file beside it",
    sniff: sniff_spheres,
    first_timestep: name_timestep,
    open: Open::Particles(open_spheres),
};

/// YADE interactions: VTKExporter legacy `.vtk` lines or VTKRecorder `intrs` `.vtp`.
pub const VTK_INTRS: Format = Format {
    name: "yade-vtk-intrs",
    engines: &[Engine::Yade],
    kind: Kind::Contacts,
    description: "YADE interactions: VTKExporter legacy .vtk LINES (no ids: endpoints matched to spheres) or VTKRecorder intrs .vtp (forceN, absForceT)",
    sniff: sniff_intrs,
    first_timestep: name_timestep,
    open: Open::Contacts(open_intrs),
};

/// `yade.export.text` / `textExt`.
pub const TEXT: Format = Format {
    name: "yade-text",
    engines: &[Engine::Yade],
    kind: Kind::Particles,
    description:
        "yade.export.text/textExt (#format x_y_z_r, x_y_z_r_matId, id_x_y_z_r_matId, x_y_z_r_attrs)",
    sniff: sniff_text,
    first_timestep: name_timestep,
    open: Open::Particles(open_text),
};

fn read_all(src: Source) -> Result<(PathBuf, Vec<u8>), ReadError> {
    let (path, mut r) = src.into_parts();
    let mut bytes = Vec::new();
    r.read_to_end(&mut bytes)
        .map_err(|e| ReadError::in_file(&path, format!("cannot read: {e}")))?;
    Ok((path, bytes))
}

/// The periodic cell file YADE writes beside a spheres file, if there is one.
pub fn cell_file_for(spheres: &Path) -> Option<PathBuf> {
    let name = spheres.file_name()?.to_str()?;
    for (from, to) in [("-spheres-", "-periCell-"), ("spheres.", "pericell.")] {
        if let Some(i) = name.rfind(from) {
            let mut n = format!("{}{}{}", &name[..i], to, &name[i + from.len()..]);
            if to == "pericell." {
                if let Some(stem) = n.strip_suffix(".vtk") {
                    n = format!("{stem}.vtu");
                }
            }
            let p = spheres.with_file_name(n);
            if p.is_file() {
                return Some(p);
            }
        }
    }
    None
}

struct OneSnapshot {
    snap: Option<Snapshot>,
    path: PathBuf,
    columns: Vec<ColumnInfo>,
    format: &'static str,
}

impl ParticleReader for OneSnapshot {
    fn next(&mut self, snap: &mut Snapshot) -> Result<bool, ReadError> {
        match self.snap.take() {
            Some(s) => {
                *snap = s;
                Ok(true)
            }
            None => Ok(false),
        }
    }
    fn path(&self) -> &Path {
        &self.path
    }
    fn columns(&self) -> &[ColumnInfo] {
        &self.columns
    }
    fn format(&self) -> &'static str {
        self.format
    }
}

fn bounding_box(snap: &mut Snapshot, periodic: Option<[bool; 3]>) {
    let p = &snap.particles;
    let mut lo = Vector::repeat(f64::INFINITY);
    let mut hi = Vector::repeat(f64::NEG_INFINITY);
    let r = p.radius.get();
    for (i, x) in p.position.iter().enumerate() {
        let ri = r.map_or(0.0, |r| r[i]);
        lo = lo.inf(&(x - Vector::repeat(ri)));
        hi = hi.sup(&(x + Vector::repeat(ri)));
    }
    if p.is_empty() {
        lo = Vector::zeros();
        hi = Vector::zeros();
    }
    snap.sim_box = SimBox::orthogonal(lo, hi, periodic.unwrap_or([false; 3]));
}

/// The box of a text export, which holds none. Along `--periodic` axes it is the cell, and
/// YADE writes the unwrapped `state.pos`: the spheres' bounding box would then be taken as
/// the period, a wrong volume (ν 15 % off in the acceptance run), so the cell has to come
/// from `--box` and the positions are wrapped into it; without `--box` that is an error
/// where the numbers depend on it (`average`). Other axes keep the bounding box.
fn text_box(path: &Path, snap: &mut Snapshot, opts: &ReadOptions) -> Result<(), ReadError> {
    let per = opts.periodic.unwrap_or([false; 3]);
    if !per.iter().any(|&p| p) {
        bounding_box(snap, opts.periodic);
        return Ok(());
    }
    let axes = |given: usize| -> String {
        ["x", "y", "z"]
            .iter()
            .zip(per)
            .skip(given)
            .filter(|(_, p)| *p)
            .map(|(a, _)| *a)
            .collect()
    };
    let region = opts.region.as_deref().unwrap_or(&[]);
    let missing = axes(region.len() / 2);
    if !missing.is_empty() {
        if !opts.need_periodic_cell {
            bounding_box(snap, opts.periodic);
            return Ok(());
        }
        return Err(ReadError::in_file(
            path,
            format!(
                "a YADE text export holds unwrapped positions and no periodic cell, so --periodic {} needs the cell along {missing} as --box xlo,xhi,ylo,yhi,zlo,zhi (O.cell.hSize, orthogonal cells only), or average the VTKExporter/VTKRecorder files, which carry the cell",
                axes(0)
            ),
        ));
    }
    bounding_box(snap, None);
    let (mut lo, mut hi) = (snap.sim_box.lo, snap.sim_box.hi);
    for k in 0..region.len() / 2 {
        lo[k] = region[2 * k];
        hi[k] = region[2 * k + 1];
    }
    snap.sim_box = SimBox::orthogonal(lo, hi, per);
    for x in snap.particles.position.iter_mut() {
        *x = snap.sim_box.wrap(x);
    }
    Ok(())
}

fn array_columns(data: &VtkData, names: &YadeNames) -> Vec<ColumnInfo> {
    let mut v = vec![ColumnInfo::new(0, "Points", "position")];
    for (i, a) in data.point_arrays().iter().enumerate() {
        let n = a.name.as_str();
        let has = |l: &[String]| l.iter().any(|s| s == n);
        let meaning = if has(&names.id) {
            "id"
        } else if has(&names.radius) {
            "radius"
        } else if has(&names.mass) {
            "mass"
        } else if has(&names.velocity) {
            "velocity"
        } else if has(&names.omega) {
            "angular velocity"
        } else {
            "ignored"
        };
        v.push(ColumnInfo::new(i + 1, n, meaning));
    }
    v
}

fn open_spheres(src: Source, opts: &ReadOptions) -> Result<Box<dyn ParticleReader>, ReadError> {
    let (path, bytes) = read_all(src)?;
    let names = YadeNames::default();
    let mut data = VtkData::default();
    parse_vtk(&path, &bytes, &mut data)?;
    let mut snap = Snapshot::default();
    spheres_from_vtk(&path, &data, &names, &mut snap)?;
    snap.timestep = timestep_from_name(&path).unwrap_or(0);
    match cell_file_for(&path) {
        Some(cell) => {
            let mut cd = VtkData::default();
            read_vtk(&cell, &mut Vec::new(), &mut cd)?;
            snap.sim_box = cell_from_vtk(&cell, &cd)?;
        }
        None => bounding_box(&mut snap, opts.periodic),
    }
    Ok(Box::new(OneSnapshot {
        snap: Some(snap),
        columns: array_columns(&data, &names),
        path,
        format: VTK_SPHERES.name,
    }))
}

fn open_text(src: Source, opts: &ReadOptions) -> Result<Box<dyn ParticleReader>, ReadError> {
    let (path, bytes) = read_all(src)?;
    let text = String::from_utf8(bytes)
        .map_err(|e| ReadError::in_file(&path, format!("not text: {e}")))?;
    let mut snap = Snapshot::default();
    read_text(&path, &text, &mut snap)?;
    // As for YADE's VTK files: the export carries no iteration, users put it in the name.
    snap.timestep = timestep_from_name(&path).unwrap_or(0);
    text_box(&path, &mut snap, opts)?;
    let first = text.lines().next().unwrap_or("").to_string();
    Ok(Box::new(OneSnapshot {
        snap: Some(snap),
        columns: vec![ColumnInfo::new(
            1,
            first,
            "x y z r (+ id, matId as type, attrs)",
        )],
        path,
        format: TEXT.name,
    }))
}

struct IntrsReader {
    path: PathBuf,
    data: VtkData,
    xml: bool,
    done: bool,
    names: YadeNames,
    matcher: ImageMatcher,
    columns: Vec<ColumnInfo>,
}

fn open_intrs(
    src: Source,
    opts: &ReadOptions,
    _wall: bool,
) -> Result<Box<dyn ContactReader>, ReadError> {
    let (path, bytes) = read_all(src)?;
    let mut data = VtkData::default();
    parse_vtk(&path, &bytes, &mut data)?;
    let mut names = YadeNames::default();
    // --contact-columns in VTK inputs names arrays: fn=normalForce,ft=shearForce.
    if let Some(spec) = &opts.contact_columns {
        for item in spec.split(',').filter(|s| !s.is_empty()) {
            let (k, v) = item.split_once('=').unwrap_or((item, ""));
            if v.is_empty() || !names.set(k.trim(), v.trim()) {
                return Err(ReadError::in_file(
                    &path,
                    format!("--contact-columns '{item}': for YADE files give fn=, ft=, force=, cp= or delta= with an array name"),
                ));
            }
        }
    }
    let columns = data
        .cell_arrays()
        .iter()
        .enumerate()
        .map(|(i, a)| {
            let n = a.name.as_str();
            let has = |l: &[String]| l.iter().any(|s| s == n);
            let meaning = if has(&names.normal_force) {
                "normal force on body 2 (YADE), read as the force on id1"
            } else if has(&names.shear_force) {
                "tangential force on body 2 (YADE), read as the force on id1"
            } else if has(&names.total_force) {
                "force on body 2 (YADE), read as the force on id1"
            } else if has(&names.unsigned_shear_force) {
                "ignored: |shearForce| per component, sign lost"
            } else if has(&names.contact_point) {
                "contact point (places sphere–wall and sphere–facet rows)"
            } else if has(&names.overlap) {
                "overlap (penetrationDepth)"
            } else {
                "ignored"
            };
            ColumnInfo::new(i + 1, n, meaning)
        })
        .collect();
    let xml = !bytes.starts_with(b"# vtk");
    Ok(Box::new(IntrsReader {
        path,
        data,
        xml,
        done: false,
        names,
        matcher: ImageMatcher::default(),
        columns,
    }))
}

impl ContactReader for IntrsReader {
    fn next(&mut self, frame: &mut ContactSnapshot) -> Result<bool, ReadError> {
        if self.done {
            return Ok(false);
        }
        self.done = true;
        frame.clear();
        frame.path.clone_from(&self.path);
        frame.timestep = timestep_from_name(&self.path).unwrap_or(0);
        // Which spheres the interactions join is only known once matched to the particles
        // (attach); until then the frame holds one placeholder per interaction, so that
        // `info` counts them: VTKExporter writes one line each, VTKRecorder one value each
        // plus a second for every cell-crossing one ((values + lines) / 2 interactions).
        let lines = self.data.n_cells();
        let n = if self.xml {
            let values = self
                .names
                .normal_force
                .iter()
                .chain(&self.names.unsigned_shear_force)
                .find_map(|nm| self.data.cell_array(nm))
                .map_or(lines, |a| a.tuples());
            (values + lines) / 2
        } else {
            lines
        };
        frame.contacts.id1.resize(n, 0);
        frame
            .contacts
            .partner
            .resize(n, granavg_model::Partner::Particle(0));
        Ok(true)
    }
    fn attach(
        &mut self,
        particles: &Snapshot,
        frame: &mut ContactSnapshot,
    ) -> Result<(), ReadError> {
        let warnings = &mut frame.warnings;
        warnings.clear();
        frame.left_out = if self.xml {
            interactions_from_recorder(
                &self.path,
                &self.data,
                &self.names,
                particles,
                &mut self.matcher,
                &mut frame.contacts,
                warnings,
            )?;
            0
        } else {
            interactions_from_exporter(
                &self.path,
                &self.data,
                &self.names,
                particles,
                &mut self.matcher,
                &mut frame.contacts,
                warnings,
            )?
        };
        Ok(())
    }
    fn path(&self) -> &Path {
        &self.path
    }
    fn columns(&self) -> &[ColumnInfo] {
        &self.columns
    }
    fn format(&self) -> &'static str {
        VTK_INTRS.name
    }
}
