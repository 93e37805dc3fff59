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

/// Sets `key` (a dotted path or alias) in a scene's JSON value.
pub fn apply_override(value: &mut serde_json::Value, key: &str, raw: &str) -> Result<()> {
    let path = OVERRIDE_ALIASES.iter().find(|(alias, _)| *alias == key).map(|(_, p)| *p).unwrap_or(key);
    let parsed: serde_json::Value =
        serde_json::from_str(raw).unwrap_or_else(|_| serde_json::Value::String(raw.to_string()));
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
