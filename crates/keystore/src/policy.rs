//! SROS2 policy files (`<policy version="0.2.0">`, as `ros2 security create_permission` reads
//! them): per enclave, which node may publish, subscribe, serve (`reply`) and call (`request`)
//! which ROS names; and the DDS topic names those rules become.

use std::collections::BTreeSet;

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PolicyError {
    #[error("policy is not XML: {0}")]
    Xml(String),
    #[error("policy: {0}")]
    Invalid(String),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Policy {
    pub enclaves: Vec<EnclavePolicy>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct EnclavePolicy {
    /// `/packing_cell/intake`.
    pub path: String,
    pub profiles: Vec<Profile>,
}

/// What one node (in one namespace) may do. Names are ROS names, relative to `namespace`
/// unless they start with `/`; `*` matches as in DDS permissions (fnmatch).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Profile {
    pub namespace: String,
    pub node: String,
    pub publish: Vec<String>,
    pub subscribe: Vec<String>,
    /// Services the node serves.
    pub reply: Vec<String>,
    /// Services the node calls.
    pub request: Vec<String>,
}

/// DDS topic names (`rt/...`, `rq/...Request`, `rr/...Reply`) a participant may write and read.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DdsRules {
    pub publish: BTreeSet<String>,
    pub subscribe: BTreeSet<String>,
}

/// The parameter services ros2-client starts for every node.
const PARAMETER_SERVICES: [&str; 6] = [
    "describe_parameters",
    "get_parameter_types",
    "get_parameters",
    "list_parameters",
    "set_parameters",
    "set_parameters_atomically",
];

impl Policy {
    pub fn parse(xml: &str) -> Result<Policy, PolicyError> {
        let document =
            roxmltree::Document::parse(xml).map_err(|e| PolicyError::Xml(e.to_string()))?;
        let root = document.root_element();
        if root.tag_name().name() != "policy" {
            return Err(invalid(format!(
                "the root element is <{}>, not <policy>",
                root.tag_name().name()
            )));
        }
        let mut enclaves = Vec::new();
        for enclaves_node in elements(root) {
            expect_tag(enclaves_node, "enclaves")?;
            for enclave in elements(enclaves_node) {
                enclaves.push(parse_enclave(enclave)?);
            }
        }
        if enclaves.is_empty() {
            return Err(invalid("it has no <enclave>".into()));
        }
        for (i, enclave) in enclaves.iter().enumerate() {
            if enclaves[..i].iter().any(|e| e.path == enclave.path) {
                return Err(invalid(format!("enclave {} is given twice", enclave.path)));
            }
        }
        Ok(Policy { enclaves })
    }

    pub fn enclave(&self, path: &str) -> Result<&EnclavePolicy, PolicyError> {
        self.enclaves
            .iter()
            .find(|e| e.path == path)
            .ok_or_else(|| {
                let known: Vec<&str> = self.enclaves.iter().map(|e| e.path.as_str()).collect();
                invalid(format!(
                    "it has no enclave {path} (it has: {})",
                    known.join(", ")
                ))
            })
    }
}

impl EnclavePolicy {
    /// The DDS names its participant may write and read: the profiles' rules, and what
    /// ros2-client opens for every node by itself (discovery info, `/rosout`,
    /// `/parameter_events`, `/clock`, the node's own parameter services).
    pub fn dds_rules(&self) -> DdsRules {
        let mut rules = DdsRules::default();
        for profile in &self.profiles {
            let topic = |name: &String| format!("rt{}", resolve(&profile.namespace, name));
            let request = |name: &str| format!("rq{}Request", resolve(&profile.namespace, name));
            let reply = |name: &str| format!("rr{}Reply", resolve(&profile.namespace, name));
            rules.publish.extend(profile.publish.iter().map(topic));
            rules.subscribe.extend(profile.subscribe.iter().map(topic));
            for service in &profile.reply {
                rules.subscribe.insert(request(service));
                rules.publish.insert(reply(service));
            }
            for service in &profile.request {
                rules.publish.insert(request(service));
                rules.subscribe.insert(reply(service));
            }
            for service in PARAMETER_SERVICES {
                let own = format!("{}/{service}", profile.node);
                rules.subscribe.insert(request(&own));
                rules.publish.insert(reply(&own));
            }
            rules.publish.extend(
                ["ros_discovery_info", "rt/rosout", "rt/parameter_events"].map(String::from),
            );
            rules.subscribe.extend(
                ["ros_discovery_info", "rt/parameter_events", "rt/clock"].map(String::from),
            );
        }
        rules
    }
}

