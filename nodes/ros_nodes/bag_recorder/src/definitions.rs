//! Message definitions in the `ros2msg` encoding rosbag2 stores in MCAP schemas: the type's
//! `.msg` lines, then every nested type's, each after a line of 80 `=` and `MSG:
//! <package>/msg/<Name>` (rosbag2's `docs/message_definition_encoding.md`).
//!
//! The lines are generated from the Rust types of `cpg_rbf_msgs` (their wire layout as
//! [`cpg_rbf_msgs::schema`] reads it back from the serde implementation, which that crate's
//! tests compare field by field with the `.msg` files through the real ROS 2 IDL parser),
//! not kept by hand; comments are left out. `byte` and `char` fields are written as
//! `uint8`, their wire type.

use std::collections::{BTreeMap, VecDeque};
use std::fmt::Write as _;
use std::sync::OnceLock;

use cpg_rbf_msgs::{
    ConstValue, RosConstant, RosMessage, TypeVisitor,
    schema::{Arity, Field, FieldType, schema_of},
};

/// The 80-character separator line between the definitions of one schema.
pub const SEPARATOR: &str =
    "================================================================================";

#[derive(Debug, Clone, Default)]
struct TypeDef {
    fields: Vec<Field>,
    constants: &'static [RosConstant],
}

/// Every message type `cpg_rbf_msgs` defines, by full ROS name
/// (`sensor_msgs/msg/JointState`), with its fields and constants.
#[derive(Debug, Clone, Default)]
pub struct Definitions {
    types: BTreeMap<String, TypeDef>,
}

struct Collect<'a>(&'a mut Definitions);

impl TypeVisitor for Collect<'_> {
    fn message<M: RosMessage>(&mut self) {
        match schema_of::<M>() {
            Ok((schema, _)) => {
                for (name, fields) in schema.types {
                    self.0.types.entry(name).or_default().fields = fields;
                }
                self.0
                    .types
                    .entry(M::TYPE_NAME.as_str().to_string())
                    .or_default()
                    .constants = M::CONSTANTS;
            }
            Err(e) => log::warn!("no definition for {}: {e}", M::TYPE_NAME),
        }
    }
}

impl Definitions {
    /// The definitions of every type of `cpg_rbf_msgs` (built once).
    pub fn suite() -> &'static Definitions {
        static ALL: OnceLock<Definitions> = OnceLock::new();
        ALL.get_or_init(|| {
            let mut d = Definitions::default();
            cpg_rbf_msgs::visit_all(&mut Collect(&mut d));
            d
        })
    }

    /// Whether `type_name` (`pkg/msg/Name`) is known.
    pub fn knows(&self, type_name: &str) -> bool {
        self.types.contains_key(type_name)
    }

    /// Every known type name.
    pub fn type_names(&self) -> impl Iterator<Item = &str> {
        self.types.keys().map(String::as_str)
    }

    /// The complete `ros2msg` definition of `type_name`: its own lines, then each nested
    /// type once (breadth first, in field order). `None` for a type this crate does not know.
    pub fn ros2msg(&self, type_name: &str) -> Option<String> {
        let top = self.types.get(type_name)?;
        let mut text = body(top);
        let mut seen = vec![type_name.to_string()];
        let mut queue: VecDeque<String> = nested(top).collect();
        while let Some(dep) = queue.pop_front() {
            if seen.contains(&dep) {
                continue;
            }
            seen.push(dep.clone());
            let def = self.types.get(&dep)?;
            let _ = write!(text, "{SEPARATOR}\nMSG: {dep}\n{}", body(def));
            queue.extend(nested(def));
        }
        Some(text)
    }
}

/// The types of a definition's message fields, in field order.
fn nested(def: &TypeDef) -> impl Iterator<Item = String> + '_ {
    def.fields.iter().filter_map(|f| match &f.ty {
        FieldType::Message(name) => Some(name.clone()),
        _ => None,
    })
}

/// `pkg/msg/Name` as a `.msg` field type: `pkg/Name`.
fn field_type_name(ty: &FieldType) -> String {
    match ty {
        FieldType::Message(name) => match name.split('/').collect::<Vec<_>>()[..] {
            [pkg, _, name] => format!("{pkg}/{name}"),
            _ => name.clone(),
        },
        other => other.ros_name().to_string(),
    }
}

fn body(def: &TypeDef) -> String {
    let mut text = String::new();
    for c in def.constants {
        let value = match c.value {
            ConstValue::Bool(b) => b.to_string(),
            ConstValue::Int(i) => i.to_string(),
            ConstValue::Float(f) => format!("{f:?}"),
            ConstValue::Str(s) => format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\"")),
        };
        let _ = writeln!(text, "{} {}={value}", c.ros_type, c.name);
    }
    for f in &def.fields {
        let ty = field_type_name(&f.ty);
        let _ = match f.arity {
            Arity::Single => writeln!(text, "{ty} {}", f.name),
            Arity::Array(n) => writeln!(text, "{ty}[{n}] {}", f.name),
            Arity::Sequence => writeln!(text, "{ty}[] {}", f.name),
        };
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn joint_state_has_its_fields_then_header_then_time() {
        let text = Definitions::suite()
            .ros2msg("sensor_msgs/msg/JointState")
            .expect("known");
        let want = format!(
            "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n\
             float64[] effort\n{SEPARATOR}\nMSG: std_msgs/msg/Header\n\
             builtin_interfaces/Time stamp\nstring frame_id\n{SEPARATOR}\n\
             MSG: builtin_interfaces/msg/Time\nint32 sec\nuint32 nanosec\n"
        );
        assert_eq!(text, want);
    }

    #[test]
    fn constants_fixed_arrays_and_shared_types_once() {
        let d = Definitions::suite();
        let faults = d.ros2msg("cpg_rbf_msgs/msg/LegFaults").unwrap();
        assert!(
            faults.starts_with("string SOURCE_SERVICE=\"service\"\n"),
            "{faults}"
        );
        let odom = d.ros2msg("nav_msgs/msg/Odometry").unwrap();
        assert!(odom.contains("float64[36] covariance\n"), "{odom}");
        // Header appears once although Odometry reaches Time twice (header, nothing else).
        assert_eq!(odom.matches("MSG: std_msgs/msg/Header\n").count(), 1);
        assert_eq!(odom.matches("MSG: geometry_msgs/msg/Point\n").count(), 1);
        let diag = d.ros2msg("diagnostic_msgs/msg/DiagnosticArray").unwrap();
        assert!(
            diag.contains("MSG: diagnostic_msgs/msg/DiagnosticStatus\nbyte OK=0\n"),
            "{diag}"
        );
        assert!(d.ros2msg("no_msgs/msg/Nothing").is_none());
    }

    #[test]
    fn every_topic_type_of_the_suite_is_known() {
        let d = Definitions::suite();
        for t in [
            "trajectory_msgs/msg/JointTrajectory",
            "sensor_msgs/msg/JointState",
            "sensor_msgs/msg/Imu",
            "nav_msgs/msg/Odometry",
            "cpg_rbf_msgs/msg/Policy",
            "cpg_rbf_msgs/msg/LegFaults",
            "cpg_rbf_msgs/msg/ControllerState",
            "diagnostic_msgs/msg/DiagnosticArray",
            "rosgraph_msgs/msg/Clock",
            "tf2_msgs/msg/TFMessage",
        ] {
            assert!(d.knows(t), "{t}");
            let text = d.ros2msg(t).unwrap();
            assert!(!text.is_empty() && text.ends_with('\n'), "{t}: {text:?}");
        }
    }
}
