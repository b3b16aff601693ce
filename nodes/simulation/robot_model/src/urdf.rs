//! Reading a URDF and checking that it is something this project can simulate: a tree
//! rooted at the base link, revolute/continuous/fixed joints, primitive collision geometry
//! (box, cylinder, capsule, sphere: meshes are rejected, not silently dropped), physical
//! inertias, no `mimic`.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use crate::error::ModelError;

/// Parses a URDF file with urdf-rs.
pub fn read(path: &Path) -> Result<urdf_rs::Robot, ModelError> {
    let text = std::fs::read_to_string(path).map_err(|source| ModelError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    urdf_rs::read_from_string(&text).map_err(|e| ModelError::UrdfParse {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// The eigenvalues (ascending) of a symmetric 3x3 matrix, closed form.
pub fn symmetric_eigenvalues(m: [[f64; 3]; 3]) -> [f64; 3] {
    let p1 = m[0][1].powi(2) + m[0][2].powi(2) + m[1][2].powi(2);
    let q = (m[0][0] + m[1][1] + m[2][2]) / 3.0;
    if p1 == 0.0 {
        let mut d = [m[0][0], m[1][1], m[2][2]];
        d.sort_by(f64::total_cmp);
        return d;
    }
    let p2 = (m[0][0] - q).powi(2) + (m[1][1] - q).powi(2) + (m[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let b = |i: usize, j: usize| (m[i][j] - if i == j { q } else { 0.0 }) / p;
    let det_b = b(0, 0) * (b(1, 1) * b(2, 2) - b(1, 2) * b(2, 1))
        - b(0, 1) * (b(1, 0) * b(2, 2) - b(1, 2) * b(2, 0))
        + b(0, 2) * (b(1, 0) * b(2, 1) - b(1, 1) * b(2, 0));
    let r = (det_b / 2.0).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let e_max = q + 2.0 * p * phi.cos();
    let e_min = q + 2.0 * p * (phi + 2.0 * std::f64::consts::PI / 3.0).cos();
    let e_mid = 3.0 * q - e_max - e_min;
    [e_min, e_mid, e_max]
}

/// Why an `<inertial>` is not physical, or `None`: mass finite and > 0, the tensor positive
/// definite and its principal moments satisfying the triangle inequality (a + b >= c).
pub fn inertial_problem(inertial: &urdf_rs::Inertial) -> Option<String> {
    let m = inertial.mass.value;
    if !(m.is_finite() && m > 0.0) {
        return Some(format!("mass {m} kg must be finite and > 0"));
    }
    let i = &inertial.inertia;
    let all = [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
    if all.iter().any(|v| !v.is_finite()) {
        return Some(format!("inertia {all:?} is not finite"));
    }
    let e = symmetric_eigenvalues([
        [i.ixx, i.ixy, i.ixz],
        [i.ixy, i.iyy, i.iyz],
        [i.ixz, i.iyz, i.izz],
    ]);
    if e[0] <= 0.0 {
        return Some(format!(
            "inertia is not positive definite (principal moments {e:?} kg m^2)"
        ));
    }
    // Relative tolerance for the round-off of the written numbers (a rod has a + b = c).
    if e[0] + e[1] < e[2] * (1.0 - 1e-6) {
        return Some(format!(
            "principal moments {e:?} kg m^2 violate the triangle inequality ({} + {} < {})",
            e[0], e[1], e[2]
        ));
    }
    None
}

fn element_err(path: &Path, element: String, reason: impl Into<String>) -> ModelError {
    ModelError::Urdf {
        path: path.to_path_buf(),
        element,
        reason: reason.into(),
    }
}

/// Checks the URDF's structure, joints, geometry and inertias (see the module doc).
pub fn check(path: &Path, robot: &urdf_rs::Robot, base_link: &str) -> Result<(), ModelError> {
    let mut links = HashSet::new();
    for l in &robot.links {
        if !links.insert(l.name.as_str()) {
            return Err(element_err(
                path,
                format!("link \"{}\"", l.name),
                "duplicate link name",
            ));
        }
    }
    if !links.contains(base_link) {
        return Err(element_err(
            path,
            format!("link \"{base_link}\""),
            "the base_link of robot.yaml is not a link of this URDF",
        ));
    }
    let mut joint_names = HashSet::new();
    let mut parent_of: HashMap<&str, (&str, &urdf_rs::JointType)> = HashMap::new();
    for j in &robot.joints {
        let el = format!("joint \"{}\"", j.name);
        if !joint_names.insert(j.name.as_str()) {
            return Err(element_err(path, el, "duplicate joint name"));
        }
        for (what, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains(link.as_str()) {
                return Err(element_err(
                    path,
                    el,
                    format!("{what} link \"{link}\" does not exist"),
                ));
            }
        }
        if parent_of
            .insert(
                j.child.link.as_str(),
                (j.parent.link.as_str(), &j.joint_type),
            )
            .is_some()
        {
            return Err(element_err(
                path,
                el,
                format!(
                    "link \"{}\" is the child of two joints (not a tree)",
                    j.child.link
                ),
            ));
        }
        match j.joint_type {
            urdf_rs::JointType::Revolute => {
                let l = &j.limit;
                if !(l.lower.is_finite() && l.upper.is_finite() && l.lower < l.upper) {
                    return Err(element_err(
                        path,
                        format!("{el} limit"),
                        format!("lower {} must be below upper {} (rad)", l.lower, l.upper),
                    ));
                }
            }
            urdf_rs::JointType::Continuous | urdf_rs::JointType::Fixed => {}
            ref other => {
                return Err(element_err(
                    path,
                    el,
                    format!("type {other:?} is not supported (revolute, continuous, fixed)"),
                ));
            }
        }
        if !matches!(j.joint_type, urdf_rs::JointType::Fixed) {
            let a = j.axis.xyz.0;
            let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            if !(n.is_finite() && n > 1e-9) {
                return Err(element_err(
                    path,
                    format!("{el} axis"),
                    format!("{a:?} is not a direction"),
                ));
            }
        }
        if j.mimic.is_some() {
            return Err(element_err(
                path,
                format!("{el} mimic"),
                "mimic joints are not supported",
            ));
        }
        if let Some(d) = &j.dynamics
            && !(d.damping.is_finite()
                && d.damping >= 0.0
                && d.friction.is_finite()
                && d.friction >= 0.0)
        {
            return Err(element_err(
                path,
                format!("{el} dynamics"),
                "damping and friction must be finite and >= 0",
            ));
        }
    }
    if parent_of.contains_key(base_link) {
        return Err(element_err(
            path,
            format!("link \"{base_link}\""),
            "the base link must be the root of the tree (it is some joint's child)",
        ));
    }
    for l in &robot.links {
        let el = format!("link \"{}\"", l.name);
        // Every link must hang from the base link.
        let mut cur = l.name.as_str();
        let mut steps = 0;
        while cur != base_link {
            match parent_of.get(cur) {
                Some((p, _)) => cur = p,
                None => {
                    return Err(element_err(
                        path,
                        el,
                        format!("is not connected to the base link \"{base_link}\""),
                    ));
                }
            }
            steps += 1;
            if steps > robot.links.len() {
                return Err(element_err(path, el, "its joints form a loop"));
            }
        }
        // A link that moves on its own needs a physical inertia; a link welded to its
        // parent by a fixed joint may be massless (a frame).
        let welded = matches!(
            parent_of.get(l.name.as_str()),
            Some((_, urdf_rs::JointType::Fixed))
        );
        let massless = l.inertial.mass.value == 0.0 && {
            let i = &l.inertial.inertia;
            [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz]
                .iter()
                .all(|v| *v == 0.0)
        };
        if !(welded && massless)
            && let Some(problem) = inertial_problem(&l.inertial)
        {
            return Err(element_err(path, format!("{el} inertial"), problem));
        }
        for (k, c) in l.collision.iter().enumerate() {
            let cel = format!("{el} collision[{k}] geometry");
            let ok = match &c.geometry {
                urdf_rs::Geometry::Box { size } => size.0.iter().all(|v| v.is_finite() && *v > 0.0),
                urdf_rs::Geometry::Cylinder { radius, length }
                | urdf_rs::Geometry::Capsule { radius, length } => {
                    radius.is_finite() && *radius > 0.0 && length.is_finite() && *length >= 0.0
                }
                urdf_rs::Geometry::Sphere { radius } => radius.is_finite() && *radius > 0.0,
                urdf_rs::Geometry::Mesh { filename, .. } => {
                    return Err(element_err(
                        path,
                        cel,
                        format!(
                            "mesh \"{filename}\": only box, cylinder, capsule and sphere are simulated"
                        ),
                    ));
                }
            };
            if !ok {
                return Err(element_err(path, cel, "sizes must be finite and > 0"));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_a_rotated_diagonal_tensor() {
        // diag(1, 2, 3) rotated 30 deg about z
        let (c, s) = (30f64.to_radians().cos(), 30f64.to_radians().sin());
        let m = [
            [c * c + 2.0 * s * s, (1.0 - 2.0) * c * s, 0.0],
            [(1.0 - 2.0) * c * s, s * s + 2.0 * c * c, 0.0],
            [0.0, 0.0, 3.0],
        ];
        let e = symmetric_eigenvalues(m);
        for (got, want) in e.iter().zip([1.0, 2.0, 3.0]) {
            assert!((got - want).abs() < 1e-12, "{e:?}");
        }
    }

    #[test]
    fn inertial_problems_are_named() {
        let mut i = urdf_rs::Inertial::default();
        i.mass.value = 1.0;
        i.inertia.ixx = 1.0;
        i.inertia.iyy = 1.0;
        i.inertia.izz = 3.0;
        assert!(
            inertial_problem(&i).unwrap().contains("triangle"),
            "{:?}",
            inertial_problem(&i)
        );
        i.inertia.izz = -1.0;
        assert!(inertial_problem(&i).unwrap().contains("positive definite"));
        i.inertia.izz = 1.5;
        assert_eq!(inertial_problem(&i), None);
        i.mass.value = 0.0;
        assert!(inertial_problem(&i).unwrap().contains("mass"));
    }
}
