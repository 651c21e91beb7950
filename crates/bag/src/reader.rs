//! Reading bags back: every message of every MCAP file of a bag directory, in file order, with
//! its topic and type. Files cut short by a crash are read up to the damage (the last complete
//! chunk), and the damage is reported, not fatal.

use crate::metadata::MetadataFile;
use crate::writer::TopicSpec;
use anyhow::{Context as _, Result};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq)]
pub struct BagMessage {
    pub topic: String,
    /// `package/msg/Name`, from the channel's schema.
    pub type_name: String,
    pub log_time: u64,
    pub publish_time: u64,
    /// CDR bytes with their encapsulation header.
    pub data: Vec<u8>,
}

/// What one MCAP file gave.
#[derive(Debug, Clone)]
pub struct FileRead {
    pub path: PathBuf,
    pub messages: Vec<BagMessage>,
    /// Topics in order of first appearance (from the summary when there is one, else from the
    /// channels the messages name).
    pub topics: Vec<TopicSpec>,
    /// The file has a summary section and footer (it was closed properly).
    pub has_summary: bool,
    /// Where reading stopped early, and why.
    pub damage: Option<String>,
}

/// The storage files of a bag directory: those `metadata.yaml` names that exist, then any other
/// `.mcap` file there (a crash can leave files the metadata does not know yet), in split order.
pub fn storage_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut files: Vec<PathBuf> = Vec::new();
    if let Ok(meta) = MetadataFile::read(dir) {
        for f in &meta.rosbag2_bagfile_information.relative_file_paths {
            let name = Path::new(f).file_name().unwrap_or_default();
            let path = dir.join(name);
            if path.exists() && !files.contains(&path) {
                files.push(path);
            }
        }
    }
    let mut others: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("{}: cannot list the bag directory", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "mcap") && !files.contains(p))
        .collect();
    others.sort_by_key(|p| (split_index(p), p.clone()));
    files.extend(others);
    Ok(files)
}

/// `name_12.mcap` -> 12 (files without an index sort first).
fn split_index(path: &Path) -> u64 {
    path.file_stem()
        .and_then(|s| s.to_str())
        .and_then(|s| s.rsplit('_').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0)
}

fn spec_of(channel: &mcap::Channel) -> TopicSpec {
    TopicSpec {
        name: channel.topic.clone(),
        type_name: channel
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default(),
        definition: channel
            .schema
            .as_ref()
            .map(|s| String::from_utf8_lossy(&s.data).into_owned())
            .unwrap_or_default(),
        qos: channel
            .metadata
            .get("offered_qos_profiles")
            .cloned()
            .unwrap_or_default(),
    }
}

/// Reads one MCAP file, tolerating a cut-off end.
pub fn read_file(path: &Path) -> Result<FileRead> {
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    read_bytes(path, &bytes)
}

/// The most a chunk may claim to hold uncompressed: the `mcap` reader allocates what a chunk
/// header claims, so a corrupt header would abort the process instead of failing the read.
const MAX_CHUNK_UNCOMPRESSED: u64 = 256 << 20;

/// How much of `bytes` the `mcap` reader may be given: the whole records from the start, up to a
/// cut-off end or the first chunk whose header claims an impossible size (with what is wrong).
fn readable_prefix(bytes: &[u8]) -> (usize, Option<String>) {
    const MAGIC: usize = 8;
    const CHUNK: u8 = 0x06;
    let u64_at = |at: usize| -> Option<u64> {
        Some(u64::from_le_bytes(bytes.get(at..at + 8)?.try_into().ok()?))
    };
    let mut at = MAGIC;
    while at + 9 <= bytes.len() {
        let (opcode, Some(len)) = (bytes[at], u64_at(at + 1)) else {
            break;
        };
        let body = at + 9;
        let Some(end) = usize::try_from(len).ok().and_then(|l| body.checked_add(l)) else {
            break;
        };
        if opcode == CHUNK {
            // Chunk: message start time, end time, then the uncompressed size.
            if let Some(size) = u64_at(body + 16) {
                if size > MAX_CHUNK_UNCOMPRESSED || size > 4096 * len.max(1) {
                    let why = format!(
                        "a chunk at byte {at} claims {size} bytes uncompressed from {len}: corrupt"
                    );
                    return (at, Some(why));
                }
            }
        }
        if end > bytes.len() {
            break;
        }
        at = end;
    }
    // A cut-off last record (or trailing bytes after the footer) is left to the reader.
    match at {
        at if at + 9 > bytes.len() => (bytes.len(), None),
        at => (at, None),
    }
}

