//! The bag writer: a rosbag2 bag directory with MCAP files (`ros2` profile, `ros2msg` schemas,
//! `cdr` messages), chunked and compressed, split by size or duration, and `metadata.yaml`.
//!
//! Durability: [`BagWriter::flush`] closes the current chunk and hands it to the OS, so a process
//! killed afterwards (even with SIGKILL) leaves every message up to that flush readable by a
//! linear MCAP reader; [`crate::repair`] then restores the summary and `metadata.yaml`.

use crate::metadata::{
    BagInfo, FileInfo, MetadataFile, Nanoseconds, NanosecondsSinceEpoch, TopicMetadata,
    TopicWithCount, VERSION,
};
use anyhow::{anyhow, bail, Context as _, Result};
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compression {
    None,
    Zstd,
    Lz4,
}

impl std::str::FromStr for Compression {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "" | "none" => Ok(Compression::None),
            "zstd" => Ok(Compression::Zstd),
            "lz4" => Ok(Compression::Lz4),
            other => Err(format!(
                "compression `{other}` is not one of: none, zstd, lz4"
            )),
        }
    }
}

#[derive(Debug, Clone)]
pub struct WriterOptions {
    pub compression: Compression,
    /// Target uncompressed chunk size, bytes.
    pub chunk_size: u64,
    /// Start a new file when the current one reaches this many bytes.
    pub split_size: Option<u64>,
    /// Start a new file when the current one spans this many nanoseconds of log time.
    pub split_duration: Option<u64>,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            compression: Compression::Zstd,
            chunk_size: 1024 * 1024,
            split_size: None,
            split_duration: None,
        }
    }
}

/// A topic as the bag declares it.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicSpec {
    pub name: String,
    /// `package/msg/Name`.
    pub type_name: String,
    /// The full `ros2msg` definition text (with dependencies).
    pub definition: String,
    /// `offered_qos_profiles` YAML text (may be empty).
    pub qos: String,
}

impl TopicSpec {
    /// The spec of a generated message type.
    pub fn of<T: packing_msgs::RosMessage>(name: &str, qos: &str) -> TopicSpec {
        TopicSpec {
            name: name.to_string(),
            type_name: T::ros_name(),
            definition: T::DEFINITION.to_string(),
            qos: qos.to_string(),
        }
    }
}

/// Index of a topic added to a [`BagWriter`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicId(pub usize);

/// A `Write + Seek` that knows how many bytes it has taken.
struct Counted {
    inner: BufWriter<File>,
    position: u64,
    /// The furthest byte written, shared with [`McapFile`] (the writer seeks back to fill in
    /// chunk lengths).
    size: Arc<AtomicU64>,
}

impl Write for Counted {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.position += n as u64;
        if self.position > self.size.load(Ordering::Relaxed) {
            self.size.store(self.position, Ordering::Relaxed);
        }
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl Seek for Counted {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.position = self.inner.seek(pos)?;
        Ok(self.position)
    }
}

/// One MCAP file being written.
pub(crate) struct McapFile {
    writer: mcap::Writer<Counted>,
    pub(crate) path: PathBuf,
    size: Arc<AtomicU64>,
    channels: Vec<Option<u16>>,
    sequences: Vec<u32>,
    pub(crate) first: Option<u64>,
    pub(crate) last: u64,
    pub(crate) count: u64,
}

impl McapFile {
    pub(crate) fn create(path: &Path, options: &WriterOptions) -> Result<McapFile> {
        let file =
            File::create(path).with_context(|| format!("{}: cannot create", path.display()))?;
        let compression = match options.compression {
            Compression::None => None,
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
        };
        let size = Arc::new(AtomicU64::new(0));
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library("packing-cell bag (mcap-rust)")
            .compression(compression)
            .chunk_size(Some(options.chunk_size.max(1024)))
            // One worker per chunk is enough here: two cores are shared by the whole cell.
            .compression_threads(0)
            // zstd level 1: about the ratio of the default level 3 on bag data, and faster.
            .compression_level(if options.compression == Compression::Zstd {
                1
            } else {
                0
            })
            .create(Counted {
                inner: BufWriter::with_capacity(1 << 20, file),
                position: 0,
                size: size.clone(),
            })
            .with_context(|| format!("{}: cannot start MCAP", path.display()))?;
        Ok(McapFile {
            writer,
            path: path.to_path_buf(),
            size,
            channels: Vec::new(),
            sequences: Vec::new(),
            first: None,
            last: 0,
            count: 0,
        })
    }

