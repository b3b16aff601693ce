//! Rust types of every ROS 2 interface the CPG-RBF node suite puts on the wire.
//!
//! Each message is a plain serde struct whose fields are declared **in the order of its
//! `.msg` file**: with CDR (the ROS 2 wire encoding) the order of the fields is the whole
//! contract, discovery does not check it. The crate holds
//! - the standard interfaces the suite uses ([`builtin_interfaces`], [`std_msgs`],
//!   [`geometry_msgs`], [`sensor_msgs`], [`nav_msgs`], [`trajectory_msgs`],
//!   [`rosgraph_msgs`], [`std_srvs`], [`diagnostic_msgs`], [`tf2_msgs`]);
//! - the package's own interfaces ([`msg`], [`srv`], [`action`]), defined for ROS 2 users
//!   by the rosidl package in this folder (`msg/`, `srv/`, `action/`, `package.xml`).
//!
//! Every message implements [`RosMessage`], whose [`RosMessage::TYPE_NAME`] gives its ROS
//! name (`sensor_msgs/msg/JointState`); services implement [`RosService`] and actions
//! [`RosAction`]. With the default feature `ros2-client` every message also implements
//! `ros2_client::Message`, so it can be published, subscribed and served directly.
//!
//! The [`schema`] module reads a type's wire layout back from its serde implementation;
//! the crate's tests compare that layout with the `.msg` files as parsed by the real ROS 2
//! IDL parser (`rosidl_adapter`), field by field.

use std::fmt;

use serde::{Serialize, de::DeserializeOwned};

mod fixed_array;
pub mod schema;

mod custom;
mod standard;

pub use custom::{action, msg, srv};
pub use standard::{
    builtin_interfaces, diagnostic_msgs, geometry_msgs, nav_msgs, rosgraph_msgs, sensor_msgs,
    std_msgs, std_srvs, tf2_msgs, trajectory_msgs,
};

pub use schema::SchemaError;

/// The three kinds of ROS 2 interface definitions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum InterfaceKind {
    /// A `.msg` file, or a message type of a topic.
    Msg,
    /// A `.srv` file; its request and response types are `<Name>_Request`/`<Name>_Response`.
    Srv,
    /// An `.action` file; its parts are `<Name>_Goal`, `<Name>_Result`, `<Name>_Feedback`.
    Action,
}

impl InterfaceKind {
    /// The folder / name component: `"msg"`, `"srv"` or `"action"`.
    pub const fn as_str(self) -> &'static str {
        match self {
            InterfaceKind::Msg => "msg",
            InterfaceKind::Srv => "srv",
            InterfaceKind::Action => "action",
        }
    }
}

/// A ROS 2 interface name: package, kind and name, e.g. `sensor_msgs/msg/JointState`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RosTypeName {
    full: &'static str,
    package: &'static str,
    kind: InterfaceKind,
    name: &'static str,
}

impl RosTypeName {
    /// Parses `"package/kind/Name"` at compile time (used in `const` items, where a
    /// malformed name is a compile error).
    pub const fn parse(full: &'static str) -> RosTypeName {
        let bytes = full.as_bytes();
        let mut first = 0;
        while first < bytes.len() && bytes[first] != b'/' {
            first += 1;
        }
        let mut second = first + 1;
        while second < bytes.len() && bytes[second] != b'/' {
            second += 1;
        }
        assert!(
            first > 0 && second < bytes.len() && second + 1 < bytes.len(),
            "a ROS type name has the form package/kind/Name"
        );
        let (package, rest) = full.split_at(first);
        let (kind, name) = rest.split_at(second - first);
        let (_, name) = name.split_at(1);
        let kind = match kind.as_bytes() {
            b"/msg" => InterfaceKind::Msg,
            b"/srv" => InterfaceKind::Srv,
            b"/action" => InterfaceKind::Action,
            _ => panic!("the kind of a ROS type name is msg, srv or action"),
        };
        RosTypeName {
            full,
            package,
            kind,
            name,
        }
    }

    /// The ROS package, e.g. `sensor_msgs`.
    pub const fn package(&self) -> &'static str {
        self.package
    }

    /// `msg`, `srv` or `action`.
    pub const fn kind(&self) -> InterfaceKind {
        self.kind
    }

    /// The type's own name, e.g. `JointState` or `SwapPolicy_Request`.
    pub const fn name(&self) -> &'static str {
        self.name
    }

    /// `package/kind/Name`, as `ros2 interface show` takes it.
    pub const fn as_str(&self) -> &'static str {
        self.full
    }

    /// The DDS type name ROS 2 uses on the wire: `sensor_msgs::msg::dds_::JointState_`.
    pub fn dds_type_name(&self) -> String {
        format!(
            "{}::{}::dds_::{}_",
            self.package,
            self.kind.as_str(),
            self.name
        )
    }
}

impl fmt::Display for RosTypeName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.full)
    }
}

/// The value of a constant declared in a `.msg` file (`byte OK=0`, `string X="x"`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ConstValue {
    /// `bool` constants.
    Bool(bool),
    /// Signed and unsigned integer constants (`byte`, `uint8`, `int32` ...).
    Int(i64),
    /// `float32` / `float64` constants.
    Float(f64),
    /// `string` constants.
    Str(&'static str),
}

/// A constant of a message definition, with its ROS type (`"byte"`, `"string"` ...).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RosConstant {
    /// Constant name as in the `.msg` file, e.g. `OK`.
    pub name: &'static str,
    /// ROS primitive type as in the `.msg` file, e.g. `byte`.
    pub ros_type: &'static str,
    /// Its value.
    pub value: ConstValue,
}

