//! `--set KEY=VALUE` overrides and JSON merge patches, applied to a scene's JSON before it
//! is parsed, so that what they produce is validated like any scene file.

use crate::error::{CoreError, Result};

/// RFC 7386: `patch`'s keys replace `target`'s, recursively into objects; `null` removes.
pub fn merge_patch(target: &mut serde_json::Value, patch: &serde_json::Value) {
    let Some(patch_obj) = patch.as_object() else {
        *target = patch.clone();
        return;
    };
    if !target.is_object() {
        *target = serde_json::Value::Object(serde_json::Map::new());
    }
    if let Some(obj) = target.as_object_mut() {
        for (key, value) in patch_obj {
            if value.is_null() {
                obj.remove(key);
            } else {
                merge_patch(obj.entry(key.clone()).or_insert(serde_json::Value::Null), value);
            }
        }
    }
}

/// Short names accepted by `--set` for the fields people change most.
pub const OVERRIDE_ALIASES: &[(&str, &str)] = &[
    ("n", "lattice.count"),
    ("h", "model.h"),
    ("skin", "neighbour.skin"),
    ("list", "neighbour.list"),
    ("every", "output.every"),
];

/// The JSON value of `--set KEY=RAW`: JSON where it parses (a duplicate key in an object is
/// an error), a number a double cannot hold an error, a whole number written as a float
/// (`1e6`) a whole number, and anything else a plain string.
fn override_value(key: &str, raw: &str) -> Result<serde_json::Value> {
    let field = || format!("--set {key}");
    if looks_numeric(raw) {
        return match raw.parse::<f64>() {
            Ok(x) if x.is_finite() => {
                // Counts and steps are whole numbers; `n=1e6` means one.
                if x == x.trunc() && x.abs() < 9.007_199_254_740_992e15 {
                    if x < 0.0 {
                        return Ok(serde_json::Value::from(x as i64));
                    }
                    return Ok(serde_json::Value::from(x as u64));
                }
                match serde_json::from_str::<serde_json::Value>(raw) {
                    Ok(v) if v.is_number() => Ok(v),
                    _ => Ok(serde_json::Number::from_f64(x).map(serde_json::Value::Number).unwrap_or_default()),
                }
            }
            _ => Err(CoreError::invalid(
                field(),
                format!("a number that a double can hold (magnitude below about 1.8e308), got {raw}"),
            )),
        };
    }
    if raw.starts_with(['{', '[', '"']) {
        return super::strict::parse_strict_at(raw, &field(), override_path(key));
    }
    Ok(match raw {
        "true" => serde_json::Value::Bool(true),
        "false" => serde_json::Value::Bool(false),
        "null" => serde_json::Value::Null,
        _ => serde_json::Value::String(raw.to_string()),
    })
}

/// Whether `raw` is written as a number (`-1`, `2.5`, `1e400`, `.5`), finite or not.
fn looks_numeric(raw: &str) -> bool {
    let body = raw.strip_prefix(['-', '+']).unwrap_or(raw);
    let mut chars = body.chars();
    let starts = matches!(chars.next(), Some(c) if c.is_ascii_digit() || c == '.');
    starts
        && body.chars().all(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-'))
        && body.chars().any(|c| c.is_ascii_digit())
}

/// The dotted path a `--set` key stands for (its alias resolved).
pub fn override_path(key: &str) -> &str {
    OVERRIDE_ALIASES.iter().find(|(alias, _)| *alias == key).map(|(_, p)| *p).unwrap_or(key)
}

/// Sets `key` (a dotted path or alias) in a scene's JSON value.
pub fn apply_override(value: &mut serde_json::Value, key: &str, raw: &str) -> Result<()> {
    if key.is_empty() || key.split('.').any(str::is_empty) {
        return Err(CoreError::invalid(
            "--set",
            format!("KEY=VALUE with KEY a dotted path such as model.h, got {key:?}"),
        ));
    }
    let path = override_path(key);
    let parsed = override_value(key, raw)?;
    if path == "lattice.count" {
        // A count replaces explicit cells, so `--set n=...` works on any lattice scene.
        if let Some(lat) = value.get_mut("lattice").and_then(|l| l.as_object_mut()) {
            lat.remove("cells");
        } else {
            return Err(CoreError::invalid("--set n", "a scene that starts from a lattice"));
        }
    }
    let mut cursor = value;
    let parts: Vec<&str> = path.split('.').collect();
    for (k, part) in parts.iter().enumerate() {
        let last = k + 1 == parts.len();
        // A list (`stages.1.steps`) is indexed by number, within its length.
        if cursor.is_array() {
            let Some(list) = cursor.as_array_mut() else { break };
            let len = list.len();
            let index = part.parse::<usize>().ok().filter(|&i| i < len).ok_or_else(|| {
                CoreError::invalid(format!("--set {key}"), format!("an index below {len} at {part:?}"))
            })?;
            if last {
                list[index] = parsed;
                return Ok(());
            }
            cursor = &mut list[index];
            continue;
        }
        let obj = cursor
            .as_object_mut()
            .ok_or_else(|| CoreError::invalid(format!("--set {key}"), format!("{part:?} to be inside an object")))?;
        if last {
            obj.insert((*part).to_string(), parsed);
            return Ok(());
        }
        cursor = obj.entry((*part).to_string()).or_insert_with(|| serde_json::json!({}));
    }
    Ok(())
}
