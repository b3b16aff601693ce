//! The six rcl_interfaces parameter services and `/parameter_events`, so `ros2 param list
//! /node`, `ros2 param get /node x`, `ros2 param set /node x 0.5` and `ros2 param describe`
//! work on every node of the suite.
//!
//! ros2-client 0.12.1 has parameter services of its own, but creates them with the
//! Enhanced service mapping hard-coded (`ServiceMapping::Enhanced; //TODO: parameterize`
//! in its `Node::spinner`), so a ROS 2 user on rmw_cyclonedds_cpp cannot reach them, and
//! they serve ros2-client's own untyped store. The node builder disables them and starts
//! these instead: same service names and types (`/node/get_parameters`,
//! `rcl_interfaces/srv/GetParameters`, ...), ros2-client's `rcl_interfaces` wire types, the
//! node's service mapping, and [`Params`] as the store (types, ranges, read-only and
//! validators enforced on `ros2 param set`).

use ros2_client::{
    Context, Name, Node, Publisher, Server, ServiceMapping, ServiceTypeName,
    builtin_interfaces::Time as RosTime,
    parameters::raw,
    rcl_interfaces::{
        DescribeParametersRequest, DescribeParametersResponse, GetParameterTypesRequest,
        GetParameterTypesResponse, GetParametersRequest, GetParametersResponse,
        ListParametersRequest, ListParametersResponse, ListParametersResult,
        SetParametersAtomicallyResponse, SetParametersRequest, SetParametersResponse,
    },
};
use tokio::task::JoinHandle;

use crate::{
    clock::RosClock,
    error::{GlueError, Result},
    params::{ParamType, ParamValue, Params},
    qos,
    service::send_reply,
};

/// Most parameters (or names) one request may carry. A `set_parameters` with more is refused
/// whole (one failed result naming the limit, nothing set); a `get_parameters`,
/// `get_parameter_types` or `describe_parameters` with more gets an empty answer (those
/// responses have no field for a reason: the node logs it). Values themselves are bounded
/// by [`crate::params::MAX_STRING_BYTES`] and [`crate::params::MAX_ARRAY_LEN`].
pub const MAX_PARAMETERS_PER_REQUEST: usize = 1024;

fn too_many(n: usize) -> Option<String> {
    (n > MAX_PARAMETERS_PER_REQUEST).then(|| {
        format!(
            "{n} parameters in one request, more than the limit {MAX_PARAMETERS_PER_REQUEST}: \
             nothing done"
        )
    })
}

/// rcl_interfaces/msg/ParameterValue from ours.
pub fn to_raw(value: &ParamValue) -> raw::ParameterValue {
    let mut out = raw::ParameterValue {
        ptype: value.param_type() as u8,
        boolean_value: false,
        int_value: 0,
        double_value: 0.0,
        string_value: String::new(),
        byte_array: vec![],
        bool_array: vec![],
        int_array: vec![],
        double_array: vec![],
        string_array: vec![],
    };
    match value {
        ParamValue::NotSet => {}
        ParamValue::Bool(b) => out.boolean_value = *b,
        ParamValue::Integer(i) => out.int_value = *i,
        ParamValue::Double(d) => out.double_value = *d,
        ParamValue::String(s) => out.string_value = s.clone(),
        ParamValue::ByteArray(v) => out.byte_array = v.clone(),
        ParamValue::BoolArray(v) => out.bool_array = v.clone(),
        ParamValue::IntegerArray(v) => out.int_array = v.clone(),
        ParamValue::DoubleArray(v) => out.double_array = v.clone(),
        ParamValue::StringArray(v) => out.string_array = v.clone(),
    }
    out
}

