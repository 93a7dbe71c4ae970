//! YADE interactions from VTK files into contacts, with YADE's conventions turned into the
//! model's: YADE's `normalForce`/`shearForce` act on the SECOND body (`id2`), the model wants
//! the force on `id1`, so every force is negated; the branch is `x1 − x2` of the touching
//! images.

use super::image_matcher::{ImageMatcher, Match};
use super::names::YadeNames;
use crate::error::ReadError;
use crate::vtk::{CellKind, VtkArray, VtkData};
use granavg_model::{Contacts, Partner, Snapshot, Vector};
use std::path::Path;

fn find<'a>(data: &'a VtkData, names: &[String]) -> Option<&'a VtkArray> {
    names.iter().find_map(|n| data.cell_array(n))
}

/// Builds `matcher` for the spheres of `snap`, wrapping into its box where that is periodic.
fn rebuild(matcher: &mut ImageMatcher, snap: &Snapshot) {
    let p = &snap.particles;
    let rmin = p
        .radius
        .get()
        .and_then(|r| r.iter().copied().reduce(f64::min))
        .unwrap_or(0.0);
    // Distinct centres are at least about 2 r − δ apart; the files round far below 5 % of r.
    let tol = 0.05 * rmin;
    let per = snap.sim_box.periodic();
    let cell = per
        .iter()
        .any(|&q| q)
        .then(|| (snap.sim_box.lo, snap.sim_box.cell(), per));
    matcher.rebuild(&p.position, cell, tol);
}

struct Pair {
    a: Match,
    b: Match,
}

/// The branch `x1 − x2` of matched images `a` and `b`.
fn image_branch(snap: &Snapshot, pair: &Pair, h: &granavg_model::Matrix) -> Vector {
    let p = &snap.particles;
    let img = |m: &Match| {
        p.position[m.row] + h * Vector::new(m.image[0] as f64, m.image[1] as f64, m.image[2] as f64)
    };
    img(&pair.a) - img(&pair.b)
}

/// Fills the common columns of one contact between spheres of rows `pair.a.row`,
/// `pair.b.row` with branch `x1 − x2`.
fn push_pair(
    snap: &Snapshot,
    pair: &Pair,
    branch: Vector,
    periodic: bool,
    out: &mut Contacts,
) -> Vector {
    let p = &snap.particles;
    out.id1.push(p.id[pair.a.row]);
    out.partner.push(Partner::Particle(p.id[pair.b.row]));
    out.branch.push(branch);
    out.pos1.push(p.position[pair.a.row]);
    out.pos2.push(p.position[pair.b.row]);
    out.periodic.push(periodic);
    if let Some(r) = p.radius.get() {
        out.overlap
            .push(r[pair.a.row] + r[pair.b.row] - branch.norm());
    }
    branch
}

fn start_columns(out: &mut Contacts, with_overlap: bool) {
    out.clear();
    out.set_all_absent();
    out.branch.start();
    out.pos1.start();
    out.pos2.start();
    out.periodic.start();
    if with_overlap {
        out.overlap.start();
    }
}

fn vector_or_scalar<'a>(
    path: &Path,
    data: &'a VtkData,
    names: &[String],
    n: usize,
) -> Result<Option<&'a VtkArray>, ReadError> {
    match find(data, names) {
        None => Ok(None),
        Some(a) if (a.components == 3 || a.components == 1) && a.tuples() == n => Ok(Some(a)),
        Some(a) => Err(ReadError::at_line(
            path,
            a.line,
            format!(
                "array {} has {} tuples of {} components, expected {n} of 3 (or 1)",
                a.name,
                a.tuples(),
                a.components
            ),
        )),
    }
}

/// An array of `n` tuples of `components` components, or `None` where there is none.
fn exact_array<'a>(
    path: &Path,
    data: &'a VtkData,
    names: &[String],
    n: usize,
    components: usize,
) -> Result<Option<&'a VtkArray>, ReadError> {
    match find(data, names) {
        None => Ok(None),
        Some(a) if a.components == components && a.tuples() == n => Ok(Some(a)),
        Some(a) => Err(ReadError::at_line(
            path,
            a.line,
            format!(
                "array {} has {} tuples of {} components, expected {n} of {components}",
                a.name,
                a.tuples(),
                a.components
            ),
        )),
    }
}

