//! ROS 2 parameters: values, `--params-file` YAML, `-p` overrides, typed declaration, and
//! the live store that `ros2 param` reads and writes (see [`crate::param_services`]).
//!
//! Precedence, lowest first: the node's default < params files, in the order given (within
//! a file, entries in document order; `/**` and exact node keys alike) < `-p name:=value`
//! arguments, in order. A value given for a parameter the node never declares is an error
//! naming the parameter and the file, so a typo does not go unnoticed.

use std::{
    collections::BTreeMap,
    fmt,
    path::{Path, PathBuf},
    sync::{Arc, Mutex},
};

use serde_yaml::Value as Yaml;
use tokio::sync::broadcast;

use crate::error::{GlueError, ParamSource, Result};

/// A ROS 2 parameter value (rcl_interfaces/msg/ParameterValue).
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    /// Not set (a deleted or unknown parameter).
    NotSet,
    /// `bool`
    Bool(bool),
    /// `integer` (int64)
    Integer(i64),
    /// `double` (float64)
    Double(f64),
    /// `string`
    String(String),
    /// `byte_array`
    ByteArray(Vec<u8>),
    /// `bool_array`
    BoolArray(Vec<bool>),
    /// `integer_array`
    IntegerArray(Vec<i64>),
    /// `double_array`
    DoubleArray(Vec<f64>),
    /// `string_array`
    StringArray(Vec<String>),
}

/// The type of a [`ParamValue`] (rcl_interfaces/msg/ParameterType codes).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum ParamType {
    /// 0
    NotSet = 0,
    /// 1
    Bool = 1,
    /// 2
    Integer = 2,
    /// 3
    Double = 3,
    /// 4
    String = 4,
    /// 5
    ByteArray = 5,
    /// 6
    BoolArray = 6,
    /// 7
    IntegerArray = 7,
    /// 8
    DoubleArray = 8,
    /// 9
    StringArray = 9,
}

impl fmt::Display for ParamType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ParamType::NotSet => "not set",
            ParamType::Bool => "bool",
            ParamType::Integer => "integer",
            ParamType::Double => "double",
            ParamType::String => "string",
            ParamType::ByteArray => "byte array",
            ParamType::BoolArray => "bool array",
            ParamType::IntegerArray => "integer array",
            ParamType::DoubleArray => "double array",
            ParamType::StringArray => "string array",
        })
    }
}

impl ParamValue {
    /// Its type.
    pub fn param_type(&self) -> ParamType {
        match self {
            ParamValue::NotSet => ParamType::NotSet,
            ParamValue::Bool(_) => ParamType::Bool,
            ParamValue::Integer(_) => ParamType::Integer,
            ParamValue::Double(_) => ParamType::Double,
            ParamValue::String(_) => ParamType::String,
            ParamValue::ByteArray(_) => ParamType::ByteArray,
            ParamValue::BoolArray(_) => ParamType::BoolArray,
            ParamValue::IntegerArray(_) => ParamType::IntegerArray,
            ParamValue::DoubleArray(_) => ParamType::DoubleArray,
            ParamValue::StringArray(_) => ParamType::StringArray,
        }
    }

    /// Converts a YAML value as rcl does: scalars by their YAML type, lists of one scalar
    /// type to arrays. An empty list becomes an empty string array; [`ParamValue::coerce_to`]
    /// then turns it into whichever array type the parameter has.
    pub fn from_yaml(value: &Yaml) -> std::result::Result<ParamValue, String> {
        Ok(match value {
            Yaml::Null => ParamValue::NotSet,
            Yaml::Bool(b) => ParamValue::Bool(*b),
            Yaml::Number(n) => match n.as_i64() {
                Some(i) => ParamValue::Integer(i),
                None => ParamValue::Double(n.as_f64().ok_or("number out of range")?),
            },
            Yaml::String(s) => ParamValue::String(s.clone()),
            Yaml::Sequence(items) => {
                let scalars = items
                    .iter()
                    .map(ParamValue::from_yaml)
                    .collect::<std::result::Result<Vec<_>, _>>()?;
                array_from(scalars)?
            }
            Yaml::Mapping(_) => return Err("a map is not a parameter value".into()),
            Yaml::Tagged(t) => ParamValue::from_yaml(&t.value)?,
        })
    }

