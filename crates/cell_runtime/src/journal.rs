//! A node's durable state as an append-only JSON-lines file: each record is written and fsynced
//! before the node acts on it, so a kill -9 at any moment loses nothing acknowledged. A torn last
//! line (the crash came mid-write, before the fsync) is dropped on opening; a line that does not
//! parse is skipped and reported. [`Journal::rewrite`] compacts: the live records go to a new
//! file, fsynced, renamed over the old one, so a crash leaves the old log or the new, never a mix.

use serde::de::DeserializeOwned;
use serde::Serialize;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::marker::PhantomData;
use std::path::{Path, PathBuf};

/// What opening found besides the records: lines it had to skip, with why.
pub type Skipped = Vec<String>;

pub struct Journal<T> {
    path: PathBuf,
    file: File,
    /// Lines in the file, live or not.
    lines: usize,
    record: PhantomData<fn(T)>,
}

impl<T: Serialize + DeserializeOwned> Journal<T> {
    /// Opens (creating) `dir/file_name` and reads every record in it, oldest first.
    pub fn open(dir: &Path, file_name: &str) -> anyhow::Result<(Journal<T>, Vec<T>, Skipped)> {
        std::fs::create_dir_all(dir)
            .map_err(|e| anyhow::anyhow!("cannot create state directory {}: {e}", dir.display()))?;
        let path = dir.join(file_name);
        let bytes = match std::fs::read(&path) {
            Ok(bytes) => bytes,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
            Err(e) => anyhow::bail!("cannot read {}: {e}", path.display()),
        };
        let complete = bytes.iter().rposition(|b| *b == b'\n').map_or(0, |i| i + 1);
        let mut skipped = Vec::new();
        if complete < bytes.len() {
            skipped.push(format!(
                "{}: dropped a torn last record ({} bytes)",
                path.display(),
                bytes.len() - complete
            ));
        }
        let mut records = Vec::new();
        let mut lines = 0;
        for (number, line) in bytes[..complete].split(|b| *b == b'\n').enumerate() {
            if line.is_empty() {
                continue;
            }
            lines += 1;
            match serde_json::from_slice::<T>(line) {
                Ok(record) => records.push(record),
                Err(e) => skipped.push(format!("{}:{}: {e}", path.display(), number + 1)),
            }
        }
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|e| anyhow::anyhow!("cannot open {}: {e}", path.display()))?;
        // Cut a torn tail so the next record starts on a line of its own.
        file.set_len(complete as u64)?;
        let journal = Journal {
            path,
            file,
            lines,
            record: PhantomData,
        };
        Ok((journal, records, skipped))
    }

    /// Appends and fsyncs: when this returns Ok the record survives any crash.
    pub fn append(&mut self, record: &T) -> anyhow::Result<()> {
        let mut line = serde_json::to_vec(record)?;
        line.push(b'\n');
        self.file
            .write_all(&line)
            .and_then(|()| self.file.sync_data())
            .map_err(|e| anyhow::anyhow!("cannot write {}: {e}", self.path.display()))?;
        self.lines += 1;
        Ok(())
    }

    /// Replaces the file by `records` (new file, fsync, rename, fsync of the folder).
    pub fn rewrite<'a>(&mut self, records: impl IntoIterator<Item = &'a T>) -> anyhow::Result<()>
    where
        T: 'a,
    {
        let mut text = Vec::new();
        let mut lines = 0;
        for record in records {
            serde_json::to_writer(&mut text, record)?;
            text.push(b'\n');
            lines += 1;
        }
        let fresh = self.path.with_extension("compacting");
        let context =
            |e: std::io::Error| anyhow::anyhow!("cannot compact {}: {e}", self.path.display());
        let mut file = File::create(&fresh).map_err(context)?;
        file.write_all(&text)
            .and_then(|()| file.sync_all())
            .map_err(context)?;
        std::fs::rename(&fresh, &self.path).map_err(context)?;
        if let Some(dir) = self.path.parent() {
            File::open(dir)
                .and_then(|d| d.sync_all())
                .map_err(context)?;
        }
        self.file = OpenOptions::new()
            .append(true)
            .open(&self.path)
            .map_err(context)?;
        self.lines = lines;
        Ok(())
    }

    /// Lines in the file (live records and ones replaced since the last rewrite).
    pub fn lines(&self) -> usize {
        self.lines
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("journal_{}_{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    #[test]
    fn records_survive_reopening_and_a_torn_tail_is_dropped() {
        let dir = scratch("torn");
        let (mut journal, records, _) = Journal::<Vec<u32>>::open(&dir, "log.jsonl").unwrap();
        assert!(records.is_empty());
        journal.append(&vec![1]).unwrap();
        journal.append(&vec![2, 3]).unwrap();
        drop(journal);
        let mut file = OpenOptions::new()
            .append(true)
            .open(dir.join("log.jsonl"))
            .unwrap();
        file.write_all(b"[4, 5").unwrap();
        drop(file);
        let (mut journal, records, skipped) = Journal::<Vec<u32>>::open(&dir, "log.jsonl").unwrap();
        assert_eq!(records, [vec![1], vec![2, 3]]);
        assert_eq!(skipped.len(), 1, "{skipped:?}");
        journal.append(&vec![6]).unwrap();
        drop(journal);
        let (_, records, skipped) = Journal::<Vec<u32>>::open(&dir, "log.jsonl").unwrap();
        assert_eq!(records, [vec![1], vec![2, 3], vec![6]]);
        assert!(skipped.is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_rewrite_keeps_only_what_it_is_given() {
        let dir = scratch("rewrite");
        let (mut journal, _, _) = Journal::<u32>::open(&dir, "log.jsonl").unwrap();
        for i in 0..5 {
            journal.append(&i).unwrap();
        }
        journal.rewrite(&[3, 4]).unwrap();
        assert_eq!(journal.lines(), 2);
        journal.append(&5).unwrap();
        drop(journal);
        let (_, records, _) = Journal::<u32>::open(&dir, "log.jsonl").unwrap();
        assert_eq!(records, [3, 4, 5]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
