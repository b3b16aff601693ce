//! The Rust types must match the `.msg`/`.srv`/`.action` files field by field, as the real
//! ROS 2 IDL parser reads them: a wrong field order or type is silent garbage on the wire.
//!
//! The package's own definitions (`msgs/msg`, `msgs/srv`, `msgs/action`) and the reference
//! standard definitions (`msgs/tests/reference`) are parsed by `rosidl_adapter` (Debian
//! `python3-rosidl`, run with `/usr/bin/python3`, override with `ROSIDL_PYTHON`) through
//! `tests/rosidl_dump.py`; the Rust layout is read from each type's serde implementation
//! (`cpg_rbf_msgs::schema`), which is what CDR encodes. The test fails, and does not skip,
//! when the parser is missing.

use std::{
    collections::{BTreeMap, BTreeSet},
    path::{Path, PathBuf},
    process::Command,
};

use byteorder::LittleEndian;
use cpg_rbf_msgs::{
    ConstValue, RosAction, RosMessage, RosService, TypeVisitor,
    schema::{self, Arity, Field, Schema},
    visit_all,
};
use serde_json::Value;

fn manifest_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs rosidl_dump.py on `roots`; panics with install instructions if rosidl is missing.
fn rosidl_dump(roots: &[&Path]) -> Value {
    let python = std::env::var("ROSIDL_PYTHON").unwrap_or_else(|_| "/usr/bin/python3".into());
    let script = manifest_dir().join("tests/rosidl_dump.py");
    let output = Command::new(&python)
        .arg(&script)
        .args(roots)
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "cannot run {python} (needed with the ROS 2 IDL parser: \
                 apt-get install -y python3-rosidl): {e}"
            )
        });
    assert!(
        output.status.success(),
        "{} failed ({}). The ROS 2 IDL parser is required: apt-get install -y python3-rosidl\n\
         stderr:\n{}",
        script.display(),
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).expect("rosidl_dump.py prints JSON")
}

/// The Rust side, gathered from every type of the crate.
#[derive(Default)]
struct RustSide {
    /// Top-level message types, by ROS name.
    messages: BTreeMap<String, Schema>,
    constants: BTreeMap<String, Vec<(String, String, String)>>,
    services: BTreeMap<String, Vec<String>>,
    actions: BTreeMap<String, Vec<String>>,
    problems: Vec<String>,
}

impl TypeVisitor for RustSide {
    fn message<M: RosMessage>(&mut self) {
        let name = M::TYPE_NAME.as_str().to_string();
        let (schema, sample) = match schema::schema_of::<M>() {
            Ok(x) => x,
            Err(e) => {
                self.problems
                    .push(format!("{name}: layout cannot be read: {e}"));
                return;
            }
        };
        if schema.type_name != name {
            self.problems.push(format!(
                "{name}: serde struct name is `{}`, must be the ROS name \
                 (#[serde(rename = \"{name}\")])",
                schema.type_name
            ));
        }
        // Serialize must write what Deserialize reads.
        match schema::serialized_schema(&sample) {
            Ok(written) if written == schema => {}
            Ok(written) => self.problems.push(format!(
                "{name}: Serialize writes {:?} but Deserialize reads {:?}",
                written.fields, schema.fields
            )),
            Err(e) => self.problems.push(format!("{name}: Serialize layout: {e}")),
        }
        // The CDR codec of rustdds must round-trip the sample (distinct values everywhere).
        match cdr_encoding::to_vec::<M, LittleEndian>(&sample) {
            Ok(bytes) => match cdr_encoding::from_bytes::<M, LittleEndian>(&bytes) {
                Ok((back, used)) => {
                    if back != sample {
                        self.problems
                            .push(format!("{name}: CDR round trip changed the value"));
                    }
                    if used != bytes.len() {
                        self.problems.push(format!(
                            "{name}: CDR decode used {used} of {} bytes",
                            bytes.len()
                        ));
                    }
                }
                Err(e) => self.problems.push(format!("{name}: CDR decode: {e}")),
            },
            Err(e) => self.problems.push(format!("{name}: CDR encode: {e}")),
        }
        let constants = M::CONSTANTS
            .iter()
            .map(|c| {
                let value = match c.value {
                    ConstValue::Bool(b) => b.to_string(),
                    ConstValue::Int(i) => i.to_string(),
                    ConstValue::Float(f) => f.to_string(),
                    ConstValue::Str(s) => s.to_string(),
                };
                (c.name.to_string(), c.ros_type.to_string(), value)
            })
            .collect();
        self.constants.insert(name.clone(), constants);
        if self.messages.insert(name.clone(), schema).is_some() {
            self.problems.push(format!("{name}: visited twice"));
        }
    }