/// With the `ros2-client` feature, `ros2_client::Message` (so every [`RosMessage`] can be
/// published and served by ros2-client); without it, nothing.
#[cfg(feature = "ros2-client")]
pub trait WireMessage: ros2_client::Message {}
#[cfg(feature = "ros2-client")]
impl<T: ros2_client::Message> WireMessage for T {}
/// With the `ros2-client` feature, `ros2_client::Message`; without it, nothing.
#[cfg(not(feature = "ros2-client"))]
pub trait WireMessage {}
#[cfg(not(feature = "ros2-client"))]
impl<T> WireMessage for T {}

/// A ROS 2 message (a topic type, or one part of a service or action).
///
/// The serde implementation is the CDR contract; the serde struct name of every type is
/// its full ROS name (`#[serde(rename = "sensor_msgs/msg/JointState")]`), which formats
/// such as CDR, JSON and YAML ignore and [`schema`] uses to name nested types.
pub trait RosMessage:
    Serialize + DeserializeOwned + WireMessage + Clone + fmt::Debug + PartialEq + Send + Sync + 'static
{
    /// The ROS name of the type, e.g. `sensor_msgs/msg/JointState`.
    const TYPE_NAME: RosTypeName;
    /// Constants declared in the definition (empty for most types).
    const CONSTANTS: &'static [RosConstant] = &[];
}

/// A ROS 2 service type: request and response messages.
pub trait RosService: 'static {
    /// `<pkg>/srv/<Name>_Request`.
    type Request: RosMessage;
    /// `<pkg>/srv/<Name>_Response`.
    type Response: RosMessage;
    /// The service type name, e.g. `std_srvs/srv/Trigger`.
    const TYPE_NAME: RosTypeName;
}

/// A ROS 2 action type: goal, result and feedback messages.
pub trait RosAction: 'static {
    /// `<pkg>/action/<Name>_Goal`.
    type Goal: RosMessage;
    /// `<pkg>/action/<Name>_Result`.
    type Result: RosMessage;
    /// `<pkg>/action/<Name>_Feedback`.
    type Feedback: RosMessage;
    /// The action type name, e.g. `cpg_rbf_msgs/action/Train`.
    const TYPE_NAME: RosTypeName;
}

/// Something that wants to look at every interface type of the crate, generically
/// (see [`visit_all`]): the crate's tests use it to check each type's wire layout.
pub trait TypeVisitor {
    /// Called once for every message type, including service and action parts.
    fn message<M: RosMessage>(&mut self);
    /// Called once for every service type (after its request and response messages).
    fn service<S: RosService>(&mut self) {}
    /// Called once for every action type (after its goal, result and feedback messages).
    fn action<A: RosAction>(&mut self) {}
}

/// Calls `visitor` for every interface type defined in this crate.
pub fn visit_all<V: TypeVisitor>(visitor: &mut V) {
    standard::visit(visitor);
    custom::visit(visitor);
}

/// Defines a message struct: adds the derives, names the serde struct after the ROS type
/// and implements [`RosMessage`] (and `ros2_client::Message` with the feature).
macro_rules! ros_message {
    (
        $(#[$meta:meta])*
        ros_type = $full:tt;
        $(constants = $consts:expr;)?
        pub struct $name:ident { $($body:tt)* }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        #[serde(rename = $full)]
        pub struct $name { $($body)* }

        impl $crate::RosMessage for $name {
            const TYPE_NAME: $crate::RosTypeName = $crate::RosTypeName::parse($full);
            $(const CONSTANTS: &'static [$crate::RosConstant] = $consts;)?
        }

        #[cfg(feature = "ros2-client")]
        impl ros2_client::Message for $name {}
    };
}
pub(crate) use ros_message;

/// Defines a service marker type implementing [`RosService`].
macro_rules! ros_service {
    ($(#[$meta:meta])* ros_type = $full:tt; pub struct $name:ident($req:ty, $resp:ty);) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
        pub struct $name;

        impl $crate::RosService for $name {
            type Request = $req;
            type Response = $resp;
            const TYPE_NAME: $crate::RosTypeName = $crate::RosTypeName::parse($full);
        }
    };
}
pub(crate) use ros_service;

/// Defines an action marker type implementing [`RosAction`].
macro_rules! ros_action {
    ($(#[$meta:meta])* ros_type = $full:tt; pub struct $name:ident($goal:ty, $result:ty, $feedback:ty);) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
        pub struct $name;

        impl $crate::RosAction for $name {
            type Goal = $goal;
            type Result = $result;
            type Feedback = $feedback;
            const TYPE_NAME: $crate::RosTypeName = $crate::RosTypeName::parse($full);
        }
    };
}
pub(crate) use ros_action;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_names_split_into_package_kind_name() {
        let t = RosTypeName::parse("cpg_rbf_msgs/srv/SwapPolicy_Request");
        assert_eq!(t.package(), "cpg_rbf_msgs");
        assert_eq!(t.kind(), InterfaceKind::Srv);
        assert_eq!(t.name(), "SwapPolicy_Request");
        assert_eq!(
            t.dds_type_name(),
            "cpg_rbf_msgs::srv::dds_::SwapPolicy_Request_"
        );
        assert_eq!(
            <sensor_msgs::JointState as RosMessage>::TYPE_NAME.dds_type_name(),
            "sensor_msgs::msg::dds_::JointState_"
        );
    }
}
