//! `--set PATH=VALUE`: one override applied to a scenario's JSON value before it is parsed.

use super::{strict, ScenarioError};
use serde_json::Value;

/// Apply one `path=value` override to a scenario JSON value.
///
/// The value uses JSON syntax (`0.3`, `"walls"`, `[1,2]`); text that is not valid JSON is taken as
/// a string, so `--set lattice.sides=walls` works. Every parent on the path must exist; the last key
/// may be new (strict parsing afterwards rejects keys the scenario does not know).
pub fn apply_override(root: &mut Value, spec: &str) -> Result<(), ScenarioError> {
    let err = |reason: String| ScenarioError::Override {
        spec: spec.to_string(),
        reason,
    };
    let (path, raw) = spec
        .split_once('=')
        .ok_or_else(|| err("expected PATH=VALUE, e.g. rule.k=0.3".into()))?;
    let path = path.trim();
    if path.is_empty() {
        return Err(err("empty path".into()));
    }
    // Text that is not JSON is a string; JSON with a duplicate key is refused, not truncated.
    let value: Value = match strict::parse(raw.trim()) {
        Ok(v) => v,
        Err(e) if e.to_string().starts_with("duplicate key") => {
            return Err(err(format!("the value is invalid: {e}")))
        }
        Err(_) => Value::String(raw.trim().to_string()),
    };
    let keys: Vec<&str> = path.split('.').collect();
    let mut node = root;
    for (depth, key) in keys.iter().enumerate() {
        let last = depth + 1 == keys.len();
        let here = keys[..depth].join(".");
        match node {
            Value::Object(map) => {
                if last {
                    map.insert(key.to_string(), value);
                    return Ok(());
                }
                node = map.get_mut(*key).ok_or_else(|| {
                    err(format!(
                        "`{}` does not exist in the scenario",
                        keys[..=depth].join(".")
                    ))
                })?;
            }
            Value::Array(items) => {
                let idx: usize = key.parse().map_err(|_| {
                    err(format!(
                        "`{here}` is a list: index it with a number, not `{key}`"
                    ))
                })?;
                let len = items.len();
                let slot = items.get_mut(idx).ok_or_else(|| {
                    err(format!(
                        "`{here}` has {len} entries, index {idx} does not exist"
                    ))
                })?;
                if last {
                    *slot = value;
                    return Ok(());
                }
                node = slot;
            }
            _ => {
                return Err(err(format!(
                    "`{here}` is a value, not an object: cannot set `{key}` inside it"
                )))
            }
        }
    }
    // `split('.')` yields at least one key, and the loop returns on the last one.
    Err(err("empty path".to_string()))
}
