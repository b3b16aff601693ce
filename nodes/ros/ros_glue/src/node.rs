//! Building a node: command line, parameters, DDS participant, clock, parameter services.

use std::{
    net::IpAddr,
    str::FromStr,
    sync::{
        Arc,
        atomic::{AtomicU16, Ordering},
    },
    time::Duration,
};

use cpg_rbf_msgs::{RosAction, RosMessage, RosService, rosgraph_msgs::Clock};
use futures::StreamExt;
use ros2_client::{
    ActionTypeName, Client, Context, MessageTypeName, Node, NodeName, NodeOptions, Publisher,
    QosProfile, Server, ServiceMapping, ServiceTypeName, Subscription,
    action::{ActionClientQosPolicies, ActionServerQosPolicies},
};
use rustdds::DomainParticipantBuilder;
use tokio::task::JoinHandle;

use crate::{
    args::{Remap, RosArgs},
    clock::{RosClock, SimTimeSender},
    error::{GlueError, Result},
    logging, names, param_services,
    params::Params,
    qos,
};

/// Environment variable naming the DDS interfaces (comma-separated IP addresses, `all` for
/// every interface). The `dds_interfaces` parameter overrides it.
pub const ENV_INTERFACES: &str = "CPG_RBF_DDS_INTERFACES";
/// Environment variable naming the unicast DDS discovery peers (comma-separated IPv4
/// addresses or host names). The `dds_peers` parameter overrides it.
pub const ENV_PEERS: &str = "CPG_RBF_DDS_PEERS";
/// Most peers a node accepts: each peer gets every SPDP announcement at
/// [`PEER_PARTICIPANT_IDS`] ports, so a list far longer than any pool is a mistake.
pub const MAX_PEERS: usize = 64;
/// The participant ids (0..this) whose well-known SPDP unicast port a peer is sent the
/// announcements at: the participants of one DDS domain on one host take the ids from 0
/// up, so at most this many nodes per host and domain are reachable through a peer entry
/// (rustdds's bound for its localhost peers; Cyclone DDS's `MaxAutoParticipantIndex`).
pub const PEER_PARTICIPANT_IDS: u16 = rustdds::SPDP_LOCALHOST_PEER_COUNT;
/// Environment variable naming the service mapping (`cyclone`, `fastdds`/`enhanced`,
/// `basic`). The `service_mapping` parameter overrides it; `RMW_IMPLEMENTATION` is the
/// fallback.
pub const ENV_SERVICE_MAPPING: &str = "CPG_RBF_SERVICE_MAPPING";
/// The ROS 2 domain id variable.
pub const ENV_DOMAIN_ID: &str = "ROS_DOMAIN_ID";
/// Largest domain id whose RTPS ports fit in 16 bits (7400 + 250 d + 11 + 2 * 120).
pub const MAX_DOMAIN_ID: u16 = 232;

/// The ROS 2 distro whose wire details (GID format) ros2-client was built for, as a Cargo
/// feature of ros2-client (the workspace uses its default, `jazzy`; Humble needs the
/// workspace dependency built with `default-features = false, features = ["dds",
/// "humble", "mio_1", "mio_06"]`). ros2-client logs a warning when `ROS_DISTRO` differs.
pub const ROS_DISTRO: ros2_client::RosDistro = ros2_client::COMPILED_ROS_DISTRO;

/// Parses a service mapping name: `cyclone` (rmw_cyclonedds_cpp), `fastdds`/`enhanced`
/// (rmw_fastrtps_cpp, ROS 2's default RMW), `basic`.
pub fn parse_service_mapping(text: &str) -> Option<ServiceMapping> {
    match text.trim().to_ascii_lowercase().as_str() {
        "cyclone" | "cyclonedds" | "rmw_cyclonedds_cpp" => Some(ServiceMapping::Cyclone),
        "enhanced" | "fastdds" | "fastrtps" | "rmw_fastrtps_cpp" | "rmw_fastrtps_dynamic_cpp" => {
            Some(ServiceMapping::Enhanced)
        }
        "basic" | "rmw_connextdds" => Some(ServiceMapping::Basic),
        _ => None,
    }
}

/// Parses a DDS interface list: `all`, or comma/space-separated IP addresses.
pub fn parse_interfaces(text: &str) -> std::result::Result<Vec<IpAddr>, String> {
    if text.trim().eq_ignore_ascii_case("all") {
        return Ok(vec![]);
    }
    text.split([',', ' '])
        .filter(|s| !s.is_empty())
        .map(|s| IpAddr::from_str(s).map_err(|e| format!("`{s}`: {e}")))
        .collect()
}

/// Splits a peer list (comma or space separated; empty entries ignored) and checks each
/// entry's form: an IPv4 address, or a host name (letters, digits, `-`, `.`), no port.
/// At most [`MAX_PEERS`] entries.
pub fn parse_peers(text: &str) -> std::result::Result<Vec<String>, String> {
    let peers: Vec<String> = text
        .split([',', ' '])
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::to_string)
        .collect();
    if peers.len() > MAX_PEERS {
        return Err(format!(
            "{} peers, at most {MAX_PEERS} (each gets every discovery announcement at {PEER_PARTICIPANT_IDS} ports)",
            peers.len()
        ));
    }
    for p in &peers {
        check_peer_form(p)?;
    }
    Ok(peers)
}