/// A row of the file read as a contact: YADE's vectors are on body 2, the model's on id1,
/// so they are multiplied by `sign` (−1 where id1 is body 1, +1 where the sphere is body 2
/// of a sphere–wall interaction); a scalar normal force acts on id1 along `normal`.
struct Kept {
    row: usize,
    sign: f64,
    normal: Vector,
}

/// Interactions from `yade.export.VTKExporter.exportInteractions`: a POLYDATA of LINES, one
/// per interaction, from body 1's position to body 2's position plus `hSize·cellDist`, with no
/// ids. Each endpoint is matched to a sphere of `snap` (the spheres of the same state, with
/// the periodic cell as box), up to a periodic image. Cell arrays named as in `names` give
/// the forces; vectors are YADE's (on body 2) and are turned into the model's (on id1).
///
/// With its default `ids='all'` the exporter also writes interactions of spheres with walls
/// and facets (or with spheres left out of the spheres file): one endpoint is then that
/// body's own position, which no sphere sits at. Such a row is a wall contact of its sphere
/// if the file carries the contact point (`contactPoint`): the branch is then
/// `cp − x_sphere`, as for every wall contact, and the overlap `penetrationDepth` where
/// given, else `r − |cp − x_sphere|` (YADE puts a wall's contact point on its plane, which
/// makes this the depth; a facet's in the middle of the overlap, half the depth). Without a
/// contact point the row cannot be placed: it is left out, counted, and named in one warning.
/// Returns how many rows were left out.
pub fn interactions_from_exporter(
    path: &Path,
    data: &VtkData,
    names: &YadeNames,
    snap: &Snapshot,
    matcher: &mut ImageMatcher,
    out: &mut Contacts,
    warnings: &mut Vec<String>,
) -> Result<usize, ReadError> {
    let n = data.n_cells();
    if n > 0 && data.cell_kind != CellKind::Lines {
        return Err(ReadError::at_line(
            path,
            data.cells_line,
            "expected LINES (one per interaction)",
        ));
    }
    rebuild(matcher, snap);
    let h = *matcher.cell();
    let fnv = vector_or_scalar(path, data, &names.normal_force, n)?;
    let ftv = vector_or_scalar(path, data, &names.shear_force, n)?;
    let ftot = vector_or_scalar(path, data, &names.total_force, n)?;
    let cpv = exact_array(path, data, &names.contact_point, n, 3)?;
    let depth = exact_array(path, data, &names.overlap, n, 1)?;
    let radii = snap.particles.radius.get();
    start_columns(out, radii.is_some() || depth.is_some());
    if cpv.is_some() {
        out.contact_point.start();
    }
    let mut kept: Vec<Kept> = Vec::with_capacity(n);
    let mut left_out = 0usize;
    for c in 0..n {
        let cell = data.cell(c);
        if cell.len() != 2 {
            return Err(ReadError::at_line(
                path,
                data.cells_line,
                format!(
                    "interaction {c}: a line of {} points, expected 2",
                    cell.len()
                ),
            ));
        }
        let point = |k: usize| Vector::from(data.point(cell[k]));
        let (ma, mb) = (matcher.find(&point(0)), matcher.find(&point(1)));
        let p = &snap.particles;
        match (ma, mb) {
            (Some(a), Some(b)) => {
                let pair = Pair { a, b };
                if pair.a.row == pair.b.row {
                    return Err(ReadError::at_line(
                        path,
                        data.cells_line,
                        format!(
                            "interaction {c}: both endpoints are sphere {}",
                            p.id[pair.a.row]
                        ),
                    ));
                }
                let branch = image_branch(snap, &pair, &h);
                let periodic = pair.a.image != pair.b.image;
                push_pair(snap, &pair, branch, periodic, out);
                if radii.is_none() && depth.is_some() {
                    out.overlap.push(f64::NAN);
                }
                if let Some(cp) = cpv {
                    out.contact_point.push(Vector::from(cp.vector(c)));
                }
                kept.push(Kept {
                    row: c,
                    sign: -1.0,
                    normal: branch.normalize(),
                });
            }
            (Some(s), None) | (None, Some(s)) => {
                let Some(cp) = cpv else {
                    left_out += 1;
                    continue;
                };
                let sphere_is_body1 = ma.is_some();
                let image = Vector::new(s.image[0] as f64, s.image[1] as f64, s.image[2] as f64);
                // The sphere where the file's endpoint puts it, next to the contact point.
                let xs = p.position[s.row] + h * image;
                let xc = Vector::from(cp.vector(c));
                let other = point(if sphere_is_body1 { 1 } else { 0 });
                out.id1.push(p.id[s.row]);
                out.partner.push(Partner::Wall(0));
                // x1 − x2 with the other body's own position, as getStress() takes it; the
                // averaging uses the contact point of a wall contact instead.
                out.branch.push(xs - other);
                out.pos1.push(p.position[s.row]);
                out.pos2.push(other);
                out.periodic.push(false);
                if out.overlap.is_present() {
                    out.overlap
                        .push(radii.map_or(f64::NAN, |r| r[s.row] - (xs - xc).norm()));
                }
                out.contact_point.push(xc);
                kept.push(Kept {
                    row: c,
                    sign: if sphere_is_body1 { -1.0 } else { 1.0 },
                    normal: (xs - xc).normalize(),
                });
            }
            (None, None) => {
                let (x, y) = (point(0), point(1));
                // Without a periodic cell no image can be found: the likelier cause then.
                let hint = if snap.sim_box.periodic().iter().any(|&p| p) {
                    ""
                } else {
                    "; the spheres have no periodic cell, so no image could be tried: an interaction across the cell needs the periCell file of the same state beside the spheres file"
                };
                return Err(data.points_error(
                    path,
                    1 + cell[0] as u64,
                    format!(
                        "interaction {c}: neither endpoint, ({}, {}, {}) nor ({}, {}, {}), is a sphere centre or a periodic image of one (expected the spheres file of the same state{hint})",
                        x.x, x.y, x.z, y.x, y.y, y.z
                    ),
                ));
            }
        }
    }
    if let Some(d) = depth {
        let col = out.overlap.start();
        col.clear();
        col.extend(kept.iter().map(|k| d.values[k.row]));
    }
    if left_out > 0 {
        warnings.push(format!(
            "{}: {left_out} of {n} interactions join a sphere to a body that is not in the spheres file (a wall, a facet, or a sphere not exported), and the file has no contact point array ({}) to place them: they are left out, so sigma, fabric and contacts miss their forces (export them with what=dict(..., contactPoint='i.geom.contactPoint'), or only sphere pairs with ids=[...])",
            path.display(),
            names.contact_point.join("|")
        ));
    }
    fill_forces(path, fnv, ftv, ftot, &kept, names, data, out, warnings)?;
    contact_moment_warning(path, data, warnings);
    Ok(left_out)
}

