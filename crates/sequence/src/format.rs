//! The model file: one versioned JSON file that holds a trained [`Model`], its reading
//! (checked: names must be states, tables must fit) and writing, and the migration of older
//! versions.
//!
//! # Format (`format: "packing-sequence-model"`, `version: 5`)
//! ```text
//! {
//!   "format": "packing-sequence-model", "version": 5,
//!   "params":   { support_threshold, beam_width, chunk, max_levels, choice: {pair_prior,
//!                 next_prior, pos_prior, rate_prior, bins, l2, max_iter} },
//!   "training": { source, sequences, participants, items },
//!   "states":   ["start", "002 masterchef can", ...],          // chain states, start first
//!   "objects":  [{ name, sequences, items, mean_position }],   // per object, sorted by name
//!   "pairs":    [{ from, to, count, support, probability }],   // the kept chain transitions
//!   "choice":   { weights: { <feature>: w },                   // see features::FEATURES
//!                 layout_weights: { <feature>: w },            // optional: orders with a layout
//!                 precedes, next, next2: [{ from, to, count }],
//!                 positions: [{ name, bins }], rate_pos: [{ name, bins: [[available, chosen]] }],
//!                 rate_packed, rate_left, rate_last: [{ from, to, available, chosen }],
//!                 rate_last_pos: [first half, second half: [{ from, to, available, chosen }]] }
//! }
//! ```
//! `mean_position` is the mean of position / (length - 1) over the object's items (0 = packed
//! first); it orders the `frequency` baseline and the search fallback. Real numbers are written
//! with nine significant digits. A reader rejects another `format`, a newer `version`, names
//! that are not states or objects, and tables that do not fit the parameters.
//!
//! # Versions
//! - Version 1 stored fitted choice weights without count tables; its `choice` section does
//!   not parse here (retrain the model).
//! - Version 2 introduced the count tables.
//! - Version 3 added the table `rate_last_pos` and the weights of [`V3_WEIGHTS`]. A version-2
//!   file is upgraded on reading: the table is empty and the new weights are 0, which is
//!   exactly the version-2 model.
//! - Version 4 added the attribute features ([`v4_weights`]); an older file is upgraded with
//!   those weights 0. Attributes themselves are not in the file: a loaded model takes them from
//!   the built-in catalog, and [`Model::with_catalog`] from the catalog the cell runs with.
//! - Version 5 added the layout features ([`v5_weights`]); an older file is upgraded with those
//!   weights 0, and plans as it did with or without a layout.

use crate::attributes::Attributes;
use crate::chain::{Catalog, Chain, Pair, START};
use crate::choice::{ChoiceModel, ChoiceParams};
use crate::features::{ATTRIBUTE_FEATURES, D, FEATURES, LAYOUT_AT};
use crate::model::{Model, ObjectStats, TrainParams, TrainingSummary};
use crate::table::Table;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub const FORMAT: &str = "packing-sequence-model";
/// The version written; every version from 2 up to it is read.
pub const VERSION: u32 = 5;
/// The choice-model weights that version 3 added (0 in an upgraded version-2 file).
pub const V3_WEIGHTS: [&str; 3] = ["rate_last_pos", "pair_min", "rate_left_max"];
/// Version 4 added the attribute features: the weights from `a_volume` to `a_like_last` (0 in
/// an upgraded file, which is then exactly the older model).
pub fn v4_weights() -> &'static [&'static str] {
    &FEATURES[ATTRIBUTE_FEATURES..LAYOUT_AT]
}
/// Version 5 added the layout features ([`crate::layout::LAYOUT_FEATURES`]; 0 in an upgraded
/// file).
pub fn v5_weights() -> &'static [&'static str] {
    &FEATURES[LAYOUT_AT..]
}

/// A model file that cannot be read or written, or is not a model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{path}: cannot read or write: {error}")]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },
    #[error("{path}: malformed model file: {error}")]
    Json {
        path: PathBuf,
        error: serde_json::Error,
    },
    #[error("{path}: {what}")]
    Invalid { path: PathBuf, what: String },
}