    fn service<S: RosService>(&mut self) {
        self.services.insert(
            S::TYPE_NAME.as_str().to_string(),
            vec![
                S::Request::TYPE_NAME.as_str().to_string(),
                S::Response::TYPE_NAME.as_str().to_string(),
            ],
        );
    }

    fn action<A: RosAction>(&mut self) {
        self.actions.insert(
            A::TYPE_NAME.as_str().to_string(),
            vec![
                A::Goal::TYPE_NAME.as_str().to_string(),
                A::Result::TYPE_NAME.as_str().to_string(),
                A::Feedback::TYPE_NAME.as_str().to_string(),
            ],
        );
    }
}

/// `(name, type, array)` of a Rust field in the JSON form rosidl_dump.py uses.
fn rust_field_json(f: &Field) -> (String, String, Value) {
    let array = match f.arity {
        Arity::Single => Value::Null,
        Arity::Array(n) => Value::from(n),
        Arity::Sequence => Value::from("sequence"),
    };
    (f.name.clone(), f.ty.ros_name().to_string(), array)
}

fn idl_field_json(f: &Value) -> (String, String, Value) {
    (
        f["name"].as_str().unwrap_or_default().to_string(),
        f["type"].as_str().unwrap_or_default().to_string(),
        f["array"].clone(),
    )
}

/// Compares one type's fields; returns a description of every difference.
fn compare_fields(type_name: &str, rust: &[Field], idl: &Value) -> Vec<String> {
    let mut idl_fields: Vec<_> = idl["fields"]
        .as_array()
        .map(|a| a.iter().map(idl_field_json).collect())
        .unwrap_or_default();
    if idl_fields.is_empty() {
        // rosidl generates this filler for empty structures; it is on the wire.
        idl_fields.push((
            "structure_needs_at_least_one_member".into(),
            "uint8".into(),
            Value::Null,
        ));
    }
    let rust_fields: Vec<_> = rust.iter().map(rust_field_json).collect();
    let mut problems = Vec::new();
    for i in 0..rust_fields.len().max(idl_fields.len()) {
        match (rust_fields.get(i), idl_fields.get(i)) {
            (Some(r), Some(d)) if r == d => {}
            (r, d) => problems.push(format!(
                "{type_name} field #{i}: Rust {r:?} but {} says {d:?}",
                idl["file"].as_str().unwrap_or("the definition")
            )),
        }
    }
    problems
}

fn idl_constants(idl: &Value) -> Vec<(String, String, String)> {
    idl["constants"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|c| {
                    let value = match &c["value"] {
                        Value::String(s) => s.clone(),
                        Value::Bool(b) => b.to_string(),
                        other => other.to_string(),
                    };
                    (
                        c["name"].as_str().unwrap_or_default().to_string(),
                        c["type"].as_str().unwrap_or_default().to_string(),
                        value,
                    )
                })
                .collect()
        })
        .unwrap_or_default()
}

fn names_of(v: &Value) -> BTreeSet<String> {
    v.as_object()
        .map(|o| o.keys().cloned().collect())
        .unwrap_or_default()
}

