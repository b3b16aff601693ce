//! The wire layout of a message type, read back from its serde implementation.
//!
//! CDR encodes a struct as its fields in declaration order, each by its serde type; the
//! layout of a Rust type on the wire is therefore exactly what its `Deserialize` impl asks
//! a deserializer for. [`schema_of`] drives `T::deserialize` with a recording deserializer
//! and so gets the field names, ROS types and array-ness in wire order, for `T` and every
//! message nested in it, plus a sample value with distinct values in every field and two
//! elements in every sequence. [`serialized_schema`] records what `Serialize` writes for a
//! value; the crate's tests check both agree and compare them with the `.msg` files as
//! parsed by `rosidl_adapter`. Nothing here is hand-maintained, so a field table cannot
//! drift from the code that puts bytes on the wire.

use std::{collections::BTreeMap, fmt};

use serde::{
    Deserializer, Serialize, Serializer,
    de::{self, DeserializeOwned, DeserializeSeed, SeqAccess, Visitor},
    ser::{self, Impossible},
};

/// The ROS 2 IDL type of a field (without its array-ness).
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FieldType {
    /// `bool`
    Bool,
    /// `int8`
    Int8,
    /// `uint8`, `byte` or `char` (all one octet on the wire)
    UInt8,
    /// `int16`
    Int16,
    /// `uint16`
    UInt16,
    /// `int32`
    Int32,
    /// `uint32`
    UInt32,
    /// `int64`
    Int64,
    /// `uint64`
    UInt64,
    /// `float32`
    Float32,
    /// `float64`
    Float64,
    /// `string` (unbounded)
    String,
    /// A nested message, by its full ROS name, e.g. `builtin_interfaces/msg/Time`.
    Message(String),
}

impl FieldType {
    /// The name of the type as `rosidl_adapter` spells it (`float64`, or `pkg/msg/Name`
    /// for nested messages). `byte` and `char` are reported as `uint8`.
    pub fn ros_name(&self) -> &str {
        match self {
            FieldType::Bool => "bool",
            FieldType::Int8 => "int8",
            FieldType::UInt8 => "uint8",
            FieldType::Int16 => "int16",
            FieldType::UInt16 => "uint16",
            FieldType::Int32 => "int32",
            FieldType::UInt32 => "uint32",
            FieldType::Int64 => "int64",
            FieldType::UInt64 => "uint64",
            FieldType::Float32 => "float32",
            FieldType::Float64 => "float64",
            FieldType::String => "string",
            FieldType::Message(name) => name,
        }
    }
}

/// Whether a field is a single value, a fixed-size array (`T[N]`) or a sequence (`T[]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Arity {
    /// A single value.
    Single,
    /// A fixed-size array of this many elements (no length on the wire).
    Array(usize),
    /// An unbounded sequence (a `u32` length, then the elements).
    Sequence,
}

/// One field of a message, as it is on the wire.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Field {
    /// Field name (the Rust field name, which must equal the `.msg` field name).
    pub name: String,
    /// Element type.
    pub ty: FieldType,
    /// Single value, fixed-size array or sequence.
    pub arity: Arity,
}

impl fmt::Display for Field {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.arity {
            Arity::Single => write!(f, "{} {}", self.ty.ros_name(), self.name),
            Arity::Array(n) => write!(f, "{}[{n}] {}", self.ty.ros_name(), self.name),
            Arity::Sequence => write!(f, "{}[] {}", self.ty.ros_name(), self.name),
        }
    }
}

/// The wire layout of a message type and of every message type nested in it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Schema {
    /// Full ROS name of the top-level type (its serde struct name).
    pub type_name: String,
    /// Fields of the top-level type, in wire order.
    pub fields: Vec<Field>,
    /// Every message type reachable from the top-level one (itself included), by full ROS
    /// name.
    pub types: BTreeMap<String, Vec<Field>>,
}