fn check_peer_form(p: &str) -> std::result::Result<(), String> {
    if let Ok(ip) = IpAddr::from_str(p) {
        return match ip {
            IpAddr::V4(v4) if v4.is_multicast() || v4.is_broadcast() || v4.is_unspecified() => {
                Err(format!("`{p}` is not a unicast address"))
            }
            IpAddr::V4(_) => Ok(()),
            IpAddr::V6(_) => Err(format!(
                "`{p}`: IPv6 peers are not supported (the DDS unicast transport is IPv4)"
            )),
        };
    }
    if p.contains(':') {
        return Err(format!(
            "`{p}`: a peer is an address or a host name, without a port (DDS uses the domain's well-known ports)"
        ));
    }
    // All digits and dots but no address (`10.0.0.300`): a mistyped address, not a name.
    if p.chars().all(|c| c.is_ascii_digit() || c == '.') {
        return Err(format!("`{p}` is not an IPv4 address"));
    }
    let name_ok = p.len() <= 253
        && p.split('.').all(|label| {
            !label.is_empty()
                && label.len() <= 63
                && !label.starts_with('-')
                && !label.ends_with('-')
                && label.chars().all(|c| c.is_ascii_alphanumeric() || c == '-')
        });
    if name_ok {
        Ok(())
    } else {
        Err(format!("`{p}` is neither an IPv4 address nor a host name"))
    }
}

/// Resolves peers (checked by [`parse_peers`]) to IPv4 addresses: an address stands for
/// itself, a host name for all its IPv4 addresses (resolved once, when the node starts).
pub fn resolve_peers(peers: &[String]) -> std::result::Result<Vec<IpAddr>, String> {
    use std::net::ToSocketAddrs;
    let mut out: Vec<IpAddr> = Vec::new();
    for p in peers {
        check_peer_form(p)?;
        let addrs: Vec<IpAddr> = match IpAddr::from_str(p) {
            Ok(ip) => vec![ip],
            Err(_) => (p.as_str(), 0)
                .to_socket_addrs()
                .map_err(|e| format!("host name `{p}` does not resolve: {e}"))?
                .map(|a| a.ip())
                .filter(IpAddr::is_ipv4)
                .collect(),
        };
        if addrs.is_empty() {
            return Err(format!("host name `{p}` has no IPv4 address"));
        }
        for a in addrs {
            if !out.contains(&a) {
                out.push(a);
            }
        }
    }
    Ok(out)
}

/// Checks that every address is one of this machine's: DDS pinned to an address that no
/// interface has starts, then reaches nobody. Tried by binding a UDP socket to it (port 0,
/// closed at once), which fails with "cannot assign requested address" for such an address.
pub fn check_local_addresses(addrs: &[IpAddr]) -> std::result::Result<(), String> {
    for addr in addrs {
        if let Err(e) = std::net::UdpSocket::bind((*addr, 0)) {
            return Err(format!(
                "{addr} is not an address of this machine ({e}); give local addresses or [all]"
            ));
        }
    }
    Ok(())
}

/// Builds a [`RosNode`]. Every setting has a default, so `RosNode::builder("x").build()`
/// gives a working node on `ROS_DOMAIN_ID` (or 0), loopback only, Cyclone service mapping.
#[derive(Debug)]
#[must_use]
pub struct NodeBuilder {
    name: String,
    namespace: String,
    args: Option<RosArgs>,
    domain_id: Option<u16>,
    interfaces: Option<Vec<IpAddr>>,
    peers: Option<Vec<IpAddr>>,
    service_mapping: Option<ServiceMapping>,
    rosout: bool,
}

impl NodeBuilder {
    /// The node's namespace unless `-r __ns:=` says otherwise (default `/`).
    pub fn namespace(mut self, ns: &str) -> Self {
        self.namespace = ns.to_string();
        self
    }

    /// Use this command line instead of the process's `--ros-args` blocks: an executable
    /// passes [`RosArgs::for_program`] (which refuses stray arguments), tests their own.
    pub fn args(mut self, args: RosArgs) -> Self {
        self.args = Some(args);
        self
    }

    /// Use this domain id instead of `ROS_DOMAIN_ID` (tests give each a private one).
    pub fn domain_id(mut self, id: u16) -> Self {
        self.domain_id = Some(id);
        self
    }

    /// Pin DDS to these local addresses (empty = all interfaces), overriding the
    /// `dds_interfaces` parameter and `CPG_RBF_DDS_INTERFACES`.
    pub fn interfaces(mut self, addrs: impl IntoIterator<Item = IpAddr>) -> Self {
        self.interfaces = Some(addrs.into_iter().collect());
        self
    }

    /// Discover other participants by unicast at these addresses, with no multicast at
    /// all (empty = multicast discovery), overriding the `dds_peers` parameter and
    /// `CPG_RBF_DDS_PEERS`.
    pub fn peers(mut self, addrs: impl IntoIterator<Item = IpAddr>) -> Self {
        self.peers = Some(addrs.into_iter().collect());
        self
    }

    /// Use this service mapping, overriding the `service_mapping` parameter and the
    /// environment.
    pub fn service_mapping(mut self, mapping: ServiceMapping) -> Self {
        self.service_mapping = Some(mapping);
        self
    }

    /// Publish log records on `/rosout` (default true; `--disable-rosout-logs` turns off).
    pub fn rosout(mut self, enabled: bool) -> Self {
        self.rosout = enabled;
        self
    }

