//! The ROS 2 environment variables that choose the DDS domain and how far discovery reaches.
//! ros2-client does not read them itself.

use crate::security::Security;
use ros2_client::dds::rustdds::{
    DomainParticipant, DomainParticipantBuilder, DomainParticipantSecurityConfigFiles,
};
use std::net::Ipv4Addr;

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DdsEnvironment {
    pub domain_id: u16,
    /// Keep DDS on the loopback interface.
    pub localhost_only: bool,
}

impl DdsEnvironment {
    pub fn from_env() -> Result<Self, String> {
        Self::from_vars(|key| std::env::var(key).ok())
    }

    pub fn from_vars(var: impl Fn(&str) -> Option<String>) -> Result<Self, String> {
        let domain_id = match var("ROS_DOMAIN_ID").filter(|v| !v.trim().is_empty()) {
            None => 0,
            Some(text) => match text.trim().parse::<u16>() {
                Ok(id) if id <= 232 => id,
                _ => return Err(format!("ROS_DOMAIN_ID={text} is not a domain id (0..=232)")),
            },
        };
        let range = var("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .unwrap_or_default()
            .to_uppercase();
        let localhost_only =
            range == "LOCALHOST" || var("ROS_LOCALHOST_ONLY").as_deref() == Some("1");
        Ok(Self {
            domain_id,
            localhost_only,
        })
    }

    /// A participant in the domain, in its enclave when `security` says so.
    pub fn participant(&self, security: &Security) -> anyhow::Result<DomainParticipant> {
        let mut builder = DomainParticipantBuilder::new(self.domain_id);
        if self.localhost_only {
            builder = builder.with_only_networks([Ipv4Addr::LOCALHOST]);
        }
        if let Security::Enclave { dir, .. } = security {
            // Private keys are unencrypted PKCS#8 (RustDDS ignores a password).
            let files =
                DomainParticipantSecurityConfigFiles::with_ros_default_names(dir, String::new());
            builder = builder.builtin_security(files);
        }
        builder.build().map_err(|e| match security {
            Security::Enclave { enclave, dir } => anyhow::anyhow!(
                "cannot join DDS domain {} in enclave {enclave} ({}): {e:?}",
                self.domain_id,
                dir.display()
            ),
            _ => anyhow::anyhow!("cannot join DDS domain {}: {e:?}", self.domain_id),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn env(pairs: &[(&str, &str)]) -> Result<DdsEnvironment, String> {
        let pairs: Vec<(String, String)> = pairs
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        DdsEnvironment::from_vars(|key| {
            pairs.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone())
        })
    }

    #[test]
    fn reads_the_ros_variables() {
        assert_eq!(
            env(&[]).unwrap(),
            DdsEnvironment {
                domain_id: 0,
                localhost_only: false
            }
        );
        assert_eq!(env(&[("ROS_DOMAIN_ID", "42")]).unwrap().domain_id, 42);
        assert!(
            env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")])
                .unwrap()
                .localhost_only
        );
        assert!(env(&[("ROS_LOCALHOST_ONLY", "1")]).unwrap().localhost_only);
        assert!(
            !env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")])
                .unwrap()
                .localhost_only
        );
        assert!(env(&[("ROS_DOMAIN_ID", "300")]).is_err());
        assert!(env(&[("ROS_DOMAIN_ID", "x")]).is_err());
    }
}