impl Model {
    /// The default model: `config/model.json`, trained on the shared BoxED scenes, embedded.
    pub fn builtin() -> Model {
        Self::from_json(include_str!("../../../config/model.json"))
            .expect("config/model.json is a valid model (checked by a unit test)")
    }

    /// Reads a model file; errors name the file.
    pub fn load(path: &Path) -> Result<Model, ModelError> {
        let text = std::fs::read_to_string(path).map_err(|error| ModelError::Io {
            path: path.to_path_buf(),
            error,
        })?;
        Self::from_json(&text).map_err(|e| match e {
            ModelError::Json { error, .. } => ModelError::Json {
                path: path.to_path_buf(),
                error,
            },
            ModelError::Invalid { what, .. } => ModelError::Invalid {
                path: path.to_path_buf(),
                what,
            },
            other => other,
        })
    }

    /// Parses a model file's text (errors carry an empty path).
    pub fn from_json(text: &str) -> Result<Model, ModelError> {
        let file: ModelFile = serde_json::from_str(text).map_err(|error| ModelError::Json {
            path: PathBuf::new(),
            error,
        })?;
        Model::try_from(file).map_err(|what| ModelError::Invalid {
            path: PathBuf::new(),
            what,
        })
    }

    /// The model file's text (pretty JSON, one trailing newline).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&ModelFile::from(self))
            .expect("a model file has string keys and plain values, so it always serialises")
            + "\n"
    }

    /// Writes [`Model::to_json`] to `path`.
    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        std::fs::write(path, self.to_json()).map_err(|error| ModelError::Io {
            path: path.to_path_buf(),
            error,
        })
    }
}

/// The file as written: names instead of indices, non-zero counts only.
#[derive(Serialize, Deserialize)]
pub(crate) struct ModelFile {
    format: String,
    version: u32,
    params: TrainParams,
    training: TrainingSummary,
    states: Vec<String>,
    objects: Vec<ObjectStats>,
    pairs: Vec<Pair>,
    choice: ChoiceFile,
}

#[derive(Serialize, Deserialize)]
struct ChoiceFile {
    /// One weight per feature (see `features::FEATURES`) ...
    weights: BTreeMap<String, f64>,
    /// ... and for orders with a known layout, when trained on layouts (version 5).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    layout_weights: Option<BTreeMap<String, f64>>,
    /// Orders in which `from`'s first copy precedes `to`'s (non-zero counts only).
    precedes: Vec<Count>,
    /// Transitions `from -> to` (`from` may be `start`).
    next: Vec<Count>,
    /// `from` two steps before `to` (`start` = none).
    next2: Vec<Count>,
    /// Per object, its items at each progress bin.
    positions: Vec<Positions>,
    /// Choice steps: per object and progress bin, `[available, chosen]`.
    rate_pos: Vec<RatePos>,
    /// Choice steps with `from` already packed: `to` available / chosen.
    rate_packed: Vec<Rate>,
    /// Choice steps with `from` still left: `to` available / chosen.
    rate_left: Vec<Rate>,
    /// Choice steps right after `from` (`start` first): `to` available / chosen.
    rate_last: Vec<Rate>,
    /// As `rate_last`, in the first and the second half of the order (version 3).
    #[serde(default)]
    rate_last_pos: Vec<Vec<Rate>>,
}

#[derive(Serialize, Deserialize)]
struct RatePos {
    name: String,
    bins: Vec<[u32; 2]>,
}

#[derive(Serialize, Deserialize)]
struct Rate {
    from: String,
    to: String,
    available: u32,
    chosen: u32,
}

#[derive(Serialize, Deserialize)]
struct Count {
    from: String,
    to: String,
    count: u32,
}

#[derive(Serialize, Deserialize)]
struct Positions {
    name: String,
    bins: Vec<u32>,
}

fn round(x: f64) -> f64 {
    // Nine significant digits keep the file readable and diffs small.
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let s = format!("{x:.8e}");
    s.parse().unwrap_or(x)
}

