//! `packing bag info DIR`: what a bag holds (files, time span, topics with types and counts,
//! chunk compression), from the MCAP summaries when the files have them, else by reading.

use crate::metadata::MetadataFile;
use crate::reader::storage_files;
use anyhow::{Context as _, Result};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

#[derive(Debug, Clone, PartialEq)]
pub struct TopicCount {
    pub name: String,
    pub type_name: String,
    pub messages: u64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct FileSummary {
    pub name: String,
    pub bytes: u64,
    pub messages: u64,
    pub chunks: usize,
    /// Chunk compression seen (`zstd`, `lz4`, `` for none).
    pub compression: Vec<String>,
    pub has_summary: bool,
    pub damage: Option<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct BagInfo {
    pub has_metadata: bool,
    pub files: Vec<FileSummary>,
    pub topics: Vec<TopicCount>,
    pub messages: u64,
    pub start_ns: u64,
    pub end_ns: u64,
}

pub fn info(dir: &Path) -> Result<BagInfo> {
    let has_metadata = MetadataFile::read(dir).is_ok();
    let mut files = Vec::new();
    let mut topics: Vec<TopicCount> = Vec::new();
    let (mut start, mut end) = (u64::MAX, 0u64);
    let add = |topics: &mut Vec<TopicCount>, name: &str, ty: &str, n: u64| match topics
        .iter_mut()
        .find(|t| t.name == name)
    {
        Some(t) => t.messages += n,
        None => topics.push(TopicCount {
            name: name.into(),
            type_name: ty.into(),
            messages: n,
        }),
    };
    for path in storage_files(dir)? {
        let bytes =
            std::fs::read(&path).with_context(|| format!("{}: cannot read", path.display()))?;
        let name = path
            .file_name()
            .unwrap_or_default()
            .to_string_lossy()
            .into_owned();
        let summary = mcap::Summary::read(&bytes).ok().flatten();
        let mut file = FileSummary {
            name,
            bytes: bytes.len() as u64,
            messages: 0,
            chunks: 0,
            compression: Vec::new(),
            has_summary: summary.is_some(),
            damage: None,
        };
        match summary
            .as_ref()
            .and_then(|s| s.stats.clone().map(|st| (s, st)))
        {
            Some((s, stats)) => {
                file.messages = stats.message_count;
                file.chunks = s.chunk_indexes.len();
                for c in &s.chunk_indexes {
                    if !file.compression.contains(&c.compression) {
                        file.compression.push(c.compression.clone());
                    }
                }
                if stats.message_count > 0 {
                    start = start.min(stats.message_start_time);
                    end = end.max(stats.message_end_time);
                }
                let mut ids: Vec<_> = s.channels.keys().copied().collect();
                ids.sort();
                for id in ids {
                    let c = &s.channels[&id];
                    let ty = c.schema.as_ref().map(|s| s.name.as_str()).unwrap_or("");
                    let n = stats.channel_message_counts.get(&id).copied().unwrap_or(0);
                    add(&mut topics, &c.topic, ty, n);
                }
            }
            None => {
                let read = crate::reader::read_bytes(&path, &bytes)?;
                file.messages = read.messages.len() as u64;
                file.damage = read.damage.clone();
                let mut counts: BTreeMap<&str, u64> = BTreeMap::new();
                for m in &read.messages {
                    start = start.min(m.log_time);
                    end = end.max(m.log_time);
                    *counts.entry(&m.topic).or_default() += 1;
                }
                for t in &read.topics {
                    add(
                        &mut topics,
                        &t.name,
                        &t.type_name,
                        counts.get(t.name.as_str()).copied().unwrap_or(0),
                    );
                }
            }
        }
        files.push(file);
    }
    let messages = files.iter().map(|f| f.messages).sum();
    if messages == 0 {
        start = 0;
    }
    Ok(BagInfo {
        has_metadata,
        files,
        topics,
        messages,
        start_ns: start,
        end_ns: end,
    })
}

impl std::fmt::Display for BagInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let bytes: u64 = self.files.iter().map(|f| f.bytes).sum();
        let mut out = String::new();
        let _ = writeln!(out, "Files:             {}", self.files.len());
        let _ = writeln!(out, "Bag size:          {:.1} KiB", bytes as f64 / 1024.0);
        let _ = writeln!(out, "Storage id:        mcap");
        let _ = writeln!(
            out,
            "Duration:          {:.3} s",
            self.end_ns.saturating_sub(self.start_ns) as f64 * 1e-9
        );
        let _ = writeln!(out, "Start:             {} ns", self.start_ns);
        let _ = writeln!(out, "End:               {} ns", self.end_ns);
        let _ = writeln!(out, "Messages:          {}", self.messages);
        let _ = writeln!(out, "Topic information:");
        for t in &self.topics {
            let _ = writeln!(
                out,
                "  Topic: {} | Type: {} | Count: {} | Serialization Format: cdr",
                t.name, t.type_name, t.messages
            );
        }
        for file in &self.files {
            let compression: Vec<&str> = file
                .compression
                .iter()
                .map(|c| if c.is_empty() { "none" } else { c.as_str() })
                .collect();
            let _ = writeln!(
                out,
                "  File: {} | {} bytes | {} messages | {} chunks ({}){}",
                file.name,
                file.bytes,
                file.messages,
                file.chunks,
                if compression.is_empty() {
                    "-".into()
                } else {
                    compression.join(", ")
                },
                match (&file.damage, file.has_summary) {
                    (Some(d), _) => format!(" | DAMAGED: {d}; run `packing bag repair`"),
                    (None, false) => " | no summary; run `packing bag repair`".into(),
                    _ => String::new(),
                }
            );
        }
        if !self.has_metadata {
            let _ = writeln!(out, "metadata.yaml is missing: run `packing bag repair`");
        }
        f.write_str(out.trim_end())
    }
}