/// Cohesive and rolling-resistance laws (`Law2_ScGeom6D_CohFrictPhys_CohesionMoment`,
/// Mindlin's `includeMoment`) apply moments at the contacts; exported (`moment_twist`,
/// `moment_bending`, `momentBend`, ...) they say so, and the couple stress leaves them out, as
/// it does LAMMPS' rolling and twisting torques (`InputScript::contact_moment_warning`).
fn contact_moment_warning(path: &Path, data: &VtkData, warnings: &mut Vec<String>) {
    let moments: Vec<&str> = data
        .cell_arrays()
        .iter()
        .map(|a| a.name.as_str())
        .filter(|n| {
            let n = n.to_ascii_lowercase();
            n.contains("moment") || n.contains("torque")
        })
        .collect();
    if !moments.is_empty() {
        warnings.push(format!(
            "{}: {}: the interactions carry contact moments: the couple stress (couple_*) and torque_resistance count only the moments l x f of the contact forces about the particle centres (the paper's M); the moments the contact law applies at the contacts are not in them",
            path.display(),
            moments.join(", ")
        ));
    }
}

#[allow(clippy::too_many_arguments)]
fn fill_forces(
    path: &Path,
    fnv: Option<&VtkArray>,
    ftv: Option<&VtkArray>,
    ftot: Option<&VtkArray>,
    kept: &[Kept],
    names: &YadeNames,
    data: &VtkData,
    out: &mut Contacts,
    warnings: &mut Vec<String>,
) -> Result<(), ReadError> {
    let on_id1 = |a: &VtkArray, k: &Kept| k.sign * Vector::from(a.vector(k.row));
    if let Some(a) = fnv {
        let col = out.force_normal.start();
        if a.components == 3 {
            col.extend(kept.iter().map(|k| on_id1(a, k)));
        } else {
            // forceN = normalForce · n12 with n12 from body 1 to body 2, positive in
            // compression: on id1 it pushes away from the partner (or the contact point).
            col.extend(kept.iter().map(|k| a.values[k.row] * k.normal));
            warnings.push(format!(
                "{}: normal force given as a scalar ({}); taken as YADE's signed normalForce·n along the branch",
                path.display(),
                a.name
            ));
        }
    }
    match ftv {
        Some(a) if a.components == 3 => {
            out.force_tangential
                .start()
                .extend(kept.iter().map(|k| on_id1(a, k)));
        }
        Some(a) => warnings.push(format!(
            "{}: tangential force {} is a scalar (no direction): tangential and total force are left absent (NaN downstream)",
            path.display(),
            a.name
        )),
        None => {
            if let Some(a) = names.unsigned_shear_force.iter().find_map(|nm| data.cell_array(nm)) {
                warnings.push(format!(
                    "{}: {} holds |shearForce| per component, its sign is lost: tangential and total force are left absent (NaN downstream)",
                    path.display(),
                    a.name
                ));
            }
        }
    }
    if let Some(a) = ftot {
        if a.components == 3 {
            out.force.start().extend(kept.iter().map(|k| on_id1(a, k)));
        }
    }
    if !kept.is_empty() && fnv.is_none() && out.total_force(0).is_none() {
        warnings.push(format!(
            "{}: no force arrays (expected {} / {}): contact forces are absent",
            path.display(),
            names.normal_force.join("|"),
            names.shear_force.join("|")
        ));
    }
    Ok(())
}

