//! The subset of the ROS 2 command line the nodes understand:
//! `--ros-args -r __ns:=/cell1 -r __node:=NAME -p key:=value --params-file FILE --enclave PATH`.
//!
//! Everything before `--ros-args` (or after a closing `--`) is left to the node itself.

use crate::params::{parse_value, ParamValue};

#[derive(Debug, Clone, PartialEq)]
pub struct RosArgs {
    pub namespace: Option<String>,
    pub node_name: Option<String>,
    /// `-p key:=value`, in the order given (later wins).
    pub params: Vec<(String, ParamValue)>,
    pub params_files: Vec<String>,
    /// `--enclave /packing_cell/intake` (or `-e`): the node's SROS2 enclave.
    pub enclave: Option<String>,
    /// Arguments that are not ROS arguments.
    pub rest: Vec<String>,
}

pub fn parse_ros_args(args: impl IntoIterator<Item = String>) -> Result<RosArgs, String> {
    let mut parsed = RosArgs {
        namespace: None,
        node_name: None,
        params: Vec::new(),
        params_files: Vec::new(),
        enclave: None,
        rest: Vec::new(),
    };
    let mut in_ros_args = false;
    let mut args = args.into_iter();
    while let Some(arg) = args.next() {
        if !in_ros_args {
            if arg == "--ros-args" {
                in_ros_args = true;
            } else {
                parsed.rest.push(arg);
            }
            continue;
        }
        let mut value_of = |flag: &str| args.next().ok_or_else(|| format!("{flag} needs a value"));
        match arg.as_str() {
            "--" => in_ros_args = false,
            "--ros-args" => {}
            "-r" | "--remap" => {
                let rule = value_of(&arg)?;
                let (from, to) = rule
                    .split_once(":=")
                    .ok_or_else(|| format!("remap `{rule}` must look like from:=to"))?;
                match from {
                    "__ns" => parsed.namespace = Some(normalize_namespace(to)?),
                    "__node" | "__name" => parsed.node_name = Some(to.to_string()),
                    _ => {
                        return Err(format!(
                            "remapping `{from}` is not supported (only __ns and __node)"
                        ))
                    }
                }
            }
            "-p" | "--param" => {
                let assignment = value_of(&arg)?;
                let (key, value) = assignment
                    .split_once(":=")
                    .ok_or_else(|| format!("parameter `{assignment}` must look like key:=value"))?;
                parsed.params.push((key.to_string(), parse_value(value)));
            }
            "--params-file" => parsed.params_files.push(value_of(&arg)?),
            "-e" | "--enclave" => parsed.enclave = Some(value_of(&arg)?),
            "--log-level" => {
                value_of(&arg)?;
            }
            other => return Err(format!("unknown ROS argument `{other}`")),
        }
    }
    Ok(parsed)
}

/// `/cell1`, `cell1` and `/cell1/` all mean `/cell1`; `/` is the root.
pub fn normalize_namespace(ns: &str) -> Result<String, String> {
    let trimmed = ns.trim_matches('/');
    if trimmed.is_empty() {
        return Ok("/".into());
    }
    let valid = trimmed.split('/').all(|part| {
        part.chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && part.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    });
    if valid {
        Ok(format!("/{trimmed}"))
    } else {
        Err(format!("namespace `{ns}` is not a valid ROS namespace"))
    }
}

/// The DDS-facing full name of a topic or service: relative names go under the namespace.
pub fn resolve_name(namespace: &str, name: &str) -> String {
    if name.starts_with('/') {
        name.to_string()
    } else if namespace == "/" {
        format!("/{name}")
    } else {
        format!("{namespace}/{name}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(line: &str) -> Vec<String> {
        line.split_whitespace().map(String::from).collect()
    }

    #[test]
    fn parses_the_usual_ros_arguments() {
        let parsed = parse_ros_args(args(
            "--verbose --ros-args -r __ns:=/cell1 -r __node:=intake2 -p method:=beam3 -p width:=5 \
             --params-file config/intake.yaml --enclave /packing_cell/intake",
        ))
        .unwrap();
        assert_eq!(parsed.enclave.as_deref(), Some("/packing_cell/intake"));
        assert_eq!(parsed.namespace.as_deref(), Some("/cell1"));
        assert_eq!(parsed.node_name.as_deref(), Some("intake2"));
        assert_eq!(
            parsed.params,
            vec![
                ("method".into(), ParamValue::String("beam3".into())),
                ("width".into(), ParamValue::Integer(5)),
            ]
        );
        assert_eq!(parsed.params_files, vec!["config/intake.yaml".to_string()]);
        assert_eq!(parsed.rest, vec!["--verbose".to_string()]);
    }

    #[test]
    fn rejects_what_it_cannot_honour() {
        assert!(parse_ros_args(args("--ros-args -r chatter:=talk")).is_err());
        assert!(parse_ros_args(args("--ros-args -p nonsense")).is_err());
        assert!(parse_ros_args(args("--ros-args -r")).is_err());
        assert!(parse_ros_args(args("--ros-args -r __ns:=/1bad")).is_err());
    }

    #[test]
    fn names_resolve_under_the_namespace() {
        assert_eq!(resolve_name("/", "orders"), "/orders");
        assert_eq!(
            resolve_name("/cell1", "orders/accepted"),
            "/cell1/orders/accepted"
        );
        assert_eq!(resolve_name("/cell1", "/tf"), "/tf");
        assert_eq!(normalize_namespace("cell1/").unwrap(), "/cell1");
    }
}