    fn channel(&mut self, id: usize, spec: &TopicSpec) -> Result<u16> {
        if self.channels.len() <= id {
            self.channels.resize(id + 1, None);
            self.sequences.resize(id + 1, 0);
        }
        if let Some(c) = self.channels[id] {
            return Ok(c);
        }
        let schema =
            self.writer
                .add_schema(&spec.type_name, "ros2msg", spec.definition.as_bytes())?;
        let mut metadata = BTreeMap::new();
        metadata.insert("offered_qos_profiles".to_string(), spec.qos.clone());
        let channel = self
            .writer
            .add_channel(schema, &spec.name, "cdr", &metadata)?;
        self.channels[id] = Some(channel);
        Ok(channel)
    }

    pub(crate) fn write(
        &mut self,
        id: usize,
        spec: &TopicSpec,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<()> {
        let channel_id = self.channel(id, spec)?;
        let sequence = self.sequences[id];
        self.writer.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id,
                sequence,
                log_time,
                publish_time,
            },
            data,
        )?;
        self.sequences[id] = sequence.wrapping_add(1);
        self.first = Some(self.first.map_or(log_time, |f| f.min(log_time)));
        self.last = self.last.max(log_time);
        self.count += 1;
        Ok(())
    }

    pub(crate) fn flush(&mut self) -> Result<()> {
        self.writer
            .flush()
            .with_context(|| format!("{}: cannot flush", self.path.display()))
    }

    /// Bytes handed to the file so far (the open chunk is not counted).
    pub(crate) fn size(&mut self) -> u64 {
        self.size.load(Ordering::Relaxed)
    }

    pub(crate) fn finish(mut self) -> Result<FileInfo> {
        self.writer
            .finish()
            .with_context(|| format!("{}: cannot write the MCAP summary", self.path.display()))?;
        let mut inner = self.writer.into_inner();
        inner.flush()?;
        let file = inner.inner.into_inner().map_err(|e| anyhow!("{e}"))?;
        file.sync_data().ok();
        let first = self.first.unwrap_or(0);
        Ok(FileInfo::new(&self.path, first, self.last, self.count))
    }
}

/// What a closed bag holds.
#[derive(Debug, Clone, PartialEq)]
pub struct BagSummary {
    pub dir: PathBuf,
    pub messages: u64,
    pub files: Vec<String>,
    pub per_topic: Vec<(String, u64)>,
}

/// Writes one rosbag2 bag directory.
pub struct BagWriter {
    dir: PathBuf,
    stem: String,
    options: WriterOptions,
    topics: Vec<(TopicSpec, u64)>,
    current: Option<McapFile>,
    closed: Vec<FileInfo>,
}

