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

/// Checks for parameter values, for a node's validator: each says what a good value is.
pub mod check {
    use super::ParamValue;
    use std::ops::RangeInclusive;

    /// An integer in `range`.
    pub fn integer(value: &ParamValue, range: RangeInclusive<i64>) -> Result<i64, String> {
        match value {
            ParamValue::Integer(n) if range.contains(n) => Ok(*n),
            _ => Err(format!(
                "must be an integer from {} to {}",
                range.start(),
                range.end()
            )),
        }
    }

    /// A finite number in `range` (an integer is a number too); not NaN, not infinite.
    pub fn number(value: &ParamValue, range: RangeInclusive<f64>) -> Result<f64, String> {
        let n = match value {
            ParamValue::Double(d) => Some(*d),
            ParamValue::Integer(i) => Some(*i as f64),
            _ => None,
        };
        match n {
            Some(n) if n.is_finite() && range.contains(&n) => Ok(n),
            _ => Err(format!(
                "must be a number from {} to {}",
                range.start(),
                range.end()
            )),
        }
    }

    pub fn boolean(value: &ParamValue) -> Result<bool, String> {
        match value {
            ParamValue::Boolean(b) => Ok(*b),
            _ => Err("must be true or false".into()),
        }
    }

    /// Any text (a path, a name).
    pub fn text(value: &ParamValue) -> Result<&str, String> {
        match value {
            ParamValue::String(s) => Ok(s),
            _ => Err("must be a string".into()),
        }
    }

    /// One of `choices`.
    pub fn one_of<'a>(value: &'a ParamValue, choices: &[&str]) -> Result<&'a str, String> {
        match value {
            ParamValue::String(s) if choices.contains(&s.as_str()) => Ok(s),
            _ => Err(format!("must be one of: {}", choices.join(", "))),
        }
    }
}

/// A folder parameter as a path: a leading `~/` is the home folder (`$HOME`), as in a shell.
pub fn expand_home(path: &str) -> std::path::PathBuf {
    match (path.strip_prefix("~/"), std::env::var_os("HOME")) {
        (Some(rest), Some(home)) => std::path::Path::new(&home).join(rest),
        _ => path.into(),
    }
}

/// What values a declared parameter takes.
#[derive(Debug, Clone)]
pub enum Kind {
    /// Any text (a path, a name; may be empty).
    Text,
    /// A service or topic name: not empty, no whitespace.
    Name,
    Boolean,
    Integer(std::ops::RangeInclusive<i64>),
    Number(std::ops::RangeInclusive<f64>),
    OneOf(&'static [&'static str]),
}

impl Kind {
    /// Whether `value` is one this kind takes; `Err` says what a good value is.
    pub fn check(&self, value: &ParamValue) -> Result<(), String> {
        match self {
            Kind::Text => check::text(value).map(drop),
            Kind::Name => check::text(value).and_then(|t| {
                match t.is_empty() || t.contains(char::is_whitespace) {
                    true => Err("must be a service name".into()),
                    false => Ok(()),
                }
            }),
            Kind::Boolean => check::boolean(value).map(drop),
            Kind::Integer(range) => check::integer(value, range.clone()).map(drop),
            Kind::Number(range) => check::number(value, range.clone()).map(drop),
            Kind::OneOf(choices) => check::one_of(value, choices).map(drop),
        }
    }
}

/// One parameter of a node, declared once: its name, default, the values it takes and what it
/// does. A node's defaults, its validator and its README table all come from its list.
#[derive(Debug, Clone)]
pub struct Declared {
    pub name: &'static str,
    pub default: ParamValue,
    pub kind: Kind,
    /// What it does, for the README (markdown, one line).
    pub doc: &'static str,
}

impl Declared {
    pub fn new(name: &'static str, default: ParamValue, kind: Kind, doc: &'static str) -> Self {
        Declared {
            name,
            default,
            kind,
            doc,
        }
    }
}

/// The defaults of `declared`, as `CellNode::start_validated` takes them.
pub fn defaults(declared: &[Declared]) -> Vec<(&'static str, ParamValue)> {
    declared
        .iter()
        .map(|d| (d.name, d.default.clone()))
        .collect()
}

