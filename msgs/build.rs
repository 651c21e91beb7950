// A build script fails the build by panicking: unwrap is its error report.
#![allow(clippy::unwrap_used)]
//! Generates the Rust types of the interfaces from their `.msg` / `.srv` / `.action` files, so
//! those files are the one source of truth. `msg/`, `srv/` and `action/` are this package's own;
//! `ros/<package>/msg/` holds the standard ROS 2 messages we use (same fields, same order, so they
//! are wire-compatible).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[path = "build/type_hash.rs"]
mod type_hash;

const OWN_PACKAGE: &str = "packing_msgs";

struct Field {
    ty: String,
    name: String,
}

struct Constant {
    ty: String,
    name: String,
    value: String,
}

struct Definition {
    package: String,
    name: String,
    text: String,
    fields: Vec<Field>,
    constants: Vec<Constant>,
}

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    for dir in ["msg", "srv", "action", "ros"] {
        println!("cargo:rerun-if-changed={dir}");
    }
    let messages = read_messages(&root);
    let services = read_parts(&root.join("srv"), "srv", &["Request", "Response"]);
    let actions = read_parts(
        &root.join("action"),
        "action",
        &["Goal", "Result", "Feedback"],
    );

    let mut hashes = type_hash::Descriptions::default();
    for def in messages.values() {
        hashes.add(format!("{}/msg/{}", def.package, def.name), def);
    }
    for (name, parts) in &services {
        hashes.add(format!("{OWN_PACKAGE}/srv/{name}_Request"), &parts[0]);
        hashes.add(format!("{OWN_PACKAGE}/srv/{name}_Response"), &parts[1]);
    }
    for (name, parts) in &actions {
        hashes.add_action(OWN_PACKAGE, name, parts);
    }

    let mut out = String::new();
    emit_messages(&mut out, &messages, &hashes);
    emit_services(&mut out, &services, &hashes);
    emit_actions(&mut out, &actions, &hashes);
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    std::fs::write(out_dir.join("generated.rs"), out).unwrap();
}

/// The standard messages (`ros/<package>/msg/`) and this package's own (`msg/`), by full name.
fn read_messages(root: &Path) -> BTreeMap<String, Definition> {
    let mut messages = BTreeMap::new();
    for package_dir in sorted_dirs(&root.join("ros")) {
        let package = package_dir
            .file_name()
            .unwrap()
            .to_str()
            .unwrap()
            .to_string();
        for file in sorted_files(&package_dir.join("msg"), "msg") {
            let def = parse_file(&package, &file, &read(&file));
            messages.insert(full_name(&def.package, &def.name), def);
        }
    }
    for file in sorted_files(&root.join("msg"), "msg") {
        let def = parse_file(OWN_PACKAGE, &file, &read(&file));
        messages.insert(full_name(&def.package, &def.name), def);
    }
    messages
}

/// Services or actions of `dir`: each file's name and its parts, split at `---` lines and named
/// `<Name><Part>` (`NextObjectRequest`, `PackOrderFeedback`).
fn read_parts(dir: &Path, ext: &str, parts: &[&str]) -> Vec<(String, Vec<Definition>)> {
    if !dir.exists() {
        return Vec::new();
    }
    let mut all = Vec::new();
    for file in sorted_files(dir, ext) {
        let text = read(&file);
        let name = stem(&file);
        let texts: Vec<&str> = text.split("\n---").collect();
        assert!(
            texts.len() == parts.len(),
            "{}: a .{ext} needs {} parts between `---` lines",
            file.display(),
            parts.len()
        );
        let defs = texts
            .iter()
            .zip(parts)
            .map(|(text, part)| {
                let mut def = parse_file(OWN_PACKAGE, &file, text);
                def.name = format!("{name}{part}");
                def
            })
            .collect();
        all.push((name, defs));
    }
    all
}

fn emit_messages(
    out: &mut String,
    messages: &BTreeMap<String, Definition>,
    hashes: &type_hash::Descriptions,
) {
    let mut by_package: BTreeMap<&str, Vec<&Definition>> = BTreeMap::new();
    for def in messages.values() {
        by_package
            .entry(def.package.as_str())
            .or_default()
            .push(def);
    }
    for (package, defs) in &by_package {
        let module = module_of(package);
        writeln!(out, "pub mod {module} {{").unwrap();
        for def in defs {
            let definition = full_definition(def, messages);
            let hash = hashes.hash(&format!("{}/msg/{}", def.package, def.name));
            emit_struct(out, def, Some((&definition, &hash)));
        }
        writeln!(out, "}}").unwrap();
    }
}