fn parse_enclave(node: roxmltree::Node) -> Result<EnclavePolicy, PolicyError> {
    expect_tag(node, "enclave")?;
    let path = attribute(node, "path")?;
    if !path.starts_with('/') || path.contains("//") || path.contains("..") {
        return Err(invalid(format!(
            "enclave path `{path}` must be absolute, like /packing_cell/intake"
        )));
    }
    let mut profiles = Vec::new();
    for profiles_node in elements(node) {
        expect_tag(profiles_node, "profiles")?;
        for profile in elements(profiles_node) {
            profiles.push(parse_profile(profile, &path)?);
        }
    }
    if profiles.is_empty() {
        return Err(invalid(format!("enclave {path} has no <profile>")));
    }
    Ok(EnclavePolicy { path, profiles })
}

fn parse_profile(node: roxmltree::Node, enclave: &str) -> Result<Profile, PolicyError> {
    expect_tag(node, "profile")?;
    let mut profile = Profile {
        namespace: attribute(node, "ns")?,
        node: attribute(node, "node")?,
        ..Profile::default()
    };
    let at = format!("enclave {enclave}, node {}", profile.node);
    for rules in elements(node) {
        let (item_tag, kinds): (&str, [(&str, &mut Vec<String>); 2]) = match rules.tag_name().name()
        {
            "topics" => (
                "topic",
                [
                    ("publish", &mut profile.publish),
                    ("subscribe", &mut profile.subscribe),
                ],
            ),
            "services" => (
                "service",
                [
                    ("reply", &mut profile.reply),
                    ("request", &mut profile.request),
                ],
            ),
            other => {
                return Err(invalid(format!(
                    "{at}: <{other}> is not supported (only <topics> and <services>)"
                )))
            }
        };
        let mut names = Vec::new();
        for item in elements(rules) {
            expect_tag(item, item_tag)?;
            let name = item.text().unwrap_or("").trim();
            if name.is_empty() || name.starts_with('~') {
                return Err(invalid(format!(
                    "{at}: <{item_tag}>{name}</{item_tag}> is not a name this policy takes"
                )));
            }
            names.push(name.to_string());
        }
        let mut allowed = false;
        for (kind, list) in kinds {
            match rules.attribute(kind) {
                None => {}
                Some("ALLOW") => {
                    list.extend(names.iter().cloned());
                    allowed = true;
                }
                Some(other) => {
                    return Err(invalid(format!("{at}: {kind}=\"{other}\": only ALLOW is supported (what is not allowed is denied)")))
                }
            }
        }
        if !allowed {
            return Err(invalid(format!(
                "{at}: <{}> says neither of {item_tag} kinds ALLOW",
                rules.tag_name().name()
            )));
        }
    }
    Ok(profile)
}

/// A ROS name under a namespace: `orders` in `/` is `/orders`, in `/cell1` `/cell1/orders`.
fn resolve(namespace: &str, name: &str) -> String {
    if name.starts_with('/') {
        name.to_string()
    } else {
        format!("{}/{name}", namespace.trim_end_matches('/'))
    }
}

fn elements<'a>(node: roxmltree::Node<'a, 'a>) -> impl Iterator<Item = roxmltree::Node<'a, 'a>> {
    node.children().filter(|c| c.is_element())
}