/// Checks `value` of parameter `name` of node `node` against its declaration.
pub fn validate(
    node: &str,
    declared: &[Declared],
    name: &str,
    value: &ParamValue,
) -> Result<(), String> {
    match declared.iter().find(|d| d.name == name) {
        Some(d) => d.kind.check(value),
        None => Err(format!("is not a parameter of {node}")),
    }
}

/// The README's table of `declared`: parameter, default, what it does.
pub fn markdown_table(declared: &[Declared]) -> String {
    let mut table = String::from("| parameter | default | |\n|---|---|---|\n");
    for d in declared {
        let default = match &d.default {
            ParamValue::String(s) if s.is_empty() => "\"\"".to_string(),
            ParamValue::String(s) => format!("`{s}`"),
            ParamValue::Double(x) => format!("{x}"),
            ParamValue::Integer(n) => format!("{n}"),
            ParamValue::Boolean(b) => format!("{b}"),
            other => format!("{other:?}"),
        };
        table.push_str(&format!("| `{}` | {default} | {} |\n", d.name, d.doc));
    }
    table
}

/// A test that the README beside the calling crate's `Cargo.toml` holds the table of the
/// parameters `$declared` (an expression giving `Vec<Declared>`).
#[macro_export]
macro_rules! readme_holds_params {
    ($declared:expr) => {
        #[test]
        fn the_readme_table_is_the_declaration() {
            let readme = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"));
            let held = $crate::params::readme_holds_table(readme, &$declared);
            assert_eq!(held, Ok(()));
        }
    };
}

/// `Ok` when `readme` holds the table of `declared` as [`markdown_table`] writes it; else the
/// table it should hold.
pub fn readme_holds_table(readme: &str, declared: &[Declared]) -> Result<(), String> {
    let table = markdown_table(declared);
    match readme.contains(&table) {
        true => Ok(()),
        false => Err(format!("the README's parameter table is not:\n{table}")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_declared_parameter_gives_its_default_its_check_and_its_row() {
        let declared = [
            Declared::new(
                "pacing",
                ParamValue::String("fast".into()),
                Kind::OneOf(&["fast", "realtime"]),
                "how time goes",
            ),
            Declared::new(
                "rate_hz",
                ParamValue::Double(240.0),
                Kind::Number(30.0..=2000.0),
                "physics rate",
            ),
        ];
        assert_eq!(
            defaults(&declared)[1],
            ("rate_hz", ParamValue::Double(240.0))
        );
        assert!(validate("n", &declared, "rate_hz", &ParamValue::Double(10.0)).is_err());
        assert!(validate(
            "n",
            &declared,
            "pacing",
            &ParamValue::String("realtime".into())
        )
        .is_ok());
        assert_eq!(
            validate("n", &declared, "colour", &ParamValue::Boolean(true)),
            Err("is not a parameter of n".into())
        );
        assert_eq!(
            markdown_table(&declared),
            "| parameter | default | |\n|---|---|---|\n| `pacing` | `fast` | how time goes |\n| `rate_hz` | 240 | physics rate |\n"
        );
    }

    #[test]
    fn checks_say_what_a_good_value_is() {
        use check::*;
        assert_eq!(integer(&ParamValue::Integer(5), 1..=10), Ok(5));
        assert!(integer(&ParamValue::Integer(0), 1..=10)
            .unwrap_err()
            .contains("from 1 to 10"));
        assert!(integer(&ParamValue::Double(5.0), 1..=10).is_err());
        assert_eq!(number(&ParamValue::Integer(2), 0.0..=3.0), Ok(2.0));
        for bad in [f64::NAN, f64::INFINITY, -1.0] {
            assert!(
                number(&ParamValue::Double(bad), 0.0..=3.0).is_err(),
                "{bad}"
            );
        }
        assert!(boolean(&ParamValue::String("yes".into())).is_err());
        assert_eq!(
            one_of(&ParamValue::String("b".into()), &["a", "b"]),
            Ok("b")
        );
        assert!(one_of(&ParamValue::String("c".into()), &["a", "b"])
            .unwrap_err()
            .contains("a, b"));
        assert!(text(&ParamValue::Integer(1)).is_err());
    }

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