impl BagWriter {
    /// Creates `dir` (which must not hold a bag yet); files are named `<dir name>_<i>.mcap`.
    pub fn create(dir: &Path, options: WriterOptions) -> Result<BagWriter> {
        if dir.join(crate::metadata::METADATA_FILE).exists() {
            bail!("{}: already holds a bag", dir.display());
        }
        std::fs::create_dir_all(dir)
            .with_context(|| format!("{}: cannot create the bag directory", dir.display()))?;
        let stem = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .filter(|n| !n.is_empty() && n != "." && n != "..")
            .unwrap_or_else(|| "bag".into());
        Ok(BagWriter {
            dir: dir.to_path_buf(),
            stem,
            options,
            topics: Vec::new(),
            current: None,
            closed: Vec::new(),
        })
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Declares a topic (idempotent by name).
    pub fn add_topic(&mut self, spec: TopicSpec) -> TopicId {
        if let Some(i) = self.topics.iter().position(|(t, _)| t.name == spec.name) {
            return TopicId(i);
        }
        self.topics.push((spec, 0));
        TopicId(self.topics.len() - 1)
    }

    fn file_path(&self, index: usize) -> PathBuf {
        self.dir.join(format!("{}_{index}.mcap", self.stem))
    }

    /// Writes one message (CDR bytes with their header); `log_time` in ns since the epoch.
    pub fn write(&mut self, topic: TopicId, log_time: u64, data: &[u8]) -> Result<()> {
        self.write_with_publish_time(topic, log_time, log_time, data)
    }

    pub fn write_with_publish_time(
        &mut self,
        topic: TopicId,
        log_time: u64,
        publish_time: u64,
        data: &[u8],
    ) -> Result<()> {
        if topic.0 >= self.topics.len() {
            bail!("topic id {} was not added", topic.0);
        }
        if let Some(file) = &mut self.current {
            let too_big = self
                .options
                .split_size
                .is_some_and(|limit| file.size() >= limit);
            let too_long = self.options.split_duration.is_some_and(|limit| {
                file.first
                    .is_some_and(|first| log_time.saturating_sub(first) >= limit)
            });
            if too_big || too_long {
                self.close_file()?;
            }
        }
        let next_path = self.file_path(self.closed.len());
        let file = match &mut self.current {
            Some(file) => file,
            none => none.insert(McapFile::create(&next_path, &self.options)?),
        };
        let (spec, count) = &mut self.topics[topic.0];
        file.write(topic.0, spec, log_time, publish_time, data)
            .with_context(|| format!("{}: cannot write", file.path.display()))?;
        *count += 1;
        Ok(())
    }

    /// Closes the open chunk and hands it to the OS: readable after a crash from here on.
    pub fn flush(&mut self) -> Result<()> {
        match &mut self.current {
            Some(file) => file.flush(),
            None => Ok(()),
        }
    }

    fn close_file(&mut self) -> Result<()> {
        if let Some(file) = self.current.take() {
            self.closed.push(file.finish()?);
            self.write_metadata()?;
        }
        Ok(())
    }

    fn metadata(&self) -> MetadataFile {
        let topics = self
            .topics
            .iter()
            .map(|(spec, count)| spec.with_count(*count))
            .collect();
        metadata_for(topics, self.closed.clone())
    }

    fn write_metadata(&self) -> Result<()> {
        self.metadata().write(&self.dir)
    }

    /// Finishes the last file and writes `metadata.yaml`.
    pub fn finish(mut self) -> Result<BagSummary> {
        self.close_file()?;
        // A bag that got no message still gets a metadata file (and no storage file).
        self.write_metadata()?;
        Ok(BagSummary {
            dir: self.dir.clone(),
            messages: self.topics.iter().map(|(_, c)| c).sum(),
            files: self.closed.iter().map(|f| f.path.clone()).collect(),
            per_topic: self
                .topics
                .iter()
                .map(|(t, c)| (t.name.clone(), *c))
                .collect(),
        })
    }
}

/// `metadata.yaml` contents for these topics and files.
impl TopicSpec {
    /// The topic as `metadata.yaml` lists it, with how many messages it holds.
    pub(crate) fn with_count(&self, count: u64) -> TopicWithCount {
        TopicWithCount {
            topic_metadata: TopicMetadata {
                name: self.name.clone(),
                type_name: self.type_name.clone(),
                serialization_format: "cdr".into(),
                offered_qos_profiles: self.qos.clone(),
            },
            message_count: count,
        }
    }
}

pub(crate) fn metadata_for(topics: Vec<TopicWithCount>, files: Vec<FileInfo>) -> MetadataFile {
    let with_messages: Vec<&FileInfo> = files.iter().filter(|f| f.message_count > 0).collect();
    let start = with_messages
        .iter()
        .map(|f| f.starting_time.nanoseconds_since_epoch)
        .min()
        .unwrap_or(0);
    let end = with_messages
        .iter()
        .map(|f| f.starting_time.nanoseconds_since_epoch + f.duration.nanoseconds)
        .max()
        .unwrap_or(0);
    MetadataFile {
        rosbag2_bagfile_information: BagInfo {
            version: VERSION,
            storage_identifier: "mcap".into(),
            duration: Nanoseconds {
                nanoseconds: end.saturating_sub(start),
            },
            starting_time: NanosecondsSinceEpoch {
                nanoseconds_since_epoch: start,
            },
            message_count: topics.iter().map(|t| t.message_count).sum(),
            topics_with_message_count: topics,
            // Compression is inside the MCAP chunks, which rosbag2 does not list here.
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: files.iter().map(|f| f.path.clone()).collect(),
            files,
        },
    }
}