    /// Creates the node; must run inside a tokio runtime (background tasks are spawned).
    pub fn build(self) -> Result<RosNode> {
        let runtime = tokio::runtime::Handle::try_current().map_err(|_| GlueError::NoRuntime)?;
        let args = match self.args {
            Some(a) => a,
            None => RosArgs::from_env()?,
        };
        logging::init_logging(args.log_level, !args.disable_stdout);

        let name = args.node_name.clone().unwrap_or(self.name);
        names::validate_node_name(&name)?;
        let namespace =
            names::normalize_namespace(args.namespace.as_deref().unwrap_or(&self.namespace))?;
        let fqn = names::fully_qualified(&namespace, &name);
        let remaps = args.remaps_for(&fqn, &name);
        let params = Params::new(&fqn, args.param_overrides(&fqn, &name)?);

        let use_sim_time: bool = params
            .declare(
                "use_sim_time",
                false,
                "follow /clock (rosgraph_msgs/Clock) instead of the system clock",
            )
            .read_only()
            .get()?;
        let env_mapping = std::env::var(ENV_SERVICE_MAPPING)
            .ok()
            .or_else(|| std::env::var("RMW_IMPLEMENTATION").ok())
            .unwrap_or_else(|| "cyclone".into());
        let mapping_text: String = params
            .declare(
                "service_mapping",
                env_mapping,
                "DDS service mapping of the peers: cyclone (rmw_cyclonedds_cpp) or fastdds (rmw_fastrtps_cpp)",
            )
            .read_only()
            .validate(|s| {
                parse_service_mapping(s)
                    .map(|_| ())
                    .ok_or_else(|| "expected cyclone, fastdds or basic".into())
            })
            .get()?;
        let service_mapping = self
            .service_mapping
            .or_else(|| parse_service_mapping(&mapping_text))
            .unwrap_or(ServiceMapping::Cyclone);
        let env_interfaces = match std::env::var(ENV_INTERFACES) {
            Ok(v) => {
                parse_interfaces(&v).map_err(|reason| GlueError::BadEnv {
                    var: ENV_INTERFACES,
                    value: v.clone(),
                    reason,
                    cause: None,
                })?;
                v.split([',', ' '])
                    .filter(|s| !s.is_empty())
                    .map(str::to_string)
                    .collect()
            }
            Err(_) => vec!["127.0.0.1".to_string()],
        };
        let interface_texts: Vec<String> = params
            .declare(
                "dds_interfaces",
                env_interfaces,
                "local IP addresses DDS uses (empty or [all] = every interface); default loopback only",
            )
            .read_only()
            .validate(|v| parse_interfaces(&v.join(",")).map(|_| ()))
            .get()?;
        let interfaces = match self.interfaces {
            Some(i) => i,
            None => parse_interfaces(&interface_texts.join(",")).unwrap_or_default(),
        };
        check_local_addresses(&interfaces).map_err(|reason| GlueError::BadSetting {
            name: "dds_interfaces",
            value: interface_texts.join(","),
            reason,
        })?;

        let env_peers = match std::env::var(ENV_PEERS) {
            Ok(v) => parse_peers(&v).map_err(|reason| GlueError::BadEnv {
                var: ENV_PEERS,
                value: v.clone(),
                reason,
                cause: None,
            })?,
            Err(_) => vec![],
        };
        let peer_texts: Vec<String> = params
            .declare(
                "dds_peers",
                env_peers,
                "unicast DDS discovery peers (IPv4 addresses or host names); given, DDS uses no multicast; empty = multicast discovery",
            )
            .read_only()
            .validate(|v| parse_peers(&v.join(",")).map(|_| ()))
            .get()?;
        let peers = match self.peers {
            Some(p) => p,
            None => resolve_peers(&peer_texts).map_err(|reason| GlueError::BadSetting {
                name: "dds_peers",
                value: peer_texts.join(","),
                reason,
            })?,
        };

        let domain_id = match self.domain_id {
            Some(d) => d,
            None => domain_id_from_env()?,
        };
        if domain_id > MAX_DOMAIN_ID {
            return Err(GlueError::BadSetting {
                name: "domain id",
                value: domain_id.to_string(),
                reason: format!("must be 0..={MAX_DOMAIN_ID}"),
            });
        }

        let mut dpb = DomainParticipantBuilder::new(domain_id);
        if !interfaces.is_empty() {
            dpb = dpb.with_only_networks(interfaces.clone());
        }
        if !peers.is_empty() {
            // Unicast only, as Cyclone DDS with `Peers` and `AllowMulticast false`: the
            // peers are where multicast does not reach (or is not wanted), and a request
            // to one worker multicast would reach every host (patches/README.md).
            dpb = dpb.with_unicast_peers(peers.clone()).allow_multicast(false);
        }
        let participant = dpb
            .build()
            .map_err(|e| GlueError::dds(format!("participant on domain {domain_id}"), e))?;
        let context = Context::from_domain_participant(participant)
            .map_err(|e| GlueError::dds("ROS 2 context", e))?;
        let rosout = self.rosout && !args.disable_rosout;
        let options = NodeOptions::new()
            .enable_rosout(rosout)
            // ros2-client's own parameter services use the Enhanced mapping only and its
            // own store: ours (param_services) follow `service_mapping` and `Params`.
            .start_parameter_services(false);
        let node_name = NodeName::new(&namespace, &name).map_err(|e| GlueError::BadName {
            name: fqn.clone(),
            reason: e.to_string(),
            cause: Some(Box::new(e)),
        })?;
        let mut node = context
            .new_node(node_name, options)
            .map_err(|e| GlueError::dds(format!("node {fqn}"), e))?;

        let mut tasks = Vec::new();
        let spinner = node
            .spinner()
            .map_err(|e| GlueError::dds(format!("spinner of {fqn}"), e))?;
        // Not in `tasks`: the spinner stops by itself when the ros2-client Node is dropped.
        runtime.spawn(async move {
            if let Err(e) = spinner.spin().await {
                log::error!("ROS spinner stopped: {e}");
            }
        });

        let clock = if use_sim_time {
            let (clock, feed) = RosClock::simulated();
            let topic = names::resolve("/clock", &namespace, &name, &remaps)?;
            let sub = create_subscription::<Clock>(&mut node, &topic, qos::CLOCK)?;
            tasks.push(runtime.spawn(feed_sim_time(sub, feed)));
            clock
        } else {
            RosClock::system()
        };

        tasks.push(param_services::start(
            &runtime,
            &context,
            &mut node,
            &fqn,
            service_mapping,
            params.clone(),
            clock.clone(),
        )?);

        if rosout {
            logging::attach_rosout(
                node.logging_handle(),
                args.log_level.unwrap_or(log::LevelFilter::Info),
            );
        }
        log::info!(
            "node {fqn} on ROS_DOMAIN_ID {domain_id}, DDS interfaces {}, {}, service mapping {service_mapping:?}, \
             {} time, ros2-client built for {ROS_DISTRO}",
            if interfaces.is_empty() {
                "all".to_string()
            } else {
                format!("{interfaces:?}")
            },
            if peers.is_empty() {
                "multicast discovery".to_string()
            } else {
                format!("unicast peers {peers:?} (no multicast)")
            },
            if use_sim_time { "simulation" } else { "system" },
        );

        Ok(RosNode {
            node,
            _context: context,
            name,
            namespace,
            fqn,
            remaps,
            params,
            clock,
            service_mapping,
            domain_id,
            interfaces,
            peers,
            program_args: args.program_args,
            tasks,
        })
    }
}