/// What went wrong reading a type's layout. The only error type of this crate.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum SchemaError {
    /// The type uses a serde construct that has no ROS 2 IDL equivalent.
    #[error("field `{path}`: serde {what} has no ROS 2 IDL equivalent")]
    Unsupported {
        /// Dotted path of the field from the top-level type.
        path: String,
        /// The serde construct, e.g. `option` or `map`.
        what: &'static str,
    },
    /// An array of arrays (ROS 2 has none).
    #[error("field `{path}`: arrays of arrays have no ROS 2 IDL equivalent")]
    NestedArray {
        /// Dotted path of the field.
        path: String,
    },
    /// The elements of one array were (de)serialized as different types.
    #[error("field `{path}`: the elements of the array have different types")]
    MixedElements {
        /// Dotted path of the field.
        path: String,
    },
    /// The same nested type name was seen with two different field lists.
    #[error("type `{type_name}` is laid out two different ways")]
    Inconsistent {
        /// Full ROS name of the type.
        type_name: String,
    },
    /// The top level was not a struct.
    #[error("the top-level type is not a struct")]
    NotAStruct,
    /// A message raised by the type's own serde implementation.
    #[error("serde: {0}")]
    Serde(String),
}

impl de::Error for SchemaError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        SchemaError::Serde(msg.to_string())
    }
}

impl ser::Error for SchemaError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        SchemaError::Serde(msg.to_string())
    }
}

/// Shape of one value: a scalar/message, or an array of them.
#[derive(Clone, Debug, PartialEq)]
enum Shape {
    Scalar(FieldType),
    Array(usize, Box<Shape>),
    Seq(Box<Shape>),
}

fn field_from_shape(name: &str, shape: Shape, path: &str) -> Result<Field, SchemaError> {
    let (ty, arity) = match shape {
        Shape::Scalar(ty) => (ty, Arity::Single),
        Shape::Array(n, inner) => match *inner {
            Shape::Scalar(ty) => (ty, Arity::Array(n)),
            _ => return Err(SchemaError::NestedArray { path: path.into() }),
        },
        Shape::Seq(inner) => match *inner {
            Shape::Scalar(ty) => (ty, Arity::Sequence),
            _ => return Err(SchemaError::NestedArray { path: path.into() }),
        },
    };
    Ok(Field {
        name: name.to_string(),
        ty,
        arity,
    })
}

fn record_type(
    types: &mut BTreeMap<String, Vec<Field>>,
    name: &str,
    fields: Vec<Field>,
) -> Result<(), SchemaError> {
    match types.get(name) {
        Some(existing) if *existing != fields => Err(SchemaError::Inconsistent {
            type_name: name.to_string(),
        }),
        Some(_) => Ok(()),
        None => {
            types.insert(name.to_string(), fields);
            Ok(())
        }
    }
}

fn into_schema(
    shape: Option<Shape>,
    types: BTreeMap<String, Vec<Field>>,
) -> Result<Schema, SchemaError> {
    match shape {
        Some(Shape::Scalar(FieldType::Message(type_name))) => Ok(Schema {
            fields: types.get(&type_name).cloned().unwrap_or_default(),
            type_name,
            types,
        }),
        _ => Err(SchemaError::NotAStruct),
    }
}

/// Number of elements the sample value gets in every sequence.
const SAMPLE_SEQUENCE_LEN: usize = 2;

/// Reads the wire layout of `T` from its `Deserialize` impl, and returns it with a sample
/// value: every number distinct, every string distinct, every sequence two elements long.
pub fn schema_of<T: DeserializeOwned>() -> Result<(Schema, T), SchemaError> {
    let mut recorder = Recorder::default();
    let mut shape = None;
    let value = T::deserialize(SlotDe {
        rec: &mut recorder,
        path: String::new(),
        shape: &mut shape,
    })?;
    Ok((into_schema(shape, recorder.types)?, value))
}

/// Reads the wire layout `Serialize` writes for `value`. Sequences must not be empty (the
/// element type of an empty sequence cannot be seen): use the sample from [`schema_of`].
pub fn serialized_schema<T: Serialize>(value: &T) -> Result<Schema, SchemaError> {
    let mut types = BTreeMap::new();
    let shape = value.serialize(SlotSer {
        types: &mut types,
        path: String::new(),
    })?;
    into_schema(Some(shape), types)
}

#[derive(Default)]
struct Recorder {
    types: BTreeMap<String, Vec<Field>>,
    counter: u64,
}

impl Recorder {
    fn next(&mut self) -> u64 {
        self.counter += 1;
        self.counter
    }
}

struct SlotDe<'r> {
    rec: &'r mut Recorder,
    path: String,
    shape: &'r mut Option<Shape>,
}