    /// Parses the value of `-p name:=value`: YAML, as rcl parses it (`true`, `3`, `0.5`,
    /// `[a, b]`, `"quoted"`).
    pub fn parse_cli(text: &str) -> std::result::Result<ParamValue, String> {
        let yaml: Yaml = serde_yaml::from_str(text).map_err(|e| e.to_string())?;
        match yaml {
            // `-p name:=` (nothing) is an empty string, not "unset".
            Yaml::Null if text.trim().is_empty() => Ok(ParamValue::String(String::new())),
            other => ParamValue::from_yaml(&other),
        }
    }

    /// This value as the type `want`, if it can be without loss: integers become doubles
    /// (`rate_hz: 60` for a double), an empty array becomes any array type. Anything else
    /// must already be `want`.
    pub fn coerce_to(self, want: ParamType) -> std::result::Result<ParamValue, ParamValue> {
        if self.param_type() == want {
            return Ok(self);
        }
        match (self, want) {
            (ParamValue::Integer(i), ParamType::Double) => Ok(ParamValue::Double(i as f64)),
            (ParamValue::IntegerArray(v), ParamType::DoubleArray) => Ok(ParamValue::DoubleArray(
                v.into_iter().map(|i| i as f64).collect(),
            )),
            (ParamValue::StringArray(v), t) if v.is_empty() => Ok(match t {
                ParamType::ByteArray => ParamValue::ByteArray(vec![]),
                ParamType::BoolArray => ParamValue::BoolArray(vec![]),
                ParamType::IntegerArray => ParamValue::IntegerArray(vec![]),
                ParamType::DoubleArray => ParamValue::DoubleArray(vec![]),
                ParamType::StringArray => ParamValue::StringArray(vec![]),
                _ => return Err(ParamValue::StringArray(v)),
            }),
            (other, _) => Err(other),
        }
    }
}

fn array_from(scalars: Vec<ParamValue>) -> std::result::Result<ParamValue, String> {
    let Some(first) = scalars.first() else {
        return Ok(ParamValue::StringArray(vec![]));
    };
    // A list mixing integers and doubles is a double array (YAML `[1, 0.5]`).
    let all_numbers = scalars
        .iter()
        .all(|v| matches!(v, ParamValue::Integer(_) | ParamValue::Double(_)));
    if all_numbers && scalars.iter().any(|v| matches!(v, ParamValue::Double(_))) {
        return Ok(ParamValue::DoubleArray(
            scalars
                .iter()
                .map(|v| match v {
                    ParamValue::Integer(i) => *i as f64,
                    ParamValue::Double(d) => *d,
                    _ => 0.0,
                })
                .collect(),
        ));
    }
    let want = first.param_type();
    if scalars.iter().any(|v| v.param_type() != want) {
        return Err("a list must hold values of one type".into());
    }
    Ok(match want {
        ParamType::Bool => ParamValue::BoolArray(
            scalars
                .into_iter()
                .filter_map(|v| match v {
                    ParamValue::Bool(b) => Some(b),
                    _ => None,
                })
                .collect(),
        ),
        ParamType::Integer => ParamValue::IntegerArray(
            scalars
                .into_iter()
                .filter_map(|v| match v {
                    ParamValue::Integer(i) => Some(i),
                    _ => None,
                })
                .collect(),
        ),
        ParamType::String => ParamValue::StringArray(
            scalars
                .into_iter()
                .filter_map(|v| match v {
                    ParamValue::String(s) => Some(s),
                    _ => None,
                })
                .collect(),
        ),
        other => return Err(format!("a list of {other} values is not a parameter value")),
    })
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::NotSet => write!(f, "(not set)"),
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Integer(i) => write!(f, "{i}"),
            ParamValue::Double(d) => write!(f, "{d}"),
            ParamValue::String(s) => write!(f, "{s:?}"),
            ParamValue::ByteArray(v) => write!(f, "{v:?}"),
            ParamValue::BoolArray(v) => write!(f, "{v:?}"),
            ParamValue::IntegerArray(v) => write!(f, "{v:?}"),
            ParamValue::DoubleArray(v) => write!(f, "{v:?}"),
            ParamValue::StringArray(v) => write!(f, "{v:?}"),
        }
    }
}

/// A Rust type that a parameter can be declared as.
pub trait ParamKind: Sized + Clone + Send + 'static {
    /// The ROS parameter type it is stored as.
    const TYPE: ParamType;
    /// Into the stored value.
    fn to_value(&self) -> ParamValue;
    /// From a stored value of type [`ParamKind::TYPE`] (range checks for narrow integers).
    fn from_value(value: &ParamValue) -> std::result::Result<Self, String>;
}

