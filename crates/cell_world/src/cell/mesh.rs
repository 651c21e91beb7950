//! BoxED meshes as collision shapes: the OBJ file of a catalog object, its convex hull in the
//! catalog's upright frame scaled to the catalog size, simplified to at most 64 points.

use crate::convert;
use catalog::ObjectSpec;
use rapier3d::math::{Real, Vector};
use rapier3d::prelude::SharedShape;
use std::path::{Path, PathBuf};

/// Mesh file of a catalog object in a BoxED mesh folder (`boxed::dataset::mesh_file`).
pub fn mesh_file(dir: &Path, spec: &ObjectSpec) -> Option<PathBuf> {
    boxed::dataset::mesh_file(dir, &spec.name)
}

/// What a cell packs as shapes, for two nodes to check they agree: `primitives`, or `hulls`
/// and a fingerprint of the catalog's mesh files (FNV-1a over each one's name and bytes, in
/// catalog order), so the same meshes agree in any folder on any host and other meshes do not.
/// Each folder's is read once per process (every order and every request asks).
pub fn shape_set(dir: Option<&Path>, catalog: &catalog::Catalog) -> String {
    type Known = std::collections::HashMap<(PathBuf, Vec<String>), String>;
    static KNOWN: std::sync::Mutex<Option<Known>> = std::sync::Mutex::new(None);
    let Some(dir) = dir else {
        return "primitives".to_string();
    };
    let key = (
        dir.to_path_buf(),
        catalog.objects.iter().map(|s| s.name.clone()).collect(),
    );
    let mut known = KNOWN.lock().unwrap_or_else(|e| e.into_inner());
    known
        .get_or_insert_with(Known::new)
        .entry(key)
        .or_insert_with(|| fingerprint(dir, catalog))
        .clone()
}

