//! SROS2's security environment, which ros2-client does not read itself:
//! `ROS_SECURITY_ENABLE=true`, `ROS_SECURITY_STRATEGY=Enforce|Permissive`,
//! `ROS_SECURITY_KEYSTORE=DIR`, and the node's enclave from `--ros-args --enclave PATH`
//! (`ROS_SECURITY_ENCLAVE_OVERRIDE` wins over it, as in rcl; `/` when neither is given).
//! The enclave's files are `DIR/enclaves/<PATH>/` (`packing keystore enclave` makes them).

use keystore::ENCLAVE_FILES;
use std::path::PathBuf;

/// How the node joins DDS.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Security {
    /// Security off (`ROS_SECURITY_ENABLE` unset or not `true`).
    Off,
    /// In the enclave whose files are in this folder.
    Enclave { enclave: String, dir: PathBuf },
    /// Permissive strategy and the enclave's files are missing: plain DDS, with this warning.
    PermissiveWithout(String),
}

impl Security {
    /// From the environment variables (`var`) and the `--enclave` ROS argument.
    pub fn from_vars(
        var: impl Fn(&str) -> Option<String>,
        enclave_arg: Option<&str>,
    ) -> Result<Security, String> {
        if var("ROS_SECURITY_ENABLE").is_none_or(|v| v.trim() != "true") {
            return Ok(Security::Off);
        }
        let enforce = match var("ROS_SECURITY_STRATEGY").as_deref().map(str::trim) {
            None | Some("") | Some("Enforce") => true,
            Some("Permissive") => false,
            Some(other) => {
                return Err(format!(
                    "ROS_SECURITY_STRATEGY={other}: it is Enforce or Permissive"
                ))
            }
        };
        let enclave = var("ROS_SECURITY_ENCLAVE_OVERRIDE")
            .filter(|e| !e.trim().is_empty())
            .or_else(|| enclave_arg.map(String::from))
            .unwrap_or_else(|| "/".into());
        if !enclave.starts_with('/') || enclave.split('/').any(|part| part == "..") {
            return Err(format!(
                "enclave `{enclave}` must be an absolute path like /packing_cell/intake"
            ));
        }
        let missing = |why: String| {
            if enforce {
                Err(format!("{why} (ROS_SECURITY_STRATEGY=Enforce refuses to start without it; `packing keystore` makes a keystore)"))
            } else {
                Ok(Security::PermissiveWithout(format!(
                    "{why}: running WITHOUT security (ROS_SECURITY_STRATEGY=Permissive)"
                )))
            }
        };
        let Some(keystore) = var("ROS_SECURITY_KEYSTORE").filter(|k| !k.trim().is_empty()) else {
            return missing("ROS_SECURITY_ENABLE=true but ROS_SECURITY_KEYSTORE is not set".into());
        };
        let dir = keystore::enclave_dir(&PathBuf::from(keystore), &enclave);
        let absent: Vec<&str> = ENCLAVE_FILES
            .iter()
            .copied()
            .filter(|file| !dir.join(file).is_file())
            .collect();
        if !absent.is_empty() {
            return missing(format!(
                "enclave {enclave}: {} lacks {}",
                dir.display(),
                absent.join(", ")
            ));
        }
        Ok(Security::Enclave { enclave, dir })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn security(pairs: &[(&str, String)], enclave: Option<&str>) -> Result<Security, String> {
        Security::from_vars(
            |key| {
                pairs
                    .iter()
                    .find(|(k, _)| *k == key)
                    .map(|(_, v)| v.clone())
            },
            enclave,
        )
    }

    fn keystore_with(enclave: &str) -> tempfile::TempDir {
        let keystore = tempfile::tempdir().unwrap();
        let dir = keystore.path().join("enclaves").join(enclave);
        std::fs::create_dir_all(&dir).unwrap();
        for file in ENCLAVE_FILES {
            std::fs::write(dir.join(file), "x").unwrap();
        }
        keystore
    }

    /// Security enabled, with `keystore`.
    fn enabled_in(keystore: &tempfile::TempDir) -> Vec<(&'static str, String)> {
        vec![
            ("ROS_SECURITY_ENABLE", "true".to_string()),
            (
                "ROS_SECURITY_KEYSTORE",
                keystore.path().display().to_string(),
            ),
        ]
    }

    #[test]
    fn off_unless_enabled() {
        assert_eq!(security(&[], Some("/a")), Ok(Security::Off));
        let off = [("ROS_SECURITY_ENABLE", "false".to_string())];
        assert_eq!(security(&off, None), Ok(Security::Off));
    }

    #[test]
    fn the_enclave_folder_is_found_and_the_override_wins() {
        let keystore = keystore_with("packing_cell/intake");
        let vars = enabled_in(&keystore);
        let found = security(&vars, Some("/packing_cell/intake")).unwrap();
        assert_eq!(
            found,
            Security::Enclave {
                enclave: "/packing_cell/intake".into(),
                dir: keystore.path().join("enclaves/packing_cell/intake"),
            }
        );
        let mut overridden = vars.to_vec();
        overridden.push((
            "ROS_SECURITY_ENCLAVE_OVERRIDE",
            "/packing_cell/intake".into(),
        ));
        assert_eq!(security(&overridden, Some("/elsewhere")).unwrap(), found);
    }

    #[test]
    fn enforce_refuses_missing_files_and_permissive_warns() {
        let keystore = keystore_with("packing_cell/intake");
        let vars = enabled_in(&keystore);
        let refused = security(&vars, Some("/packing_cell/planner")).unwrap_err();
        assert!(refused.contains("lacks identity_ca.cert.pem"), "{refused}");
        assert!(refused.contains("Enforce"), "{refused}");
        let mut permissive = vars.to_vec();
        permissive.push(("ROS_SECURITY_STRATEGY", "Permissive".into()));
        assert!(matches!(
            security(&permissive, Some("/packing_cell/planner")),
            Ok(Security::PermissiveWithout(_))
        ));
        let no_keystore = [("ROS_SECURITY_ENABLE", "true".to_string())];
        assert!(security(&no_keystore, None)
            .unwrap_err()
            .contains("ROS_SECURITY_KEYSTORE"));
        let mut bad = vars.to_vec();
        bad.push(("ROS_SECURITY_STRATEGY", "Sometimes".into()));
        assert!(security(&bad, None)
            .unwrap_err()
            .contains("Enforce or Permissive"));
        assert!(security(&vars, Some("relative"))
            .unwrap_err()
            .contains("absolute"));
    }
}