macro_rules! param_kind {
    ($t:ty, $pt:ident, $v:ident => $to:expr, $p:pat => $from:expr) => {
        impl ParamKind for $t {
            const TYPE: ParamType = ParamType::$pt;
            fn to_value(&self) -> ParamValue {
                let $v = self;
                $to
            }
            fn from_value(value: &ParamValue) -> std::result::Result<Self, String> {
                match value {
                    $p => $from,
                    other => Err(format!(
                        "expected {}, got {}",
                        ParamType::$pt,
                        other.param_type()
                    )),
                }
            }
        }
    };
}

param_kind!(bool, Bool, v => ParamValue::Bool(*v), ParamValue::Bool(b) => Ok(*b));
param_kind!(i64, Integer, v => ParamValue::Integer(*v), ParamValue::Integer(i) => Ok(*i));
param_kind!(f64, Double, v => ParamValue::Double(*v), ParamValue::Double(d) => Ok(*d));
param_kind!(String, String, v => ParamValue::String(v.clone()), ParamValue::String(s) => Ok(s.clone()));
param_kind!(PathBuf, String, v => ParamValue::String(v.display().to_string()), ParamValue::String(s) => Ok(PathBuf::from(s)));
param_kind!(Vec<bool>, BoolArray, v => ParamValue::BoolArray(v.clone()), ParamValue::BoolArray(a) => Ok(a.clone()));
param_kind!(Vec<i64>, IntegerArray, v => ParamValue::IntegerArray(v.clone()), ParamValue::IntegerArray(a) => Ok(a.clone()));
param_kind!(Vec<f64>, DoubleArray, v => ParamValue::DoubleArray(v.clone()), ParamValue::DoubleArray(a) => Ok(a.clone()));
param_kind!(Vec<String>, StringArray, v => ParamValue::StringArray(v.clone()), ParamValue::StringArray(a) => Ok(a.clone()));
param_kind!(u32, Integer, v => ParamValue::Integer(i64::from(*v)), ParamValue::Integer(i) =>
    u32::try_from(*i).map_err(|_| format!("{i} is outside 0..={}", u32::MAX)));
param_kind!(u16, Integer, v => ParamValue::Integer(i64::from(*v)), ParamValue::Integer(i) =>
    u16::try_from(*i).map_err(|_| format!("{i} is outside 0..={}", u16::MAX)));
param_kind!(u64, Integer, v => ParamValue::Integer(*v as i64), ParamValue::Integer(i) =>
    u64::try_from(*i).map_err(|_| format!("{i} is negative")));
param_kind!(usize, Integer, v => ParamValue::Integer(*v as i64), ParamValue::Integer(i) =>
    usize::try_from(*i).map_err(|_| format!("{i} is negative")));

/// One value given for a parameter from outside the node (file or `-p`).
#[derive(Clone, Debug, PartialEq)]
pub struct ParamOverride {
    /// Parameter name (dotted for nested YAML: `gait.phi_rad`).
    pub name: String,
    /// The value.
    pub value: ParamValue,
    /// Where it came from.
    pub source: ParamSource,
}

/// Matches a node-name pattern of a params file or a `-p node:name:=v` prefix against a
/// fully qualified node name. `*` matches one name token, `**` any number (also none); a
/// key without a leading `/` is taken from the root (`node` = `/node`), as rcl does.
pub fn node_pattern_matches(pattern: &str, node_fqn: &str) -> bool {
    let pattern = pattern.trim_start_matches('/');
    let pat: Vec<&str> = pattern.split('/').filter(|s| !s.is_empty()).collect();
    let name: Vec<&str> = node_fqn.split('/').filter(|s| !s.is_empty()).collect();
    fn rec(p: &[&str], n: &[&str]) -> bool {
        match p.split_first() {
            None => n.is_empty(),
            Some((&"**", rest)) => (0..=n.len()).any(|k| rec(rest, &n[k..])),
            Some((tok, rest)) => match n.split_first() {
                Some((first, nrest)) => (*tok == "*" || tok == first) && rec(rest, nrest),
                None => false,
            },
        }
    }
    rec(&pat, &name)
}

/// Reads the parameters a YAML params file gives the node `node_fqn`, in document order.
///
/// The file maps node keys (`/ns/node`, `node`, `/**`, `/**/node`) to
/// `ros__parameters:` maps; nested maps give dotted names. Other top-level content, or a
/// node key without `ros__parameters`, is an error.
pub fn read_params_file(path: &Path, node_fqn: &str) -> Result<Vec<ParamOverride>> {
    let text = std::fs::read_to_string(path).map_err(|source| GlueError::ParamsFileIo {
        path: path.to_path_buf(),
        source,
    })?;
    parse_params_yaml(&text, path, node_fqn)
}

