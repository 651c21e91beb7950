//! SROS2 keystores for the packing cell, laid out as `ros2 security create_keystore` and
//! `create_enclave` make them, so ROS 2 tools and DDS implementations read them alike:
//!
//! ```text
//! KEYSTORE/public/{ca,identity_ca,permissions_ca}.cert.pem
//! KEYSTORE/private/{ca,identity_ca,permissions_ca}.key.pem       (0600)
//! KEYSTORE/enclaves/governance.{xml,p7s}
//! KEYSTORE/enclaves/<enclave path>/{identity_ca.cert.pem, cert.pem, key.pem,
//!     permissions_ca.cert.pem, governance.p7s, permissions.xml, permissions.p7s}
//! ```
//!
//! One CA is both the identity and the permissions CA (as SROS2 makes it); an enclave's
//! permissions come from its entry in a policy file (`policy`).

pub mod documents;
pub mod pki;
pub mod policy;

pub use documents::Validity;
pub use policy::{Policy, PolicyError};

use openssl::x509::X509;
use std::path::{Path, PathBuf};

/// The cell's own policy (`config/security/policy.xml`), built in so an installed `packing`
/// makes enclaves without the source tree.
pub const CELL_POLICY: &str = include_str!("../../../config/security/policy.xml");

/// The files DDS Security reads from an enclave folder (RustDDS's and SROS2's names).
pub const ENCLAVE_FILES: [&str; 6] = [
    "identity_ca.cert.pem",
    "cert.pem",
    "key.pem",
    "permissions_ca.cert.pem",
    "governance.p7s",
    "permissions.p7s",
];