fn emit_services(
    out: &mut String,
    services: &[(String, Vec<Definition>)],
    hashes: &type_hash::Descriptions,
) {
    writeln!(out, "pub mod srv {{").unwrap();
    for (name, parts) in services {
        for part in parts {
            emit_struct(out, part, None);
        }
        writeln!(
            out,
            "/// The `{OWN_PACKAGE}/srv/{name}` service.\npub struct {name};\n\
             impl crate::RosService for {name} {{\n  type Request = {name}Request;\n  \
             type Response = {name}Response;\n  const PACKAGE: &'static str = \"{OWN_PACKAGE}\";\n  \
             const NAME: &'static str = \"{name}\";\n  const REQUEST_HASH: &'static str = \"{}\";\n  \
             const RESPONSE_HASH: &'static str = \"{}\";\n}}",
            hashes.hash(&format!("{OWN_PACKAGE}/srv/{name}_Request")),
            hashes.hash(&format!("{OWN_PACKAGE}/srv/{name}_Response"))
        )
        .unwrap();
    }
    writeln!(out, "}}").unwrap();
}

fn emit_actions(
    out: &mut String,
    actions: &[(String, Vec<Definition>)],
    hashes: &type_hash::Descriptions,
) {
    writeln!(out, "pub mod action {{").unwrap();
    for (name, parts) in actions {
        for part in parts {
            emit_struct(out, part, None);
        }
        let hash = |part: &str| hashes.hash(&format!("{OWN_PACKAGE}/action/{name}_{part}"));
        writeln!(
            out,
            "/// The `{OWN_PACKAGE}/action/{name}` action.\npub struct {name};\n\
             impl crate::RosAction for {name} {{\n  type Goal = {name}Goal;\n  \
             type Result = {name}Result;\n  type Feedback = {name}Feedback;\n  \
             const PACKAGE: &'static str = \"{OWN_PACKAGE}\";\n  const NAME: &'static str = \"{name}\";\n  \
             const TYPE_HASHES: ros2_client::action::ActionTypeHashes = \
             ros2_client::action::ActionTypeHashes {{\n    send_goal_request: {:?},\n    \
             send_goal_response: {:?},\n    get_result_request: {:?},\n    \
             get_result_response: {:?},\n    feedback_message: {:?},\n  }};\n}}",
            hash("SendGoal_Request"),
            hash("SendGoal_Response"),
            hash("GetResult_Request"),
            hash("GetResult_Response"),
            hash("FeedbackMessage"),
        )
        .unwrap();
    }
    writeln!(out, "}}").unwrap();
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn stem(path: &Path) -> String {
    path.file_stem().unwrap().to_str().unwrap().to_string()
}

fn sorted_dirs(dir: &Path) -> Vec<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    dirs.sort();
    dirs
}

fn sorted_files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == ext))
        .collect();
    files.sort();
    files
}

fn full_name(package: &str, name: &str) -> String {
    format!("{package}/{name}")
}

/// The Rust module a ROS package's messages live in.
fn module_of(package: &str) -> &str {
    if package == OWN_PACKAGE {
        "msg"
    } else {
        package
    }
}

fn parse_file(package: &str, file: &Path, text: &str) -> Definition {
    let mut fields = Vec::new();
    let mut constants = Vec::new();
    for (number, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap().trim();
        if line.is_empty() {
            continue;
        }
        let fail = || -> ! { panic!("{}:{}: no field name: `{raw}`", file.display(), number + 1) };
        let (ty, rest) = line
            .split_once(char::is_whitespace)
            .unwrap_or_else(|| fail());
        let rest = rest.trim();
        if let Some((name, value)) = rest.split_once('=') {
            constants.push(Constant {
                ty: ty.to_string(),
                name: name.trim().to_string(),
                value: value.trim().to_string(),
            });
        } else {
            // `TYPE NAME [DEFAULT]`: defaults do not change the wire format.
            let name = rest.split_whitespace().next().unwrap_or_else(|| fail());
            fields.push(Field {
                ty: resolve(package, ty),
                name: name.to_string(),
            });
        }
    }
    Definition {
        package: package.to_string(),
        name: stem(file),
        text: text.trim_start_matches('\n').to_string(),
        fields,
        constants,
    }
}

/// Qualifies a nested message type with its package: `Pose` inside geometry_msgs is `geometry_msgs/Pose`.
fn resolve(package: &str, ty: &str) -> String {
    let (base, array) = split_array(ty);
    if primitive(base).is_some() || base.contains('/') {
        ty.to_string()
    } else {
        format!("{package}/{base}{array}")
    }
}