fn domain_id_from_env() -> Result<u16> {
    match std::env::var(ENV_DOMAIN_ID) {
        Err(_) => Ok(0),
        Ok(v) if v.trim().is_empty() => Ok(0),
        Ok(v) => v.trim().parse::<u16>().map_err(|e| GlueError::BadEnv {
            var: ENV_DOMAIN_ID,
            value: v.clone(),
            reason: e.to_string(),
            cause: Some(Box::new(e)),
        }),
    }
}

/// Waits for SIGINT (Ctrl-C) or SIGTERM (what launch scripts, `ros2 launch` after its grace
/// period and service managers send) and returns the signal's name, so that an executable
/// stops cleanly on either, as rclcpp's nodes do. A signal whose handler cannot be
/// installed keeps its default action (the process ends).
pub async fn shutdown_signal() -> &'static str {
    use tokio::signal::unix::{Signal, SignalKind, signal};
    async fn received(handler: Option<Signal>) {
        match handler {
            Some(mut s) => {
                s.recv().await;
            }
            None => std::future::pending().await,
        }
    }
    let int = signal(SignalKind::interrupt()).ok();
    let term = signal(SignalKind::terminate()).ok();
    tokio::select! {
        _ = received(int) => "SIGINT",
        _ = received(term) => "SIGTERM",
    }
}

/// A fresh domain id for a test: derived from the process id and a per-process counter,
/// within `base..base + 100` (below [`MAX_DOMAIN_ID`]), so parallel test processes and
/// tests of one process rarely share one.
pub fn private_domain_id(base: u16) -> u16 {
    static NEXT: AtomicU16 = AtomicU16::new(0);
    let n = NEXT.fetch_add(1, Ordering::SeqCst);
    let span = 100u32;
    let base = base.min(MAX_DOMAIN_ID - span as u16);
    base + ((std::process::id() * 7 + u32::from(n)) % span) as u16
}

async fn feed_sim_time(sub: Subscription<Clock>, feed: SimTimeSender) {
    let stream = sub.async_stream();
    futures::pin_mut!(stream);
    while let Some(item) = stream.next().await {
        match item {
            Ok((clock, _info)) => feed.set(clock.clock),
            Err(e) => log::warn!("/clock receive error: {e}"),
        }
    }
}

fn message_type<M: RosMessage>() -> MessageTypeName {
    MessageTypeName::new(M::TYPE_NAME.package(), M::TYPE_NAME.name())
}

fn service_type<S: RosService>() -> ServiceTypeName {
    ServiceTypeName::new(S::TYPE_NAME.package(), S::TYPE_NAME.name())
}

fn action_type<A: RosAction>() -> ActionTypeName {
    ActionTypeName::new(A::TYPE_NAME.package(), A::TYPE_NAME.name())
}

fn create_subscription<M: RosMessage>(
    node: &mut Node,
    absolute: &str,
    qos: QosProfile,
) -> Result<Subscription<M>> {
    let topic = node
        .create_topic(&names::to_ros2_name(absolute)?, message_type::<M>(), &qos)
        .map_err(|e| GlueError::dds(format!("topic {absolute}"), e))?;
    node.create_subscription(&topic, Some(qos))
        .map_err(|e| GlueError::dds(format!("subscription to {absolute}"), e))
}

/// A ROS 2 node of the suite: names resolved like rcl, parameters from files and `-p`,
/// `use_sim_time`, explicit QoS, the service mapping of the peers' RMW.
pub struct RosNode {
    node: Node,
    _context: Context,
    name: String,
    namespace: String,
    fqn: String,
    remaps: Vec<Remap>,
    params: Params,
    clock: RosClock,
    service_mapping: ServiceMapping,
    domain_id: u16,
    interfaces: Vec<IpAddr>,
    peers: Vec<IpAddr>,
    program_args: Vec<String>,
    tasks: Vec<JoinHandle<()>>,
}