impl SlotDe<'_> {
    fn unsupported<T>(self, what: &'static str) -> Result<T, SchemaError> {
        Err(SchemaError::Unsupported {
            path: self.path,
            what,
        })
    }

    fn scalar(&mut self, ty: FieldType) -> u64 {
        *self.shape = Some(Shape::Scalar(ty));
        self.rec.next()
    }
}

macro_rules! scalar_de {
    ($($method:ident => $visit:ident($ty:ident, |$n:ident| $value:expr)),* $(,)?) => {
        $(fn $method<V: Visitor<'de>>(mut self, visitor: V) -> Result<V::Value, SchemaError> {
            let $n = self.scalar(FieldType::$ty);
            visitor.$visit($value)
        })*
    };
}

macro_rules! unsupported_de {
    ($($method:ident $(($($arg:ident: $ty:ty),*))? => $what:literal),* $(,)?) => {
        $(fn $method<V: Visitor<'de>>(
            self,
            $($($arg: $ty,)*)?
            _visitor: V,
        ) -> Result<V::Value, SchemaError> {
            self.unsupported($what)
        })*
    };
}

impl<'de> Deserializer<'de> for SlotDe<'_> {
    type Error = SchemaError;

    // The sample value: every scalar a distinct value (the recorder's counter, mapped into
    // the type's range).
    scalar_de! {
        deserialize_bool => visit_bool(Bool, |n| n % 2 == 1),
        deserialize_i8 => visit_i8(Int8, |n| -((n % 100) as i8)),
        deserialize_u8 => visit_u8(UInt8, |n| (n % 250) as u8 + 1),
        deserialize_i16 => visit_i16(Int16, |n| -(n as i16) * 3),
        deserialize_u16 => visit_u16(UInt16, |n| n as u16 * 3 + 256),
        deserialize_i32 => visit_i32(Int32, |n| -(n as i32) * 65_537),
        deserialize_u32 => visit_u32(UInt32, |n| n as u32 * 65_537 + 70_000),
        deserialize_i64 => visit_i64(Int64, |n| -(n as i64) * 4_294_967_311),
        deserialize_u64 => visit_u64(UInt64, |n| n * 4_294_967_311 + 5),
        deserialize_f32 => visit_f32(Float32, |n| n as f32 + 0.25),
        deserialize_f64 => visit_f64(Float64, |n| n as f64 + 0.125),
    }
    fn deserialize_str<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
        self.deserialize_string(visitor)
    }
    fn deserialize_string<V: Visitor<'de>>(mut self, visitor: V) -> Result<V::Value, SchemaError> {
        let n = self.scalar(FieldType::String);
        visitor.visit_string(format!("s{n}"))
    }
    fn deserialize_seq<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
        let mut element = None;
        let value = visitor.visit_seq(ElementsDe {
            rec: self.rec,
            path: &self.path,
            remaining: SAMPLE_SEQUENCE_LEN,
            element: &mut element,
        })?;
        let element = element.ok_or_else(|| {
            SchemaError::Serde(format!(
                "field `{}`: the sequence's Deserialize impl read no element",
                self.path
            ))
        })?;
        *self.shape = Some(Shape::Seq(Box::new(element)));
        Ok(value)
    }
    fn deserialize_tuple<V: Visitor<'de>>(
        self,
        len: usize,
        visitor: V,
    ) -> Result<V::Value, SchemaError> {
        let mut element = None;
        let value = visitor.visit_seq(ElementsDe {
            rec: self.rec,
            path: &self.path,
            remaining: len,
            element: &mut element,
        })?;
        let element = element.ok_or_else(|| SchemaError::Unsupported {
            path: self.path.clone(),
            what: "empty tuple",
        })?;
        *self.shape = Some(Shape::Array(len, Box::new(element)));
        Ok(value)
    }
    fn deserialize_struct<V: Visitor<'de>>(
        self,
        name: &'static str,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, SchemaError> {
        let mut recorded = Vec::with_capacity(fields.len());
        let value = visitor.visit_seq(FieldsDe {
            rec: &mut *self.rec,
            path: &self.path,
            names: fields,
            recorded: &mut recorded,
        })?;
        if recorded.len() != fields.len() {
            return Err(SchemaError::Serde(format!(
                "type `{name}`: its Deserialize impl read {} of {} fields",
                recorded.len(),
                fields.len()
            )));
        }
        record_type(&mut self.rec.types, name, recorded)?;
        *self.shape = Some(Shape::Scalar(FieldType::Message(name.to_string())));
        Ok(value)
    }

    unsupported_de! {
        deserialize_any => "self-describing value",
        deserialize_i128 => "i128",
        deserialize_u128 => "u128",
        deserialize_char => "char (use u8 for ROS char)",
        deserialize_bytes => "bytes",
        deserialize_byte_buf => "byte buffer",
        deserialize_option => "option",
        deserialize_unit => "unit",
        deserialize_map => "map",
        deserialize_identifier => "identifier",
        deserialize_ignored_any => "ignored value",
        deserialize_unit_struct(_name: &'static str) => "unit struct",
        deserialize_newtype_struct(_name: &'static str) => "newtype struct",
        deserialize_tuple_struct(_name: &'static str, _len: usize) => "tuple struct",
        deserialize_enum(_name: &'static str, _variants: &'static [&'static str]) => "enum",
    }
}

/// The elements of a sequence or fixed-size array.
struct ElementsDe<'a> {
    rec: &'a mut Recorder,
    path: &'a str,
    remaining: usize,
    element: &'a mut Option<Shape>,
}

impl<'de> SeqAccess<'de> for ElementsDe<'_> {
    type Error = SchemaError;

    fn next_element_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> Result<Option<S::Value>, SchemaError> {
        if self.remaining == 0 {
            return Ok(None);
        }
        self.remaining -= 1;
        let mut shape = None;
        let value = seed.deserialize(SlotDe {
            rec: &mut *self.rec,
            path: format!("{}[]", self.path),
            shape: &mut shape,
        })?;
        match (&*self.element, shape) {
            (_, None) => {
                return Err(SchemaError::Serde(format!(
                    "field `{}`: an element was not read",
                    self.path
                )));
            }
            (None, Some(shape)) => *self.element = Some(shape),
            (Some(first), Some(shape)) if *first == shape => {}
            (Some(_), Some(_)) => {
                return Err(SchemaError::MixedElements {
                    path: self.path.to_string(),
                });
            }
        }
        Ok(Some(value))
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.remaining)
    }
}

/// The fields of a struct, read in order.
struct FieldsDe<'a> {
    rec: &'a mut Recorder,
    path: &'a str,
    names: &'static [&'static str],
    recorded: &'a mut Vec<Field>,
}

