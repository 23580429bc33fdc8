//! Reading JSON input field by field, so every refusal names the field (`mpc.vx[1]: ...`).
//!
//! Serde's own errors name a line and column, not a field; the problem files are small, so we
//! walk a `serde_json::Value` instead and keep the path as we go. Unknown fields are ignored
//! (the spec allows extra optional fields).

use serde_json::{Map, Value};
use std::fmt;

/// A refusal of input or parameters, naming the offending field.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FieldError {
    /// Dotted path of the field, e.g. `mpc.vx` or `obstacles[2].circle.radius`.
    pub field: String,
    /// What is wrong with it.
    pub message: String,
}

impl FieldError {
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        FieldError { field: field.into(), message: message.into() }
    }
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "{}: {}", self.field, self.message)
        }
    }
}

impl std::error::Error for FieldError {}

/// Joins a parent path and a key (`""` + `mpc` = `mpc`, `mpc` + `vx` = `mpc.vx`).
pub fn join(parent: &str, key: &str) -> String {
    if parent.is_empty() {
        key.to_string()
    } else {
        format!("{parent}.{key}")
    }
}

/// The value as a JSON object.
pub fn object<'a>(v: &'a Value, path: &str) -> Result<&'a Map<String, Value>, FieldError> {
    v.as_object().ok_or_else(|| FieldError::new(path, format!("expected an object, found {}", kind(v))))
}

/// A required member of an object.
pub fn required<'a>(obj: &'a Map<String, Value>, parent: &str, key: &str) -> Result<&'a Value, FieldError> {
    obj.get(key).ok_or_else(|| FieldError::new(join(parent, key), "missing"))
}

/// A finite number.
pub fn number(v: &Value, path: &str) -> Result<f64, FieldError> {
    match v.as_f64() {
        Some(x) if x.is_finite() => Ok(x),
        Some(_) => Err(FieldError::new(path, "must be finite")),
        None => Err(FieldError::new(path, format!("expected a number, found {}", kind(v)))),
    }
}

/// An array of exactly `n` finite numbers.
pub fn numbers(v: &Value, path: &str, n: usize) -> Result<Vec<f64>, FieldError> {
    let arr = v
        .as_array()
        .ok_or_else(|| FieldError::new(path, format!("expected an array of {n} numbers, found {}", kind(v))))?;
    if arr.len() != n {
        return Err(FieldError::new(path, format!("expected {n} numbers, found {}", arr.len())));
    }
    arr.iter().enumerate().map(|(i, x)| number(x, &format!("{path}[{i}]"))).collect()
}

/// A two-vector.
pub fn vec2(v: &Value, path: &str) -> Result<[f64; 2], FieldError> {
    let x = numbers(v, path, 2)?;
    Ok([x[0], x[1]])
}

/// A non-negative integer.
pub fn count(v: &Value, path: &str) -> Result<usize, FieldError> {
    match v.as_u64() {
        Some(n) => usize::try_from(n).map_err(|_| FieldError::new(path, "too large")),
        None => Err(FieldError::new(path, format!("expected a non-negative integer, found {}", kind(v)))),
    }
}

/// A boolean.
pub fn boolean(v: &Value, path: &str) -> Result<bool, FieldError> {
    v.as_bool().ok_or_else(|| FieldError::new(path, format!("expected true or false, found {}", kind(v))))
}

/// A string.
pub fn string<'a>(v: &'a Value, path: &str) -> Result<&'a str, FieldError> {
    v.as_str().ok_or_else(|| FieldError::new(path, format!("expected a string, found {}", kind(v))))
}

/// Short description of a JSON value for messages.
pub fn kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
        Value::Object(_) => "an object",
    }
}

/// Parses text as JSON, with serde's position in the message.
pub fn parse_text(text: &str) -> Result<Value, FieldError> {
    serde_json::from_str(text).map_err(|e| FieldError::new("", format!("not valid JSON: {e}")))
}