impl From<&Model> for ModelFile {
    fn from(m: &Model) -> ModelFile {
        let n = m.catalog.len();
        let state_name = |s: usize| {
            if s == START {
                "start".to_string()
            } else {
                m.catalog.names[s - 1].clone()
            }
        };
        let table = |t: &Table<u32>, from: &dyn Fn(usize) -> String| {
            t.cells()
                .into_iter()
                .filter(|e| e.2 > 0)
                .map(|(r, o, count)| Count {
                    from: from(r),
                    to: m.catalog.names[o].clone(),
                    count,
                })
                .collect()
        };
        let c = &m.choice;
        let bins = c.params.bins.max(1);
        // Rows `rows` of `t` (a block of `rate_last_pos`, or all of another table).
        let rates =
            |t: &Table<[u32; 2]>, rows: std::ops::Range<usize>, from: &dyn Fn(usize) -> String| {
                t.cells()
                    .into_iter()
                    .filter(|e| e.2[0] > 0 && rows.contains(&e.0))
                    .map(|(r, o, [available, chosen])| Rate {
                        from: from(r - rows.start),
                        to: m.catalog.names[o].clone(),
                        available,
                        chosen,
                    })
                    .collect()
            };
        let named = |w: [f64; D]| -> BTreeMap<String, f64> {
            FEATURES
                .iter()
                .zip(w)
                .map(|(k, v)| (k.to_string(), round(v)))
                .collect()
        };
        let choice = ChoiceFile {
            weights: named(c.weights),
            layout_weights: c.layout_weights.map(named),
            precedes: table(&c.prec, &|r| m.catalog.names[r].clone()),
            next: table(&c.next, &state_name),
            next2: table(&c.next2, &state_name),
            positions: (0..n)
                .map(|o| Positions {
                    name: m.catalog.names[o].clone(),
                    bins: c.pos[o * bins..(o + 1) * bins].to_vec(),
                })
                .collect(),
            rate_pos: (0..n)
                .map(|o| RatePos {
                    name: m.catalog.names[o].clone(),
                    bins: c.rate_pos[o * bins..(o + 1) * bins].to_vec(),
                })
                .collect(),
            rate_packed: rates(&c.rate_packed, 0..n, &|r| m.catalog.names[r].clone()),
            rate_left: rates(&c.rate_left, 0..n, &|r| m.catalog.names[r].clone()),
            rate_last: rates(&c.rate_last, 0..n + 1, &state_name),
            rate_last_pos: (0..2)
                .map(|h| {
                    rates(
                        &c.rate_last_pos,
                        h * (n + 1)..(h + 1) * (n + 1),
                        &state_name,
                    )
                })
                .collect(),
        };
        ModelFile {
            format: FORMAT.into(),
            version: VERSION,
            params: m.params,
            training: m.training.clone(),
            states: (0..=n).map(state_name).collect(),
            objects: m
                .objects
                .iter()
                .map(|o| ObjectStats {
                    mean_position: round(o.mean_position),
                    ..o.clone()
                })
                .collect(),
            pairs: m
                .pairs
                .iter()
                .map(|p| Pair {
                    support: round(p.support),
                    probability: round(p.probability),
                    ..p.clone()
                })
                .collect(),
            choice,
        }
    }
}

impl TryFrom<ModelFile> for Model {
    type Error = String;
    /// Checks the header, upgrades an older version, then reads the states, the chain, the
    /// choice tables and the objects; the first part that does not fit is the error.
    fn try_from(f: ModelFile) -> Result<Model, String> {
        check_header(&f)?;
        let f = upgrade(f);
        let catalog = catalog_of(&f.states)?;
        let names = Names { catalog: &catalog };
        let chain = chain_of(&f.pairs, &names)?;
        let mut choice = choice_of(&f.choice, &f.params.choice, &names)?;
        let objects = objects_of(f.objects, &names)?;
        choice.key = objects.iter().map(|o| o.mean_position).collect();
        choice.set_attributes(Attributes::of_names(
            &catalog.names,
            &catalog::Catalog::builtin(),
        ));
        choice.refresh();
        Ok(Model::assemble(
            f.params, f.training, catalog, objects, f.pairs, chain, choice,
        ))
    }
}

