//! RIHS01 type hashes (REP 2011), computed as `rosidl_generator_type_description` computes them:
//! the SHA-256 of the type's description and of every type it refers to, as Python's
//! `json.dumps(..., separators=(', ', ': '))` writes them, defaults left out. ROS 2 endpoints
//! announce the hash in USER_DATA (`typehash=RIHS01_<hex>;`) and rclpy compares it with its own.

use super::{primitive, split_array, Definition};
use sha2::{Digest, Sha256};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

/// One field as the description has it (`type_description_interfaces/msg/Field`).
struct FieldDescription {
    name: String,
    type_id: u32,
    capacity: u64,
    string_capacity: u64,
    nested_type_name: String,
}

/// Every type's own description by full name (`pkg/msg/Name`, `pkg/srv/Name_Request`).
#[derive(Default)]
pub struct Descriptions(BTreeMap<String, Vec<FieldDescription>>);

const NESTED: u32 = 1;
const INT8: u32 = 2;
const UINT8: u32 = 3;
const BOOLEAN: u32 = 15;
const BOUNDED_STRING: u32 = 21;
const ARRAY: u32 = 48;
const BOUNDED_SEQUENCE: u32 = 96;
const UNBOUNDED_SEQUENCE: u32 = 144;

impl Descriptions {
    /// A message type, under `pkg/<kind>/<name>` (kind `msg`, or `srv` for a service's
    /// `Name_Request` and `Name_Response`, whose hashes its request and reply topics announce).
    pub fn add(&mut self, full_name: String, def: &Definition) {
        let mut fields: Vec<FieldDescription> = def.fields.iter().map(field).collect();
        if fields.is_empty() {
            // An IDL structure needs a member: rosidl gives empty messages this one.
            fields.push(plain("structure_needs_at_least_one_member", UINT8));
        }
        self.0.insert(full_name, fields);
    }

    /// An action `pkg/action/Name` from its goal, result and feedback: the types its services
    /// and its feedback topic carry, as rosidl derives them.
    pub fn add_action(&mut self, package: &str, name: &str, parts: &[Definition]) {
        let base = format!("{package}/action/{name}");
        for (def, part) in parts.iter().zip(["Goal", "Result", "Feedback"]) {
            self.add(format!("{base}_{part}"), def);
        }
        let nested = |field: &str, type_name: &str| FieldDescription {
            nested_type_name: type_name.to_string(),
            ..plain(field, NESTED)
        };
        let uuid = "unique_identifier_msgs/msg/UUID";
        let goal_id = || nested("goal_id", uuid);
        let derived = [
            (
                "SendGoal_Request",
                vec![goal_id(), nested("goal", &format!("{base}_Goal"))],
            ),
            (
                "SendGoal_Response",
                vec![
                    plain("accepted", BOOLEAN),
                    nested("stamp", "builtin_interfaces/msg/Time"),
                ],
            ),
            ("GetResult_Request", vec![goal_id()]),
            (
                "GetResult_Response",
                vec![
                    plain("status", INT8),
                    nested("result", &format!("{base}_Result")),
                ],
            ),
            (
                "FeedbackMessage",
                vec![goal_id(), nested("feedback", &format!("{base}_Feedback"))],
            ),
        ];
        for (part, fields) in derived {
            self.0.insert(format!("{base}_{part}"), fields);
        }
        let bytes = FieldDescription {
            type_id: UINT8 + ARRAY,
            capacity: 16,
            ..plain("uuid", UINT8)
        };
        self.0.insert(uuid.to_string(), vec![bytes]);
    }

    /// `RIHS01_<hex>` of a type added before, with every type it refers to.
    pub fn hash(&self, full_name: &str) -> String {
        let mut referenced = BTreeSet::new();
        let mut queue = vec![full_name.to_string()];
        while let Some(name) = queue.pop() {
            for f in self.fields(&name) {
                if !f.nested_type_name.is_empty() && referenced.insert(f.nested_type_name.clone()) {
                    queue.push(f.nested_type_name.clone());
                }
            }
        }
        let mut json = String::from("{\"type_description\": ");
        self.write(&mut json, full_name);
        json.push_str(", \"referenced_type_descriptions\": [");
        for (i, name) in referenced.iter().enumerate() {
            if i > 0 {
                json.push_str(", ");
            }
            self.write(&mut json, name);
        }
        json.push_str("]}");
        let digest = Sha256::digest(json.as_bytes());
        let mut out = String::from("RIHS01_");
        for byte in digest {
            write!(out, "{byte:02x}").unwrap();
        }
        out
    }

    fn fields(&self, name: &str) -> &[FieldDescription] {
        self.0
            .get(name)
            .unwrap_or_else(|| panic!("type hash: no description of {name}"))
    }

    fn write(&self, json: &mut String, name: &str) {
        write!(json, "{{\"type_name\": \"{name}\", \"fields\": [").unwrap();
        for (i, f) in self.fields(name).iter().enumerate() {
            if i > 0 {
                json.push_str(", ");
            }
            write!(
                json,
                "{{\"name\": \"{}\", \"type\": {{\"type_id\": {}, \"capacity\": {}, \
                 \"string_capacity\": {}, \"nested_type_name\": \"{}\"}}}}",
                f.name, f.type_id, f.capacity, f.string_capacity, f.nested_type_name
            )
            .unwrap();
        }
        json.push_str("]}");
    }
}

fn plain(name: &str, type_id: u32) -> FieldDescription {
    FieldDescription {
        name: name.to_string(),
        type_id,
        capacity: 0,
        string_capacity: 0,
        nested_type_name: String::new(),
    }
}

/// A `.msg` field (`geometry_msgs/Pose[]`, `string<=8`, `uint8[16]`) as the description has it.
fn field(f: &super::Field) -> FieldDescription {
    let (base, array) = split_array(&f.ty);
    let (element, string_capacity) = match base.split_once("<=") {
        Some(("string", n)) => (BOUNDED_STRING, bound(n, &f.ty)),
        _ => (element_id(base), 0),
    };
    let nested_type_name = if element == NESTED {
        let (package, name) = base.split_once('/').unwrap();
        format!("{package}/msg/{name}")
    } else {
        String::new()
    };
    let inner = array.trim_start_matches('[').trim_end_matches(']');
    let (offset, capacity) = match inner.strip_prefix("<=") {
        _ if array.is_empty() => (0, 0),
        Some(n) => (BOUNDED_SEQUENCE, bound(n, &f.ty)),
        None if inner.is_empty() => (UNBOUNDED_SEQUENCE, 0),
        None => (ARRAY, bound(inner, &f.ty)),
    };
    FieldDescription {
        name: f.name.clone(),
        type_id: element + offset,
        capacity,
        string_capacity,
        nested_type_name,
    }
}

fn bound(n: &str, ty: &str) -> u64 {
    n.parse()
        .unwrap_or_else(|_| panic!("type hash: bad bound in `{ty}`"))
}

/// The element's `FIELD_TYPE_*` id. In `.msg`, `char` is IDL `uint8` and `byte` is `octet`.
fn element_id(base: &str) -> u32 {
    match base {
        "int8" => INT8,
        "uint8" | "char" => UINT8,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => BOOLEAN,
        "byte" => 16,
        "string" => 17,
        _ => {
            assert!(primitive(base).is_none(), "type hash: no id for {base}");
            NESTED
        }
    }
}
