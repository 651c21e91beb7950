//! `packing keystore`: SROS2 keystores for a secure cell (`launch_scripts/cell.sh --secure`).

use anyhow::Context as _;
use chrono::{DateTime, NaiveDate, Utc};
use clap::{Args, Subcommand};
use keystore::{Policy, Validity};
use std::path::PathBuf;

#[derive(Args)]
pub struct KeystoreArgs {
    #[command(subcommand)]
    command: KeystoreCommand,
}

#[derive(Subcommand)]
enum KeystoreCommand {
    /// Make a keystore: a CA (identities and permissions) and the signed governance.
    Create {
        dir: PathBuf,
        /// Also make every enclave of the policy.
        #[arg(long)]
        enclaves: bool,
        #[command(flatten)]
        options: EnclaveOptions,
    },
    /// Make (or make anew) enclaves: a key, an identity from the keystore's CA, and the
    /// signed permissions the policy gives the enclave.
    Enclave {
        dir: PathBuf,
        /// Enclave paths, e.g. /packing_cell/intake (see `--all`).
        enclaves: Vec<String>,
        /// Every enclave of the policy.
        #[arg(long)]
        all: bool,
        #[command(flatten)]
        options: EnclaveOptions,
    },
}

#[derive(Args)]
struct EnclaveOptions {
    /// SROS2 policy XML; default: the cell's own (config/security/policy.xml, built in).
    #[arg(long)]
    policy: Option<PathBuf>,
    /// Certificates and permissions hold from this time (YYYY-MM-DD or RFC 3339, UTC);
    /// default: an hour ago.
    #[arg(long, value_parser = utc_time)]
    valid_from: Option<DateTime<Utc>>,
    /// ... until this time; default: ten years on.
    #[arg(long, value_parser = utc_time)]
    valid_until: Option<DateTime<Utc>>,
}

impl EnclaveOptions {
    fn policy(&self) -> anyhow::Result<Policy> {
        let text = match &self.policy {
            Some(path) => std::fs::read_to_string(path)
                .with_context(|| format!("cannot read the policy {}", path.display()))?,
            None => keystore::CELL_POLICY.to_string(),
        };
        Ok(Policy::parse(&text)?)
    }

    fn validity(&self) -> Validity {
        let default = Validity::from_now(10);
        Validity {
            not_before: self.valid_from.unwrap_or(default.not_before),
            not_after: self.valid_until.unwrap_or(default.not_after),
        }
    }
}

fn utc_time(text: &str) -> Result<DateTime<Utc>, String> {
    if let Ok(time) = DateTime::parse_from_rfc3339(text) {
        return Ok(time.with_timezone(&Utc));
    }
    NaiveDate::parse_from_str(text, "%Y-%m-%d")
        .ok()
        .and_then(|day| day.and_hms_opt(0, 0, 0))
        .map(|time| time.and_utc())
        .ok_or_else(|| format!("`{text}` is not a date (YYYY-MM-DD) or an RFC 3339 time"))
}

pub fn run(args: KeystoreArgs) -> anyhow::Result<()> {
    match args.command {
        KeystoreCommand::Create {
            dir,
            enclaves,
            options,
        } => {
            let policy = options.policy()?;
            keystore::create(&dir, &options.validity())?;
            println!("keystore {}", dir.display());
            if enclaves {
                let all: Vec<String> = policy.enclaves.iter().map(|e| e.path.clone()).collect();
                make_enclaves(&dir, &all, &policy, &options)?;
            }
            Ok(())
        }
        KeystoreCommand::Enclave {
            dir,
            enclaves,
            all,
            options,
        } => {
            let policy = options.policy()?;
            let enclaves = if all {
                policy.enclaves.iter().map(|e| e.path.clone()).collect()
            } else if enclaves.is_empty() {
                anyhow::bail!("name the enclaves to make (e.g. /packing_cell/intake), or --all");
            } else {
                enclaves
            };
            make_enclaves(&dir, &enclaves, &policy, &options)
        }
    }
}

fn make_enclaves(
    dir: &std::path::Path,
    enclaves: &[String],
    policy: &Policy,
    options: &EnclaveOptions,
) -> anyhow::Result<()> {
    let validity = options.validity();
    for enclave in enclaves {
        let folder = keystore::create_enclave(dir, enclave, policy, &validity)
            .with_context(|| format!("enclave {enclave}"))?;
        println!("enclave {enclave}: {}", folder.display());
    }
    Ok(())
}