#[derive(Debug, thiserror::Error)]
pub enum KeystoreError {
    #[error("{0}")]
    Policy(#[from] PolicyError),
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("OpenSSL: {0}")]
    OpenSsl(#[from] openssl::error::ErrorStack),
    #[error("{0}")]
    Invalid(String),
}

const CA_NAME: &str = "packing cell CA";

/// Makes a new keystore in `dir` (created if missing): the CA and the signed governance.
/// Refuses a folder that already holds a keystore: its CA signs every enclave made so far.
pub fn create(dir: &Path, validity: &Validity) -> Result<(), KeystoreError> {
    if dir.join("public/ca.cert.pem").exists() {
        return Err(KeystoreError::Invalid(format!(
            "{} already holds a keystore (its CA signed the enclaves there); remove it to start anew",
            dir.display()
        )));
    }
    let key = pki::new_key()?;
    let ca = pki::certificate_authority(&key, CA_NAME, validity)?;
    let ca_pem = ca.to_pem()?;
    let key_pem = pki::key_pem(&key)?;
    for name in ["ca", "identity_ca", "permissions_ca"] {
        write(&dir.join(format!("public/{name}.cert.pem")), &ca_pem)?;
        write_private(&dir.join(format!("private/{name}.key.pem")), &key_pem)?;
    }
    let governance = documents::governance_xml();
    write(&dir.join("enclaves/governance.xml"), governance.as_bytes())?;
    write(
        &dir.join("enclaves/governance.p7s"),
        &pki::sign_smime(governance.as_bytes(), &ca, &key)?,
    )?;
    Ok(())
}

/// Makes (or makes anew) the enclave `enclave` (`/packing_cell/intake`) of the keystore in
/// `dir`: a key, an identity certificate `CN=<enclave>` from the keystore's CA, and the
/// permissions its entry in `policy` gives, signed. Returns the enclave's folder.
pub fn create_enclave(
    dir: &Path,
    enclave: &str,
    policy: &Policy,
    validity: &Validity,
) -> Result<PathBuf, KeystoreError> {
    let rules = policy.enclave(enclave)?.dds_rules();
    if validity.not_after <= validity.not_before {
        return Err(KeystoreError::Invalid(
            "the validity ends before it starts".into(),
        ));
    }
    let ca = X509::from_pem(&read(&dir.join("public/identity_ca.cert.pem"))?)?;
    let ca_key = openssl::pkey::PKey::private_key_from_pem(&read(
        &dir.join("private/identity_ca.key.pem"),
    )?)?;
    let permissions_ca_pem = read(&dir.join("public/permissions_ca.cert.pem"))?;
    let permissions_ca = X509::from_pem(&permissions_ca_pem)?;
    let permissions_key = openssl::pkey::PKey::private_key_from_pem(&read(
        &dir.join("private/permissions_ca.key.pem"),
    )?)?;
    let governance = read(&dir.join("enclaves/governance.p7s"))?;

    let folder = enclave_dir(dir, enclave);
    let key = pki::new_key()?;
    let certificate = pki::identity(&key, enclave, validity, &ca_key, &ca)?;
    let subject = format!("CN={enclave}");
    let permissions = documents::permissions_xml(enclave, &subject, &rules, validity);
    let signed = pki::sign_smime(permissions.as_bytes(), &permissions_ca, &permissions_key)?;
    write(&folder.join("identity_ca.cert.pem"), &ca.to_pem()?)?;
    write(&folder.join("permissions_ca.cert.pem"), &permissions_ca_pem)?;
    write(&folder.join("governance.p7s"), &governance)?;
    write(&folder.join("cert.pem"), &certificate.to_pem()?)?;
    write_private(&folder.join("key.pem"), &pki::key_pem(&key)?)?;
    write(&folder.join("permissions.xml"), permissions.as_bytes())?;
    write(&folder.join("permissions.p7s"), &signed)?;
    Ok(folder)
}

/// The folder of `enclave` in the keystore `dir`: `dir/enclaves/packing_cell/intake`.
pub fn enclave_dir(dir: &Path, enclave: &str) -> PathBuf {
    dir.join("enclaves").join(enclave.trim_start_matches('/'))
}

fn read(path: &Path) -> Result<Vec<u8>, KeystoreError> {
    std::fs::read(path).map_err(|source| KeystoreError::Io {
        path: path.to_path_buf(),
        source,
    })
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), KeystoreError> {
    write_with_mode(path, bytes, 0o644)
}

/// A private key: readable by its owner only.
fn write_private(path: &Path, bytes: &[u8]) -> Result<(), KeystoreError> {
    write_with_mode(path, bytes, 0o600)
}

/// Writes a new file (an old one is replaced, so its mode cannot linger), making its folder.
fn write_with_mode(path: &Path, bytes: &[u8], mode: u32) -> Result<(), KeystoreError> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    let io = |source| KeystoreError::Io {
        path: path.to_path_buf(),
        source,
    };
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).map_err(io)?;
    }
    let _ = std::fs::remove_file(path);
    let mut file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .mode(mode)
        .open(path)
        .map_err(io)?;
    file.write_all(bytes).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_enclave_of_the_cell_policy_is_made() {
        let dir = tempfile::tempdir().unwrap();
        let validity = Validity::from_now(1);
        create(dir.path(), &validity).unwrap();
        let policy = Policy::parse(CELL_POLICY).unwrap();
        for enclave in &policy.enclaves {
            let folder = create_enclave(dir.path(), &enclave.path, &policy, &validity).unwrap();
            for file in ENCLAVE_FILES {
                assert!(folder.join(file).is_file(), "{}/{file}", folder.display());
            }
        }
        let key = dir.path().join("enclaves/packing_cell/intake/key.pem");
        use std::os::unix::fs::PermissionsExt;
        assert_eq!(
            std::fs::metadata(key).unwrap().permissions().mode() & 0o777,
            0o600
        );
    }

    #[test]
    fn a_keystore_is_not_overwritten_and_unknown_enclaves_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let validity = Validity::from_now(1);
        create(dir.path(), &validity).unwrap();
        let again = create(dir.path(), &validity).unwrap_err();
        assert!(
            again.to_string().contains("already holds a keystore"),
            "{again}"
        );
        let policy = Policy::parse(CELL_POLICY).unwrap();
        let unknown = create_enclave(dir.path(), "/elsewhere", &policy, &validity).unwrap_err();
        assert!(
            unknown.to_string().contains("no enclave /elsewhere"),
            "{unknown}"
        );
        let missing = create_enclave(
            &dir.path().join("nothing"),
            "/packing_cell/intake",
            &policy,
            &validity,
        );
        assert!(matches!(missing, Err(KeystoreError::Io { .. })));
    }
}
