//! `metadata.yaml`, the file rosbag2 writes beside the storage files (format version 5, which
//! every rosbag2 release since Humble and PyPI `rosbags` read).

use serde::{Deserialize, Serialize};
use std::path::Path;

pub const METADATA_FILE: &str = "metadata.yaml";
pub const VERSION: u32 = 5;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetadataFile {
    pub rosbag2_bagfile_information: BagInfo,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BagInfo {
    pub version: u32,
    pub storage_identifier: String,
    pub duration: Nanoseconds,
    pub starting_time: NanosecondsSinceEpoch,
    pub message_count: u64,
    pub topics_with_message_count: Vec<TopicWithCount>,
    #[serde(default)]
    pub compression_format: String,
    #[serde(default)]
    pub compression_mode: String,
    pub relative_file_paths: Vec<String>,
    #[serde(default)]
    pub files: Vec<FileInfo>,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Nanoseconds {
    pub nanoseconds: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NanosecondsSinceEpoch {
    pub nanoseconds_since_epoch: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicWithCount {
    pub topic_metadata: TopicMetadata,
    pub message_count: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicMetadata {
    pub name: String,
    /// `package/msg/Name`.
    #[serde(rename = "type")]
    pub type_name: String,
    pub serialization_format: String,
    /// A YAML list of QoS profiles, as a string (rosbag2 stores it so).
    #[serde(default)]
    pub offered_qos_profiles: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileInfo {
    pub path: String,
    pub starting_time: NanosecondsSinceEpoch,
    pub duration: Nanoseconds,
    pub message_count: u64,
}

impl FileInfo {
    /// The entry of the MCAP file at `path` holding `count` messages logged from `first` to `last` (ns).
    pub fn new(path: &Path, first: u64, last: u64, count: u64) -> FileInfo {
        FileInfo {
            path: path
                .file_name()
                .unwrap_or_default()
                .to_string_lossy()
                .into_owned(),
            starting_time: NanosecondsSinceEpoch {
                nanoseconds_since_epoch: first,
            },
            duration: Nanoseconds {
                nanoseconds: last.saturating_sub(first),
            },
            message_count: count,
        }
    }
}

impl MetadataFile {
    pub fn read(dir: &Path) -> anyhow::Result<MetadataFile> {
        let path = dir.join(METADATA_FILE);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| anyhow::anyhow!("{}: cannot read: {e}", path.display()))?;
        serde_yaml::from_str(&text)
            .map_err(|e| anyhow::anyhow!("{}: not rosbag2 metadata: {e}", path.display()))
    }

    /// Writes `metadata.yaml` atomically (a temporary file renamed over it).
    pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
        let path = dir.join(METADATA_FILE);
        let tmp = dir.join(".metadata.yaml.tmp");
        let text = serde_yaml::to_string(self)?;
        std::fs::write(&tmp, text)
            .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", tmp.display()))?;
        std::fs::rename(&tmp, &path)
            .map_err(|e| anyhow::anyhow!("{}: cannot write: {e}", path.display()))?;
        Ok(())
    }
}

/// The QoS rosbag2 records for a reliable publisher (`offered_qos_profiles`), as YAML text.
pub fn qos_yaml(reliable: bool, transient_local: bool, depth: u32) -> String {
    format!(
        "- history: 1\n  depth: {depth}\n  reliability: {}\n  durability: {}\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false\n",
        if reliable { 1 } else { 2 },
        if transient_local { 1 } else { 2 },
    )
}