impl<'de> SeqAccess<'de> for FieldsDe<'_> {
    type Error = SchemaError;

    fn next_element_seed<S: DeserializeSeed<'de>>(
        &mut self,
        seed: S,
    ) -> Result<Option<S::Value>, SchemaError> {
        let Some(name) = self.names.get(self.recorded.len()) else {
            return Ok(None);
        };
        let path = if self.path.is_empty() {
            (*name).to_string()
        } else {
            format!("{}.{name}", self.path)
        };
        let mut shape = None;
        let value = seed.deserialize(SlotDe {
            rec: &mut *self.rec,
            path: path.clone(),
            shape: &mut shape,
        })?;
        let shape = shape
            .ok_or_else(|| SchemaError::Serde(format!("field `{path}`: its value was not read")))?;
        self.recorded.push(field_from_shape(name, shape, &path)?);
        Ok(Some(value))
    }

    fn size_hint(&self) -> Option<usize> {
        Some(self.names.len() - self.recorded.len())
    }
}

/// Serializer recording the shape of one value.
struct SlotSer<'a> {
    types: &'a mut BTreeMap<String, Vec<Field>>,
    path: String,
}

impl SlotSer<'_> {
    fn unsupported(self, what: &'static str) -> SchemaError {
        SchemaError::Unsupported {
            path: self.path,
            what,
        }
    }
}

fn scalar(ty: FieldType) -> Result<Shape, SchemaError> {
    Ok(Shape::Scalar(ty))
}

impl<'a> Serializer for SlotSer<'a> {
    type Ok = Shape;
    type Error = SchemaError;
    type SerializeSeq = ElementsSer<'a>;
    type SerializeTuple = ElementsSer<'a>;
    type SerializeTupleStruct = Impossible<Shape, SchemaError>;
    type SerializeTupleVariant = Impossible<Shape, SchemaError>;
    type SerializeMap = Impossible<Shape, SchemaError>;
    type SerializeStruct = FieldsSer<'a>;
    type SerializeStructVariant = Impossible<Shape, SchemaError>;

