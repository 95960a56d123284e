//! The official Foxglove JSON schemas of the messages the view publishes, stored in
//! the repository (`docs/foxglove-schemas/`, copied unchanged from the Foxglove SDK
//! repository's `schemas/jsonschema/` folder, MIT licence; source and commit in
//! `docs/foxglove-schemas/README.md`). Each channel carries its schema as a
//! `jsonschema` schema record, so Foxglove (and any MCAP tool) knows the type by
//! name and the messages can be validated against the very text that describes them.

/// Schema name of the grid messages.
pub const GRID_NAME: &str = "foxglove.Grid";
/// Schema name of the scene messages.
pub const SCENE_UPDATE_NAME: &str = "foxglove.SceneUpdate";
/// Schema encoding of both (MCAP well-known value).
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// Message encoding of every channel (MCAP well-known value).
pub const MESSAGE_ENCODING: &str = "json";

/// `foxglove.Grid` JSON schema.
pub const GRID_JSON: &str = include_str!("../../docs/foxglove-schemas/Grid.json");
/// `foxglove.SceneUpdate` JSON schema.
pub const SCENE_UPDATE_JSON: &str = include_str!("../../docs/foxglove-schemas/SceneUpdate.json");

/// The foxglove schema record of `name` (one of the two above).
pub fn schema(name: &'static str, json: &'static str) -> foxglove::Schema {
    foxglove::Schema::new(name, SCHEMA_ENCODING, json.as_bytes())
}

#[cfg(test)]
pub(crate) mod check {
    //! A structural check of our JSON against the stored schemas: every required
    //! key is there, every key we write is a property the schema defines, with the
    //! schema's JSON type, and enum values are among the schema's `const`s. (The cross-process test runs a
    //! full JSON Schema validator, Python `jsonschema`, on the recorded messages.)

    use serde_json::Value;

    fn type_ok(want: &str, v: &Value) -> bool {
        match want {
            "object" => v.is_object(),
            "array" => v.is_array(),
            "string" => v.is_string(),
            "boolean" => v.is_boolean(),
            "integer" => v.is_u64() || v.is_i64(),
            "number" => v.is_number(),
            _ => false,
        }
    }

    /// Errors of `v` against `schema`, with JSON paths.
    pub(crate) fn errors(schema: &Value, v: &Value, path: &str, out: &mut Vec<String>) {
        if let Some(t) = schema.get("type").and_then(Value::as_str) {
            if !type_ok(t, v) {
                out.push(format!("{path}: expected {t}, found {v}"));
                return;
            }
        }
        if let Some(options) = schema.get("oneOf").and_then(Value::as_array) {
            if !options.iter().any(|o| o.get("const") == Some(v)) {
                out.push(format!("{path}: {v} is not one of the enum values"));
            }
        }
        if let Some(min) = schema.get("minimum").and_then(Value::as_f64) {
            if v.as_f64().is_some_and(|x| x < min) {
                out.push(format!("{path}: {v} < {min}"));
            }
        }
        if let (Some(required), Some(obj)) = (
            schema.get("required").and_then(Value::as_array),
            v.as_object(),
        ) {
            for k in required.iter().filter_map(Value::as_str) {
                if !obj.contains_key(k) {
                    out.push(format!("{path}: required property `{k}` missing"));
                }
            }
        }
        if let (Some(props), Some(obj)) = (
            schema.get("properties").and_then(Value::as_object),
            v.as_object(),
        ) {
            for (k, sub) in obj {
                match props.get(k) {
                    Some(s) => errors(s, sub, &format!("{path}.{k}"), out),
                    None => out.push(format!("{path}: unknown property `{k}`")),
                }
            }
        }
        if let (Some(items), Some(arr)) = (schema.get("items"), v.as_array()) {
            for (i, sub) in arr.iter().enumerate() {
                errors(items, sub, &format!("{path}[{i}]"), out);
            }
        }
    }

    /// Panics with every error of `message` against the schema text `schema_json`.
    pub(crate) fn assert_valid(schema_json: &str, message: &impl serde::Serialize) {
        let schema: Value = serde_json::from_str(schema_json).unwrap_or(Value::Null);
        assert!(schema.is_object(), "the stored schema does not parse");
        let v = serde_json::to_value(message).unwrap_or(Value::Null);
        let mut out = Vec::new();
        errors(&schema, &v, "$", &mut out);
        assert!(out.is_empty(), "schema errors: {out:#?}");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stored_schemas_are_the_named_types() {
        for (name, json) in [
            (GRID_NAME, GRID_JSON),
            (SCENE_UPDATE_NAME, SCENE_UPDATE_JSON),
        ] {
            let v: serde_json::Value = serde_json::from_str(json).unwrap_or_default();
            assert_eq!(v["title"], name);
        }
    }

    #[test]
    fn the_structural_check_finds_wrong_keys_types_and_enums() {
        let grid: serde_json::Value = serde_json::from_str(GRID_JSON).unwrap_or_default();
        let mut out = Vec::new();
        let bad = serde_json::json!({
            "column_count": -1,
            "colour": 3,
            "fields": [{"name": "k", "offset": 0, "type": 42}],
            "data": 5
        });
        check::errors(&grid, &bad, "$", &mut out);
        // 4 wrong values, and 6 required keys missing (timestamp, frame_id, pose,
        // cell_size, row_stride, cell_stride).
        assert_eq!(out.len(), 4 + 6, "{out:#?}");
    }
}
