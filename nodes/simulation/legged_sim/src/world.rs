//! Building the rapier world of a robot folder: one multibody (reduced coordinates) with a
//! free base, Z up, links welded by fixed joints merged into their parent body, primitive
//! collision shapes, position servos on every leg joint, and a ground box.
//!
//! The spawn height is computed in f64 from the URDF and the initial pose, so that the
//! lowest collision shape starts `spawn_clearance_m` above the ground.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;
use robot_model::RobotModel;
use robot_model::urdf_rs;

use crate::error::SimError;

/// Default gap between the lowest collision shape and the ground at spawn, m.
pub const SPAWN_CLEARANCE_M: f64 = 0.002;

/// Collision groups: ground, the body (base link and what is welded to it), one per leg.
pub(crate) const GROUND_GROUP: u32 = 1;
pub(crate) const BODY_GROUP: u32 = 2;
pub(crate) fn leg_group(leg: usize) -> u32 {
    4 << leg
}
/// At most this many legs (collision group bits).
pub const MAX_LEGS: usize = 29;

pub(crate) type Iso = Isometry3<f64>;

pub(crate) fn urdf_pose(p: &urdf_rs::Pose) -> Iso {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

pub(crate) fn to_pose(iso: &Iso) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

/// A capsule-like piece of a leg for the leg-to-leg distance: segment a-b (body frame of
/// `body`) swollen by `radius`.
#[derive(Debug, Clone)]
pub(crate) struct LegSegment {
    pub body: RigidBodyHandle,
    pub a: Vector3<f64>,
    pub b: Vector3<f64>,
    pub radius: f64,
}

/// Where a foot is.
#[derive(Debug, Clone)]
pub(crate) struct FootSite {
    pub body: RigidBodyHandle,
    /// The foot link's origin in the body frame.
    pub local: Vector3<f64>,
    /// Colliders whose ground contact counts as foot contact.
    pub colliders: Vec<ColliderHandle>,
    /// Radius of the foot link's sphere (0 without one), m: the ground contact point is
    /// this far below the foot point.
    pub radius_m: f64,
}

/// The physics state of a robot and its ground. Cloning it is how an episode is reset.
#[derive(Clone)]
pub(crate) struct PhysicsState {
    pub bodies: RigidBodySet,
    pub colliders: ColliderSet,
    pub multibody_joints: MultibodyJointSet,
    pub impulse_joints: ImpulseJointSet,
    pub islands: IslandManager,
    pub broad_phase: BroadPhaseBvh,
    pub narrow_phase: NarrowPhase,
    pub soft_bodies: SoftBodySet,
}

/// Handles into a [`PhysicsState`] (identical in every clone of it).
#[derive(Debug, Clone)]
pub(crate) struct Layout {
    pub ground: ColliderHandle,
    pub root: RigidBodyHandle,
    pub body_colliders: Vec<ColliderHandle>,
    pub multibody: MultibodyIndex,
    /// Per joint (joint-vector order): the multibody link it moves.
    pub joint_links: Vec<usize>,
    pub feet: Vec<FootSite>,
    /// Per leg: its distance geometry.
    pub leg_segments: Vec<Vec<LegSegment>>,
    /// Per leg: its colliders, and whether each is on the leg's first link (the one hinged
    /// to the body, e.g. a coxa).
    pub leg_colliders: Vec<Vec<(ColliderHandle, bool)>>,
}

/// One rigid body of the multibody: a URDF link with the links welded to it.
struct BodyPlan {
    /// The URDF link that names the body.
    link: usize,
    /// The joint (URDF index) that moves it, `None` for the root.
    joint: Option<usize>,
    parent_body: Option<usize>,
    /// World pose in the initial static pose (base at the origin until the spawn shift).
    world: Iso,
    /// Merged links with their pose in the body frame.
    members: Vec<(usize, Iso)>,
    leg: Option<usize>,
}

fn unsupported(path: &Path, element: String, reason: impl Into<String>) -> SimError {
    SimError::Unsupported {
        path: path.to_path_buf(),
        element,
        reason: reason.into(),
    }
}

/// Lowest z (world) of a collision shape at `pose`.
fn lowest_z(geometry: &urdf_rs::Geometry, pose: &Iso) -> f64 {
    let c = pose.translation.vector;
    let axis_z = |i: usize| pose.rotation * Vector3::ith(i, 1.0);
    match geometry {
        urdf_rs::Geometry::Sphere { radius } => c.z - radius,
        urdf_rs::Geometry::Capsule { radius, length } => {
            c.z - (length / 2.0) * axis_z(2).z.abs() - radius
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            let a = axis_z(2);
            c.z - (length / 2.0) * a.z.abs() - radius * (1.0 - a.z * a.z).max(0.0).sqrt()
        }
        urdf_rs::Geometry::Box { size } => {
            c.z - (0..3)
                .map(|i| size.0[i] / 2.0 * axis_z(i).z.abs())
                .sum::<f64>()
        }
        urdf_rs::Geometry::Mesh { .. } => c.z,
    }
}

/// The rapier shape of a URDF primitive (URDF cylinders and capsules lie along z).
fn shape_of(
    path: &Path,
    link: &str,
    geometry: &urdf_rs::Geometry,
) -> Result<ColliderBuilder, SimError> {
    Ok(match geometry {
        urdf_rs::Geometry::Sphere { radius } => ColliderBuilder::ball(*radius as f32),
        urdf_rs::Geometry::Capsule { radius, length } => {
            ColliderBuilder::capsule_z(*length as f32 / 2.0, *radius as f32)
        }
        urdf_rs::Geometry::Box { size } => {
            let [x, y, z] = size.0;
            ColliderBuilder::cuboid(x as f32 / 2.0, y as f32 / 2.0, z as f32 / 2.0)
        }
        urdf_rs::Geometry::Cylinder { radius, length } => {
            // rapier cylinders lie along y: turn onto z.
            ColliderBuilder::cylinder(*length as f32 / 2.0, *radius as f32)
        }
        urdf_rs::Geometry::Mesh { filename, .. } => {
            return Err(unsupported(
                path,
                format!("link \"{link}\" collision"),
                format!("mesh \"{filename}\" (primitive geometry only)"),
            ));
        }
    })
}

/// The distance segment of a shape at `pose` (body frame): its axis and radius. Boxes are
/// approximated by their longest axis and half their middle extent.
fn segment_of(geometry: &urdf_rs::Geometry, pose: &Iso) -> (Vector3<f64>, Vector3<f64>, f64) {
    let c = pose.translation.vector;
    let along = |axis: usize, half: f64| {
        let d = pose.rotation * Vector3::ith(axis, half);
        (c - d, c + d)
    };
    match geometry {
        urdf_rs::Geometry::Sphere { radius } => (c, c, *radius),
        urdf_rs::Geometry::Capsule { radius, length }
        | urdf_rs::Geometry::Cylinder { radius, length } => {
            let (a, b) = along(2, length / 2.0);
            (a, b, *radius)
        }
        urdf_rs::Geometry::Box { size } => {
            let mut idx = [0usize, 1, 2];
            idx.sort_by(|&i, &j| size.0[j].total_cmp(&size.0[i]));
            let (a, b) = along(idx[0], size.0[idx[0]] / 2.0);
            (a, b, size.0[idx[1]] / 2.0)
        }
        urdf_rs::Geometry::Mesh { .. } => (c, c, 0.0),
    }
}

/// Builds the world. `initial_rad` is the pose (joint-vector order) the robot spawns in;
/// `settings` gives the ground's friction and restitution, the spawn clearance and the
/// scale of every link's mass.
pub(crate) fn build(
    model: &RobotModel,
    initial_rad: &[f64],
    settings: &crate::sim::SimSettings,
) -> Result<(PhysicsState, Layout), SimError> {
    let ground_friction = settings.ground_friction;
    let spawn_clearance_m = settings.spawn_clearance_m;
    let restitution = settings.restitution as f32;
    let mass_scale = settings.mass_scale;
    let path = model.urdf_path.as_path();
    let urdf = &model.urdf;
    let spec = &model.spec;
    if spec.legs.len() > MAX_LEGS {
        return Err(SimError::InvalidSetting {
            field: "legs".into(),
            reason: format!("{} legs, at most {MAX_LEGS}", spec.legs.len()),
        });
    }
    let link_index: HashMap<&str, usize> = urdf
        .links
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name.as_str(), i))
        .collect();
    // Joint-vector index and leg of each actuated URDF joint.
    let mut actuated: HashMap<&str, (usize, usize)> = HashMap::new();
    {
        let mut k = 0;
        for (leg, l) in spec.legs.iter().enumerate() {
            for j in &l.joints {
                actuated.insert(j.name.as_str(), (k, leg));
                k += 1;
            }
        }
    }
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); urdf.links.len()];
    for (ji, j) in urdf.joints.iter().enumerate() {
        children[link_index[j.parent.link.as_str()]].push(ji);
        let el = format!("joint \"{}\"", j.name);
        if let Some(d) = &j.dynamics
            && (d.damping != 0.0 || d.friction != 0.0)
        {
            return Err(unsupported(
                path,
                format!("{el} dynamics"),
                "joint damping/friction are not simulated; model them in the servo (robot.yaml servo)",
            ));
        }
        if !matches!(j.joint_type, urdf_rs::JointType::Fixed)
            && !actuated.contains_key(j.name.as_str())
        {
            return Err(unsupported(
                path,
                el,
                "a movable joint that is not a leg joint of robot.yaml (passive joints are not simulated)",
            ));
        }
    }

    // Plan the bodies: depth-first from the base link, fixed joints merge.
    let base = link_index[model.base_link.as_str()];
    let mut plans: Vec<BodyPlan> = vec![BodyPlan {
        link: base,
        joint: None,
        parent_body: None,
        world: Iso::identity(),
        members: vec![(base, Iso::identity())],
        leg: None,
    }];
    let mut stack: Vec<(usize, usize, Iso)> = vec![(base, 0, Iso::identity())]; // (link, body, link-in-body)
    let mut body_of_link = vec![usize::MAX; urdf.links.len()];
    let mut link_in_body = vec![Iso::identity(); urdf.links.len()];
    body_of_link[base] = 0;
    while let Some((link, body, in_body)) = stack.pop() {
        for &ji in &children[link] {
            let j = &urdf.joints[ji];
            let child = link_index[j.child.link.as_str()];
            let origin = urdf_pose(&j.origin);
            if matches!(j.joint_type, urdf_rs::JointType::Fixed) {
                let pose = in_body * origin;
                plans[body].members.push((child, pose));
                body_of_link[child] = body;
                link_in_body[child] = pose;
                stack.push((child, body, pose));
            } else {
                let (k, leg) = actuated[j.name.as_str()];
                let axis = Vector3::from(j.axis.xyz.0).normalize();
                let q = initial_rad[k];
                let world = plans[body].world
                    * in_body
                    * origin
                    * UnitQuaternion::from_scaled_axis(axis * q);
                plans.push(BodyPlan {
                    link: child,
                    joint: Some(ji),
                    parent_body: Some(body),
                    world,
                    members: vec![(child, Iso::identity())],
                    leg: Some(leg),
                });
                let b = plans.len() - 1;
                body_of_link[child] = b;
                link_in_body[child] = Iso::identity();
                stack.push((child, b, Iso::identity()));
            }
        }
    }
    // Legs inherit down the tree (a body below a leg joint belongs to that leg).
    for b in 1..plans.len() {
        if let Some(p) = plans[b].parent_body
            && let Some(leg) = plans[p].leg
            && plans[b].leg != Some(leg)
        {
            // a joint of leg X hanging below a joint of leg Y: not a leg tree we can score
            if plans[b].leg.is_some() {
                let name = &urdf.links[plans[b].link].name;
                return Err(unsupported(
                    path,
                    format!("link \"{name}\""),
                    "its joint belongs to another leg than its parent's",
                ));
            }
            plans[b].leg = Some(leg);
        }
    }

    // Spawn height.
    let mut min_z = f64::INFINITY;
    for plan in &plans {
        for (li, pose) in &plan.members {
            for c in &urdf.links[*li].collision {
                min_z = min_z.min(lowest_z(
                    &c.geometry,
                    &(plan.world * pose * urdf_pose(&c.origin)),
                ));
            }
        }
    }
    if !min_z.is_finite() {
        return Err(unsupported(path, "robot".into(), "no collision geometry"));
    }
    let lift = Iso::translation(0.0, 0.0, spawn_clearance_m - min_z);

    let mut bodies = RigidBodySet::new();
    let mut colliders = ColliderSet::new();
    let mut multibody_joints = MultibodyJointSet::new();
    let impulse_joints = ImpulseJointSet::new();

    let ground_body =
        bodies.insert(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -1.0)));
    let ground = colliders.insert_with_parent(
        ColliderBuilder::cuboid(100.0, 100.0, 1.0)
            .friction(ground_friction as f32)
            .restitution(restitution)
            .collision_groups(InteractionGroups::new(
                Group::from_bits_truncate(GROUND_GROUP),
                Group::ALL,
                InteractionTestMode::And,
            )),
        ground_body,
        &mut bodies,
    );

    let all_legs: u32 = (0..spec.legs.len()).map(leg_group).fold(0, |a, b| a | b);
    let mut handles = Vec::with_capacity(plans.len());
    let mut body_colliders = Vec::new();
    let mut colliders_of_link: Vec<Vec<ColliderHandle>> = vec![Vec::new(); urdf.links.len()];
    let mut leg_segments: Vec<Vec<LegSegment>> = vec![Vec::new(); spec.legs.len()];
    let mut leg_colliders: Vec<Vec<(ColliderHandle, bool)>> = vec![Vec::new(); spec.legs.len()];
    for plan in &plans {
        // Mass properties of the merged links, about the body's centre of mass (f64).
        let mut mass = 0.0;
        let mut moment = Vector3::zeros();
        for (li, pose) in &plan.members {
            let inertial = &urdf.links[*li].inertial;
            let m = inertial.mass.value;
            mass += m;
            moment += m * (pose * urdf_pose(&inertial.origin)).translation.vector;
        }
        if mass <= 0.0 {
            let name = &urdf.links[plan.link].name;
            return Err(unsupported(
                path,
                format!("link \"{name}\" inertial"),
                "a moving body needs a mass > 0",
            ));
        }
        let com = moment / mass;
        let mut inertia = Matrix3::zeros();
        for (li, pose) in &plan.members {
            let inertial = &urdf.links[*li].inertial;
            let i = &inertial.inertia;
            let local = Matrix3::new(
                i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
            );
            let frame = pose * urdf_pose(&inertial.origin);
            let r = frame.rotation.to_rotation_matrix();
            let d = frame.translation.vector - com;
            let m = inertial.mass.value;
            inertia += r.matrix() * local * r.matrix().transpose()
                + m * (Matrix3::identity() * d.dot(&d) - d * d.transpose());
        }
        // A uniform mass scale (robustness checks) scales the inertia with it.
        let mprops = MassProperties::with_inertia_matrix(
            Vector::new(com.x as f32, com.y as f32, com.z as f32),
            (mass * mass_scale) as f32,
            Matrix::from_cols_array(&std::array::from_fn(|k| {
                (inertia[(k % 3, k / 3)] * mass_scale) as f32
            })),
        );
        let handle = bodies.insert(
            RigidBodyBuilder::dynamic()
                .pose(to_pose(&(lift * plan.world)))
                .additional_mass_properties(mprops)
                .can_sleep(false),
        );
        handles.push(handle);
        let (member, filter) = match plan.leg {
            // The body collides with the ground and the legs (a leg folded under or over it
            // hits it, as on the real robot); the link hinged to the body does not, its
            // joint disables that contact. A leg collides with the ground, the body and the
            // other legs.
            None => (BODY_GROUP, GROUND_GROUP | all_legs),
            Some(leg) => (
                leg_group(leg),
                GROUND_GROUP | BODY_GROUP | (all_legs & !leg_group(leg)),
            ),
        };
        for (li, pose) in &plan.members {
            let link = &urdf.links[*li];
            for c in &link.collision {
                let mut at = pose * urdf_pose(&c.origin);
                let builder = shape_of(path, &link.name, &c.geometry)?;
                if matches!(c.geometry, urdf_rs::Geometry::Cylinder { .. }) {
                    at *= UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.0);
                }
                let ch = colliders.insert_with_parent(
                    builder
                        .position(to_pose(&at))
                        .density(0.0)
                        .friction(ground_friction as f32)
                        .restitution(restitution)
                        .collision_groups(InteractionGroups::new(
                            Group::from_bits_truncate(member),
                            Group::from_bits_truncate(filter),
                            InteractionTestMode::And,
                        )),
                    handle,
                    &mut bodies,
                );
                colliders_of_link[*li].push(ch);
                match plan.leg {
                    None => body_colliders.push(ch),
                    Some(leg) => {
                        leg_colliders[leg].push((ch, plan.parent_body == Some(0)));
                        let (a, b, radius) =
                            segment_of(&c.geometry, &(pose * urdf_pose(&c.origin)));
                        leg_segments[leg].push(LegSegment {
                            body: handle,
                            a,
                            b,
                            radius,
                        });
                    }
                }
            }
        }
    }

    // Joints, with servos.
    let mut joint_bodies = vec![usize::MAX; spec.num_joints()];
    for (b, plan) in plans.iter().enumerate() {
        let Some(ji) = plan.joint else { continue };
        let j = &urdf.joints[ji];
        let (k, _) = actuated[j.name.as_str()];
        joint_bodies[k] = b;
        let parent = plan.parent_body.expect("a jointed body has a parent");
        let parent_link = link_index[j.parent.link.as_str()];
        let axis = Vector3::from(j.axis.xyz.0).normalize();
        let to_axis = UnitQuaternion::rotation_between(&Vector3::x(), &axis)
            .unwrap_or_else(|| UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::PI));
        let frame1 = link_in_body[parent_link] * urdf_pose(&j.origin) * to_axis;
        let frame2 = Iso::from_parts(Translation3::identity(), to_axis);
        let js = spec.joints().nth(k).expect("joint index");
        let act = &model.actuators[k];
        let joint = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
            .local_frame1(to_pose(&frame1))
            .local_frame2(to_pose(&frame2))
            .limits(JointAxis::AngX, [js.lower_rad as f32, js.upper_rad as f32])
            .motor_model(JointAxis::AngX, MotorModel::ForceBased)
            .motor_position(
                JointAxis::AngX,
                initial_rad[k] as f32,
                act.stiffness_nm_per_rad as f32,
                act.damping_nm_s_per_rad as f32,
            )
            .motor_max_force(JointAxis::AngX, act.torque_limit_nm as f32)
            .contacts_enabled(false)
            .build();
        multibody_joints
            .insert(handles[parent], handles[b], joint, true)
            .ok_or_else(|| {
                unsupported(
                    path,
                    format!("joint \"{}\"", j.name),
                    "rapier refused the multibody joint (a loop?)",
                )
            })?;
    }
    let root = handles[0];
    let link_id = |mbj: &MultibodyJointSet, h: RigidBodyHandle| {
        *mbj.rigid_body_link(h)
            .expect("every body is in the multibody")
    };
    let multibody = link_id(&multibody_joints, root).multibody;
    let joint_links: Vec<usize> = joint_bodies
        .iter()
        .map(|&b| link_id(&multibody_joints, handles[b]).id)
        .collect();
    {
        let mb = multibody_joints
            .get_multibody_mut(multibody)
            .expect("multibody");
        for (k, &l) in joint_links.iter().enumerate() {
            let link = mb.link_mut(l).expect("link");
            link.joint.apply_displacement(&[initial_rad[k] as f32]);
            // the servo's reflected rotor inertia, on the joint's generalized coordinate
            let dof = link.assembly_id();
            mb.armature_mut()[dof] = model.actuators[k].armature_kg_m2 as f32;
            mb.damping_mut()[dof] = settings.joint_damping_nm_s_per_rad as f32;
        }
        // The free base: 3 translational then 3 rotational coordinates. rapier damps the
        // rotational ones by default; the value is the declared one.
        let base = mb.root().assembly_id();
        for d in 0..3 {
            mb.damping_mut()[base + d] = 0.0;
            mb.damping_mut()[base + 3 + d] = settings.base_angular_damping_nm_s_per_rad as f32;
        }
        mb.forward_kinematics(&bodies, true);
        mb.update_rigid_bodies(&mut bodies, true);
    }

    let mut feet = Vec::with_capacity(spec.legs.len());
    for foot in &model.foot_links {
        let li = link_index[foot.as_str()];
        let b = body_of_link[li];
        let mut cs = colliders_of_link[li].clone();
        if cs.is_empty() {
            cs = plans[b]
                .members
                .iter()
                .flat_map(|(m, _)| colliders_of_link[*m].iter().copied())
                .collect();
        }
        let radius_m = model
            .urdf
            .links
            .iter()
            .find(|l| &l.name == foot)
            .and_then(|l| {
                l.collision.iter().find_map(|c| match c.geometry {
                    urdf_rs::Geometry::Sphere { radius } => Some(radius),
                    _ => None,
                })
            })
            .unwrap_or(0.0);
        feet.push(FootSite {
            body: handles[b],
            local: link_in_body[li].translation.vector,
            colliders: cs,
            radius_m,
        });
    }
    let state = PhysicsState {
        bodies,
        colliders,
        multibody_joints,
        impulse_joints,
        islands: IslandManager::new(),
        broad_phase: BroadPhaseBvh::new(),
        narrow_phase: NarrowPhase::new(),
        soft_bodies: SoftBodySet::new(),
    };
    Ok((
        state,
        Layout {
            ground,
            root,
            body_colliders,
            multibody,
            joint_links,
            feet,
            leg_segments,
            leg_colliders,
        },
    ))
}
