//! Strict JSON for scenes: a duplicate key is an error (`serde_json::Value` would keep the
//! last one silently, so a scene with two `dt`s would run with whichever came second), and
//! serde's messages are put in words a scene's author knows (no Rust type names).

use crate::error::{CoreError, Result};
use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde_json::{Map, Value};
use std::fmt;

/// Parses JSON text into a value, refusing a key that appears twice in one object; `name`
/// (a file, or `--set KEY`) and the line appear in errors.
pub fn parse_strict(text: &str, name: &str) -> Result<Value> {
    parse_strict_at(text, name, "")
}

/// [`parse_strict`] for a value that sits at `path` in a scene (a `--set` value), so that
/// errors name where a duplicate key is.
pub fn parse_strict_at(text: &str, name: &str, path: &str) -> Result<Value> {
    let mut de = serde_json::Deserializer::from_str(text);
    let value = Strict { path: path.to_string() }
        .deserialize(&mut de)
        .and_then(|v| de.end().map(|()| v))
        .map_err(|e| CoreError::parse(name, Some(e.line()), humanize(&e.to_string())))?;
    Ok(value)
}

/// A value at `path` (dotted, `[k]` for list items), for messages.
struct Strict {
    path: String,
}

impl<'de> DeserializeSeed<'de> for Strict {
    type Value = Value;

    fn deserialize<D: de::Deserializer<'de>>(self, deserializer: D) -> std::result::Result<Value, D::Error> {
        deserializer.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Strict {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }

    fn visit_bool<E>(self, v: bool) -> std::result::Result<Value, E> {
        Ok(Value::Bool(v))
    }

    fn visit_i64<E>(self, v: i64) -> std::result::Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_u64<E>(self, v: u64) -> std::result::Result<Value, E> {
        Ok(Value::from(v))
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> std::result::Result<Value, E> {
        serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| E::custom(format!("a finite number at {}, got {v}", self.describe())))
    }

    fn visit_str<E>(self, v: &str) -> std::result::Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }

    fn visit_string<E>(self, v: String) -> std::result::Result<Value, E> {
        Ok(Value::String(v))
    }

    fn visit_unit<E>(self) -> std::result::Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_none<E>(self) -> std::result::Result<Value, E> {
        Ok(Value::Null)
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> std::result::Result<Value, A::Error> {
        let mut list = Vec::new();
        loop {
            let item = Strict { path: format!("{}[{}]", self.path, list.len()) };
            match seq.next_element_seed(item)? {
                Some(v) => list.push(v),
                None => return Ok(Value::Array(list)),
            }
        }
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> std::result::Result<Value, A::Error> {
        let mut out = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if out.contains_key(&key) {
                return Err(de::Error::custom(format!(
                    "duplicate key {key:?} in {} (each key may appear once; which one was meant?)",
                    self.describe()
                )));
            }
            let child = if self.path.is_empty() { key.clone() } else { format!("{}.{key}", self.path) };
            let value = map.next_value_seed(Strict { path: child })?;
            out.insert(key, value);
        }
        Ok(Value::Object(out))
    }
}

impl Strict {
    fn describe(&self) -> String {
        if self.path.is_empty() { "the top-level object".into() } else { format!("`{}`", self.path) }
    }
}

/// serde's wording with Rust's type names replaced by what a scene's author would write.
pub fn humanize(message: &str) -> String {
    const WORDS: &[(&str, &str)] = &[
        ("expected usize", "expected a whole number >= 0"),
        ("expected u64", "expected a whole number >= 0"),
        ("expected u32", "expected a whole number >= 0"),
        ("expected u16", "expected a whole number >= 0"),
        ("expected u8", "expected a whole number >= 0"),
        ("expected i64", "expected a whole number"),
        ("expected i32", "expected a whole number"),
        ("expected f64", "expected a number"),
        ("expected f32", "expected a number"),
        ("expected a sequence", "expected a list [...]"),
        ("expected a map", "expected an object {...}"),
        ("invalid type: sequence", "invalid type: a list"),
        ("invalid type: map", "invalid type: an object"),
        ("invalid type: unit value", "invalid type: null"),
        ("floating point `", "number `"),
    ];
    let mut text = message.to_string();
    for (from, to) in WORDS {
        text = text.replace(from, to);
    }
    // `expected struct LatticeSpec`, `expected enum Boundary`: an object, or one of the names.
    for (marker, replacement) in [("expected struct ", "expected an object"), ("expected enum ", "expected a name")] {
        while let Some(at) = text.find(marker) {
            let rest = &text[at + marker.len()..];
            let end = rest.find(|c: char| !(c.is_alphanumeric() || c == '_')).unwrap_or(rest.len());
            text = format!("{}{replacement}{}", &text[..at], &rest[end..]);
        }
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicate_keys_are_refused_with_their_path_and_line() {
        let err = parse_strict("{\n \"dt\": 1,\n \"model\": {\"h\": 3,\n \"h\": 4}}", "s.json").expect_err("duplicate");
        let text = err.to_string();
        assert!(text.contains("duplicate key \"h\" in `model`") && text.contains("s.json:4"), "{text}");
        let err = parse_strict(r#"{"dt": 1, "dt": 2}"#, "s").expect_err("duplicate");
        assert!(err.to_string().contains("in the top-level object"), "{err}");
        let err = parse_strict(r#"{"stages": [{"steps": 1}, {"steps": 1, "steps": 2}]}"#, "s").expect_err("dup");
        assert!(err.to_string().contains("`stages[1]`"), "{err}");
    }

    #[test]
    fn good_json_parses_as_serde_json_does() -> Result<()> {
        let text = r#"{"a": [1, -2, 3.5, "x", null, true, {"b": {}}], "c": 1e300}"#;
        let strict = parse_strict(text, "s")?;
        let plain: Value = serde_json::from_str(text).map_err(|e| CoreError::parse("s", None, e.to_string()))?;
        assert_eq!(strict, plain);
        assert!(parse_strict("{} x", "s").is_err(), "trailing text");
        assert!(parse_strict(&"[".repeat(10_000), "s").is_err(), "deep nesting is an error, not a stack overflow");
        Ok(())
    }

    #[test]
    fn type_names_become_words() {
        assert_eq!(
            humanize("invalid type: string \"abc\", expected usize"),
            "invalid type: string \"abc\", expected a whole number >= 0"
        );
        assert_eq!(
            humanize("invalid type: map, expected struct LatticeSpec"),
            "invalid type: an object, expected an object"
        );
        assert_eq!(
            humanize("invalid type: floating point `1.5`, expected u64"),
            "invalid type: number `1.5`, expected a whole number >= 0"
        );
    }
}
