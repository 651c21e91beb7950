//! The object catalog: what the cell knows about each grocery object and about the box.
//!
//! Loaded from `config/catalog.yaml` (built into the binary as the default, so the cell runs
//! anywhere). Lookup accepts what people type: `004 sugar box`, `sugar box`, `Sugar_Box`.

use serde::Deserialize;
use std::path::Path;

/// The catalog shipped with the cell.
pub const BUILTIN_YAML: &str = include_str!("../../../config/catalog.yaml");

#[derive(Debug, thiserror::Error)]
pub enum CatalogError {
    #[error("cannot read catalog {path}: {source}")]
    Read {
        path: String,
        source: std::io::Error,
    },
    #[error("catalog {origin} is not valid: {message}")]
    Invalid { origin: String, message: String },
}

/// Collision primitive; its dimensions follow from the object's upright `size`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    Box,
    Cylinder,
    Sphere,
    Capsule,
}

/// One product. What an operator gives to add one: `name`, `size`, `mass`, `shape`, and for a
/// fragile item its `load_limit` (optionally also `fragile: true`, which then requires it).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Canonical name, exactly as in BoxED (`004 sugar box`).
    pub name: String,
    /// Upright bounding box [x, y, z] in metres, z up.
    pub size: [f64; 3],
    pub mass: f64,
    pub shape: Shape,
    /// Most weight (N) that may rest on this object; `None` for robust items.
    #[serde(default)]
    pub load_limit: Option<f64>,
    /// True where the size was estimated rather than measured.
    #[serde(default)]
    pub estimated: bool,
    /// Optional and redundant with `load_limit`: `true` requires a `load_limit`, `false`
    /// forbids one. Absent: fragile exactly when a `load_limit` is given.
    #[serde(default)]
    pub fragile: Option<bool>,
    /// True for an item that may rest only as it stands on the table (eggs in their carton, a
    /// banana): it is never turned onto another face.
    #[serde(default)]
    pub upright_only: bool,
}

impl ObjectSpec {
    /// The id of the `copy`-th (from 1) of this object in an order: `004 sugar box #2`. The
    /// simulated cell names its objects so, and `/tf` their frames from it.
    pub fn object_id(&self, copy: usize) -> String {
        format!("{} #{copy}", self.name)
    }

    pub fn volume(&self) -> f64 {
        self.size.iter().product()
    }
    pub fn is_fragile(&self) -> bool {
        self.load_limit.is_some()
    }
    /// Area of the upright bounding box's base (m^2).
    pub fn footprint(&self) -> f64 {
        self.size[0] * self.size[1]
    }
    /// Upright height (m).
    pub fn height(&self) -> f64 {
        self.size[2]
    }
    /// Name without the numeric prefix: `sugar box`.
    pub fn short_name(&self) -> &str {
        self.name
            .split_once(' ')
            .map_or(&self.name, |(_, rest)| rest)
    }
}

#[derive(Debug, Clone, Deserialize)]
pub struct BoxSpec {
    /// Inner size [x, y, z] in metres.
    pub inner: [f64; 3],
    pub wall: f64,
    pub floor: f64,
}

impl BoxSpec {
    pub fn volume(&self) -> f64 {
        self.inner.iter().product()
    }
}

#[derive(Debug, Clone, Copy, Deserialize)]
pub struct Material {
    pub friction: f64,
    pub restitution: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Catalog {
    pub version: u32,
    #[serde(rename = "box")]
    pub box_spec: BoxSpec,
    pub table_height: f64,
    pub material: Material,
    pub gripper_friction: f64,
    pub objects: Vec<ObjectSpec>,
}

impl Catalog {
    pub fn builtin() -> Catalog {
        Self::from_yaml(BUILTIN_YAML, "built-in catalog").expect("the built-in catalog is valid")
    }

    pub fn load(path: &Path) -> Result<Catalog, CatalogError> {
        let text = std::fs::read_to_string(path).map_err(|source| CatalogError::Read {
            path: path.display().to_string(),
            source,
        })?;
        Self::from_yaml(&text, &path.display().to_string())
    }