pub(crate) fn read_bytes(path: &Path, bytes: &[u8]) -> Result<FileRead> {
    let (readable, corrupt) = readable_prefix(bytes);
    let bytes = &bytes[..readable];
    let summary = match corrupt {
        None => mcap::Summary::read(bytes).ok().flatten(),
        Some(_) => None,
    };
    let mut topics: Vec<TopicSpec> = Vec::new();
    if let Some(s) = &summary {
        let mut channels: Vec<_> = s.channels.values().collect();
        channels.sort_by_key(|c| c.id);
        topics.extend(channels.into_iter().map(|c| spec_of(c)));
    }
    let mut messages = Vec::new();
    let mut damage = None;
    // Every record's length is bounded, so a corrupt one is an error, not a huge allocation.
    let options = mcap::sans_io::LinearReaderOptions::default()
        .with_skip_end_magic(true)
        .with_record_length_limit(MAX_CHUNK_UNCOMPRESSED as usize);
    let stream = mcap::io::MessageReader::new_with_options(std::io::Cursor::new(bytes), options);
    {
        {
            for item in stream {
                match item {
                    Ok(m) => {
                        if !topics.iter().any(|t| t.name == m.channel.topic) {
                            topics.push(spec_of(&m.channel));
                        }
                        messages.push(BagMessage {
                            topic: m.channel.topic.clone(),
                            type_name: m
                                .channel
                                .schema
                                .as_ref()
                                .map(|s| s.name.clone())
                                .unwrap_or_default(),
                            log_time: m.log_time,
                            publish_time: m.publish_time,
                            data: m.data.into_owned(),
                        });
                    }
                    Err(e) => {
                        damage = Some(format!("stopped after {} messages: {e}", messages.len()));
                        break;
                    }
                }
            }
        }
    }
    if let Some(corrupt) = corrupt {
        damage = Some(match damage {
            Some(d) => format!("{corrupt}; {d}"),
            None => corrupt,
        });
    }
    if summary.is_none() && damage.is_none() {
        damage = Some("no summary section (the writer did not close the file)".into());
    }
    Ok(FileRead {
        path: path.to_path_buf(),
        messages,
        topics,
        has_summary: summary.is_some(),
        damage,
    })
}

/// Every storage file of a bag directory, read.
pub fn read_bag(dir: &Path) -> Result<Vec<FileRead>> {
    storage_files(dir)?.iter().map(|p| read_file(p)).collect()
}

/// Every message of a bag, in file order then as written.
pub fn messages(dir: &Path) -> Result<Vec<BagMessage>> {
    Ok(read_bag(dir)?
        .into_iter()
        .flat_map(|f| f.messages)
        .collect())
}

/// The bag directories under `root` (itself included): folders with `metadata.yaml` or `.mcap`
/// files, sorted by path.
pub fn find_bags(root: &Path) -> Result<Vec<PathBuf>> {
    let mut found = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let entries =
            std::fs::read_dir(&dir).with_context(|| format!("{}: cannot list", dir.display()))?;
        let mut is_bag = false;
        for e in entries.filter_map(|e| e.ok()) {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p
                .file_name()
                .is_some_and(|n| n == crate::metadata::METADATA_FILE)
                || p.extension().is_some_and(|e| e == "mcap")
            {
                is_bag = true;
            }
        }
        if is_bag {
            found.push(dir);
        }
    }
    found.sort();
    Ok(found)
}