/// [`read_params_file`] on text already read (`path` is for messages).
pub fn parse_params_yaml(text: &str, path: &Path, node_fqn: &str) -> Result<Vec<ParamOverride>> {
    let bad = |reason: String| GlueError::ParamsFile {
        path: path.to_path_buf(),
        reason,
    };
    let doc: Yaml = serde_yaml::from_str(text).map_err(|source| GlueError::ParamsYaml {
        path: path.to_path_buf(),
        source,
    })?;
    let top = match doc {
        Yaml::Null => return Ok(vec![]),
        Yaml::Mapping(m) => m,
        _ => {
            return Err(bad(
                "the top level must map node names to `ros__parameters`".into(),
            ));
        }
    };
    let mut out = Vec::new();
    for (key, body) in top {
        let key = key
            .as_str()
            .ok_or_else(|| bad(format!("node key {key:?} is not a string")))?
            .to_string();
        // `/ns: node: ros__parameters:` nesting is allowed too.
        collect_node(&key, &body, path, node_fqn, &mut out)?;
    }
    Ok(out)
}

fn collect_node(
    key: &str,
    body: &Yaml,
    path: &Path,
    node_fqn: &str,
    out: &mut Vec<ParamOverride>,
) -> Result<()> {
    let bad = |reason: String| GlueError::ParamsFile {
        path: path.to_path_buf(),
        reason,
    };
    let map = body
        .as_mapping()
        .ok_or_else(|| bad(format!("`{key}` must hold `ros__parameters:`")))?;
    for (sub, value) in map {
        let sub = sub
            .as_str()
            .ok_or_else(|| bad(format!("key {sub:?} under `{key}` is not a string")))?;
        if sub == "ros__parameters" {
            if node_pattern_matches(key, node_fqn) {
                let params = value.as_mapping().ok_or_else(|| {
                    bad(format!(
                        "`{key}: ros__parameters` must be a map of parameters"
                    ))
                })?;
                flatten(params, "", path, out)?;
            }
        } else {
            collect_node(&format!("{key}/{sub}"), value, path, node_fqn, out)?;
        }
    }
    Ok(())
}

fn flatten(
    map: &serde_yaml::Mapping,
    prefix: &str,
    path: &Path,
    out: &mut Vec<ParamOverride>,
) -> Result<()> {
    for (k, v) in map {
        let k = k.as_str().ok_or_else(|| GlueError::ParamsFile {
            path: path.to_path_buf(),
            reason: format!("parameter name {k:?} is not a string"),
        })?;
        let name = if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Yaml::Mapping(m) => flatten(m, &name, path, out)?,
            other => {
                let value = ParamValue::from_yaml(other).map_err(|reason| GlueError::BadParam {
                    name: name.clone(),
                    source_: ParamSource::File(path.to_path_buf()),
                    reason,
                })?;
                out.push(ParamOverride {
                    name,
                    value,
                    source: ParamSource::File(path.to_path_buf()),
                });
            }
        }
    }
    Ok(())
}

/// Static description of a declared parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamDescriptor {
    /// Human-readable description, with units (`ros2 param describe`).
    pub description: String,
    /// Its type; fixed once declared.
    pub param_type: ParamType,
    /// May not be changed after start-up.
    pub read_only: bool,
    /// Inclusive numeric range, if any (integers and doubles).
    pub range: Option<(f64, f64)>,
}

type Validator = Arc<dyn Fn(&ParamValue) -> std::result::Result<(), String> + Send + Sync>;

struct Entry {
    value: ParamValue,
    source: ParamSource,
    descriptor: ParamDescriptor,
    validator: Option<Validator>,
}

/// A change of a parameter at run time (after `ros2 param set` or [`Params::set`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ParamChange {
    /// The parameter.
    pub name: String,
    /// Its new value.
    pub value: ParamValue,
}

struct Inner {
    node_fqn: String,
    overrides: Vec<ParamOverride>,
    entries: BTreeMap<String, Entry>,
}

/// The parameters of one node: declared with defaults, overridden from files and `-p`,
/// readable and settable at run time (by `ros2 param set` through
/// [`crate::param_services`], or by the node). Cheap to clone (shared).
#[derive(Clone)]
pub struct Params {
    inner: Arc<Mutex<Inner>>,
    changes: broadcast::Sender<ParamChange>,
}