    pub fn from_yaml(text: &str, origin: &str) -> Result<Catalog, CatalogError> {
        let invalid = |message: String| CatalogError::Invalid {
            origin: origin.into(),
            message,
        };
        let catalog: Catalog = serde_yaml::from_str(text).map_err(|e| invalid(e.to_string()))?;
        for (i, object) in catalog.objects.iter().enumerate() {
            validate_object(object)
                .map_err(|m| invalid(format!("objects[{i}] ({:?}): {m}", object.name)))?;
        }
        for (i, object) in catalog.objects.iter().enumerate() {
            // Full and short names are both looked up, so neither may be another's.
            let keys = |o: &ObjectSpec| [normalize(&o.name), normalize(o.short_name())];
            let mine = keys(object);
            if let Some(other) = catalog.objects[..i]
                .iter()
                .find(|o| keys(o).iter().any(|k| mine.contains(k)))
            {
                return Err(invalid(format!(
                    "{} is listed twice (as {:?}): names and names without the number must be unique",
                    object.name, other.name
                )));
            }
        }
        let b = &catalog.box_spec;
        if !b.inner.iter().all(|&s| positive(s)) || !positive(b.wall) || !positive(b.floor) {
            return Err(invalid(
                "box: inner, wall and floor must be positive numbers (metres)".into(),
            ));
        }
        Ok(catalog)
    }

    pub fn get(&self, canonical_name: &str) -> Option<&ObjectSpec> {
        self.objects.iter().find(|o| o.name == canonical_name)
    }

    /// Finds an object by what a person typed: full or short name, any case, `_` for space.
    pub fn lookup(&self, typed: &str) -> Option<&ObjectSpec> {
        let key = normalize(typed);
        if key.is_empty() {
            return None;
        }
        self.objects
            .iter()
            .find(|o| normalize(&o.name) == key || normalize(o.short_name()) == key)
    }