/// Interactions from VTKRecorder's `intr` recorder (`*-intrs.*.vtp`).
///
/// Its points are the (wrapped) body positions, indexed by the lines; cell arrays `forceN`
/// (YADE's signed `normalForce·n`) and `absForceT` (`|shearForce|` per component, sign lost).
/// YADE 2023.02a writes an interaction that crosses the periodic cell as two extra points
/// (an image of body 1, then one of body 2) and two copies of its values, but no line for it.
/// With V values, L lines and P points there are C = (V − L)/2 such interactions, and the
/// bodies are the first P − 2C points. Walking the values in order, a crossing interaction is
/// a pair of identical consecutive values; the walk must use up exactly L lines and C pairs.
/// Tangential and total force stay absent (see the warning).
pub fn interactions_from_recorder(
    path: &Path,
    data: &VtkData,
    names: &YadeNames,
    snap: &Snapshot,
    matcher: &mut ImageMatcher,
    out: &mut Contacts,
    warnings: &mut Vec<String>,
) -> Result<(), ReadError> {
    let lines = data.n_cells();
    if lines > 0 && data.cell_kind != CellKind::Lines {
        return Err(ReadError::in_file(
            path,
            "expected Lines (one per interaction)",
        ));
    }
    let fna = find(data, &names.normal_force);
    let fta = names
        .unsigned_shear_force
        .iter()
        .find_map(|nm| data.cell_array(nm));
    let values = match (fna, fta) {
        (Some(a), _) => a.tuples(),
        (None, Some(a)) => a.tuples(),
        (None, None) => lines,
    };
    if let (Some(a), Some(b)) = (fna, fta) {
        if a.tuples() != b.tuples() {
            return Err(ReadError::in_file(
                path,
                format!(
                    "arrays {} and {} have {} and {} tuples",
                    a.name,
                    b.name,
                    a.tuples(),
                    b.tuples()
                ),
            ));
        }
    }
    if values < lines || (values - lines) % 2 != 0 || data.n_points() < values - lines {
        return Err(ReadError::in_file(
            path,
            format!(
                "{values} interaction values for {lines} lines and {} points: not VTKRecorder's layout (values = lines + 2 × crossing, points = bodies + 2 × crossing)",
                data.n_points()
            ),
        ));
    }
    let crossing = (values - lines) / 2;
    let bodies = data.n_points() - 2 * crossing;
    rebuild(matcher, snap);
    let h = *matcher.cell();
    start_columns(out, snap.particles.radius.is_present());
    let same = |i: usize, j: usize| -> bool {
        let eq = |a: Option<&VtkArray>| {
            a.map_or(true, |a| {
                let c = a.components;
                a.values[i * c..(i + 1) * c] == a.values[j * c..(j + 1) * c]
            })
        };
        eq(fna) && eq(fta)
    };
    // Only YADE's periodic runs write the extra points of crossing interactions, so spheres
    // without a cell are a spheres recorder without "pericell", not a different state.
    let no_cell = if snap.sim_box.periodic().iter().any(|&q| q) {
        ""
    } else {
        " (the spheres have no periodic cell: record \"pericell\" with them, so that its pericell.N.vtu is next to the spheres file)"
    };
    let find_pt = |pt: usize, what: &str| -> Result<Match, ReadError> {
        let x = Vector::from(data.point(pt));
        matcher.find(&x).ok_or_else(|| {
            ReadError::in_file(
                path,
                format!("{what}: point {pt} ({}, {}, {}) is no sphere centre, nor a periodic image of one{no_cell}", x.x, x.y, x.z),
            )
        })
    };
    let mut value_rows: Vec<usize> = Vec::new();
    let mut branches: Vec<Vector> = Vec::new();
    let (mut k, mut l, mut c) = (0usize, 0usize, 0usize);
    while k < values {
        let is_pair =
            c < crossing && k + 1 < values && same(k, k + 1) && (fna.is_some() || fta.is_some());
        let pair = if is_pair {
            // The two extra points are images of body 1 and body 2 (which images depends on
            // YADE's wrap bookkeeping and is not always the touching one, so only their rows
            // are used; the branch is the minimum image).
            let a = find_pt(bodies + 2 * c, &format!("crossing interaction {c}"))?;
            let b = find_pt(bodies + 2 * c + 1, &format!("crossing interaction {c}"))?;
            c += 1;
            k += 2;
            Pair { a, b }
        } else {
            if l == lines {
                return Err(ReadError::in_file(
                    path,
                    format!("cannot align VTKRecorder's values with its lines: value {k} is left over after {lines} lines and {c} of {crossing} crossing interactions"),
                ));
            }
            let cell = data.cell(l);
            if cell.len() != 2 {
                return Err(ReadError::in_file(
                    path,
                    format!("line {l} has {} points, expected 2", cell.len()),
                ));
            }
            if cell[0] >= bodies || cell[1] >= bodies {
                return Err(ReadError::in_file(
                    path,
                    format!("line {l} names a point beyond the {bodies} bodies"),
                ));
            }
            let a = find_pt(cell[0], &format!("line {l}"))?;
            let b = find_pt(cell[1], &format!("line {l}"))?;
            l += 1;
            value_rows.push(k);
            k += 1;
            Pair { a, b }
        };
        if is_pair {
            value_rows.push(k - 2);
        }
        if pair.a.row == pair.b.row {
            return Err(ReadError::in_file(
                path,
                format!(
                    "interaction at value {} joins sphere {} to itself",
                    value_rows.last().unwrap_or(&0),
                    snap.particles.id[pair.a.row]
                ),
            ));
        }
        let p = &snap.particles.position;
        let (branch, periodic) = if is_pair {
            (
                snap.sim_box.minimum_image(&(p[pair.a.row] - p[pair.b.row])),
                true,
            )
        } else {
            (image_branch(snap, &pair, &h), pair.a.image != pair.b.image)
        };
        branches.push(push_pair(snap, &pair, branch, periodic, out));
    }
    if l != lines || c != crossing {
        return Err(ReadError::in_file(
            path,
            format!("cannot align VTKRecorder's values with its lines: used {l} of {lines} lines and {c} of {crossing} crossing interactions"),
        ));
    }
    if let Some(a) = fna {
        if a.components != 1 {
            return Err(ReadError::in_file(
                path,
                format!(
                    "array {} has {} components, expected 1",
                    a.name, a.components
                ),
            ));
        }
        out.force_normal.start().extend(
            value_rows
                .iter()
                .zip(&branches)
                .map(|(&k, b)| a.values[k] * b.normalize()),
        );
    } else {
        warnings.push(format!(
            "{}: no forceN array: normal forces are absent",
            path.display()
        ));
    }
    if let Some(a) = fta {
        warnings.push(format!(
            "{}: {} holds |shearForce| per component, its sign is lost: tangential and total force are left absent (NaN downstream)",
            path.display(),
            a.name
        ));
    }
    Ok(())
}