impl fmt::Debug for Params {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let inner = self.lock();
        f.debug_struct("Params")
            .field("node", &inner.node_fqn)
            .field("names", &inner.entries.keys().collect::<Vec<_>>())
            .finish()
    }
}

/// Builder of one parameter declaration, see [`Params::declare`].
#[must_use = "call .get() to declare the parameter"]
pub struct Declare<'a, T: ParamKind> {
    params: &'a Params,
    name: String,
    default: T,
    descriptor: ParamDescriptor,
    validator: Option<Validator>,
}

impl<T: ParamKind> fmt::Debug for Declare<'_, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Declare").field("name", &self.name).finish()
    }
}

impl<T: ParamKind> Declare<'_, T> {
    /// May not change after start-up (`ros2 param set` is refused).
    pub fn read_only(mut self) -> Self {
        self.descriptor.read_only = true;
        self
    }

    /// Inclusive range for a numeric parameter; values outside are refused.
    pub fn range(mut self, min: f64, max: f64) -> Self {
        self.descriptor.range = Some((min, max));
        self
    }

    /// An extra check run on every value (start-up and run time); the `Err` text is the
    /// reason given to the user.
    pub fn validate(
        mut self,
        check: impl Fn(&T) -> std::result::Result<(), String> + Send + Sync + 'static,
    ) -> Self {
        self.validator = Some(Arc::new(move |v: &ParamValue| {
            let typed = T::from_value(v)?;
            check(&typed)
        }));
        self
    }

    /// Declares the parameter and returns its value: the last override given for it, or
    /// the default. Errors name the parameter and where the bad value came from.
    pub fn get(self) -> Result<T> {
        let Declare {
            params,
            name,
            default,
            descriptor,
            validator,
        } = self;
        let mut inner = params.lock();
        if inner.entries.contains_key(&name) {
            return Err(GlueError::DuplicateParam { name });
        }
        let mut value = default.to_value();
        let mut source = ParamSource::Default;
        check_value(&name, &value, &source, &descriptor, validator.as_ref())?;
        for o in inner.overrides.iter().filter(|o| o.name == name) {
            let coerced =
                o.value
                    .clone()
                    .coerce_to(T::TYPE)
                    .map_err(|given| GlueError::BadParam {
                        name: name.clone(),
                        source_: o.source.clone(),
                        reason: format!("expected {}, got {} {given}", T::TYPE, given.param_type()),
                    })?;
            check_value(&name, &coerced, &o.source, &descriptor, validator.as_ref())?;
            value = coerced;
            source = o.source.clone();
        }
        let typed = T::from_value(&value).map_err(|reason| GlueError::BadParam {
            name: name.clone(),
            source_: source.clone(),
            reason,
        })?;
        inner.entries.insert(
            name,
            Entry {
                value,
                source,
                descriptor,
                validator,
            },
        );
        Ok(typed)
    }
}

fn check_value(
    name: &str,
    value: &ParamValue,
    source: &ParamSource,
    descriptor: &ParamDescriptor,
    validator: Option<&Validator>,
) -> Result<()> {
    let bad = |reason: String| GlueError::BadParam {
        name: name.to_string(),
        source_: source.clone(),
        reason,
    };
    if value.param_type() != descriptor.param_type {
        return Err(bad(format!(
            "expected {}, got {}",
            descriptor.param_type,
            value.param_type()
        )));
    }
    if let Some((min, max)) = descriptor.range {
        let x = match value {
            ParamValue::Integer(i) => Some(*i as f64),
            ParamValue::Double(d) => Some(*d),
            _ => None,
        };
        if let Some(x) = x
            && !(min..=max).contains(&x)
        {
            return Err(bad(format!("{x} is outside [{min}, {max}]")));
        }
    }
    if let ParamValue::Double(d) = value
        && !d.is_finite()
    {
        return Err(bad(format!("{d} is not a finite number")));
    }
    if let Some(check) = validator {
        check(value).map_err(bad)?;
    }
    Ok(())
}