fn split_array(ty: &str) -> (&str, &str) {
    match ty.find('[') {
        Some(i) => (&ty[..i], &ty[i..]),
        None => (ty, ""),
    }
}

fn primitive(base: &str) -> Option<&'static str> {
    let base = base.split("<=").next().unwrap();
    Some(match base {
        "bool" => "bool",
        "byte" | "char" | "uint8" => "u8",
        "int8" => "i8",
        "int16" => "i16",
        "uint16" => "u16",
        "int32" => "i32",
        "uint32" => "u32",
        "int64" => "i64",
        "uint64" => "u64",
        "float32" => "f32",
        "float64" => "f64",
        // Qualified: std_msgs has a message named `String`.
        "string" => "std::string::String",
        _ => return None,
    })
}

fn rust_type(ty: &str) -> String {
    let (base, array) = split_array(ty);
    let element = match primitive(base) {
        Some(p) => p.to_string(),
        None => {
            let (package, name) = base.split_once('/').unwrap();
            format!("crate::{}::{name}", module_of(package))
        }
    };
    let inner = array.trim_start_matches('[').trim_end_matches(']');
    match array {
        "" => element,
        _ if inner.is_empty() || inner.starts_with("<=") => format!("Vec<{element}>"),
        _ => format!("[{element}; {inner}]"),
    }
}

fn rust_ident(name: &str) -> String {
    const KEYWORDS: &[&str] = &[
        "type", "match", "move", "ref", "loop", "box", "mod", "use", "fn",
    ];
    if KEYWORDS.contains(&name) {
        format!("r#{name}")
    } else {
        name.to_string()
    }
}

/// The definition with its dependencies appended, as rosbag2 stores `ros2msg` schemas.
fn full_definition(def: &Definition, all: &BTreeMap<String, Definition>) -> String {
    let mut order = Vec::new();
    collect_dependencies(def, all, &mut order);
    let mut text = def.text.clone();
    for dependency in order {
        let dep = &all[&dependency];
        let _ = write!(
            text,
            "\n================================================================================\nMSG: {}\n{}",
            dependency, dep.text
        );
    }
    text
}

fn collect_dependencies(
    def: &Definition,
    all: &BTreeMap<String, Definition>,
    order: &mut Vec<String>,
) {
    for field in &def.fields {
        let (base, _) = split_array(&field.ty);
        if primitive(base).is_some() || order.iter().any(|o| o == base) {
            continue;
        }
        let dep = all.get(base).unwrap_or_else(|| {
            panic!(
                "{}/{}: field `{}` has unknown type {base}",
                def.package, def.name, field.name
            )
        });
        order.push(base.to_string());
        collect_dependencies(dep, all, order);
    }
}

/// `message`: the full definition and the type hash of a message type (a service's request and
/// response have none of their own).
fn emit_struct(out: &mut String, def: &Definition, message: Option<(&str, &str)>) {
    let big_array = def.fields.iter().any(|f| {
        let (_, array) = split_array(&f.ty);
        array
            .trim_matches(['[', ']'])
            .parse::<usize>()
            .is_ok_and(|n| n > 32)
    });
    assert!(
        !big_array,
        "{}: fixed arrays over 32 elements are not supported",
        def.name
    );
    writeln!(
        out,
        "/// `{}/{}`.\n#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]\n\
         pub struct {} {{",
        def.package, def.name, def.name
    )
    .unwrap();
    for field in &def.fields {
        writeln!(
            out,
            "  pub {}: {},",
            rust_ident(&field.name),
            rust_type(&field.ty)
        )
        .unwrap();
    }
    writeln!(out, "}}\nimpl ros2_client::Message for {} {{}}", def.name).unwrap();
    if !def.constants.is_empty() {
        writeln!(out, "impl {} {{", def.name).unwrap();
        for c in &def.constants {
            let (ty, value) = match primitive(&c.ty) {
                Some("std::string::String") => {
                    ("&'static str".to_string(), format!("{:?}", c.value))
                }
                Some(p) => (p.to_string(), c.value.clone()),
                None => panic!("{}: constant {} must be a primitive", def.name, c.name),
            };
            writeln!(out, "  pub const {}: {ty} = {value};", c.name).unwrap();
        }
        writeln!(out, "}}").unwrap();
    }
    if let Some((definition, hash)) = message {
        writeln!(
            out,
            "impl crate::RosMessage for {} {{\n  const PACKAGE: &'static str = {:?};\n  \
             const NAME: &'static str = {:?};\n  const DEFINITION: &'static str = {:?};\n  \
             const TYPE_HASH: &'static str = {hash:?};\n}}",
            def.name, def.package, def.name, definition
        )
        .unwrap();
    }
}