fn expect_tag(node: roxmltree::Node, tag: &str) -> Result<(), PolicyError> {
    match node.tag_name().name() {
        name if name == tag => Ok(()),
        other => Err(invalid(format!(
            "<{other}> where <{tag}> was expected (line {})",
            line(node)
        ))),
    }
}

fn attribute(node: roxmltree::Node, name: &str) -> Result<String, PolicyError> {
    node.attribute(name).map(String::from).ok_or_else(|| {
        invalid(format!(
            "<{}> (line {}) needs the attribute {name}",
            node.tag_name().name(),
            line(node)
        ))
    })
}

fn line(node: roxmltree::Node) -> u32 {
    node.document().text_pos_at(node.range().start).row
}

fn invalid(message: String) -> PolicyError {
    PolicyError::Invalid(message)
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLANNER: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<policy version="0.2.0">
  <enclaves>
    <enclave path="/packing_cell/planner">
      <profiles>
        <profile ns="/" node="planner">
          <topics subscribe="ALLOW"><topic>orders/accepted</topic></topics>
          <topics publish="ALLOW"><topic>packing_sequence</topic><topic>/order_status</topic></topics>
          <services reply="ALLOW"><service>next_object</service></services>
        </profile>
      </profiles>
    </enclave>
  </enclaves>
</policy>"#;

    #[test]
    fn a_profile_becomes_dds_topic_names() {
        let policy = Policy::parse(PLANNER).unwrap();
        let rules = policy.enclave("/packing_cell/planner").unwrap().dds_rules();
        for name in [
            "rt/packing_sequence",
            "rt/order_status",
            "rr/next_objectReply",
            "rt/rosout",
        ] {
            assert!(
                rules.publish.contains(name),
                "{name} in {:?}",
                rules.publish
            );
        }
        for name in [
            "rt/orders/accepted",
            "rq/next_objectRequest",
            "rt/clock",
            "ros_discovery_info",
        ] {
            assert!(
                rules.subscribe.contains(name),
                "{name} in {:?}",
                rules.subscribe
            );
        }
        assert!(rules.subscribe.contains("rq/planner/get_parametersRequest"));
        assert!(rules
            .publish
            .contains("rr/planner/set_parameters_atomicallyReply"));
        assert!(!rules.publish.contains("rt/orders"));
    }

    #[test]
    fn names_resolve_in_the_profiles_namespace() {
        let xml = PLANNER.replace(r#"ns="/""#, r#"ns="/cell1""#);
        let rules = Policy::parse(&xml).unwrap().enclaves[0].dds_rules();
        assert!(rules.publish.contains("rt/cell1/packing_sequence"));
        assert!(rules.publish.contains("rt/order_status"));
        assert!(rules.subscribe.contains("rq/cell1/next_objectRequest"));
        assert!(rules
            .subscribe
            .contains("rq/cell1/planner/get_parametersRequest"));
    }

    #[test]
    fn mistakes_are_named() {
        let unknown = Policy::parse(PLANNER)
            .unwrap()
            .enclave("/nope")
            .unwrap_err();
        assert!(
            unknown.to_string().contains("/packing_cell/planner"),
            "{unknown}"
        );
        let deny =
            Policy::parse(&PLANNER.replace(r#"reply="ALLOW""#, r#"reply="DENY""#)).unwrap_err();
        assert!(deny.to_string().contains("only ALLOW"), "{deny}");
        let actions = Policy::parse(&PLANNER.replace(
            "<services reply=\"ALLOW\"><service>next_object</service></services>",
            "<actions call=\"ALLOW\"/>",
        ))
        .unwrap_err();
        assert!(actions.to_string().contains("<actions>"), "{actions}");
        assert!(matches!(Policy::parse("<policy"), Err(PolicyError::Xml(_))));
        let relative =
            Policy::parse(&PLANNER.replace("/packing_cell/planner", "planner")).unwrap_err();
        assert!(relative.to_string().contains("absolute"), "{relative}");
    }
}
