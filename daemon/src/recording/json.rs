//! A small JSON codec for the wire types: every field written as it is (no `serde` derive,
//! which cannot do arrays longer than 32 nor non-finite floats), read back in place (a camera
//! frame never passes through the stack), and described by a JSON Schema generated from the
//! same field lists, so the schema in a recording always matches its messages.
//!
//! Non-finite floats are written as the strings `"NaN"`, `"Infinity"` and `"-Infinity"` (as
//! Python's `json` module reads them), so a recording keeps the stale markers glance
//! publishes; every other number is written in its shortest round-trip form.

use std::fmt::Write as _;

use serde_json::{Map, Value, json};

/// Why a JSON value could not be read into a field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldError {
    /// Field path from the message root, e.g. `header.seq` or `force[2]`.
    pub path: String,
    /// What was wrong.
    pub reason: String,
}

impl FieldError {
    /// An error at the current field.
    pub fn new(reason: impl Into<String>) -> Self {
        Self {
            path: String::new(),
            reason: reason.into(),
        }
    }

    /// The same error seen from the enclosing object field `name`.
    pub fn inside(mut self, name: &str) -> Self {
        self.path = if self.path.is_empty() {
            name.to_string()
        } else if self.path.starts_with('[') {
            format!("{name}{}", self.path)
        } else {
            format!("{name}.{}", self.path)
        };
        self
    }

    /// The same error seen from the enclosing array at `index`.
    pub fn at(mut self, index: usize) -> Self {
        self.path = if self.path.is_empty() || self.path.starts_with('[') {
            format!("[{index}]{}", self.path)
        } else {
            format!("[{index}].{}", self.path)
        };
        self
    }
}

impl core::fmt::Display for FieldError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        if self.path.is_empty() {
            write!(f, "{}", self.reason)
        } else {
            write!(f, "field `{}`: {}", self.path, self.reason)
        }
    }
}

/// A value that has a JSON form.
pub trait Field {
    /// Appends the JSON form of `self` to `out`.
    fn write_json(&self, out: &mut String);
    /// Overwrites `self` with the value `v`.
    fn read_json(&mut self, v: &Value) -> Result<(), FieldError>;
    /// JSON Schema of the form.
    fn schema() -> Value;
}

/// The schema of the field that `_select` picks out of an `S` (lets a macro name a field's
/// type without spelling it).
pub fn field_schema<S, T: Field>(_select: fn(&S) -> &T) -> Value {
    T::schema()
}

/// Reads object field `name` of `obj` into `dst`.
pub fn read_member<T: Field>(
    obj: &Map<String, Value>,
    name: &str,
    dst: &mut T,
) -> Result<(), FieldError> {
    let v = obj
        .get(name)
        .ok_or_else(|| FieldError::new("missing").inside(name))?;
    dst.read_json(v).map_err(|e| e.inside(name))
}