/// Ours from rcl_interfaces/msg/ParameterValue (`None` for an unknown type code).
pub fn from_raw(raw: &raw::ParameterValue) -> Option<ParamValue> {
    Some(match raw.ptype {
        0 => ParamValue::NotSet,
        1 => ParamValue::Bool(raw.boolean_value),
        2 => ParamValue::Integer(raw.int_value),
        3 => ParamValue::Double(raw.double_value),
        4 => ParamValue::String(raw.string_value.clone()),
        5 => ParamValue::ByteArray(raw.byte_array.clone()),
        6 => ParamValue::BoolArray(raw.bool_array.clone()),
        7 => ParamValue::IntegerArray(raw.int_array.clone()),
        8 => ParamValue::DoubleArray(raw.double_array.clone()),
        9 => ParamValue::StringArray(raw.string_array.clone()),
        _ => return None,
    })
}

fn describe(params: &Params, name: &str) -> raw::ParameterDescriptor {
    let d = params.descriptor(name);
    let (floating_point_range, integer_range) =
        match d.as_ref().and_then(|d| d.range.map(|r| (d.param_type, r))) {
            Some((ParamType::Integer, (lo, hi))) => (
                vec![],
                vec![raw::IntegerRange {
                    from_value: lo as i64,
                    to_value: hi as i64,
                    step: 0,
                }],
            ),
            Some((_, (lo, hi))) => (
                vec![raw::FloatingPointRange {
                    from_value: lo,
                    to_value: hi,
                    step: 0.0,
                }],
                vec![],
            ),
            None => (vec![], vec![]),
        };
    raw::ParameterDescriptor {
        name: name.to_string(),
        r#type: d.as_ref().map(|d| d.param_type as u8).unwrap_or(0),
        description: d
            .as_ref()
            .map(|d| d.description.clone())
            .unwrap_or_default(),
        additional_constraints: params
            .source(name)
            .map(|s| format!("value from {s}"))
            .unwrap_or_default(),
        read_only: d.as_ref().is_some_and(|d| d.read_only),
        dynamic_typing: false,
        floating_point_range,
        integer_range,
    }
}

/// rclcpp's ListParameters semantics: names with fewer than `depth` dots below a prefix
/// (`depth` 0 = unlimited), and the distinct prefixes of the names listed.
pub fn list(names: &[String], prefixes: &[String], depth: u64) -> ListParametersResult {
    let within = |s: &str| depth == 0 || (s.matches('.').count() as u64) < depth;
    let mut result = ListParametersResult {
        names: vec![],
        prefixes: vec![],
    };
    for name in names {
        let listed = if prefixes.is_empty() {
            within(name)
        } else {
            prefixes.iter().any(|p| {
                name == p
                    || name
                        .strip_prefix(p.as_str())
                        .and_then(|r| r.strip_prefix('.'))
                        .is_some_and(within)
            })
        };
        if listed {
            result.names.push(name.clone());
            if let Some((ns, _)) = name.rsplit_once('.')
                && !result.prefixes.iter().any(|p| p == ns)
            {
                result.prefixes.push(ns.to_string());
            }
        }
    }
    result
}

struct Servers {
    get: Server<GetParametersRequest, GetParametersResponse>,
    types: Server<GetParameterTypesRequest, GetParameterTypesResponse>,
    set: Server<SetParametersRequest, SetParametersResponse>,
    set_atomic: Server<SetParametersRequest, SetParametersAtomicallyResponse>,
    list: Server<ListParametersRequest, ListParametersResponse>,
    describe: Server<DescribeParametersRequest, DescribeParametersResponse>,
}

fn server<Req, Resp>(
    node: &mut Node,
    mapping: ServiceMapping,
    fqn: &str,
    service: &str,
    type_name: &str,
) -> Result<Server<Req, Resp>>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let name = Name::new(fqn, service).map_err(|e| GlueError::BadName {
        name: format!("{fqn}/{service}"),
        reason: e.to_string(),
        cause: Some(Box::new(e)),
    })?;
    node.create_server(
        mapping,
        &name,
        &ServiceTypeName::new("rcl_interfaces", type_name),
        qos::SERVICE,
        qos::SERVICE,
    )
    .map_err(|e| GlueError::dds(format!("parameter service {fqn}/{service}"), e))
}

