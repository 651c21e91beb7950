//! Derives `config/people_faces.json` from the BoxED scenes: for each product, the share of
//! people's releases with each of its body axes up ([`placement::people_faces`]).
//!
//! `cargo run --release -p arm_bench --bin people_faces -- [DATASET] > config/people_faces.json`
//! (DATASET: default `$BOXED_DATASET`, else `shared/boxed/Dataset` here or above).

use arm_bench::replay::body_rotation;
use boxed::dataset::{self, LoadOptions};
use placement::people_faces::PeopleFaces;

fn main() -> anyhow::Result<()> {
    let dir = match std::env::args_os().nth(1) {
        Some(d) => d.into(),
        None => dataset::default_dir().ok_or_else(|| {
            anyhow::anyhow!("no BoxED dataset: give its folder, or set BOXED_DATASET")
        })?,
    };
    let scenes = dataset::load_dataset(&dir, LoadOptions::default())?;
    let releases = scenes.iter().flat_map(|s| {
        s.placements
            .iter()
            .map(|p| (p.name.clone(), body_rotation(&p.name, &p.place)))
    });
    let faces = PeopleFaces::count(releases);
    eprintln!(
        "{} releases of {} products in {} scenes",
        faces.releases.values().sum::<usize>(),
        faces.releases.len(),
        scenes.len()
    );
    println!("{}", serde_json::to_string_pretty(&faces)?);
    Ok(())
}