impl std::fmt::Debug for RosNode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RosNode")
            .field("fqn", &self.fqn)
            .field("domain_id", &self.domain_id)
            .field("service_mapping", &self.service_mapping)
            .field("interfaces", &self.interfaces)
            .field("peers", &self.peers)
            .finish_non_exhaustive()
    }
}

impl Drop for RosNode {
    fn drop(&mut self) {
        for t in &self.tasks {
            t.abort();
        }
    }
}

impl RosNode {
    /// Starts building node `name` (the default name; `-r __node:=` overrides it).
    pub fn builder(name: &str) -> NodeBuilder {
        NodeBuilder {
            name: name.to_string(),
            namespace: "/".into(),
            args: None,
            domain_id: None,
            interfaces: None,
            peers: None,
            service_mapping: None,
            rosout: true,
        }
    }

    /// Base name (after `-r __node:=`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Namespace (after `-r __ns:=`).
    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    /// `/ns/name`.
    pub fn fully_qualified_name(&self) -> &str {
        &self.fqn
    }

    /// Arguments outside `--ros-args`, program name first.
    pub fn program_args(&self) -> &[String] {
        &self.program_args
    }

    /// The node's parameters (declare yours, then call [`Params::check_all_used`]).
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The node's clock (sim time under `use_sim_time`).
    pub fn clock(&self) -> &RosClock {
        &self.clock
    }

    /// The DDS domain id.
    pub fn domain_id(&self) -> u16 {
        self.domain_id
    }

    /// The unicast discovery peers (resolved; empty = multicast discovery).
    pub fn peers(&self) -> &[IpAddr] {
        &self.peers
    }

    /// The service mapping in use.
    pub fn service_mapping(&self) -> ServiceMapping {
        self.service_mapping
    }

    /// Resolves a topic or service name (relative, `~/`, remaps) to an absolute one.
    pub fn resolve(&self, name: &str) -> Result<String> {
        names::resolve(name, &self.namespace, &self.name, &self.remaps)
    }

    /// `name` resolved: the absolute name (for errors) and its ros2-client form.
    fn resolve_ros2(&self, name: &str) -> Result<(String, ros2_client::Name)> {
        let absolute = self.resolve(name)?;
        let ros2 = names::to_ros2_name(&absolute)?;
        Ok((absolute, ros2))
    }

    /// A service or action endpoint on `name` (resolved), made by `make` with the node's
    /// service mapping; a failure is a [`GlueError::Dds`] naming `what` and the name.
    fn named_endpoint<T, E>(
        &mut self,
        name: &str,
        what: &str,
        make: impl FnOnce(&mut Node, ServiceMapping, &ros2_client::Name) -> std::result::Result<T, E>,
    ) -> Result<T>
    where
        E: std::error::Error + Send + Sync + 'static,
    {
        let (absolute, ros2_name) = self.resolve_ros2(name)?;
        make(&mut self.node, self.service_mapping, &ros2_name)
            .map_err(|e| GlueError::dds(format!("{what} {absolute}"), e))
    }

    /// The node's DDS participant (a handle), for endpoints below ROS 2's typed ones: e.g.
    /// bag_recorder's readers that keep each sample's serialized bytes.
    pub fn dds_participant(&self) -> rustdds::DomainParticipant {
        self._context.domain_participant()
    }

    /// The underlying ros2-client node, for anything this crate does not wrap.
    pub fn ros2_node(&mut self) -> &mut Node {
        &mut self.node
    }

    /// A publisher of `M` on `topic` (resolved); pick `qos` from [`crate::qos`].
    /// `ros2 topic echo <topic>` shows what it sends.
    pub fn publisher<M: RosMessage>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Publisher<M>> {
        let absolute = self.resolve(topic)?;
        let t = self
            .node
            .create_topic(&names::to_ros2_name(&absolute)?, message_type::<M>(), &qos)
            .map_err(|e| GlueError::dds(format!("topic {absolute}"), e))?;
        self.node
            .create_publisher(&t, Some(qos))
            .map_err(|e| GlueError::dds(format!("publisher on {absolute}"), e))
    }

    /// A subscription to `M` on `topic` (resolved). `ros2 topic pub <topic> ...` feeds it.
    /// Its `async_stream()` is not `Unpin`: `futures::pin_mut!` it.
    pub fn subscription<M: RosMessage>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Subscription<M>> {
        let absolute = self.resolve(topic)?;
        create_subscription(&mut self.node, &absolute, qos)
    }

    /// A server of service type `S` on `service` (resolved), reliable depth 10, with the
    /// node's service mapping. `ros2 service call <service> <type> "{...}"` calls it.
    pub fn server<S: RosService>(
        &mut self,
        service: &str,
    ) -> Result<Server<S::Request, S::Response>> {
        self.named_endpoint(service, "service server", |node, mapping, name| {
            node.create_server(
                mapping,
                name,
                &service_type::<S>(),
                qos::SERVICE,
                qos::SERVICE,
            )
        })
    }

    /// A client of service type `S` on `service` (resolved), with the node's mapping.
    pub fn client<S: RosService>(
        &mut self,
        service: &str,
    ) -> Result<Client<S::Request, S::Response>> {
        self.named_endpoint(service, "service client", |node, mapping, name| {
            node.create_client(
                mapping,
                name,
                &service_type::<S>(),
                qos::SERVICE,
                qos::SERVICE,
            )
        })
    }

