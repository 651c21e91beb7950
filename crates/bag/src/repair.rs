//! `packing bag repair DIR`: makes a bag whose writer died (SIGKILL, power loss) readable again.
//! Each MCAP file without a summary is read up to its last complete chunk and rewritten with a
//! summary and footer (through a temporary file, renamed over the original); then
//! `metadata.yaml` is rebuilt from what the files actually hold.

use crate::metadata::FileInfo;
use crate::reader::{read_file, storage_files, FileRead};
use crate::writer::{metadata_for, McapFile, TopicSpec, WriterOptions};
use anyhow::{bail, Context as _, Result};
use std::path::{Path, PathBuf};

#[derive(Debug, Clone, PartialEq)]
pub struct FileRepair {
    pub path: PathBuf,
    pub messages: u64,
    /// The file had to be rewritten (it had no summary or was cut short).
    pub rewritten: bool,
    pub damage: Option<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct RepairReport {
    pub files: Vec<FileRepair>,
    pub messages: u64,
}

impl std::fmt::Display for RepairReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for file in &self.files {
            let name = file.path.file_name().unwrap_or_default().to_string_lossy();
            match (&file.damage, file.rewritten) {
                (Some(d), true) => writeln!(f, "{name}: rewrote {} messages ({d})", file.messages)?,
                _ => writeln!(f, "{name}: intact, {} messages", file.messages)?,
            }
        }
        write!(f, "metadata.yaml rewritten: {} messages", self.messages)
    }
}

/// Repairs the bag in `dir` in place.
pub fn repair(dir: &Path) -> Result<RepairReport> {
    let files = storage_files(dir)?;
    if files.is_empty() {
        bail!("{}: no .mcap file to repair", dir.display());
    }
    let mut topics: Vec<(TopicSpec, u64)> = Vec::new();
    let mut infos = Vec::new();
    let mut report = Vec::new();
    for path in files {
        let read = read_file(&path)?;
        for m in &read.messages {
            match topics.iter_mut().find(|(t, _)| t.name == m.topic) {
                Some((_, count)) => *count += 1,
                None => {
                    let spec = read.topics.iter().find(|t| t.name == m.topic).cloned();
                    topics.push((spec.unwrap_or_default_for(m), 1));
                }
            }
        }
        for t in &read.topics {
            if !topics.iter().any(|(s, _)| s.name == t.name) {
                topics.push((t.clone(), 0));
            }
        }
        let rewritten = !read.has_summary || read.damage.is_some();
        if rewritten {
            rewrite(&read)?;
        }
        infos.push(file_info(&read));
        report.push(FileRepair {
            path: path.clone(),
            messages: read.messages.len() as u64,
            rewritten,
            damage: read.damage.clone(),
        });
    }
    let topics_meta = topics
        .iter()
        .map(|(spec, count)| spec.with_count(*count))
        .collect();
    let meta = metadata_for(topics_meta, infos);
    meta.write(dir)?;
    Ok(RepairReport {
        messages: meta.rosbag2_bagfile_information.message_count,
        files: report,
    })
}

trait OrDefault {
    fn unwrap_or_default_for(self, m: &crate::reader::BagMessage) -> TopicSpec;
}

impl OrDefault for Option<TopicSpec> {
    fn unwrap_or_default_for(self, m: &crate::reader::BagMessage) -> TopicSpec {
        self.unwrap_or_else(|| TopicSpec {
            name: m.topic.clone(),
            type_name: m.type_name.clone(),
            definition: String::new(),
            qos: String::new(),
        })
    }
}

fn file_info(read: &FileRead) -> FileInfo {
    let first = read.messages.iter().map(|m| m.log_time).min().unwrap_or(0);
    let last = read.messages.iter().map(|m| m.log_time).max().unwrap_or(0);
    FileInfo::new(&read.path, first, last, read.messages.len() as u64)
}

/// Writes what was recovered to `<file>.repair`, then renames it over the original.
fn rewrite(read: &FileRead) -> Result<()> {
    let tmp = read.path.with_extension("mcap.repair");
    let mut out = McapFile::create(&tmp, &WriterOptions::default())?;
    for m in &read.messages {
        let index = read
            .topics
            .iter()
            .position(|t| t.name == m.topic)
            .expect("every message's topic is listed");
        out.write(
            index,
            &read.topics[index],
            m.log_time,
            m.publish_time,
            &m.data,
        )?;
    }
    out.finish()?;
    std::fs::rename(&tmp, &read.path).with_context(|| {
        format!(
            "{}: cannot replace with the repaired file",
            read.path.display()
        )
    })?;
    Ok(())
}
