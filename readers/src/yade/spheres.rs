//! Spheres and the periodic cell from YADE's VTK files (VTKExporter and VTKRecorder alike).

use super::names::YadeNames;
use crate::error::ReadError;
use crate::vtk::{VtkArray, VtkData};
use granavg_model::{Boundary, Dimension, SimBox, Snapshot, Vector};
use std::path::Path;

fn find<'a>(data: &'a VtkData, names: &[String]) -> Option<&'a VtkArray> {
    names.iter().find_map(|n| data.point_array(n))
}

/// Fills `snap.particles` from a spheres file: positions from the points, the rest from the
/// arrays `names` knows. A sphere without a radius array is an error; velocity, spin and
/// mass stay absent where the file lacks them. Ids come from an `id` array, or are the
/// spheres' order in the file (YADE's body ids when every body is a sphere). Particles are
/// sorted by id. The box and timestep are left alone.
pub fn spheres_from_vtk(
    path: &Path,
    data: &VtkData,
    names: &YadeNames,
    snap: &mut Snapshot,
) -> Result<(), ReadError> {
    let n = data.n_points();
    let p = &mut snap.particles;
    p.clear();
    p.set_all_absent();
    snap.dimension = Dimension::Three;
    let check = |a: &VtkArray, comps: usize| -> Result<(), ReadError> {
        if a.components != comps || a.tuples() != n {
            return Err(ReadError::at_line(
                path,
                a.line,
                format!(
                    "array {} has {} tuples of {} components, expected {n} of {comps}",
                    a.name,
                    a.tuples(),
                    a.components
                ),
            ));
        }
        Ok(())
    };
    let radius = find(data, &names.radius).ok_or_else(|| {
        ReadError::in_file(
            path,
            format!(
                "no sphere radius array (expected one of {})",
                names.radius.join(", ")
            ),
        )
    })?;
    check(radius, 1)?;
    let ids = find(data, &names.id);
    if let Some(a) = ids {
        check(a, 1)?;
    }
    for i in 0..n {
        let id = match ids {
            Some(a) => {
                let v = a.values[i];
                if v < 0.0 || v.fract() != 0.0 || v > 9.0e15 {
                    return Err(ReadError::at_line(
                        path,
                        a.line,
                        format!(
                            "array {}: value {} is {v}, expected a non-negative integer id",
                            a.name,
                            i + 1
                        ),
                    ));
                }
                v as u64
            }
            None => i as u64,
        };
        p.id.push(id);
        let x = data.point(i);
        p.position.push(Vector::new(x[0], x[1], x[2]));
    }
    let r = p.radius.start();
    for (i, &v) in radius.values.iter().enumerate() {
        if v <= 0.0 {
            return Err(ReadError::at_line(
                path,
                radius.line,
                format!(
                    "array {}: radius {} is {v}, expected a positive number",
                    radius.name,
                    i + 1
                ),
            ));
        }
        r.push(v);
    }
    // The members of a YADE clump are spheres of their own in the files, but a rigid clump's
    // stress has branch vectors to the clump's centre (getStress() takes those; the members'
    // own centres miss the forces inside the clump: 6-14 % of sigma in fixtures/yade/models/
    // clumps), and overlapping members count their overlap twice in nu and rho. Neither the
    // clump's centre nor its mass is in the files, so a file that says it holds clumps is refused.
    if let Some(a) = find(data, &names.clump) {
        check(a, 1)?;
        if let Some(i) = a.values.iter().position(|&c| c >= 0.0) {
            let members = a.values.iter().filter(|&&c| c >= 0.0).count();
            let message = format!(
                    "array {}: sphere {} is a member of clump {}, and {members} of the {n} spheres are clump members: granavg averages spheres as independent particles, which for clumps gives sigma without the forces inside each clump (YADE's getStress() takes branch vectors to the clump centres) and counts overlapping members twice in nu and rho; clumps are not supported",
                    a.name,
                    i + 1,
                    a.values[i]
                );
            // XML arrays have no line (0).
            return Err(match a.line {
                0 => ReadError::in_file(path, message),
                line => ReadError::at_line(path, line, message),
            });
        }
    }
    if let Some(a) = find(data, &names.mass) {
        check(a, 1)?;
        p.mass.start().extend_from_slice(&a.values);
    }
    if let Some(a) = find(data, &names.velocity) {
        check(a, 3)?;
        let c = p.velocity.start();
        c.extend((0..n).map(|i| Vector::from(a.vector(i))));
    }
    if let Some(a) = find(data, &names.omega) {
        check(a, 3)?;
        let c = p.omega.start();
        c.extend((0..n).map(|i| Vector::from(a.vector(i))));
    }
    p.sort_by_id(&mut Vec::new());
    if let Some(w) = p.id.windows(2).find(|w| w[0] == w[1]) {
        return Err(ReadError::in_file(
            path,
            format!("duplicate sphere id {}", w[0]),
        ));
    }
    Ok(())
}

/// The periodic cell from YADE's cell file (VTKExporter `exportPeriodicCell`, VTKRecorder
/// `pericell`): eight points `H·(0,0,1), H·(0,1,1), H·(1,1,1), H·(1,0,1), H·(0,0,0),
/// H·(0,1,0), H·(1,1,0), H·(1,0,0)`. The model's box needs `H` upper triangular
/// (`a = (Lx,0,0)`, `b = (xy,Ly,0)`), as a cell sheared by `velGrad[0,1]` (or any
/// upper-triangular `velGrad`) stays; anything else is an error.
pub fn cell_from_vtk(path: &Path, data: &VtkData) -> Result<SimBox, ReadError> {
    if data.n_points() != 8 {
        return Err(data.points_error(
            path,
            0,
            format!(
                "a periodic cell has 8 corner points, the file has {}",
                data.n_points()
            ),
        ));
    }
    let pt = |i: usize| Vector::from(data.point(i));
    let o = pt(4);
    let a = pt(7) - o;
    let b = pt(5) - o;
    let c = pt(0) - o;
    let scale = a.norm().max(b.norm()).max(c.norm());
    // Corners must be those of the parallelepiped (to the precision of the file).
    let tol = 1e-5 * scale;
    let corners = [(1, b + c), (2, a + b + c), (3, a + c), (6, a + b)];
    for (i, expect) in corners {
        if (pt(i) - o - expect).norm() > tol {
            return Err(data.points_error(
                path,
                0,
                format!("point {i} is not the corner of the cell spanned by points 4, 7, 5 and 0"),
            ));
        }
    }
    if a.y.abs() > tol || a.z.abs() > tol || b.z.abs() > tol || scale == 0.0 {
        return Err(data.points_error(
            path,
            0,
            format!(
                "cell vectors a = ({}, {}, {}), b = ({}, {}, {}) are not upper triangular (a = (Lx, 0, 0), b = (xy, Ly, 0)), which granavg's box needs",
                a.x, a.y, a.z, b.x, b.y, b.z
            ),
        ));
    }
    let lengths = Vector::new(a.x, b.y, c.z);
    if lengths.iter().any(|&l| l <= 0.0) {
        return Err(data.points_error(path, 0, "cell has a non-positive edge length"));
    }
    Ok(SimBox {
        lo: o,
        hi: o + lengths,
        tilt: [b.x, c.x, c.y],
        boundary: [[Boundary::Periodic; 2]; 3],
    })
}
