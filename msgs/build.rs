// A build script fails the build by panicking: unwrap is its error report.
#![allow(clippy::unwrap_used)]
//! Generates the Rust types of the interfaces from their `.msg` / `.srv` / `.action` files, so
//! those files are the one source of truth. `msg/`, `srv/` and `action/` are this package's own;
//! `control_msgs/{msg,action}/` is our copy of the part of ros-controls' control_msgs the arm
//! speaks (an interface package of its own, see `INTERFACES`); `ros/<package>/msg/` holds the
//! standard ROS 2 messages we use (same fields, same order, so they are wire-compatible).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[path = "build/type_hash.rs"]
mod type_hash;

const OWN_PACKAGE: &str = "packing_msgs";

/// The interface packages generated with their services and actions, and their folders (with
/// `msg/`, `srv/`, `action/`). This package's own go to the crate's `msg`, `srv` and `action`
/// modules; another's to a module of its name, with `srv` and `action` inside
/// (`control_msgs::GripperCommand`, `control_msgs::action::GripperCommand`).
const INTERFACES: [(&str, &str); 2] = [(OWN_PACKAGE, "."), ("control_msgs", "control_msgs")];

/// One interface package's services and actions, each with its parts.
struct Package {
    name: &'static str,
    services: Vec<(String, Vec<Definition>)>,
    actions: Vec<(String, Vec<Definition>)>,
}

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
    for dir in ["msg", "srv", "action", "ros", "control_msgs"] {
        println!("cargo:rerun-if-changed={dir}");
    }
    let messages = read_messages(&root);
    let packages: Vec<Package> = INTERFACES
        .iter()
        .map(|&(name, dir)| Package {
            name,
            services: read_parts(
                &root.join(dir).join("srv"),
                name,
                "srv",
                &["Request", "Response"],
            ),
            actions: read_parts(
                &root.join(dir).join("action"),
                name,
                "action",
                &["Goal", "Result", "Feedback"],
            ),
        })
        .collect();

    let mut hashes = type_hash::Descriptions::default();
    for def in messages.values() {
        hashes.add(format!("{}/msg/{}", def.package, def.name), def);
    }
    for package in &packages {
        let p = package.name;
        for (name, parts) in &package.services {
            hashes.add(format!("{p}/srv/{name}_Request"), &parts[0]);
            hashes.add(format!("{p}/srv/{name}_Response"), &parts[1]);
        }
        for (name, parts) in &package.actions {
            hashes.add_action(p, name, parts);
        }
    }

    // Each package's `srv` and `action` modules: at the crate's root for this package's own,
    // inside the package's module for another's.
    let mut modules = BTreeMap::new();
    for package in &packages {
        assert!(
            package.name == OWN_PACKAGE || messages.values().any(|d| d.package == package.name),
            "{}: its srv and action modules go inside its messages' module: it needs a .msg",
            package.name
        );
        let mut code = String::new();
        emit_services(&mut code, package, &hashes);
        emit_actions(&mut code, package, &hashes);
        modules.insert(package.name, code);
    }
    let mut out = String::new();
    emit_messages(&mut out, &messages, &hashes, &modules);
    out.push_str(&modules[OWN_PACKAGE]);
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    std::fs::write(out_dir.join("generated.rs"), out).unwrap();
}

/// The standard messages (`ros/<package>/msg/`) and those of `INTERFACES` (`msg/`,
/// `control_msgs/msg/`), by full name.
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
    for (package, dir) in INTERFACES {
        for file in sorted_files(&root.join(dir).join("msg"), "msg") {
            let def = parse_file(package, &file, &read(&file));
            messages.insert(full_name(&def.package, &def.name), def);
        }
    }
    messages
}

/// Services or actions of `dir`: each file's name and its parts, split at `---` lines and named
/// `<Name><Part>` (`NextObjectRequest`, `PackOrderFeedback`).
fn read_parts(
    dir: &Path,
    package: &str,
    ext: &str,
    parts: &[&str],
) -> Vec<(String, Vec<Definition>)> {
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
                let mut def = parse_file(package, &file, text);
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
    modules: &BTreeMap<&str, String>,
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
        if *package != OWN_PACKAGE {
            out.push_str(modules.get(package).map_or("", String::as_str));
        }
        writeln!(out, "}}").unwrap();
    }
}

fn emit_services(out: &mut String, package: &Package, hashes: &type_hash::Descriptions) {
    if package.services.is_empty() && package.name != OWN_PACKAGE {
        return;
    }
    let p = package.name;
    writeln!(out, "pub mod srv {{").unwrap();
    for (name, parts) in &package.services {
        for part in parts {
            emit_struct(out, part, None);
        }
        writeln!(
            out,
            "/// The `{p}/srv/{name}` service.\npub struct {name};\n\
             impl crate::RosService for {name} {{\n  type Request = {name}Request;\n  \
             type Response = {name}Response;\n  const PACKAGE: &'static str = \"{p}\";\n  \
             const NAME: &'static str = \"{name}\";\n  const REQUEST_HASH: &'static str = \"{}\";\n  \
             const RESPONSE_HASH: &'static str = \"{}\";\n}}",
            hashes.hash(&format!("{p}/srv/{name}_Request")),
            hashes.hash(&format!("{p}/srv/{name}_Response"))
        )
        .unwrap();
    }
    writeln!(out, "}}").unwrap();
}

fn emit_actions(out: &mut String, package: &Package, hashes: &type_hash::Descriptions) {
    if package.actions.is_empty() && package.name != OWN_PACKAGE {
        return;
    }
    let p = package.name;
    writeln!(out, "pub mod action {{").unwrap();
    for (name, parts) in &package.actions {
        for part in parts {
            emit_struct(out, part, None);
        }
        let hash = |part: &str| hashes.hash(&format!("{p}/action/{name}_{part}"));
        writeln!(
            out,
            "/// The `{p}/action/{name}` action.\npub struct {name};\n\
             impl crate::RosAction for {name} {{\n  type Goal = {name}Goal;\n  \
             type Result = {name}Result;\n  type Feedback = {name}Feedback;\n  \
             const PACKAGE: &'static str = \"{p}\";\n  const NAME: &'static str = \"{name}\";\n  \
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
        writeln!(
            out,
            "impl {name} {{\n  /// The RIHS01 hashes of its goal, result and feedback \
             (`{p}/action/{name}_Goal`, ...), which the types above carry.\n  \
             pub const GOAL_HASH: &'static str = {:?};\n  \
             pub const RESULT_HASH: &'static str = {:?};\n  \
             pub const FEEDBACK_HASH: &'static str = {:?};\n}}",
            hash("Goal"),
            hash("Result"),
            hash("Feedback"),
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