    /// The catalog name closest to what was typed, for "did you mean" hints.
    pub fn closest(&self, typed: &str) -> Option<&ObjectSpec> {
        let key: Vec<char> = normalize(typed).chars().take(64).collect();
        self.objects.iter().min_by_key(|o| {
            let full = edit_distance(&key, &normalize(&o.name).chars().collect::<Vec<_>>());
            let short = edit_distance(&key, &normalize(o.short_name()).chars().collect::<Vec<_>>());
            full.min(short)
        })
    }
}

/// NaN and infinity are no sizes either.
fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// What one product entry must satisfy; the message names the field and says what is expected.
fn validate_object(o: &ObjectSpec) -> Result<(), String> {
    if normalize(&o.name).is_empty() {
        return Err("name is empty".into());
    }
    if !o.size.iter().all(|&s| positive(s)) {
        return Err(format!(
            "size {:?} must be three positive numbers [x, y, z] in metres",
            o.size
        ));
    }
    if !positive(o.mass) {
        return Err(format!("mass {} must be a positive number of kg", o.mass));
    }
    if let Some(l) = o.load_limit {
        if !positive(l) {
            return Err(format!(
                "load_limit {l} must be a positive number of newtons (omit it for a robust item)"
            ));
        }
    }
    match (o.fragile, o.load_limit) {
        (Some(true), None) => Err(
            "fragile: true needs a load_limit (the most weight, in N, that may rest on it)".into(),
        ),
        (Some(false), Some(_)) => {
            Err("fragile: false contradicts its load_limit (a load limit marks it fragile)".into())
        }
        _ => Ok(()),
    }
}

/// Lower case, `_`/`-` as spaces, runs of spaces collapsed.
fn normalize(name: &str) -> String {
    name.to_lowercase()
        .replace(['_', '-'], " ")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

fn edit_distance(a: &[char], b: &[char]) -> usize {
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let substitution = diagonal + usize::from(ca != cb);
            diagonal = row[j + 1];
            row[j + 1] = substitution.min(row[j] + 1).min(row[j + 1] + 1);
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_catalog_has_the_24_boxed_objects() {
        let catalog = Catalog::builtin();
        assert_eq!(catalog.objects.len(), 24);
        assert_eq!(catalog.box_spec.inner, [0.346, 0.228, 0.165]);
        assert!(catalog.get("100 half egg carton").unwrap().estimated);
        for fragile in [
            "101 bread",
            "012 strawberry",
            "100 half egg carton",
            "011 banana",
        ] {
            assert!(catalog.get(fragile).unwrap().is_fragile(), "{fragile}");
        }
    }

    #[test]
    fn lookup_accepts_what_people_type() {
        let catalog = Catalog::builtin();
        for typed in [
            "004 sugar box",
            "sugar box",
            "sugar_box",
            "SUGAR BOX",
            " Sugar  Box ",
        ] {
            assert_eq!(
                catalog.lookup(typed).unwrap().name,
                "004 sugar box",
                "{typed}"
            );
        }
        assert!(catalog.lookup("sugar").is_none());
        assert!(catalog.lookup("").is_none());
    }

    #[test]
    fn closest_name_suggests_a_fix_for_typos() {
        let catalog = Catalog::builtin();
        assert_eq!(catalog.closest("suger box").unwrap().name, "004 sugar box");
        assert_eq!(
            catalog.closest("tooth paste").unwrap().name,
            "103 toothpaste"
        );
    }

    #[test]
    fn invalid_catalogs_are_reported() {
        let err = Catalog::from_yaml("version: 1", "test").unwrap_err();
        assert!(err.to_string().contains("test"), "{err}");
    }

    /// The built-in catalog with one more product line.
    fn with_product(line: &str) -> Result<Catalog, CatalogError> {
        Catalog::from_yaml(&format!("{BUILTIN_YAML}  - {line}\n"), "ops.yaml")
    }

    #[test]
    fn an_operator_adds_a_product_with_name_size_mass_shape_and_load_limit() {
        let c = with_product(
            "{ name: 200 flour bag, size: [0.12, 0.08, 0.25], mass: 1.0, shape: box }",
        )
        .unwrap();
        let flour = c.lookup("flour bag").unwrap();
        assert!(!flour.is_fragile());
        assert!((flour.footprint() - 0.0096).abs() < 1e-12);
        let eggs = with_product(
            "{ name: 201 eggs, size: [0.3, 0.1, 0.07], mass: 0.7, shape: box, fragile: true, load_limit: 4 }",
        )
        .unwrap();
        assert!(eggs.lookup("eggs").unwrap().is_fragile());
    }

    #[test]
    fn a_bad_product_is_refused_with_the_field_and_what_is_expected() {
        for (line, expect) in [
            ("{ name: x1, size: [0.1, 0.1], mass: 1, shape: box }", "size"),
            ("{ name: x2, size: [0.1, 0.1, 0], mass: 1, shape: box }", "size"),
            ("{ name: x3, size: [0.1, 0.1, 0.1], mass: -1, shape: box }", "mass"),
            ("{ name: x4, size: [0.1, 0.1, 0.1], mass: 1, shape: cone }", "shape"),
            ("{ name: x5, size: [0.1, 0.1, 0.1], mass: 1, shape: box, load_limit: 0 }", "load_limit"),
            ("{ name: x6, size: [0.1, 0.1, 0.1], mass: 1, shape: box, fragile: true }", "load_limit"),
            ("{ name: x7, size: [0.1, 0.1, 0.1], mass: 1, shape: box, fragile: false, load_limit: 2 }", "contradicts"),
            ("{ name: x8, size: [0.1, 0.1, 0.1], mass: 1, shape: box, load_limt: 2 }", "load_limt"),
            ("{ name: sugar box, size: [0.1, 0.1, 0.1], mass: 1, shape: box }", "twice"),
            ("{ name: \"  \", size: [0.1, 0.1, 0.1], mass: 1, shape: box }", "empty"),
        ] {
            let e = with_product(line).unwrap_err().to_string();
            assert!(e.contains("ops.yaml") && e.contains(expect), "{line}: {e}");
        }
    }
}