    /// An action server of type `A` on `action` (resolved); status latched, other
    /// endpoints reliable volatile. `ros2 action send_goal <action> <type> "{...}"`.
    pub fn action_server<A: RosAction>(
        &mut self,
        action: &str,
    ) -> Result<ros2_client::ActionServer<A::Goal, A::Result, A::Feedback>>
    where
        A::Goal: Clone,
        A::Result: Clone,
    {
        let qos = ActionServerQosPolicies {
            goal_service: qos::SERVICE,
            result_service: qos::SERVICE,
            cancel_service: qos::SERVICE,
            feedback_publisher: qos::COMMAND,
            status_publisher: qos::LATCHED,
        };
        self.named_endpoint(action, "action server", |node, mapping, name| {
            node.create_action_server(mapping, name, &action_type::<A>(), qos)
        })
    }

    /// An action client of type `A` on `action` (resolved).
    pub fn action_client<A: RosAction>(
        &mut self,
        action: &str,
    ) -> Result<ros2_client::ActionClient<A::Goal, A::Result, A::Feedback>>
    where
        A::Goal: Clone,
        A::Result: Clone,
    {
        let qos = ActionClientQosPolicies {
            goal_service: qos::SERVICE,
            result_service: qos::SERVICE,
            cancel_service: qos::SERVICE,
            feedback_subscription: qos::COMMAND,
            status_subscription: qos::LATCHED,
        };
        self.named_endpoint(action, "action client", |node, mapping, name| {
            node.create_action_client(mapping, name, &action_type::<A>(), qos)
        })
    }

    /// Waits until `publisher` is matched with at least one subscription.
    pub async fn wait_for_subscriber<M: serde::Serialize>(
        &self,
        publisher: &Publisher<M>,
        timeout: Duration,
    ) -> Result<()> {
        wait_rechecking(timeout, "a subscriber", || {
            publisher.wait_for_subscription(&self.node)
        })
        .await
    }

    /// Waits until `subscription` is matched with at least one publisher.
    pub async fn wait_for_publisher<M: 'static>(
        &self,
        subscription: &Subscription<M>,
        timeout: Duration,
    ) -> Result<()> {
        wait_rechecking(timeout, "a publisher", || {
            subscription.wait_for_publisher(&self.node)
        })
        .await
    }

    /// Waits until `client`'s server is matched (request reader and reply writer).
    pub async fn wait_for_service<Req, Resp>(
        &self,
        client: &Client<Req, Resp>,
        timeout: Duration,
    ) -> Result<()>
    where
        Req: ros2_client::Message + Clone + 'static,
        Resp: ros2_client::Message + 'static,
    {
        wait_rechecking(timeout, "the service server", || {
            client.wait_for_service(&self.node)
        })
        .await
    }

    /// Serves service `S` on `service` (resolved) with `handler`, on a task that lives as
    /// long as the node: every request gets `handler`'s response. For handlers that need
    /// other state of the node, create the [`Server`] with [`RosNode::server`] instead and
    /// poll it in the node's own loop.
    pub fn serve<S, F>(&mut self, service: &str, mut handler: F) -> Result<()>
    where
        S: RosService,
        F: FnMut(S::Request) -> S::Response + Send + 'static,
    {
        let server = self.server::<S>(service)?;
        let absolute = self.resolve(service)?;
        let task = tokio::spawn(async move {
            let requests = server.receive_request_stream();
            futures::pin_mut!(requests);
            while let Some(request) = requests.next().await {
                match request {
                    Ok((id, req)) => {
                        crate::service::send_reply(&server, id, handler(req), &absolute).await;
                    }
                    Err(e) => log::warn!("{absolute}: bad request: {e:?}"),
                }
            }
        });
        self.tasks.push(task);
        Ok(())
    }

    /// Subscribes to `M` on `topic` and forwards every sample into a bounded channel (an
    /// `Unpin` receiver that is easy to `select!` on). When the channel is full the oldest
    /// pending samples are kept and new ones dropped, with a warning; samples that fail to
    /// decode are dropped with a warning.
    pub fn subscribe_channel<M: RosMessage>(
        &mut self,
        topic: &str,
        qos: QosProfile,
        capacity: usize,
    ) -> Result<tokio::sync::mpsc::Receiver<M>> {
        let sub = self.subscription::<M>(topic, qos)?;
        let absolute = self.resolve(topic)?;
        let (tx, rx) = tokio::sync::mpsc::channel(capacity.max(1));
        let task = tokio::spawn(async move {
            let stream = sub.async_stream();
            futures::pin_mut!(stream);
            // Ends (dropping the subscription, so its DDS reader goes) as soon as the
            // receiver is dropped, not at the next sample, which may never come.
            while let Some(item) = tokio::select! {
                item = stream.next() => item,
                () = tx.closed() => None,
            } {
                match item {
                    Ok((msg, _)) => match tx.try_send(msg) {
                        Ok(()) => {}
                        Err(tokio::sync::mpsc::error::TrySendError::Full(_)) => {
                            log::warn!("{absolute}: receiver is behind, sample dropped");
                        }
                        Err(tokio::sync::mpsc::error::TrySendError::Closed(_)) => break,
                    },
                    Err(e) => log::warn!("{absolute}: undecodable sample dropped: {e:?}"),
                }
            }
        });
        self.keep_task(task);
        Ok(rx)
    }

    /// Subscribes `topic` keeping only the latest sample, mapped by `map` on the forwarding
    /// task (e.g. a conversion that should not run on the caller's loop): a burst of
    /// samples coalesces to the newest one, which is never dropped (unlike a full
    /// [`Self::subscribe_channel`], which drops the newest). `changed()` on the receiver
    /// wakes on each new value.
    pub fn subscribe_latest<M: RosMessage, T: Send + Sync + 'static>(
        &mut self,
        topic: &str,
        qos: QosProfile,
        map: impl Fn(M) -> T + Send + 'static,
    ) -> Result<tokio::sync::watch::Receiver<Option<T>>> {
        let sub = self.subscription::<M>(topic, qos)?;
        let absolute = self.resolve(topic)?;
        let (tx, rx) = tokio::sync::watch::channel(None);
        let task = tokio::spawn(async move {
            let stream = sub.async_stream();
            futures::pin_mut!(stream);
            // As in `subscribe_channel`: ends when the receiver is dropped.
            while let Some(item) = tokio::select! {
                item = stream.next() => item,
                () = tx.closed() => None,
            } {
                match item {
                    Ok((msg, _)) => {
                        tx.send_replace(Some(map(msg)));
                        if tx.is_closed() {
                            break;
                        }
                    }
                    Err(e) => log::warn!("{absolute}: undecodable sample dropped: {e:?}"),
                }
            }
        });
        self.keep_task(task);
        Ok(rx)
    }

    /// Keeps a background task alive as long as the node (aborted when it is dropped).
    pub fn attach_task(&mut self, task: JoinHandle<()>) {
        self.keep_task(task);
    }

    /// Adds `task` to the node's, forgetting those that ended (a node that subscribes
    /// once per goal would otherwise keep one handle per goal forever).
    fn keep_task(&mut self, task: JoinHandle<()>) {
        self.tasks.retain(|t| !t.is_finished());
        self.tasks.push(task);
    }
}

