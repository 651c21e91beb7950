//! Node parameters: defaults declared by the node, overridden by `--params-file` YAML
//! (`node_name: {ros__parameters: {...}}` or `/**:` for every node) and then by `-p key:=value`.

use std::collections::BTreeMap;

pub use ros2_client::ParameterValue as ParamValue;

/// Reads a `-p` value the way ROS does: bool, integer, float, else string.
pub fn parse_value(text: &str) -> ParamValue {
    match serde_yaml::from_str::<serde_yaml::Value>(text) {
        Ok(value) => from_yaml(&value).unwrap_or_else(|| ParamValue::String(text.into())),
        Err(_) => ParamValue::String(text.into()),
    }
}

fn from_yaml(value: &serde_yaml::Value) -> Option<ParamValue> {
    use serde_yaml::Value;
    Some(match value {
        Value::Bool(b) => ParamValue::Boolean(*b),
        Value::Number(n) if n.is_i64() => ParamValue::Integer(n.as_i64()?),
        Value::Number(n) => ParamValue::Double(n.as_f64()?),
        Value::String(s) => ParamValue::String(s.clone()),
        Value::Sequence(items) if items.iter().all(Value::is_string) => ParamValue::StringArray(
            items
                .iter()
                .filter_map(|v| v.as_str().map(String::from))
                .collect(),
        ),
        Value::Sequence(items) if items.iter().all(|v| v.as_i64().is_some()) => {
            ParamValue::IntegerArray(items.iter().filter_map(Value::as_i64).collect())
        }
        Value::Sequence(items) if items.iter().all(Value::is_number) => {
            ParamValue::DoubleArray(items.iter().filter_map(Value::as_f64).collect())
        }
        Value::Sequence(items) if items.iter().all(Value::is_bool) => {
            ParamValue::BooleanArray(items.iter().filter_map(Value::as_bool).collect())
        }
        _ => return None,
    })
}

/// The parameters in a ROS 2 params file that apply to `node_name` (full or base name).
pub fn params_from_file(
    text: &str,
    origin: &str,
    node_name: &str,
    full_name: &str,
) -> Result<Vec<(String, ParamValue)>, String> {
    let doc: BTreeMap<String, serde_yaml::Value> =
        serde_yaml::from_str(text).map_err(|e| format!("{origin}: not a ROS params file: {e}"))?;
    let mut params = Vec::new();
    for (key, section) in &doc {
        let applies = key == "/**"
            || key == node_name
            || key == full_name
            || key.trim_start_matches('/') == full_name.trim_start_matches('/');
        if !applies {
            continue;
        }
        let Some(values) = section.get("ros__parameters").and_then(|v| v.as_mapping()) else {
            return Err(format!(
                "{origin}: section `{key}` has no ros__parameters mapping"
            ));
        };
        for (name, value) in values {
            let name = name
                .as_str()
                .ok_or_else(|| format!("{origin}: a parameter name is not text"))?;
            let value = from_yaml(value).ok_or_else(|| {
                format!("{origin}: parameter `{name}` has a value ROS cannot hold")
            })?;
            params.push((name.to_string(), value));
        }
    }
    Ok(params)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_typed_like_ros() {
        assert_eq!(parse_value("true"), ParamValue::Boolean(true));
        assert_eq!(parse_value("42"), ParamValue::Integer(42));
        assert_eq!(parse_value("0.5"), ParamValue::Double(0.5));
        assert_eq!(parse_value("beam3"), ParamValue::String("beam3".into()));
        assert_eq!(
            parse_value("[a, b]"),
            ParamValue::StringArray(vec!["a".into(), "b".into()])
        );
    }

    #[test]
    fn params_file_sections_apply_by_node_name() {
        let text = "/**:\n  ros__parameters:\n    pacing: fast\nintake:\n  ros__parameters:\n    max_items: 200\nplanner:\n  ros__parameters:\n    method: beam3\n";
        let params = params_from_file(text, "test.yaml", "intake", "/intake").unwrap();
        assert_eq!(
            params,
            vec![
                ("pacing".into(), ParamValue::String("fast".into())),
                ("max_items".into(), ParamValue::Integer(200)),
            ]
        );
        assert!(params_from_file("intake: 3", "bad.yaml", "intake", "/intake").is_err());
    }
}
