//! The array names YADE's writers use, and which model field each stands for.

/// Which VTK array names mean which field. The defaults cover VTKRecorder's fixed names and
/// the names usually given to `VTKExporter`'s `what=` dictionaries; `--contact-columns`
/// (`fn=normalForce,ft=shearForce`) replaces an entry.
#[derive(Debug, Clone, PartialEq)]
pub struct YadeNames {
    pub id: Vec<String>,
    pub radius: Vec<String>,
    pub mass: Vec<String>,
    pub velocity: Vec<String>,
    pub omega: Vec<String>,
    /// YADE's `phys.normalForce`: the normal force on the SECOND body (a vector), or its
    /// signed magnitude along the normal (a scalar, VTKRecorder's `forceN`).
    pub normal_force: Vec<String>,
    /// YADE's `phys.shearForce`: the tangential force on the second body (a vector).
    pub shear_force: Vec<String>,
    /// `normalForce + shearForce`: the total force on the second body (a vector).
    pub total_force: Vec<String>,
    /// Arrays that hold a sign-less tangential force (VTKRecorder's `absForceT`).
    pub unsigned_shear_force: Vec<String>,
    /// YADE's `geom.contactPoint` (a vector): the only place of a sphere–wall or
    /// sphere–facet contact a VTKExporter file can carry.
    pub contact_point: Vec<String>,
    /// YADE's `geom.penetrationDepth` (a scalar): the overlap.
    pub overlap: Vec<String>,
    /// `b.clumpId` (VTKRecorder's `clumpId` recorder): −1, or the clump a sphere belongs to.
    pub clump: Vec<String>,
}

fn v(names: &[&str]) -> Vec<String> {
    names.iter().map(|s| s.to_string()).collect()
}

impl Default for YadeNames {
    fn default() -> Self {
        YadeNames {
            id: v(&["id", "ids"]),
            radius: v(&["radius", "radii"]),
            mass: v(&["mass"]),
            velocity: v(&["velocity", "linVelVec", "vel", "linVel"]),
            omega: v(&["angVel", "angVelVec", "omega", "angularVelocity"]),
            normal_force: v(&["normalForce", "forceN", "fn", "Fn"]),
            shear_force: v(&["shearForce", "forceT", "ft", "Ft", "shearForceVec"]),
            total_force: v(&["force", "totalForce"]),
            unsigned_shear_force: v(&["absForceT"]),
            contact_point: v(&["contactPoint", "cp", "contact_point"]),
            overlap: v(&["penetrationDepth", "delta", "overlap"]),
            clump: v(&["clumpId", "clump_id"]),
        }
    }
}

impl YadeNames {
    /// Replaces the names of field `key` (`id`, `radius`, `mass`, `velocity`, `omega`, `fn`,
    /// `ft`, `force`, `cp`, `delta`) by `name`. Returns `false` for an unknown key.
    pub fn set(&mut self, key: &str, name: &str) -> bool {
        let slot = match key {
            "id" => &mut self.id,
            "radius" => &mut self.radius,
            "mass" => &mut self.mass,
            "velocity" | "vel" => &mut self.velocity,
            "omega" => &mut self.omega,
            "fn" => &mut self.normal_force,
            "ft" => &mut self.shear_force,
            "force" => &mut self.total_force,
            "cp" => &mut self.contact_point,
            "delta" => &mut self.overlap,
            _ => return false,
        };
        *slot = vec![name.to_string()];
        true
    }
}