    fn serialize_bool(self, _v: bool) -> Result<Shape, SchemaError> {
        scalar(FieldType::Bool)
    }
    fn serialize_i8(self, _v: i8) -> Result<Shape, SchemaError> {
        scalar(FieldType::Int8)
    }
    fn serialize_i16(self, _v: i16) -> Result<Shape, SchemaError> {
        scalar(FieldType::Int16)
    }
    fn serialize_i32(self, _v: i32) -> Result<Shape, SchemaError> {
        scalar(FieldType::Int32)
    }
    fn serialize_i64(self, _v: i64) -> Result<Shape, SchemaError> {
        scalar(FieldType::Int64)
    }
    fn serialize_u8(self, _v: u8) -> Result<Shape, SchemaError> {
        scalar(FieldType::UInt8)
    }
    fn serialize_u16(self, _v: u16) -> Result<Shape, SchemaError> {
        scalar(FieldType::UInt16)
    }
    fn serialize_u32(self, _v: u32) -> Result<Shape, SchemaError> {
        scalar(FieldType::UInt32)
    }
    fn serialize_u64(self, _v: u64) -> Result<Shape, SchemaError> {
        scalar(FieldType::UInt64)
    }
    fn serialize_f32(self, _v: f32) -> Result<Shape, SchemaError> {
        scalar(FieldType::Float32)
    }
    fn serialize_f64(self, _v: f64) -> Result<Shape, SchemaError> {
        scalar(FieldType::Float64)
    }
    fn serialize_char(self, _v: char) -> Result<Shape, SchemaError> {
        Err(self.unsupported("char (use u8 for ROS char)"))
    }
    fn serialize_str(self, _v: &str) -> Result<Shape, SchemaError> {
        scalar(FieldType::String)
    }
    fn serialize_bytes(self, _v: &[u8]) -> Result<Shape, SchemaError> {
        Err(self.unsupported("bytes"))
    }
    fn serialize_none(self) -> Result<Shape, SchemaError> {
        Err(self.unsupported("option"))
    }
    fn serialize_some<T: Serialize + ?Sized>(self, _value: &T) -> Result<Shape, SchemaError> {
        Err(self.unsupported("option"))
    }
    fn serialize_unit(self) -> Result<Shape, SchemaError> {
        Err(self.unsupported("unit"))
    }
    fn serialize_unit_struct(self, _name: &'static str) -> Result<Shape, SchemaError> {
        Err(self.unsupported("unit struct"))
    }
    fn serialize_unit_variant(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
    ) -> Result<Shape, SchemaError> {
        Err(self.unsupported("enum"))
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        _value: &T,
    ) -> Result<Shape, SchemaError> {
        Err(self.unsupported("newtype struct"))
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
        _value: &T,
    ) -> Result<Shape, SchemaError> {
        Err(self.unsupported("enum"))
    }
    fn serialize_seq(self, _len: Option<usize>) -> Result<ElementsSer<'a>, SchemaError> {
        Ok(ElementsSer {
            types: self.types,
            path: self.path,
            fixed: None,
            element: None,
        })
    }
    fn serialize_tuple(self, len: usize) -> Result<ElementsSer<'a>, SchemaError> {
        Ok(ElementsSer {
            types: self.types,
            path: self.path,
            fixed: Some(len),
            element: None,
        })
    }
    fn serialize_tuple_struct(
        self,
        _name: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeTupleStruct, SchemaError> {
        Err(self.unsupported("tuple struct"))
    }
    fn serialize_tuple_variant(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeTupleVariant, SchemaError> {
        Err(self.unsupported("enum"))
    }
    fn serialize_map(self, _len: Option<usize>) -> Result<Self::SerializeMap, SchemaError> {
        Err(self.unsupported("map"))
    }
    fn serialize_struct(
        self,
        name: &'static str,
        len: usize,
    ) -> Result<FieldsSer<'a>, SchemaError> {
        Ok(FieldsSer {
            types: self.types,
            path: self.path,
            name,
            fields: Vec::with_capacity(len),
        })
    }
    fn serialize_struct_variant(
        self,
        _name: &'static str,
        _index: u32,
        _variant: &'static str,
        _len: usize,
    ) -> Result<Self::SerializeStructVariant, SchemaError> {
        Err(self.unsupported("enum"))
    }
}

