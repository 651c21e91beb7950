//! Keys, certificates and S/MIME signatures, with OpenSSL. Keys are EC P-256 and private keys
//! unencrypted PKCS#8: the only kinds RustDDS 0.15 reads.

use crate::documents::Validity;
use openssl::asn1::Asn1Time;
use openssl::bn::{BigNum, MsbOption};
use openssl::ec::{EcGroup, EcKey};
use openssl::error::ErrorStack;
use openssl::hash::MessageDigest;
use openssl::nid::Nid;
use openssl::pkcs7::{Pkcs7, Pkcs7Flags};
use openssl::pkey::{PKey, Private};
use openssl::stack::Stack;
use openssl::x509::extension::{
    AuthorityKeyIdentifier, BasicConstraints, KeyUsage, SubjectKeyIdentifier,
};
use openssl::x509::{X509Builder, X509NameBuilder, X509};

pub type Key = PKey<Private>;

pub fn new_key() -> Result<Key, ErrorStack> {
    let group = EcGroup::from_curve_name(Nid::X9_62_PRIME256V1)?;
    PKey::from_ec_key(EcKey::generate(&group)?)
}

pub fn key_pem(key: &Key) -> Result<Vec<u8>, ErrorStack> {
    key.private_key_to_pem_pkcs8()
}

/// A self-signed certificate authority named `common_name`.
pub fn certificate_authority(
    key: &Key,
    common_name: &str,
    validity: &Validity,
) -> Result<X509, ErrorStack> {
    let mut builder = certificate(key, common_name, validity)?;
    let name = subject(common_name)?;
    builder.set_issuer_name(&name)?;
    builder.append_extension(BasicConstraints::new().critical().ca().build()?)?;
    builder.append_extension(
        KeyUsage::new()
            .critical()
            .key_cert_sign()
            .crl_sign()
            .digital_signature()
            .build()?,
    )?;
    let identifier = SubjectKeyIdentifier::new().build(&builder.x509v3_context(None, None))?;
    builder.append_extension(identifier)?;
    builder.sign(key, MessageDigest::sha256())?;
    Ok(builder.build())
}

/// A participant's identity certificate, subject `CN=<common_name>`, signed by the CA.
pub fn identity(
    key: &Key,
    common_name: &str,
    validity: &Validity,
    ca_key: &Key,
    ca: &X509,
) -> Result<X509, ErrorStack> {
    let mut builder = certificate(key, common_name, validity)?;
    builder.set_issuer_name(ca.subject_name())?;
    builder.append_extension(BasicConstraints::new().critical().build()?)?;
    builder.append_extension(
        KeyUsage::new()
            .critical()
            .digital_signature()
            .key_agreement()
            .build()?,
    )?;
    let authority = AuthorityKeyIdentifier::new()
        .keyid(false)
        .build(&builder.x509v3_context(Some(ca), None))?;
    builder.append_extension(authority)?;
    builder.sign(ca_key, MessageDigest::sha256())?;
    Ok(builder.build())
}

fn certificate(
    key: &Key,
    common_name: &str,
    validity: &Validity,
) -> Result<X509Builder, ErrorStack> {
    let mut builder = X509Builder::new()?;
    builder.set_version(2)?;
    let mut serial = BigNum::new()?;
    serial.rand(63, MsbOption::MAYBE_ZERO, false)?;
    let serial = serial.to_asn1_integer()?;
    builder.set_serial_number(&serial)?;
    let name = subject(common_name)?;
    builder.set_subject_name(&name)?;
    builder.set_pubkey(key)?;
    let not_before = Asn1Time::from_unix(validity.not_before.timestamp())?;
    let not_after = Asn1Time::from_unix(validity.not_after.timestamp())?;
    builder.set_not_before(&not_before)?;
    builder.set_not_after(&not_after)?;
    Ok(builder)
}

fn subject(common_name: &str) -> Result<openssl::x509::X509Name, ErrorStack> {
    let mut name = X509NameBuilder::new()?;
    name.append_entry_by_nid(Nid::COMMONNAME, common_name)?;
    Ok(name.build())
}

/// `document` signed by `signer` as S/MIME (`openssl smime -sign -text`): what DDS Security
/// reads as governance.p7s and permissions.p7s.
pub fn sign_smime(document: &[u8], signer: &X509, key: &Key) -> Result<Vec<u8>, ErrorStack> {
    let flags = Pkcs7Flags::TEXT | Pkcs7Flags::DETACHED;
    let no_extra_certificates: Stack<X509> = Stack::new()?;
    let signed = Pkcs7::sign(signer, key, &no_extra_certificates, document, flags)?;
    signed.to_smime(document, flags)
}

#[cfg(test)]
mod tests {
    use super::*;
    use openssl::x509::store::X509StoreBuilder;
    use openssl::x509::X509StoreContext;

    fn verifies(certificate: &X509, ca: &X509) -> bool {
        let mut store = X509StoreBuilder::new().unwrap();
        store.add_cert(ca.clone()).unwrap();
        let store = store.build();
        let mut context = X509StoreContext::new().unwrap();
        context
            .init(&store, certificate, &Stack::new().unwrap(), |c| {
                c.verify_cert()
            })
            .unwrap()
    }

    #[test]
    fn an_identity_verifies_against_its_ca_only() {
        let validity = Validity::from_now(1);
        let (ca_key, other_key, key) = (new_key().unwrap(), new_key().unwrap(), new_key().unwrap());
        let ca = certificate_authority(&ca_key, "cell CA", &validity).unwrap();
        let other = certificate_authority(&other_key, "cell CA", &validity).unwrap();
        let intake = identity(&key, "/packing_cell/intake", &validity, &ca_key, &ca).unwrap();
        assert!(verifies(&intake, &ca));
        assert!(!verifies(&intake, &other));
        assert!(key_pem(&key)
            .unwrap()
            .starts_with(b"-----BEGIN PRIVATE KEY-----"));
    }

    #[test]
    fn a_signed_document_verifies_and_keeps_its_text() {
        let validity = Validity::from_now(1);
        let key = new_key().unwrap();
        let ca = certificate_authority(&key, "cell CA", &validity).unwrap();
        let smime = sign_smime(b"<dds/>\n", &ca, &key).unwrap();
        let (signed, content) = Pkcs7::from_smime(&smime).unwrap();
        let content = content.unwrap();
        let mut store = X509StoreBuilder::new().unwrap();
        store.add_cert(ca.clone()).unwrap();
        let mut out = Vec::new();
        signed
            .verify(
                &Stack::new().unwrap(),
                &store.build(),
                Some(&content),
                Some(&mut out),
                Pkcs7Flags::TEXT,
            )
            .unwrap();
        // S/MIME text mode signs the text with CRLF line ends.
        assert_eq!(out, b"<dds/>\r\n");
    }
}
