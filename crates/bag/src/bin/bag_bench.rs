//! Writer throughput: MB/s and messages/s through [`bag::BagWriter`] for 1 KB and 1 MB
//! messages, for each chunk compression, into a temporary directory (removed afterwards).
//!
//!   bag_bench \[TOTAL_MB\]      (default 512 MB per case)
//!
//! Payloads are pseudo-random bytes with a repeated pattern every other KB: half compressible,
//! so neither compressor gets a free ride.

use bag::{BagWriter, Compression, TopicSpec, WriterOptions};
use std::time::Instant;

fn payload(size: usize, seed: u64) -> Vec<u8> {
    let mut x = seed | 1;
    let mut v = Vec::with_capacity(size);
    v.extend_from_slice(&bag::cdr::CDR_LE_HEADER);
    while v.len() < size {
        if (v.len() / 1024) % 2 == 0 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            v.push(x as u8);
        } else {
            v.push((v.len() % 251) as u8);
        }
    }
    v
}

fn main() -> anyhow::Result<()> {
    let total_mb: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(512);
    let root = std::env::temp_dir().join(format!("bag_bench_{}", std::process::id()));
    println!("| message | compression | messages | MB | s | MB/s | messages/s | on disk MB |");
    println!("|---|---|---|---|---|---|---|---|");
    for (label, size) in [("1 KB", 1024usize), ("1 MB", 1024 * 1024)] {
        let count = (total_mb * 1024 * 1024 / size as u64).max(1);
        let messages: Vec<Vec<u8>> = (0..16).map(|i| payload(size, 7 + i)).collect();
        for (name, compression) in [
            ("none", Compression::None),
            ("lz4", Compression::Lz4),
            ("zstd", Compression::Zstd),
        ] {
            let dir = root.join(format!("{}_{name}", size));
            let mut w = BagWriter::create(
                &dir,
                WriterOptions {
                    compression,
                    ..Default::default()
                },
            )?;
            let t = w.add_topic(TopicSpec {
                name: "/bench".into(),
                type_name: "std_msgs/msg/ByteMultiArray".into(),
                definition: "byte[] data".into(),
                qos: String::new(),
            });
            let start = Instant::now();
            for i in 0..count {
                w.write(t, 1 + i, &messages[(i % 16) as usize])?;
            }
            let summary = w.finish()?;
            let secs = start.elapsed().as_secs_f64();
            assert_eq!(summary.messages, count);
            let disk: u64 = std::fs::read_dir(&dir)?
                .filter_map(|e| e.ok()?.metadata().ok())
                .map(|m| m.len())
                .sum();
            let mb = (count * size as u64) as f64 / 1e6;
            println!(
                "| {label} | {name} | {count} | {mb:.0} | {secs:.2} | {:.0} | {:.0} | {:.0} |",
                mb / secs,
                count as f64 / secs,
                disk as f64 / 1e6
            );
            std::fs::remove_dir_all(&dir)?;
        }
    }
    let _ = std::fs::remove_dir_all(&root);
    Ok(())
}