fn fingerprint(dir: &Path, catalog: &catalog::Catalog) -> String {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    let mut files = 0;
    for spec in &catalog.objects {
        let Some(bytes) = mesh_file(dir, spec).and_then(|p| std::fs::read(p).ok()) else {
            continue;
        };
        files += 1;
        for &b in spec.name.as_bytes().iter().chain(&bytes) {
            hash = (hash ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    format!("hulls of {files} meshes {hash:016x}")
}

/// True for the BoxED meshes stored Y-up (`101 Bread`); the others are z-up.
pub fn y_up(name: &str) -> bool {
    name.starts_with("101 ")
}

/// The vertices of an object's mesh in the catalog's upright axes (a Y-up mesh turned z-up:
/// file `(x, y, z)` becomes `(x, -z, y)`), unscaled and not centred. `None` without a mesh file
/// or with fewer than 4 finite vertices.
fn upright_vertices(dir: &Path, spec: &ObjectSpec) -> Option<Vec<Vector>> {
    let path = mesh_file(dir, spec)?;
    let text = std::fs::read_to_string(&path).ok()?;
    let y_up = y_up(&spec.name);
    let points: Vec<Vector> = text
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .filter_map(|l| {
            let v: Vec<Real> = l
                .split_whitespace()
                .take(3)
                .filter_map(|t| t.parse::<Real>().ok())
                // `nan` and `inf` parse as numbers; a vertex made of them is no vertex.
                .filter(|x| x.is_finite())
                .collect();
            (v.len() == 3).then(|| {
                if y_up {
                    Vector::new(v[0], -v[2], v[1])
                } else {
                    Vector::new(v[0], v[1], v[2])
                }
            })
        })
        .collect();
    (points.len() >= 4).then_some(points)
}

/// Bounding box (min, max) of a point set; `None` when it is flat along an axis.
fn bounds(points: &[Vector]) -> Option<(Vector, Vector)> {
    let (mut lo, mut hi) = (points[0], points[0]);
    for p in points {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    ((hi - lo).min_element() > 0.0).then_some((lo, hi))
}

/// Where the mesh file's origin lies in the body frame of [`hull_from_mesh`]'s hull (centred on
/// the mesh's bounding box, scaled per axis to the catalog size): the object's pivot in Unity,
/// which BoxED's poses give. `None` without a usable mesh.
pub fn mesh_origin_in_body(dir: &Path, spec: &ObjectSpec) -> Option<Vector> {
    let points = upright_vertices(dir, spec)?;
    let (lo, hi) = bounds(&points)?;
    let target = convert::vector(spec.size);
    Some(-(hi + lo) * 0.5 / (hi - lo) * target)
}

/// BoxED's one model of the toothbrush and the toothpaste together: Y-up, in units of
/// [`TOOTH_MODEL_SCALE`] m, each object a group of faces (the toothbrush's group is named so).
pub const TOOTH_MODEL: &str = "Toothpaste and Brush.obj";
pub const TOOTH_MODEL_SCALE: f64 = 0.003;

/// Where the shared model's origin (the Unity pivot of both the toothbrush and the toothpaste)
/// lies in the body frame of `102 toothbrush` or `103 toothpaste`: minus the centre of the
/// bounding box of that object's faces, turned z-up, in metres. `None` for other objects or
/// without the model.
pub fn tooth_origin_in_body(dir: &Path, name: &str) -> Option<Vector> {
    let brush = match name {
        "102 toothbrush" => true,
        "103 toothpaste" => false,
        _ => return None,
    };
    let text = std::fs::read_to_string(dir.join(TOOTH_MODEL)).ok()?;
    let mut vertices: Vec<Vector> = Vec::new();
    let mut used: Vec<Vector> = Vec::new();
    let mut in_brush = None;
    for line in text.lines() {
        if let Some(v) = line.strip_prefix("v ") {
            let v: Vec<Real> = v
                .split_whitespace()
                .take(3)
                .filter_map(|t| t.parse::<Real>().ok())
                .collect();
            if let [x, y, z] = v[..] {
                vertices.push(Vector::new(x, -z, y) * TOOTH_MODEL_SCALE as Real);
            }
        } else if let Some(g) = line.strip_prefix("g ") {
            in_brush = Some(g.to_ascii_lowercase().contains("toothbrush"));
        } else if let (Some(f), Some(b)) = (line.strip_prefix("f "), in_brush) {
            if b != brush {
                continue;
            }
            for corner in f.split_whitespace() {
                let k: i64 = corner.split('/').next()?.parse().ok()?;
                let k = if k < 0 {
                    vertices.len() as i64 + k
                } else {
                    k - 1
                };
                used.extend(usize::try_from(k).ok().and_then(|k| vertices.get(k)));
            }
        }
    }
    used.retain(|v| v.is_finite());
    if used.len() < 4 {
        return None;
    }
    let (lo, hi) = bounds(&used)?;
    Some(-(hi + lo) * 0.5)
}

/// Convex hull of an object's mesh, in the catalog's upright frame: Y-up meshes (`101 Bread`) are
/// turned z-up, the points are centred on their bounding box and scaled per axis to the catalog
/// size, and the hull is simplified to at most 64 points (farthest-point sampling, deterministic).
pub fn hull_from_mesh(dir: &Path, spec: &ObjectSpec) -> Option<SharedShape> {
    let mut points = upright_vertices(dir, spec)?;
    let (lo, hi) = bounds(&points)?;
    let ext = hi - lo;
    let target = convert::vector(spec.size);
    let centre = (hi + lo) * 0.5;
    for p in &mut points {
        *p = (*p - centre) / ext * target;
    }
    let (hull_points, _) = parry3d::transformation::convex_hull(&points);
    let simplified = farthest_points(&hull_points, 64);
    SharedShape::convex_hull(&simplified)
}

/// Up to `n` points spread over the set: start at the first extreme point, then repeatedly take
/// the point farthest from those already taken.
fn farthest_points(points: &[Vector], n: usize) -> Vec<Vector> {
    if points.len() <= n {
        return points.to_vec();
    }
    let first = (0..points.len())
        .max_by(|&a, &b| points[a].x.total_cmp(&points[b].x))
        .unwrap_or(0);
    let mut taken = vec![points[first]];
    let mut dist: Vec<Real> = points
        .iter()
        .map(|p| (*p - points[first]).length_squared())
        .collect();
    while taken.len() < n {
        let Some((far, _)) = dist.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)) else {
            break;
        };
        let p = points[far];
        taken.push(p);
        for (d, q) in dist.iter_mut().zip(points) {
            *d = d.min((*q - p).length_squared());
        }
    }
    taken
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_mesh_with_nan_and_infinite_vertices_gives_a_hull_of_the_rest_or_none() {
        let dir = std::env::temp_dir().join(format!("mesh_nan_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let catalog = catalog::Catalog::builtin();
        let Some(spec) = catalog.get("013 apple") else {
            panic!("the built-in catalog has the apple")
        };
        let cube = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\n";
        std::fs::write(
            dir.join("013 Apple.obj"),
            format!("v nan 0 0\nv inf 1 2\n{cube}"),
        )
        .unwrap();
        assert!(hull_from_mesh(&dir, spec).is_some());
        std::fs::write(dir.join("013 Apple.obj"), "v nan nan nan\nv 1 2\nf 1 2 3\n").unwrap();
        assert!(hull_from_mesh(&dir, spec).is_none());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_same_meshes_in_any_folder_are_one_shape_set_and_other_meshes_another() {
        let catalog = catalog::Catalog::builtin();
        let dirs = ["a", "b", "c"]
            .map(|n| std::env::temp_dir().join(format!("shape_set_{n}_{}", std::process::id())));
        let cube = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n";
        for (dir, text) in dirs
            .iter()
            .zip([cube, cube, "v 0 0 0\nv 2 0 0\nv 0 1 0\nv 0 0 1\n"])
        {
            std::fs::create_dir_all(dir).unwrap();
            std::fs::write(dir.join("013 Apple.obj"), text).unwrap();
        }
        let [a, b, c] = dirs.each_ref().map(|d| shape_set(Some(d), &catalog));
        assert_eq!(a, b);
        assert!(a.starts_with("hulls of 1 meshes ") && a != c, "{a} {c}");
        assert_eq!(shape_set(None, &catalog), "primitives");
        for dir in &dirs {
            let _ = std::fs::remove_dir_all(dir);
        }
    }

    #[test]
    fn pivots_are_the_file_origin_in_the_body_frame() {
        let dir = std::env::temp_dir().join(format!("mesh_pivot_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let catalog = catalog::Catalog::builtin();
        let Some(apple) = catalog.get("013 apple") else {
            panic!("the built-in catalog has the apple")
        };
        // A box from (0, 0, 0) to (2, 2, 1), scaled to the apple's size: the origin is a bottom
        // corner, half the size off the centre on every axis.
        let cube = "v 0 0 0\nv 2 0 0\nv 0 2 0\nv 0 0 1\nv 2 2 1\n";
        std::fs::write(dir.join("013 Apple.obj"), cube).unwrap();
        let p = mesh_origin_in_body(&dir, apple).unwrap();
        let half = convert::vector(apple.size) * 0.5;
        assert!((p + half).length() < 1e-6, "{p:?}");
        // The shared model, Y-up in units of 3 mm: each object's pivot from its own faces.
        let model = "v 0 0 0\nv 10 0 0\nv 0 10 20\nv 10 10 20\nv 100 10 20\n\
            g Toothbrush:toothbrush\nf 1 2 3 4\ng Tube\nf 2/1 4/2 5/3 2/1\n";
        std::fs::write(dir.join(TOOTH_MODEL), model).unwrap();
        let brush = tooth_origin_in_body(&dir, "102 toothbrush").unwrap();
        let paste = tooth_origin_in_body(&dir, "103 toothpaste").unwrap();
        // Turned z-up, (x, y, z) -> (x, -z, y): the brush spans x 0..10, y -20..0, z 0..10.
        let s = TOOTH_MODEL_SCALE as Real;
        assert!(
            (brush - Vector::new(-5.0, 10.0, -5.0) * s).length() < 1e-6,
            "{brush:?}"
        );
        assert!(
            (paste - Vector::new(-55.0, 10.0, -5.0) * s).length() < 1e-6,
            "{paste:?}"
        );
        assert!(tooth_origin_in_body(&dir, "013 apple").is_none());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