/// Refuses another format, and a version newer than this reader's.
fn check_header(f: &ModelFile) -> Result<(), String> {
    if f.format != FORMAT {
        return Err(format!("format is {:?}, expected {FORMAT:?}", f.format));
    }
    if f.version > VERSION {
        return Err(format!(
            "version {} is newer than this reader ({VERSION})",
            f.version
        ));
    }
    Ok(())
}

/// The catalog of the file's states: `start` first, then each object once.
fn catalog_of(states: &[String]) -> Result<Catalog, String> {
    if states.first().map(String::as_str) != Some("start") {
        return Err("states must begin with \"start\"".into());
    }
    let catalog = Catalog::new(states[1..].to_vec());
    if catalog.len() + 1 != states.len() {
        return Err("states repeat a name".into());
    }
    Ok(catalog)
}

/// The file's names as indices of the catalog; `what` names the field in an error.
struct Names<'a> {
    catalog: &'a Catalog,
}

impl Names<'_> {
    /// A chain state: [`START`] or an object's index + 1.
    fn state(&self, name: &str, what: &str) -> Result<usize, String> {
        if name == "start" {
            Ok(START)
        } else {
            self.catalog
                .get(name)
                .map(|i| i + 1)
                .ok_or_else(|| format!("{what}: {name:?} is not a state"))
        }
    }

    /// An object's index.
    fn object(&self, name: &str, what: &str) -> Result<usize, String> {
        self.catalog
            .get(name)
            .ok_or_else(|| format!("{what}: {name:?} is not an object"))
    }
}

/// The chain of the file's kept transitions (from a state to an object, probability >= 0).
fn chain_of(pairs: &[Pair], names: &Names) -> Result<Chain, String> {
    let n = names.catalog.len();
    let mut weights = Vec::with_capacity(pairs.len());
    for p in pairs {
        let from = names.state(&p.from, "pairs")?;
        let to = names.state(&p.to, "pairs")?;
        if to == START || !(p.probability.is_finite() && p.probability >= 0.0) {
            return Err(format!("pairs: {} -> {} is invalid", p.from, p.to));
        }
        weights.push((from, to, p.probability));
    }
    Ok(Chain::from_weights(n + 1, &weights))
}

/// The choice model's weights and count tables (the caller derives the logs once the mean
/// positions and attributes are set).
fn choice_of(
    file: &ChoiceFile,
    params: &ChoiceParams,
    names: &Names,
) -> Result<ChoiceModel, String> {
    let mut choice = ChoiceModel::zeros(names.catalog.len(), params);
    let bins = params.bins.max(1);
    choice.weights = weights_of(&file.weights, "choice.weights")?;
    if let Some(w) = &file.layout_weights {
        choice.layout_weights = Some(weights_of(w, "choice.layout_weights")?);
    }
    read_counts(file, names, &mut choice)?;
    read_binned(file, bins, names, &mut choice)?;
    read_rates(file, names, &mut choice)?;
    Ok(choice)
}

/// The pair and transition counts: `precedes`, `next` and `next2`.
fn read_counts(file: &ChoiceFile, names: &Names, choice: &mut ChoiceModel) -> Result<(), String> {
    for c in &file.precedes {
        let a = names.object(&c.from, "choice.precedes")?;
        let b = names.object(&c.to, "choice.precedes")?;
        choice.prec.set(a, b, c.count);
    }
    for (t, what, table) in [
        (&file.next, "choice.next", &mut choice.next),
        (&file.next2, "choice.next2", &mut choice.next2),
    ] {
        for c in t {
            let s = names.state(&c.from, what)?;
            let o = names.object(&c.to, what)?;
            table.set(s, o, c.count);
        }
    }
    Ok(())
}

/// The tables with one entry per object and progress bin: `positions` (which also give each
/// object's items) and `rate_pos`.
fn read_binned(
    file: &ChoiceFile,
    bins: usize,
    names: &Names,
    choice: &mut ChoiceModel,
) -> Result<(), String> {
    // Per object, one entry per progress bin; the object's index, once the count fits.
    let binned = |name: &str, len: usize, what: &str| -> Result<usize, String> {
        let o = names.object(name, what)?;
        if len != bins {
            return Err(format!(
                "{what}: {name:?} has {len} bins, params say {bins}"
            ));
        }
        Ok(o)
    };
    for p in &file.positions {
        let o = binned(&p.name, p.bins.len(), "choice.positions")?;
        choice.pos[o * bins..(o + 1) * bins].copy_from_slice(&p.bins);
        choice.items[o] = p.bins.iter().sum();
    }
    for p in &file.rate_pos {
        let o = binned(&p.name, p.bins.len(), "choice.rate_pos")?;
        choice.rate_pos[o * bins..(o + 1) * bins].copy_from_slice(&p.bins);
    }
    Ok(())
}

