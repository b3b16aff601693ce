//! Parameter values (rcl_interfaces/msg/ParameterValue), their types, and the Rust types a
//! parameter can be declared as ([`ParamKind`]).

use std::{fmt, path::PathBuf};

use serde_yaml::Value as Yaml;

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

/// Longest string value (and string-array element) a parameter may hold, bytes: a
/// `set_parameters` request or a params file can carry any size, and the store keeps,
/// publishes (`/parameter_events`) and returns (`get_parameters`) what it accepts.
pub const MAX_STRING_BYTES: usize = 64 * 1024;

/// Most elements an array parameter may hold.
pub const MAX_ARRAY_LEN: usize = 65_536;

/// Most bytes of all the strings of one string-array value together.
pub const MAX_STRING_ARRAY_BYTES: usize = 1 << 20;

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
    /// The value's sizes against [`MAX_STRING_BYTES`], [`MAX_ARRAY_LEN`] and
    /// [`MAX_STRING_ARRAY_BYTES`]; the error says which limit.
    pub fn check_size(&self) -> std::result::Result<(), String> {
        let len = match self {
            ParamValue::String(s) if s.len() > MAX_STRING_BYTES => {
                return Err(format!(
                    "a string of {} bytes, longer than the limit {MAX_STRING_BYTES}",
                    s.len()
                ));
            }
            ParamValue::ByteArray(v) => v.len(),
            ParamValue::BoolArray(v) => v.len(),
            ParamValue::IntegerArray(v) => v.len(),
            ParamValue::DoubleArray(v) => v.len(),
            ParamValue::StringArray(v) => v.len(),
            _ => 0,
        };
        if len > MAX_ARRAY_LEN {
            return Err(format!(
                "an array of {len} elements, more than the limit {MAX_ARRAY_LEN}"
            ));
        }
        if let ParamValue::StringArray(v) = self {
            if let Some(s) = v.iter().find(|s| s.len() > MAX_STRING_BYTES) {
                return Err(format!(
                    "a string element of {} bytes, longer than the limit {MAX_STRING_BYTES}",
                    s.len()
                ));
            }
            let total: usize = v.iter().map(String::len).sum();
            if total > MAX_STRING_ARRAY_BYTES {
                return Err(format!(
                    "strings of {total} bytes in all, more than the limit {MAX_STRING_ARRAY_BYTES}"
                ));
            }
        }
        Ok(())
    }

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
