//! Reading JSON input field by field, so every refusal names the field (`mpc.vx[1]: ...`).
//!
//! Serde's own errors name a line and column, not a field; the problem files are small, so we
//! walk a `serde_json::Value` instead and keep the path as we go. Unknown fields are not refused
//! (the spec allows extra optional fields), but [`unknown_fields`] names them: a misspelt
//! optional field silently takes its default (`"obstacle": [...]` plans without obstacles), so
//! the command line warns about each one.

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
    /// A refusal of `field` (dotted path; `""` for the input as a whole) with `message`.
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

/// One field of an input format, for [`unknown_fields`]: its key and, for an object (or an
/// array of objects), the fields inside. Leaves have none.
#[derive(Clone, Copy, Debug)]
pub struct Field {
    /// The field's JSON key.
    pub key: &'static str,
    /// The fields inside its object (or inside each object of its array); empty for a leaf.
    pub inner: &'static [Field],
}

impl Field {
    /// A field whose value is not looked into (a number, string, or array of numbers).
    pub const fn leaf(key: &'static str) -> Field {
        Field { key, inner: &[] }
    }
}

/// A field present in the input that no reader takes, and the known field it most resembles.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownField {
    /// Dotted path as in [`FieldError::field`], e.g. `mpc.horizn` or `obstacles[1].circle.colour`.
    pub path: String,
    /// The closest known key at that place, when one is close (a likely misspelling).
    pub suggestion: Option<&'static str>,
}

impl fmt::Display for UnknownField {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "unknown field `{}` ignored", self.path)?;
        if let Some(s) = self.suggestion {
            write!(f, " (did you mean `{s}`?)")?;
        }
        Ok(())
    }
}

/// The fields of `v` that are not in `fields`, in key order. Objects are looked into only
/// at known fields with inner fields; an array applies the same fields to each entry.
pub fn unknown_fields(v: &Value, fields: &'static [Field]) -> Vec<UnknownField> {
    let mut out = Vec::new();
    collect_unknown(v, fields, "", &mut out);
    out
}

fn collect_unknown(v: &Value, fields: &'static [Field], path: &str, out: &mut Vec<UnknownField>) {
    match v {
        Value::Array(items) => {
            for (i, item) in items.iter().enumerate() {
                collect_unknown(item, fields, &format!("{path}[{i}]"), out);
            }
        }
        Value::Object(obj) => {
            for (key, value) in obj {
                match fields.iter().find(|f| f.key == key) {
                    Some(f) if !f.inner.is_empty() => collect_unknown(value, f.inner, &join(path, key), out),
                    Some(_) => {}
                    None => out.push(UnknownField { path: join(path, key), suggestion: closest(key, fields) }),
                }
            }
        }
        _ => {}
    }
}

/// The known key nearest to `key` in edit distance, if within a third of its length (at
/// least 1): `horizn` -> `horizon`, `obstacle` -> `obstacles`; `comment` -> none.
fn closest(key: &str, fields: &[Field]) -> Option<&'static str> {
    let limit = (key.chars().count() / 3).max(1);
    fields
        .iter()
        .map(|f| (strsim::levenshtein(key, f.key), f.key))
        .filter(|&(d, _)| d <= limit)
        .min_by_key(|&(d, _)| d)
        .map(|(_, k)| k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    const INNER: &[Field] = &[Field::leaf("radius"), Field::leaf("center")];
    const FIELDS: &[Field] = &[Field::leaf("horizon"), Field { key: "obstacles", inner: INNER }, Field::leaf("goal")];

    /// Numbers read exactly: a state or an obstacle written with every digit (a logged cycle,
    /// another tool's problem) is the same `f64` here, bit for bit. serde_json's default float
    /// parser is only nearly exact (one unit in the last place off for some 17-digit numbers: a
    /// replayed closed-loop run then took other iterations in 71 of 9130 cycles); the
    /// `float_roundtrip` feature makes it exact.
    #[test]
    fn numbers_written_with_every_digit_read_back_bit_for_bit() {
        let mut bits: u64 = 0x2545_f491_4f6c_dd1d;
        for i in 0..20_000 {
            // xorshift over the bits, kept to finite numbers
            bits ^= bits << 13;
            bits ^= bits >> 7;
            bits ^= bits << 17;
            let x = f64::from_bits(bits);
            if !x.is_finite() {
                continue;
            }
            for text in [format!("{x}"), format!("{x:e}"), format!("[{x}]")] {
                let v = parse_text(&text).unwrap();
                let read = if let Value::Array(a) = &v { number(&a[0], "x") } else { number(&v, "x") }.unwrap();
                assert_eq!(read.to_bits(), x.to_bits(), "case {i}: {text} read as {read:e}");
            }
        }
    }

    #[test]
    fn unknown_fields_are_named_with_the_nearest_known_key() {
        let v = json!({"horizn": 3, "goal": [1, {"x": 2}], "comment": "hi",
                       "obstacles": [{"radius": 1}, {"raduis": 1, "center": {"x": 0}}]});
        let got: Vec<String> = unknown_fields(&v, FIELDS).iter().map(|u| u.to_string()).collect();
        assert_eq!(
            got,
            [
                "unknown field `comment` ignored",
                "unknown field `horizn` ignored (did you mean `horizon`?)",
                "unknown field `obstacles[1].raduis` ignored (did you mean `radius`?)",
            ]
        );
        assert!(unknown_fields(&json!({"horizon": 1, "obstacles": [{"radius": 2}]}), FIELDS).is_empty());
        // not an object at the top: nothing to name (the reader refuses it)
        assert!(unknown_fields(&json!(3), FIELDS).is_empty());
    }
}
