//! Strict JSON for scenarios: text parsed into a [`Value`] refusing a key given twice in one
//! object, at any depth (`serde_json::Value` silently keeps the last one), with the dotted path
//! of the duplicate in the message; and a scenario must be a JSON object.

use serde::de::{self, DeserializeSeed, MapAccess, SeqAccess, Visitor};
use serde_json::{Map, Value};
use std::fmt;

/// Parse `text` as JSON, refusing duplicate keys. The error is serde_json's (with line and
/// column); a duplicate reads ``duplicate key `lattice.width` ``.
pub fn parse(text: &str) -> Result<Value, serde_json::Error> {
    let mut de = serde_json::Deserializer::from_str(text);
    let v = Node { path: "" }.deserialize(&mut de)?;
    de.end()?;
    Ok(v)
}

/// Refuse a document that is not a JSON object (an array, a number, a string…): what a scenario
/// file, a recorded scenario and every `--set` target root must be.
pub fn require_object(v: &Value) -> Result<(), String> {
    let kind = match v {
        Value::Object(_) => return Ok(()),
        Value::Null => "null",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Array(_) => "an array",
    };
    Err(format!(
        "a scenario is a JSON object ({{\"lattice\": …, \"rule\": …}}), this is {kind}"
    ))
}

/// One value at `path` (dotted keys and list indices; empty at the root).
struct Node<'p> {
    path: &'p str,
}

fn child(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

impl<'de> DeserializeSeed<'de> for Node<'_> {
    type Value = Value;
    fn deserialize<D: de::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        d.deserialize_any(self)
    }
}

impl<'de> Visitor<'de> for Node<'_> {
    type Value = Value;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("any JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<Value, E> {
        Ok(Value::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Value, E> {
        Ok(Value::from(v))
    }
    fn visit_str<E>(self, v: &str) -> Result<Value, E> {
        Ok(Value::String(v.to_string()))
    }
    fn visit_string<E>(self, v: String) -> Result<Value, E> {
        Ok(Value::String(v))
    }
    fn visit_unit<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_none<E>(self) -> Result<Value, E> {
        Ok(Value::Null)
    }
    fn visit_some<D: de::Deserializer<'de>>(self, d: D) -> Result<Value, D::Error> {
        self.deserialize(d)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Value, A::Error> {
        let mut items = Vec::new();
        loop {
            let path = child(self.path, &items.len().to_string());
            match seq.next_element_seed(Node { path: &path })? {
                Some(v) => items.push(v),
                None => return Ok(Value::Array(items)),
            }
        }
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Value, A::Error> {
        let mut out = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            let path = child(self.path, &key);
            if out.contains_key(&key) {
                return Err(de::Error::custom(format!(
                    "duplicate key `{path}`: each key may appear once in an object"
                )));
            }
            let v = map.next_value_seed(Node { path: &path })?;
            out.insert(key, v);
        }
        Ok(Value::Object(out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn duplicates_are_named_by_path_at_any_depth() {
        let e = parse(r#"{"a": 1, "a": 2}"#).unwrap_err().to_string();
        assert!(e.contains("duplicate key `a`"), "{e}");
        let e = parse(r#"{"x": [{"k": 1}, {"k": 1, "b": {"c": 0, "c": 0}}]}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("duplicate key `x.1.b.c`"), "{e}");
    }

    #[test]
    fn parses_like_serde_json_otherwise() {
        let t = r#"{"a": [1, -2, 3.5, "s", null, true, {"b": {}}], "c": 18446744073709551615}"#;
        assert_eq!(parse(t).unwrap(), serde_json::from_str::<Value>(t).unwrap());
        assert!(parse("{} x").is_err());
        assert!(require_object(&parse("[1]").unwrap()).is_err());
        assert!(require_object(&parse("3").unwrap()).is_err());
        assert!(require_object(&parse("{}").unwrap()).is_ok());
    }
}