/// `v` as an object.
pub fn as_object(v: &Value) -> Result<&Map<String, Value>, FieldError> {
    v.as_object()
        .ok_or_else(|| FieldError::new(format!("expected an object, found {}", kind(v))))
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// Writes `"name":` (with a leading comma unless `first`).
pub fn write_key(out: &mut String, name: &str, first: bool) {
    if !first {
        out.push(',');
    }
    out.push('"');
    out.push_str(name);
    out.push_str("\":");
}

/// Writes a JSON string with the escapes JSON requires.
pub fn write_str(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

fn write_float(out: &mut String, v: f64, shortest: impl FnOnce(&mut String)) {
    if v.is_nan() {
        out.push_str("\"NaN\"");
    } else if v == f64::INFINITY {
        out.push_str("\"Infinity\"");
    } else if v == f64::NEG_INFINITY {
        out.push_str("\"-Infinity\"");
    } else {
        shortest(out);
    }
}

fn read_float(v: &Value) -> Result<f64, FieldError> {
    match v {
        Value::Number(n) => n
            .as_f64()
            .ok_or_else(|| FieldError::new("number out of range")),
        Value::String(s) => match s.as_str() {
            "NaN" => Ok(f64::NAN),
            "Infinity" => Ok(f64::INFINITY),
            "-Infinity" => Ok(f64::NEG_INFINITY),
            _ => Err(FieldError::new(format!("expected a number, found \"{s}\""))),
        },
        other => Err(FieldError::new(format!(
            "expected a number, found {}",
            kind(other)
        ))),
    }
}

fn float_schema() -> Value {
    json!({
        "oneOf": [
            {"type": "number"},
            {"type": "string", "enum": ["NaN", "Infinity", "-Infinity"]}
        ]
    })
}

impl Field for f64 {
    fn write_json(&self, out: &mut String) {
        // `{:?}` is Rust's shortest representation that parses back to the same bits.
        write_float(out, *self, |o| {
            let _ = write!(o, "{self:?}");
        });
    }
    fn read_json(&mut self, v: &Value) -> Result<(), FieldError> {
        *self = read_float(v)?;
        Ok(())
    }
    fn schema() -> Value {
        float_schema()
    }
}

impl Field for f32 {
    fn write_json(&self, out: &mut String) {
        // Written as the f64 of the same value: exactly representable, so reading it back as
        // f64 and narrowing is exact (the shortest f32 text, read as f64, could round twice).
        let wide = f64::from(*self);
        write_float(out, wide, |o| {
            let _ = write!(o, "{wide:?}");
        });
    }
    fn read_json(&mut self, v: &Value) -> Result<(), FieldError> {
        *self = read_float(v)? as f32;
        Ok(())
    }
    fn schema() -> Value {
        float_schema()
    }
}

macro_rules! integer_field {
    ($($t:ty),*) => {$(
        impl Field for $t {
            fn write_json(&self, out: &mut String) {
                let _ = write!(out, "{self}");
            }
            fn read_json(&mut self, v: &Value) -> Result<(), FieldError> {
                let n = v.as_number().ok_or_else(|| {
                    FieldError::new(format!("expected an integer, found {}", kind(v)))
                })?;
                let wide = n
                    .as_i64()
                    .map(i128::from)
                    .or_else(|| n.as_u64().map(i128::from))
                    .ok_or_else(|| FieldError::new(format!("expected an integer, found {n}")))?;
                *self = <$t>::try_from(wide).map_err(|_| {
                    FieldError::new(format!("{wide} is out of range for {}", stringify!($t)))
                })?;
                Ok(())
            }
            fn schema() -> Value {
                json!({"type": "integer", "minimum": <$t>::MIN, "maximum": <$t>::MAX})
            }
        }
    )*};
}

integer_field!(u8, u16, u32, u64, i32);

impl<T: Field, const N: usize> Field for [T; N] {
    fn write_json(&self, out: &mut String) {
        write_slice(out, self);
    }
    fn read_json(&mut self, v: &Value) -> Result<(), FieldError> {
        let items = v
            .as_array()
            .ok_or_else(|| FieldError::new(format!("expected an array, found {}", kind(v))))?;
        if items.len() != N {
            return Err(FieldError::new(format!(
                "expected {N} elements, found {}",
                items.len()
            )));
        }
        read_prefix(self, items)
    }
    fn schema() -> Value {
        json!({"type": "array", "items": T::schema(), "minItems": N, "maxItems": N})
    }
}

/// Writes `items` as a JSON array.
pub fn write_slice<T: Field>(out: &mut String, items: &[T]) {
    out.push('[');
    for (i, x) in items.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        x.write_json(out);
    }
    out.push(']');
}

/// Reads `items` into the first `items.len()` elements of `dst` (which must be long enough).
pub fn read_prefix<T: Field>(dst: &mut [T], items: &[Value]) -> Result<(), FieldError> {
    if items.len() > dst.len() {
        return Err(FieldError::new(format!(
            "{} elements, at most {} fit",
            items.len(),
            dst.len()
        )));
    }
    for (i, (d, v)) in dst.iter_mut().zip(items).enumerate() {
        d.read_json(v).map_err(|e| e.at(i))?;
    }
    Ok(())
}

/// Schema of a variable-length array of `T` with at most `max` items.
pub fn vec_schema<T: Field>(max: usize) -> Value {
    json!({"type": "array", "items": T::schema(), "maxItems": max})
}

/// Implements [`Field`] for a struct as a JSON object with the listed fields, in order.
macro_rules! json_object {
    ($ty:ty { $($field:ident),* $(,)? }) => {
        impl $crate::recording::json::Field for $ty {
            fn write_json(&self, out: &mut String) {
                out.push('{');
                let mut first = true;
                $(
                    $crate::recording::json::write_key(out, stringify!($field), first);
                    $crate::recording::json::Field::write_json(&self.$field, out);
                    first = false;
                )*
                let _ = first;
                out.push('}');
            }
            fn read_json(
                &mut self,
                v: &serde_json::Value,
            ) -> Result<(), $crate::recording::json::FieldError> {
                let obj = $crate::recording::json::as_object(v)?;
                $( $crate::recording::json::read_member(obj, stringify!($field), &mut self.$field)?; )*
                Ok(())
            }
            fn schema() -> serde_json::Value {
                let mut properties = serde_json::Map::new();
                $(
                    properties.insert(
                        stringify!($field).to_string(),
                        $crate::recording::json::field_schema(|s: &$ty| &s.$field),
                    );
                )*
                serde_json::json!({
                    "type": "object",
                    "properties": properties,
                    "required": [$(stringify!($field)),*],
                })
            }
        }
    };
}

pub(crate) use json_object;

#[cfg(test)]
mod tests {
    use super::*;

    fn round_trip<T: Field + Default + PartialEq + core::fmt::Debug>(x: T) -> T {
        let mut s = String::new();
        x.write_json(&mut s);
        let v: Value = serde_json::from_str(&s).expect("valid JSON");
        let mut y = T::default();
        y.read_json(&v).expect("readable");
        y
    }

    #[test]
    fn floats_round_trip_bit_for_bit() {
        for x in [
            0.1,
            -0.0,
            1e-310,
            f64::MAX,
            f64::MIN_POSITIVE,
            std::f64::consts::PI,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(round_trip(x).to_bits(), x.to_bits(), "{x:e}");
        }
        assert!(round_trip(f64::NAN).is_nan());
        for x in [0.1f32, 1e-45, f32::MAX, -3.75] {
            assert_eq!(round_trip(x).to_bits(), x.to_bits(), "{x:e}");
        }
    }

    #[test]
    fn integers_are_exact_and_range_checked() {
        assert_eq!(round_trip(u64::MAX), u64::MAX);
        assert_eq!(round_trip(i32::MIN), i32::MIN);
        let mut b = 0u8;
        let e = b.read_json(&json!(256)).unwrap_err();
        assert!(e.reason.contains("out of range"), "{e}");
        assert!(b.read_json(&json!(1.5)).is_err());
    }

    #[test]
    fn array_errors_name_the_element() {
        let mut a = [0.0f64; 3];
        let e = a.read_json(&json!([1.0, "x", 2.0])).unwrap_err();
        assert_eq!(
            e.inside("force").to_string().split(':').next(),
            Some("field `force[1]`")
        );
        assert!(a.read_json(&json!([1.0])).is_err());
    }

    #[test]
    fn strings_are_escaped() {
        let mut s = String::new();
        write_str(&mut s, "a\"b\\c\n");
        assert_eq!(serde_json::from_str::<String>(&s).unwrap(), "a\"b\\c\n");
    }
}