struct ElementsSer<'a> {
    types: &'a mut BTreeMap<String, Vec<Field>>,
    path: String,
    fixed: Option<usize>,
    element: Option<Shape>,
}

impl ElementsSer<'_> {
    fn element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), SchemaError> {
        let shape = value.serialize(SlotSer {
            types: &mut *self.types,
            path: format!("{}[]", self.path),
        })?;
        match &self.element {
            None => self.element = Some(shape),
            Some(first) if *first == shape => {}
            Some(_) => {
                return Err(SchemaError::MixedElements {
                    path: self.path.clone(),
                });
            }
        }
        Ok(())
    }

    fn finish(self) -> Result<Shape, SchemaError> {
        let element = self.element.ok_or_else(|| {
            SchemaError::Serde(format!(
                "field `{}`: empty array, its element type cannot be seen",
                self.path
            ))
        })?;
        Ok(match self.fixed {
            Some(n) => Shape::Array(n, Box::new(element)),
            None => Shape::Seq(Box::new(element)),
        })
    }
}

impl ser::SerializeSeq for ElementsSer<'_> {
    type Ok = Shape;
    type Error = SchemaError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), SchemaError> {
        self.element(value)
    }
    fn end(self) -> Result<Shape, SchemaError> {
        self.finish()
    }
}

impl ser::SerializeTuple for ElementsSer<'_> {
    type Ok = Shape;
    type Error = SchemaError;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> Result<(), SchemaError> {
        self.element(value)
    }
    fn end(self) -> Result<Shape, SchemaError> {
        self.finish()
    }
}

struct FieldsSer<'a> {
    types: &'a mut BTreeMap<String, Vec<Field>>,
    path: String,
    name: &'static str,
    fields: Vec<Field>,
}

impl ser::SerializeStruct for FieldsSer<'_> {
    type Ok = Shape;
    type Error = SchemaError;

    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> Result<(), SchemaError> {
        let path = if self.path.is_empty() {
            key.to_string()
        } else {
            format!("{}.{key}", self.path)
        };
        let shape = value.serialize(SlotSer {
            types: &mut *self.types,
            path: path.clone(),
        })?;
        self.fields.push(field_from_shape(key, shape, &path)?);
        Ok(())
    }

    fn end(self) -> Result<Shape, SchemaError> {
        record_type(self.types, self.name, self.fields)?;
        Ok(Shape::Scalar(FieldType::Message(self.name.to_string())))
    }
}

#[cfg(test)]
mod tests {
    use serde::{Deserialize, Serialize};

    use super::*;

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    #[serde(rename = "t/msg/Inner")]
    struct Inner {
        a: i32,
        b: String,
    }

    #[derive(Serialize, Deserialize, Debug, PartialEq)]
    #[serde(rename = "t/msg/Outer")]
    struct Outer {
        inner: Inner,
        many: Vec<Inner>,
        fixed: [f64; 2],
        flags: Vec<bool>,
    }

    #[test]
    fn layout_read_from_deserialize_and_serialize_agree() {
        let (schema, sample) = schema_of::<Outer>().expect("schema");
        assert_eq!(schema.type_name, "t/msg/Outer");
        let shown: Vec<String> = schema.fields.iter().map(ToString::to_string).collect();
        assert_eq!(
            shown,
            [
                "t/msg/Inner inner",
                "t/msg/Inner[] many",
                "float64[2] fixed",
                "bool[] flags"
            ]
        );
        assert_eq!(schema.types["t/msg/Inner"].len(), 2);
        assert_eq!(sample.many.len(), SAMPLE_SEQUENCE_LEN);
        assert_ne!(
            sample.fixed[0], sample.fixed[1],
            "sample values are distinct"
        );
        assert_eq!(serialized_schema(&sample).expect("ser schema"), schema);
    }

    #[test]
    fn option_fields_are_rejected_with_their_path() {
        #[derive(Deserialize)]
        struct WithOption {
            #[allow(dead_code)]
            maybe: Option<u8>,
        }
        let err = schema_of::<WithOption>()
            .map(|_| ())
            .expect_err("option is not IDL");
        assert_eq!(
            err,
            SchemaError::Unsupported {
                path: "maybe".into(),
                what: "option"
            }
        );
    }
}