#[test]
fn rust_types_match_the_rosidl_definitions_field_by_field() {
    let root = manifest_dir();
    let idl = rosidl_dump(&[&root, &root.join("tests/reference")]);

    let mut rust = RustSide::default();
    visit_all(&mut rust);
    let mut problems = std::mem::take(&mut rust.problems);

    let idl_types = names_of(&idl["types"]);
    let rust_types: BTreeSet<String> = rust.messages.keys().cloned().collect();
    for missing in idl_types.difference(&rust_types) {
        problems.push(format!(
            "{missing}: defined in a .msg/.srv/.action but no Rust type"
        ));
    }
    for extra in rust_types.difference(&idl_types) {
        problems.push(format!(
            "{extra}: Rust type without a definition in msgs/ or msgs/tests/reference/"
        ));
    }

    // Every layout seen, including nested ones, against rosidl (each distinct layout once).
    let mut seen: BTreeMap<&str, (&[Field], &str)> = BTreeMap::new();
    for schema in rust.messages.values() {
        for (type_name, fields) in &schema.types {
            match seen.get(type_name.as_str()) {
                Some((first, in_type)) if *first != fields.as_slice() => problems.push(format!(
                    "{type_name} is laid out differently nested in {in_type} and in {}",
                    schema.type_name
                )),
                Some(_) => {}
                None => {
                    seen.insert(type_name, (fields, &schema.type_name));
                }
            }
        }
    }
    let mut checked = 0;
    for (type_name, (fields, in_type)) in &seen {
        match idl["types"].get(*type_name) {
            Some(def) => {
                problems.extend(compare_fields(type_name, fields, def));
                checked += 1;
            }
            None => problems.push(format!("{type_name} (nested in {in_type}): no definition")),
        }
    }
    for (name, constants) in &rust.constants {
        if let Some(def) = idl["types"].get(name) {
            let mut want = idl_constants(def);
            let mut have = constants.clone();
            want.sort();
            have.sort();
            if want != have {
                problems.push(format!(
                    "{name}: Rust constants {have:?}, definition {want:?}"
                ));
            }
        }
    }

    let services: BTreeMap<String, Vec<String>> =
        serde_json::from_value(idl["services"].clone()).expect("services");
    if services != rust.services {
        problems.push(format!(
            "services differ: definitions {services:?}, Rust {:?}",
            rust.services
        ));
    }
    let actions: BTreeMap<String, Vec<String>> =
        serde_json::from_value(idl["actions"].clone()).expect("actions");
    if actions != rust.actions {
        problems.push(format!(
            "actions differ: definitions {actions:?}, Rust {:?}",
            rust.actions
        ));
    }

    assert!(
        problems.is_empty(),
        "{} mismatch(es) between the Rust types and the ROS 2 definitions:\n  {}",
        problems.len(),
        problems.join("\n  ")
    );
    assert!(checked >= idl_types.len(), "every type was compared");
    // The package's own interfaces are all there.
    for own in [
        "cpg_rbf_msgs/msg/Policy",
        "cpg_rbf_msgs/msg/ControllerState",
        "cpg_rbf_msgs/msg/LegFaults",
        "cpg_rbf_msgs/msg/EpisodeWorkerStatus",
        "cpg_rbf_msgs/srv/RunEpisode_Request",
        "cpg_rbf_msgs/action/Train_Feedback",
    ] {
        assert!(rust_types.contains(own), "{own} is defined");
    }
}

/// The comparison must catch a swapped field order, a wrong type and a missing array: a
/// deliberately wrong Rust type against a definition parsed by rosidl.
#[test]
fn a_wrong_field_order_or_type_is_reported() {
    #[derive(serde::Serialize, serde::Deserialize, Clone, Debug, PartialEq)]
    #[serde(rename = "probe_msgs/msg/Probe")]
    struct Probe {
        b: u32,
        a: f64,
        c: String,
    }

    let dir = tempfile_dir();
    let msg_dir = dir.join("probe_msgs/msg");
    std::fs::create_dir_all(&msg_dir).expect("mkdir");
    std::fs::write(
        msg_dir.join("Probe.msg"),
        "float64 a\nint32 b\nstring[] c\n",
    )
    .expect("write");
    let idl = rosidl_dump(&[&dir]);
    let (schema, _) = schema::schema_of::<Probe>().expect("schema");
    let problems = compare_fields(
        "probe_msgs/msg/Probe",
        &schema.fields,
        &idl["types"]["probe_msgs/msg/Probe"],
    );
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(
        problems.len(),
        3,
        "order (x2) and array-ness: {problems:#?}"
    );
}

/// A definition rosidl rejects fails the dump with the parser's message.
#[test]
fn an_invalid_definition_is_rejected_by_rosidl() {
    let dir = tempfile_dir();
    let msg_dir = dir.join("probe_msgs/msg");
    std::fs::create_dir_all(&msg_dir).expect("mkdir");
    std::fs::write(msg_dir.join("Bad.msg"), "float64 Bad-Name\n").expect("write");
    let python = std::env::var("ROSIDL_PYTHON").unwrap_or_else(|_| "/usr/bin/python3".into());
    let output = Command::new(python)
        .arg(manifest_dir().join("tests/rosidl_dump.py"))
        .arg(&dir)
        .output()
        .expect("run rosidl_dump.py");
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(
        output.status.code(),
        Some(1),
        "rosidl must reject it (exit 2 means rosidl is not installed): {}",
        String::from_utf8_lossy(&output.stderr)
    );
}

fn tempfile_dir() -> PathBuf {
    use std::sync::atomic::{AtomicU32, Ordering};
    static N: AtomicU32 = AtomicU32::new(0);
    let dir = std::env::temp_dir().join(format!(
        "cpg_rbf_msgs_probe_{}_{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}