impl Params {
    /// Parameters of node `node_fqn`, with the overrides from its files and `-p`.
    pub fn new(node_fqn: impl Into<String>, overrides: Vec<ParamOverride>) -> Params {
        let (changes, _) = broadcast::channel(64);
        Params {
            inner: Arc::new(Mutex::new(Inner {
                node_fqn: node_fqn.into(),
                overrides,
                entries: BTreeMap::new(),
            })),
            changes,
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Inner> {
        // A panic while holding the lock leaves consistent data (every write is one insert).
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Starts declaring parameter `name` (dotted for nested YAML) with a default and a
    /// description (with units); finish with [`Declare::get`].
    pub fn declare<T: ParamKind>(
        &self,
        name: &str,
        default: T,
        description: &str,
    ) -> Declare<'_, T> {
        Declare {
            params: self,
            name: name.to_string(),
            default,
            descriptor: ParamDescriptor {
                description: description.to_string(),
                param_type: T::TYPE,
                read_only: false,
                range: None,
            },
            validator: None,
        }
    }

    /// Fails if a file or `-p` gave a parameter that was not declared. Call it after
    /// declaring every parameter (the node builder does, for its own ones, then the node).
    pub fn check_all_used(&self) -> Result<()> {
        let inner = self.lock();
        let mut given: Vec<String> = Vec::new();
        for o in inner
            .overrides
            .iter()
            .filter(|o| !inner.entries.contains_key(&o.name))
        {
            let text = format!("`{}` (from {})", o.name, o.source);
            if !given.contains(&text) {
                given.push(text);
            }
        }
        if given.is_empty() {
            Ok(())
        } else {
            Err(GlueError::UnusedParams {
                node: inner.node_fqn.clone(),
                given,
            })
        }
    }

    /// The current value of a declared parameter, typed.
    pub fn get<T: ParamKind>(&self, name: &str) -> Result<T> {
        let inner = self.lock();
        let entry = inner
            .entries
            .get(name)
            .ok_or_else(|| GlueError::UndeclaredParam {
                name: name.to_string(),
                source_: ParamSource::Runtime,
                node: inner.node_fqn.clone(),
            })?;
        T::from_value(&entry.value).map_err(|reason| GlueError::BadParam {
            name: name.to_string(),
            source_: entry.source.clone(),
            reason,
        })
    }

    /// The current value, untyped (`NotSet` if unknown).
    pub fn value(&self, name: &str) -> ParamValue {
        self.lock()
            .entries
            .get(name)
            .map(|e| e.value.clone())
            .unwrap_or(ParamValue::NotSet)
    }

    /// Where the current value came from.
    pub fn source(&self, name: &str) -> Option<ParamSource> {
        self.lock().entries.get(name).map(|e| e.source.clone())
    }

    /// Its descriptor, if declared.
    pub fn descriptor(&self, name: &str) -> Option<ParamDescriptor> {
        self.lock().entries.get(name).map(|e| e.descriptor.clone())
    }

    /// Declared names, sorted.
    pub fn names(&self) -> Vec<String> {
        self.lock().entries.keys().cloned().collect()
    }

    /// The node's fully qualified name.
    pub fn node_fqn(&self) -> String {
        self.lock().node_fqn.clone()
    }

    /// Sets a declared, writable parameter at run time; checks type (integers are accepted
    /// for doubles), range and validator. Subscribers of [`Params::subscribe`] see the change.
    pub fn set(&self, name: &str, value: ParamValue) -> std::result::Result<ParamValue, String> {
        let value = {
            let mut inner = self.lock();
            let entry = inner
                .entries
                .get_mut(name)
                .ok_or_else(|| format!("parameter `{name}` is not declared"))?;
            if entry.descriptor.read_only {
                return Err(format!("parameter `{name}` is read-only"));
            }
            let value = value
                .coerce_to(entry.descriptor.param_type)
                .map_err(|given| {
                    format!(
                        "parameter `{name}` is a {}, not a {}",
                        entry.descriptor.param_type,
                        given.param_type()
                    )
                })?;
            check_value(
                name,
                &value,
                &ParamSource::Runtime,
                &entry.descriptor,
                entry.validator.as_ref(),
            )
            .map_err(|e| e.to_string())?;
            entry.value = value.clone();
            entry.source = ParamSource::Runtime;
            value
        };
        let _ = self.changes.send(ParamChange {
            name: name.to_string(),
            value: value.clone(),
        });
        Ok(value)
    }

    /// Sets several parameters all or nothing: every value is checked before any is set.
    pub fn set_atomically(
        &self,
        values: Vec<(String, ParamValue)>,
    ) -> std::result::Result<Vec<(String, ParamValue)>, String> {
        let checked = {
            let inner = self.lock();
            let mut checked = Vec::with_capacity(values.len());
            for (name, value) in values {
                let entry = inner
                    .entries
                    .get(&name)
                    .ok_or_else(|| format!("parameter `{name}` is not declared"))?;
                if entry.descriptor.read_only {
                    return Err(format!("parameter `{name}` is read-only"));
                }
                let value = value
                    .coerce_to(entry.descriptor.param_type)
                    .map_err(|given| {
                        format!(
                            "parameter `{name}` is a {}, not a {}",
                            entry.descriptor.param_type,
                            given.param_type()
                        )
                    })?;
                check_value(
                    &name,
                    &value,
                    &ParamSource::Runtime,
                    &entry.descriptor,
                    entry.validator.as_ref(),
                )
                .map_err(|e| e.to_string())?;
                checked.push((name, value));
            }
            checked
        };
        {
            let mut inner = self.lock();
            for (name, value) in &checked {
                if let Some(entry) = inner.entries.get_mut(name) {
                    entry.value = value.clone();
                    entry.source = ParamSource::Runtime;
                }
            }
        }
        for (name, value) in &checked {
            let _ = self.changes.send(ParamChange {
                name: name.clone(),
                value: value.clone(),
            });
        }
        Ok(checked)
    }

    /// A stream of run-time changes (`ros2 param set`), e.g. to retune the CPG frequency
    /// live. Lagging receivers lose old changes, never the current value ([`Params::get`]).
    pub fn subscribe(&self) -> broadcast::Receiver<ParamChange> {
        self.changes.subscribe()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(text: &str, node: &str) -> Result<Vec<ParamOverride>> {
        parse_params_yaml(text, Path::new("test.yaml"), node)
    }

    #[test]
    fn node_patterns_follow_rcl_wildcards() {
        assert!(node_pattern_matches("/**", "/a/b/node"));
        assert!(node_pattern_matches("/**", "/node"));
        assert!(node_pattern_matches("node", "/node"));
        assert!(!node_pattern_matches("node", "/ns/node"));
        assert!(node_pattern_matches("/ns/node", "/ns/node"));
        assert!(node_pattern_matches("/**/node", "/ns/deeper/node"));
        assert!(node_pattern_matches("/**/node", "/node"));
        assert!(node_pattern_matches("/ns/*", "/ns/x"));
        assert!(!node_pattern_matches("/ns/*", "/ns/x/y"));
        assert!(!node_pattern_matches("/other/node", "/ns/node"));
    }

    #[test]
    fn params_file_wildcard_namespaced_and_nested_keys() {
        let text = r#"
/**:
  ros__parameters:
    use_sim_time: true
/robot/controller:
  ros__parameters:
    rate_hz: 60
    gait:
      phi_rad: 0.0314
      groups: [front, middle, hind]
other:
  ros__parameters:
    rate_hz: 1
/robot:
  controller:
    ros__parameters:
      empty_list: []
"#;
        let got = file(text, "/robot/controller").expect("parses");
        let names: Vec<_> = got.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(
            names,
            [
                "use_sim_time",
                "rate_hz",
                "gait.phi_rad",
                "gait.groups",
                "empty_list"
            ]
        );
        assert_eq!(got[1].value, ParamValue::Integer(60));
        assert_eq!(
            got[3].value,
            ParamValue::StringArray(vec!["front".into(), "middle".into(), "hind".into()])
        );
    }

    #[test]
    fn params_file_errors_name_the_file() {
        let err = file("/**:\n  not_ros_parameters: 3\n", "/n").expect_err("bad layout");
        assert!(err.to_string().contains("test.yaml"), "{err}");
        let err = file("/**:\n  ros__parameters:\n    x: [1, a]\n", "/n").expect_err("mixed list");
        assert!(
            err.to_string().contains("`x`") && err.to_string().contains("test.yaml"),
            "{err}"
        );
        let err = file("- a\n- b\n", "/n").expect_err("not a map");
        assert!(err.to_string().contains("test.yaml"), "{err}");
    }

    #[test]
    fn precedence_default_then_files_in_order_then_cli() {
        let mut overrides = file(
            "/**:\n  ros__parameters:\n    phi: 0.1\n    rate_hz: 50\n",
            "/n",
        )
        .expect("file 1");
        overrides.extend(file("n:\n  ros__parameters:\n    phi: 0.2\n", "/n").expect("file 2"));
        overrides.push(ParamOverride {
            name: "phi".into(),
            value: ParamValue::parse_cli("0.3").expect("yaml"),
            source: ParamSource::CommandLine,
        });
        let params = Params::new("/n", overrides);
        let phi: f64 = params.declare("phi", 0.0, "rad").get().expect("phi");
        assert_eq!(phi, 0.3);
        assert_eq!(params.source("phi"), Some(ParamSource::CommandLine));
        // Integer YAML for a double parameter is accepted.
        let rate: f64 = params.declare("rate_hz", 60.0, "Hz").get().expect("rate");
        assert_eq!(rate, 50.0);
        let untouched: bool = params.declare("flag", true, "").get().expect("flag");
        assert!(untouched);
        params
            .check_all_used()
            .expect("all given parameters are declared");
    }

    #[test]
    fn wrong_type_and_undeclared_name_the_parameter_and_file() {
        let overrides = file(
            "/**:\n  ros__parameters:\n    rate_hz: fast\n    typo: 1\n",
            "/n",
        )
        .expect("parses");
        let params = Params::new("/n", overrides);
        let err = params
            .declare("rate_hz", 60.0, "Hz")
            .get()
            .expect_err("string for double");
        let text = err.to_string();
        assert!(
            text.contains("rate_hz") && text.contains("test.yaml"),
            "{text}"
        );
        let params = Params::new(
            "/n",
            file("/**:\n  ros__parameters:\n    typo: 1\n", "/n").expect("parses"),
        );
        let _: f64 = params
            .declare("rate_hz", 60.0, "Hz")
            .get()
            .expect("default");
        let err = params.check_all_used().expect_err("typo is not declared");
        let text = err.to_string();
        assert!(
            text.contains("typo") && text.contains("test.yaml"),
            "{text}"
        );
    }

    #[test]
    fn ranges_validators_and_read_only_hold_at_run_time() {
        let params = Params::new("/n", vec![]);
        let phi: f64 = params
            .declare("phi_rad", 0.03, "rad per update")
            .range(0.0, 0.5)
            .get()
            .expect("declare");
        assert_eq!(phi, 0.03);
        let kernels: u32 = params
            .declare("kernels", 20u32, "count")
            .read_only()
            .get()
            .expect("declare");
        assert_eq!(kernels, 20);
        let mut changes = params.subscribe();
        assert!(params.set("phi_rad", ParamValue::Double(0.9)).is_err());
        assert!(
            params
                .set("phi_rad", ParamValue::String("x".into()))
                .is_err()
        );
        assert!(params.set("kernels", ParamValue::Integer(3)).is_err());
        assert!(params.set("nope", ParamValue::Integer(3)).is_err());
        assert_eq!(
            params.get::<f64>("phi_rad").expect("get"),
            0.03,
            "unchanged"
        );
        params
            .set("phi_rad", ParamValue::Integer(0))
            .expect("integer for double");
        assert_eq!(
            changes.try_recv().expect("a change"),
            ParamChange {
                name: "phi_rad".into(),
                value: ParamValue::Double(0.0)
            }
        );
        let atomic = params.set_atomically(vec![
            ("phi_rad".into(), ParamValue::Double(0.1)),
            ("kernels".into(), ParamValue::Integer(1)),
        ]);
        assert!(atomic.is_err());
        assert_eq!(
            params.get::<f64>("phi_rad").expect("get"),
            0.0,
            "all or nothing"
        );
    }

    #[test]
    fn narrow_integers_are_range_checked() {
        let params = Params::new(
            "/n",
            vec![ParamOverride {
                name: "port".into(),
                value: ParamValue::Integer(-1),
                source: ParamSource::CommandLine,
            }],
        );
        let err = params
            .declare("port", 1u16, "")
            .get()
            .expect_err("negative");
        assert!(err.to_string().contains("port"), "{err}");
    }

    #[test]
    fn cli_values_parse_as_yaml() {
        assert_eq!(ParamValue::parse_cli("true"), Ok(ParamValue::Bool(true)));
        assert_eq!(ParamValue::parse_cli("3"), Ok(ParamValue::Integer(3)));
        assert_eq!(ParamValue::parse_cli("0.5"), Ok(ParamValue::Double(0.5)));
        assert_eq!(
            ParamValue::parse_cli("abc"),
            Ok(ParamValue::String("abc".into()))
        );
        assert_eq!(
            ParamValue::parse_cli("'3'"),
            Ok(ParamValue::String("3".into()))
        );
        assert_eq!(
            ParamValue::parse_cli("[1, 2.5]"),
            Ok(ParamValue::DoubleArray(vec![1.0, 2.5]))
        );
        assert_eq!(
            ParamValue::parse_cli(""),
            Ok(ParamValue::String(String::new()))
        );
        assert!(ParamValue::parse_cli("{a: 1}").is_err());
    }
}