/// Creates the services and the `/parameter_events` publisher and spawns their task.
pub(crate) fn start(
    runtime: &tokio::runtime::Handle,
    context: &Context,
    node: &mut Node,
    fqn: &str,
    mapping: ServiceMapping,
    params: Params,
    clock: RosClock,
) -> Result<JoinHandle<()>> {
    let servers = Servers {
        get: server(node, mapping, fqn, "get_parameters", "GetParameters")?,
        types: server(
            node,
            mapping,
            fqn,
            "get_parameter_types",
            "GetParameterTypes",
        )?,
        set: server(node, mapping, fqn, "set_parameters", "SetParameters")?,
        set_atomic: server(
            node,
            mapping,
            fqn,
            "set_parameters_atomically",
            "SetParametersAtomically",
        )?,
        list: server(node, mapping, fqn, "list_parameters", "ListParameters")?,
        describe: server(
            node,
            mapping,
            fqn,
            "describe_parameters",
            "DescribeParameters",
        )?,
    };
    let events_topic = context.get_parameter_events_topic();
    let events: Publisher<raw::ParameterEvent> = node
        .create_publisher(&events_topic, Some(qos::PARAMETER_EVENTS))
        .map_err(|e| GlueError::dds("/parameter_events publisher", e))?;
    Ok(runtime.spawn(serve(servers, events, params, clock, fqn.to_string())))
}

fn publish_event(
    events: &Publisher<raw::ParameterEvent>,
    clock: &RosClock,
    fqn: &str,
    changed: &[(String, ParamValue)],
) {
    if changed.is_empty() {
        return;
    }
    let t = clock.now();
    let event = raw::ParameterEvent {
        stamp: RosTime::new(t.sec, t.nanosec),
        node: fqn.to_string(),
        new_parameters: vec![],
        changed_parameters: changed
            .iter()
            .map(|(name, value)| raw::Parameter {
                name: name.clone(),
                value: to_raw(value),
            })
            .collect(),
        deleted_parameters: vec![],
    };
    if let Err(e) = events.publish(event) {
        log::warn!("cannot publish /parameter_events: {e:?}");
    }
}

fn set_result(r: std::result::Result<(), String>) -> raw::SetParametersResult {
    match r {
        Ok(()) => raw::SetParametersResult {
            successful: true,
            reason: String::new(),
        },
        Err(reason) => raw::SetParametersResult {
            successful: false,
            reason,
        },
    }
}