/// The choice rates given another object packed or left, the last object, and the last
/// object per half of the order.
fn read_rates(file: &ChoiceFile, names: &Names, choice: &mut ChoiceModel) -> Result<(), String> {
    let n = names.catalog.len();
    for (t, what, table) in [
        (
            &file.rate_packed,
            "choice.rate_packed",
            &mut choice.rate_packed,
        ),
        (&file.rate_left, "choice.rate_left", &mut choice.rate_left),
    ] {
        for r in t {
            let a = names.object(&r.from, what)?;
            let b = names.object(&r.to, what)?;
            table.set(a, b, [r.available, r.chosen]);
        }
    }
    for r in &file.rate_last {
        let s = names.state(&r.from, "choice.rate_last")?;
        let o = names.object(&r.to, "choice.rate_last")?;
        choice.rate_last.set(s, o, [r.available, r.chosen]);
    }
    if file.rate_last_pos.len() > 2 {
        return Err("choice.rate_last_pos: more than two halves".into());
    }
    for (h, t) in file.rate_last_pos.iter().enumerate() {
        for r in t {
            let s = names.state(&r.from, "choice.rate_last_pos")?;
            let o = names.object(&r.to, "choice.rate_last_pos")?;
            choice
                .rate_last_pos
                .set(h * (n + 1) + s, o, [r.available, r.chosen]);
        }
    }
    Ok(())
}

/// Each object's statistics, in catalog order; an object the file does not list gets none
/// (mean position 0.5).
fn objects_of(listed: Vec<ObjectStats>, names: &Names) -> Result<Vec<ObjectStats>, String> {
    let mut objects = vec![None; names.catalog.len()];
    for o in listed {
        let i = names.object(&o.name, "objects")?;
        objects[i] = Some(o);
    }
    Ok(objects
        .into_iter()
        .enumerate()
        .map(|(i, o)| {
            o.unwrap_or(ObjectStats {
                name: names.catalog.names[i].clone(),
                sequences: 0,
                items: 0,
                mean_position: 0.5,
            })
        })
        .collect())
}

/// One weight per feature, from the file's map of them (`what` names it in an error).
fn weights_of(named: &BTreeMap<String, f64>, what: &str) -> Result<[f64; D], String> {
    let mut w = [0.0; D];
    for (i, k) in FEATURES.iter().enumerate() {
        w[i] = *named
            .get(*k)
            .ok_or_else(|| format!("{what}: no weight for {k:?}"))?;
    }
    Ok(w)
}