/// Shared handle type used by nodes that serve requests from several tasks.
pub type SharedParams = Arc<Params>;

/// How often a discovery wait re-reads the match state.
const RECHECK: Duration = Duration::from_millis(250);

/// Runs a ros2-client discovery wait (`wait_for_service`, `wait_for_subscription`,
/// `wait_for_publisher`) for at most `timeout`, restarting it every [`RECHECK`]. Those waits
/// read the match state once, then resolve only on a later discovery event that finds the
/// match recorded; a match recorded after its event (the spinner maps DDS events to graph
/// events) is then never seen and the wait hangs (read in ros2-client 0.12.1's source; in
/// one CI run a 30 s wait for a running node's service timed out, most likely so). A
/// restarted wait reads the match state first. On timeout, [`GlueError::Timeout`] naming
/// `what` (what was waited for).
async fn wait_rechecking<F, Fut>(timeout: Duration, what: &str, mut wait: F) -> Result<()>
where
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = ()>,
{
    let deadline = tokio::time::Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(tokio::time::Instant::now());
        if left.is_zero() {
            return Err(GlueError::Timeout {
                what: what.into(),
                seconds: timeout.as_secs_f64(),
            });
        }
        if tokio::time::timeout(left.min(RECHECK), wait())
            .await
            .is_ok()
        {
            return Ok(());
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_local_addresses_pass() {
        assert_eq!(check_local_addresses(&[]), Ok(()));
        assert_eq!(
            check_local_addresses(&["127.0.0.1".parse().unwrap()]),
            Ok(())
        );
        // 192.0.2.0/24 is reserved for documentation (RFC 5737): no interface has it.
        let err =
            check_local_addresses(&["127.0.0.1".parse().unwrap(), "192.0.2.7".parse().unwrap()])
                .unwrap_err();
        assert!(
            err.starts_with("192.0.2.7 is not an address of this machine"),
            "{err}"
        );
    }

    #[test]
    fn arguments_outside_ros_args_are_refused_for_a_program() {
        let parse = |line: &str| RosArgs::parse(line.split(' ')).unwrap();
        assert!(parse("sim_bridge").without_program_args().is_ok());
        assert!(
            parse("sim_bridge --ros-args -p robot:=laikago")
                .without_program_args()
                .is_ok()
        );
        assert!(RosArgs::default().without_program_args().is_ok());
        let e = parse("sim_bridge -p robot:=laikago")
            .without_program_args()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(
                "unexpected arguments [\"-p\", \"robot:=laikago\"]: this node takes its \
                 settings after --ros-args (e.g. `--ros-args -p name:=value`)"
            ),
            "{e}"
        );
        let e = parse("sim_bridge --turbo --ros-args -p x:=1")
            .without_program_args()
            .unwrap_err()
            .to_string();
        assert!(e.contains("unexpected arguments [\"--turbo\"]"), "{e}");
    }

    #[tokio::test]
    async fn a_node_keeps_program_arguments_and_refuses_foreign_addresses() {
        // A node built in a library or a test (`cargo test -- --nocapture`) leaves the
        // arguments outside --ros-args to its program.
        let node = RosNode::builder("t")
            .args(RosArgs::parse("t --nocapture".split(' ')).unwrap())
            .domain_id(0)
            .build()
            .unwrap();
        assert_eq!(node.program_args(), ["t", "--nocapture"]);
        let e = RosNode::builder("t")
            .args(RosArgs::parse("t --ros-args -p dds_interfaces:=[192.0.2.7]".split(' ')).unwrap())
            .domain_id(0)
            .build()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("dds_interfaces") && e.contains("192.0.2.7 is not an address"),
            "{e}"
        );
    }

    #[tokio::test]
    async fn a_wait_that_missed_its_event_is_restarted_and_resolves() {
        // The first wait never resolves (its event was missed); the restarted one sees the
        // match at once.
        let calls = std::cell::Cell::new(0);
        let t = std::time::Instant::now();
        let r = wait_rechecking(Duration::from_secs(5), "a match", || {
            calls.set(calls.get() + 1);
            let ready = calls.get() > 1;
            async move {
                if !ready {
                    std::future::pending::<()>().await;
                }
            }
        })
        .await;
        assert!(r.is_ok(), "{r:?}");
        assert_eq!(calls.get(), 2);
        assert!(t.elapsed() < Duration::from_secs(2), "{:?}", t.elapsed());
        // A wait that never resolves times out.
        let t = std::time::Instant::now();
        let r = wait_rechecking(
            Duration::from_millis(600),
            "a match",
            std::future::pending::<()>,
        )
        .await;
        assert!(
            matches!(&r, Err(GlueError::Timeout { what, .. }) if what == "a match"),
            "{r:?}"
        );
        assert!(
            t.elapsed() >= Duration::from_millis(600),
            "{:?}",
            t.elapsed()
        );
    }

    #[test]
    fn service_mapping_names() {
        assert_eq!(
            parse_service_mapping("Cyclone"),
            Some(ServiceMapping::Cyclone)
        );
        assert_eq!(
            parse_service_mapping("rmw_cyclonedds_cpp"),
            Some(ServiceMapping::Cyclone)
        );
        assert_eq!(
            parse_service_mapping("fastdds"),
            Some(ServiceMapping::Enhanced)
        );
        assert_eq!(
            parse_service_mapping("rmw_fastrtps_cpp"),
            Some(ServiceMapping::Enhanced)
        );
        assert_eq!(parse_service_mapping("zenoh"), None);
    }

    #[test]
    fn interface_lists() {
        assert_eq!(parse_interfaces("all"), Ok(vec![]));
        assert_eq!(
            parse_interfaces("127.0.0.1, 10.0.0.2"),
            Ok(vec![
                "127.0.0.1".parse::<IpAddr>().unwrap(),
                "10.0.0.2".parse::<IpAddr>().unwrap()
            ])
        );
        assert!(parse_interfaces("lo").is_err());
    }

    #[test]
    fn peer_lists() {
        assert_eq!(parse_peers(""), Ok(vec![]));
        assert_eq!(
            parse_peers("10.0.0.2, worker-3.lan,,10.0.0.4"),
            Ok(vec![
                "10.0.0.2".into(),
                "worker-3.lan".into(),
                "10.0.0.4".into()
            ])
        );
        for (bad, why) in [
            ("10.0.0.300", "not an IPv4 address"),
            ("10.0.0.2:7410", "without a port"),
            ("::1", "IPv6 peers are not supported"),
            ("239.255.0.1", "not a unicast address"),
            ("0.0.0.0", "not a unicast address"),
            ("bad_name!", "neither an IPv4 address nor a host name"),
            ("-x.lan", "neither an IPv4 address nor a host name"),
        ] {
            let e = parse_peers(bad).unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
        let many = vec!["10.0.0.1"; MAX_PEERS + 1].join(",");
        assert!(parse_peers(&many).unwrap_err().contains("at most 64"));
        assert!(parse_peers(&vec!["10.0.0.1"; MAX_PEERS].join(",")).is_ok());

        // Addresses stand for themselves (duplicates once); names resolve to IPv4 only.
        let ips =
            resolve_peers(&["10.0.0.2".into(), "localhost".into(), "10.0.0.2".into()]).unwrap();
        assert_eq!(ips[0], "10.0.0.2".parse::<IpAddr>().unwrap());
        assert!(
            ips[1..].iter().all(|ip| ip.is_ipv4() && ip.is_loopback()),
            "{ips:?}"
        );
        assert_eq!(
            ips.iter().filter(|ip| ip.to_string() == "10.0.0.2").count(),
            1
        );
        let e = resolve_peers(&["no-such-host.invalid".into()]).unwrap_err();
        assert!(e.contains("no-such-host.invalid"), "{e}");
    }

    #[tokio::test]
    async fn bad_peers_are_refused_naming_the_parameter() {
        for (arg, why) in [
            ("dds_peers:=[10.0.0.300]", "not an IPv4 address"),
            ("dds_peers:=[no-such-host.invalid]", "does not resolve"),
        ] {
            let e = RosNode::builder("t")
                .args(RosArgs::parse(["t", "--ros-args", "-p", arg]).unwrap())
                .domain_id(0)
                .build()
                .unwrap_err()
                .to_string();
            assert!(e.contains("dds_peers") && e.contains(why), "{arg}: {e}");
        }
        let node = RosNode::builder("t")
            .args(RosArgs::parse(["t", "--ros-args", "-p", "dds_peers:=[127.0.0.1]"]).unwrap())
            .domain_id(0)
            .build()
            .unwrap();
        assert_eq!(node.peers(), ["127.0.0.1".parse::<IpAddr>().unwrap()]);
    }

    #[test]
    fn private_domain_ids_stay_in_range_and_differ() {
        let a = private_domain_id(100);
        let b = private_domain_id(100);
        assert_ne!(a, b);
        for id in [a, b] {
            assert!((100..200).contains(&id), "{id}");
        }
        assert!(private_domain_id(500) <= MAX_DOMAIN_ID);
    }

    #[test]
    fn building_outside_a_runtime_is_an_error_not_a_panic() {
        let err = RosNode::builder("n")
            .args(RosArgs::default())
            .build()
            .expect_err("no runtime");
        assert!(matches!(err, GlueError::NoRuntime));
    }
}