async fn serve(
    s: Servers,
    events: Publisher<raw::ParameterEvent>,
    params: Params,
    clock: RosClock,
    fqn: String,
) {
    use futures::StreamExt;

    let get = s.get.receive_request_stream();
    let types = s.types.receive_request_stream();
    let set = s.set.receive_request_stream();
    let set_atomic = s.set_atomic.receive_request_stream();
    let list_stream = s.list.receive_request_stream();
    let describe_stream = s.describe.receive_request_stream();
    futures::pin_mut!(get, types, set, set_atomic, list_stream, describe_stream);
    loop {
        futures::select! {
            r = get.select_next_some() => match r {
                Ok((id, req)) => {
                    let values = if let Some(why) = too_many(req.names.len()) {
                        log::warn!("get_parameters: {why}");
                        Vec::new()
                    } else {
                        req.names.iter().map(|n| to_raw(&params.value(n))).collect()
                    };
                    send_reply(&s.get, id, GetParametersResponse { values }, "get_parameters").await;
                }
                Err(e) => log::warn!("get_parameters request: {e:?}"),
            },
            r = types.select_next_some() => match r {
                Ok((id, req)) => {
                    let values = if let Some(why) = too_many(req.names.len()) {
                        log::warn!("get_parameter_types: {why}");
                        Vec::new()
                    } else {
                        req.names.iter().map(|n| params.value(n).param_type() as u8).collect()
                    };
                    send_reply(&s.types, id, GetParameterTypesResponse { values }, "get_parameter_types").await;
                }
                Err(e) => log::warn!("get_parameter_types request: {e:?}"),
            },
            r = set.select_next_some() => match r {
                Ok((id, req)) => {
                    let mut changed = Vec::new();
                    let results = if let Some(why) = too_many(req.parameter.len()) {
                        log::warn!("set_parameters: {why}");
                        vec![set_result(Err(why))]
                    } else { req.parameter.iter().map(|p| {
                        let r = match from_raw(&p.value) {
                            None => Err(format!("unknown parameter type {}", p.value.ptype)),
                            Some(ParamValue::NotSet) => Err("parameters of this node cannot be deleted".to_string()),
                            Some(v) => params.set(&p.name, v).map(|v| changed.push((p.name.clone(), v))),
                        };
                        if let Err(reason) = &r {
                            log::warn!("ros2 param set {}: refused: {reason}", crate::names::shown(&p.name));
                        }
                        set_result(r)
                    }).collect() };
                    publish_event(&events, &clock, &fqn, &changed);
                    send_reply(&s.set, id, SetParametersResponse { results }, "set_parameters").await;
                }
                Err(e) => log::warn!("set_parameters request: {e:?}"),
            },
            r = set_atomic.select_next_some() => match r {
                Ok((id, req)) => {
                    let values: std::result::Result<Vec<_>, String> = match too_many(req.parameter.len()) {
                        Some(why) => Err(why),
                        None => req.parameter.iter().map(|p| {
                            match from_raw(&p.value) {
                                Some(ParamValue::NotSet) | None => Err(format!("bad value for `{}`", crate::names::shown(&p.name))),
                                Some(v) => Ok((p.name.clone(), v)),
                            }
                        }).collect(),
                    };
                    let result = values.and_then(|v| params.set_atomically(v));
                    if let Ok(changed) = &result {
                        publish_event(&events, &clock, &fqn, changed);
                    }
                    let result = set_result(result.map(|_| ()));
                    send_reply(&s.set_atomic, id, SetParametersAtomicallyResponse { result }, "set_parameters_atomically").await;
                }
                Err(e) => log::warn!("set_parameters_atomically request: {e:?}"),
            },
            r = list_stream.select_next_some() => match r {
                Ok((id, req)) => {
                    let result = list(&params.names(), &req.prefixes, req.depth);
                    send_reply(&s.list, id, ListParametersResponse { result }, "list_parameters").await;
                }
                Err(e) => log::warn!("list_parameters request: {e:?}"),
            },
            r = describe_stream.select_next_some() => match r {
                Ok((id, req)) => {
                    let values = if let Some(why) = too_many(req.names.len()) {
                        log::warn!("describe_parameters: {why}");
                        Vec::new()
                    } else {
                        req.names.iter().map(|n| describe(&params, n)).collect()
                    };
                    send_reply(&s.describe, id, DescribeParametersResponse { values }, "describe_parameters").await;
                }
                Err(e) => log::warn!("describe_parameters request: {e:?}"),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn raw_values_round_trip() {
        for v in [
            ParamValue::NotSet,
            ParamValue::Bool(true),
            ParamValue::Integer(-3),
            ParamValue::Double(0.5),
            ParamValue::String("x".into()),
            ParamValue::DoubleArray(vec![1.0, 2.0]),
            ParamValue::StringArray(vec!["a".into()]),
        ] {
            assert_eq!(from_raw(&to_raw(&v)), Some(v));
        }
    }

    #[test]
    fn list_follows_rclcpp_depth_and_prefixes() {
        let names: Vec<String> = ["a", "gait.phi", "gait.deep.x", "use_sim_time"]
            .map(String::from)
            .to_vec();
        let all = list(&names, &[], 0);
        assert_eq!(all.names.len(), 4);
        assert_eq!(all.prefixes, ["gait", "gait.deep"]);
        let top = list(&names, &[], 1);
        assert_eq!(top.names, ["a", "use_sim_time"]);
        let gait = list(&names, &["gait".into()], 1);
        assert_eq!(gait.names, ["gait.phi"]);
    }
}
