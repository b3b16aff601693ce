//! ROS 2 parameters: values, `--params-file` YAML, `-p` overrides, typed declaration, and
//! the live store that `ros2 param` reads and writes (see [`crate::param_services`]).
//!
//! Precedence, lowest first: the node's default < params files, in the order given (within
//! a file, entries in document order; `/**` and exact node keys alike) < `-p name:=value`
//! arguments, in order. A value given for a parameter the node never declares is an error
//! naming the parameter and the file, so a typo does not go unnoticed.
//!
//! The parts: [`value`] (the value model), [`file`] (params files and node patterns), and
//! here the store ([`Params`]: typed declaration, precedence, live changes).

mod file;
mod value;

use std::{
    collections::BTreeMap,
    fmt,
    sync::{Arc, Mutex},
};

use tokio::sync::broadcast;

use crate::error::{GlueError, ParamSource, Result};

pub use file::{ParamOverride, node_pattern_matches, parse_params_yaml, read_params_file};
pub use value::{
    MAX_ARRAY_LEN, MAX_STRING_ARRAY_BYTES, MAX_STRING_BYTES, ParamKind, ParamType, ParamValue,
};

use crate::names::shown;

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

/// `value` as a run-time set of the declared parameter `name` (`entry`): refused when the
/// parameter is read-only, of another type (after coercion) or outside its descriptor and
/// validator; the message names the parameter.
fn runtime_value(
    name: &str,
    value: ParamValue,
    entry: &Entry,
) -> std::result::Result<ParamValue, String> {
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
    Ok(value)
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
    value.check_size().map_err(bad)?;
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
        // Sizes first, before the value is converted or kept (nothing is changed).
        value
            .check_size()
            .map_err(|e| format!("parameter `{}`: {e}", shown(name)))?;
        let value = {
            let mut inner = self.lock();
            let entry = inner
                .entries
                .get_mut(name)
                .ok_or_else(|| format!("parameter `{}` is not declared", shown(name)))?;
            let value = runtime_value(name, value, entry)?;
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
                value
                    .check_size()
                    .map_err(|e| format!("parameter `{}`: {e}", shown(&name)))?;
                let entry = inner
                    .entries
                    .get(&name)
                    .ok_or_else(|| format!("parameter `{}` is not declared", shown(&name)))?;
                let value = runtime_value(&name, value, entry)?;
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
    use super::file::test_file as file;
    use super::*;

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