/// Brings a file of an older version up to [`VERSION`] (see the module doc).
fn upgrade(mut f: ModelFile) -> ModelFile {
    if f.version < 3 {
        // `rate_last_pos` is absent, so it reads as empty: no counts.
        for k in V3_WEIGHTS {
            f.choice.weights.entry(k.to_string()).or_insert(0.0);
        }
        f.version = 3;
    }
    if f.version < 4 {
        for k in v4_weights() {
            f.choice.weights.entry(k.to_string()).or_insert(0.0);
        }
        f.version = 4;
    }
    if f.version < 5 {
        for k in v5_weights() {
            f.choice.weights.entry(k.to_string()).or_insert(0.0);
        }
        f.version = 5;
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::tests::{strings, toy};

    #[test]
    fn a_model_round_trips_through_its_file() {
        let m = toy();
        let text = m.to_json();
        let back = Model::from_json(&text).unwrap();
        assert_eq!(back.to_json(), text);
        // Weights are written with nine significant digits: the same plans, scores within 1e-8.
        let items = strings(&["plum", "can", "box"]);
        for &method in m.methods() {
            let (a, b) = (
                back.plan_with(method, &[], &items),
                m.plan_with(method, &[], &items),
            );
            assert_eq!(a.objects, b.objects, "{method}");
            assert!(a
                .scores
                .iter()
                .zip(&b.scores)
                .all(|(x, y)| (x - y).abs() < 1e-8));
        }
    }

    #[test]
    fn reads_version_2_files() {
        // A version-2 file has no `rate_last_pos` and no weights for the version-3 features:
        // it loads, and those weights are 0.
        let mut v: serde_json::Value = serde_json::from_str(&toy().to_json()).unwrap();
        v["version"] = 2.into();
        let c = v["choice"].as_object_mut().unwrap();
        c.remove("rate_last_pos");
        let w = c["weights"].as_object_mut().unwrap();
        for k in V3_WEIGHTS.iter().chain(v4_weights()) {
            w.remove(*k);
        }
        let m = Model::from_json(&v.to_string()).unwrap();
        let d = ATTRIBUTE_FEATURES;
        assert!(m.choice.weights[d - 3..].iter().all(|&x| x == 0.0));
        assert!(m.choice.rate_last_pos.cells().iter().all(|e| e.2 == [0, 0]));
    }

    #[test]
    fn reads_version_3_files_with_the_attribute_weights_0() {
        let mut v: serde_json::Value = serde_json::from_str(&toy().to_json()).unwrap();
        v["version"] = 3.into();
        let w = v["choice"]["weights"].as_object_mut().unwrap();
        for k in v4_weights() {
            w.remove(*k);
        }
        let m = Model::from_json(&v.to_string()).unwrap();
        let d = ATTRIBUTE_FEATURES;
        assert!(m.choice.weights[d..].iter().all(|&x| x == 0.0));
        let t = toy();
        for (a, b) in m.choice.weights[..d].iter().zip(&t.choice.weights[..d]) {
            assert!((a - b).abs() <= 1e-8 * (1.0 + b.abs()), "{a} {b}");
        }
    }

    #[test]
    fn rejects_other_formats_and_bad_names() {
        let text = toy().to_json();
        let e = Model::from_json(&text.replace(FORMAT, "other")).unwrap_err();
        assert!(e.to_string().contains("format"), "{e}");
        let e = Model::from_json(&text.replace("\"version\": 5", "\"version\": 99")).unwrap_err();
        assert!(e.to_string().contains("newer"), "{e}");
        let e =
            Model::from_json(&text.replacen("\"to\": \"can\"", "\"to\": \"pear\"", 1)).unwrap_err();
        assert!(e.to_string().contains("pear"), "{e}");
        let dir = std::env::temp_dir().join(format!("seq_model_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("m.json");
        std::fs::write(&path, "{").unwrap();
        let e = Model::load(&path).unwrap_err();
        assert!(e.to_string().contains("m.json"), "{e}");
        toy().save(&path).unwrap();
        assert_eq!(Model::load(&path).unwrap().to_json(), text);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_table_that_does_not_fit_the_bins_is_refused() {
        let mut v: serde_json::Value = serde_json::from_str(&toy().to_json()).unwrap();
        v["choice"]["rate_pos"][0]["bins"]
            .as_array_mut()
            .unwrap()
            .push(serde_json::json!([1, 0]));
        let e = Model::from_json(&v.to_string()).unwrap_err();
        assert!(e.to_string().contains("choice.rate_pos"), "{e}");
        assert!(e.to_string().contains("params say"), "{e}");
    }

    #[test]
    fn a_version_4_file_needs_every_weight() {
        let mut v: serde_json::Value = serde_json::from_str(&toy().to_json()).unwrap();
        let w = v["choice"]["weights"].as_object_mut().unwrap();
        w.remove("pair_min");
        let e = Model::from_json(&v.to_string()).unwrap_err();
        assert!(e.to_string().contains("pair_min"), "{e}");
    }

    #[test]
    fn builtin_model_loads() {
        let m = Model::builtin();
        assert_eq!(m.training.sequences, 228);
        assert_eq!(m.to_json(), include_str!("../../../config/model.json"));
    }
}
