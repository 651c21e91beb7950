//! The DDS-Security governance and permissions documents (OMG DDS-Security 1.1, the XML
//! SROS2 writes), before they are signed.

use crate::policy::DdsRules;
use chrono::{DateTime, Utc};

/// The DDS domains the documents cover: 0..=230, as SROS2 writes it (Cyclone DDS refuses a
/// larger maximum).
const DOMAINS: (u16, u16) = (0, 230);

/// When an identity and its permissions hold.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Validity {
    pub not_before: DateTime<Utc>,
    pub not_after: DateTime<Utc>,
}

impl Validity {
    /// From an hour ago (clocks of the cell's hosts disagree a little) for `years`.
    pub fn from_now(years: i64) -> Validity {
        let now = Utc::now();
        Validity {
            not_before: now - chrono::Duration::hours(1),
            not_after: now + chrono::Duration::days(365 * years),
        }
    }
}

/// The cell's governance: only authenticated participants with permissions join; RTPS
/// messages, discovery, liveliness and submessages are encrypted, so nothing of the cell's
/// traffic is readable on the wire. Payloads are not encrypted a second time (data
/// protection NONE): RTPS protection already covers them, and under data protection RustDDS
/// 0.15.1 delivers nothing here (with RTPS protection) or loses samples whose CDR size is not
/// a multiple of 4 (without).
pub fn governance_xml() -> String {
    let (min, max) = DOMAINS;
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains>
        <id_range><min>{min}</min><max>{max}</max></id_range>
      </domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>NONE</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
"#
    )
}

/// The permissions of the participant whose identity certificate has subject `subject`
/// (`CN=/packing_cell/intake`): what `rules` allow, everything else denied.
pub fn permissions_xml(
    enclave: &str,
    subject: &str,
    rules: &DdsRules,
    validity: &Validity,
) -> String {
    let (min, max) = DOMAINS;
    let topics = |names: &std::collections::BTreeSet<String>| -> String {
        names
            .iter()
            .map(|n| format!("            <topic>{}</topic>\n", escape(n)))
            .collect()
    };
    let time = |t: &DateTime<Utc>| t.format("%Y-%m-%dT%H:%M:%S").to_string();
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="{grant}">
      <subject_name>{subject}</subject_name>
      <validity>
        <not_before>{not_before}</not_before>
        <not_after>{not_after}</not_after>
      </validity>
      <allow_rule>
        <domains>
          <id_range><min>{min}</min><max>{max}</max></id_range>
        </domains>
        <publish>
          <topics>
{publish}          </topics>
        </publish>
        <subscribe>
          <topics>
{subscribe}          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
"#,
        grant = escape(enclave),
        subject = escape(subject),
        not_before = time(&validity.not_before),
        not_after = time(&validity.not_after),
        publish = topics(&rules.publish),
        subscribe = topics(&rules.subscribe),
    )
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permissions_list_the_rules_and_deny_the_rest() {
        let rules = DdsRules {
            publish: ["rt/orders".to_string()].into(),
            subscribe: ["rt/order_status".to_string(), "rt/a<b".to_string()].into(),
        };
        let xml = permissions_xml(
            "/packing_cell/client",
            "CN=/packing_cell/client",
            &rules,
            &Validity::from_now(1),
        );
        let document = roxmltree::Document::parse(&xml).unwrap();
        let texts = |tag: &str| -> Vec<String> {
            document
                .descendants()
                .filter(|n| n.has_tag_name(tag))
                .flat_map(|n| n.descendants().filter(|t| t.has_tag_name("topic")))
                .map(|t| t.text().unwrap().to_string())
                .collect()
        };
        assert_eq!(texts("publish"), ["rt/orders"]);
        assert_eq!(texts("subscribe"), ["rt/a<b", "rt/order_status"]);
        assert!(xml.contains("<subject_name>CN=/packing_cell/client</subject_name>"));
        assert!(xml.contains("<default>DENY</default>"));
    }

    #[test]
    fn governance_refuses_strangers_and_encrypts_rtps() {
        let xml = governance_xml();
        roxmltree::Document::parse(&xml).unwrap();
        assert!(xml.contains("<allow_unauthenticated_participants>false"));
        assert!(xml.contains("<rtps_protection_kind>ENCRYPT"));
    }
}
