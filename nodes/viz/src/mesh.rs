//! BoxED meshes as markers: an object's OBJ file (a BoxED mesh folder, `mesh_dir`, the file the
//! arm finds: `boxed::dataset::mesh_file`), drawn as a convex hull made the way the arm makes its
//! collision hull (the mesh in the catalog's upright frame, centred on its bounding box, scaled
//! per axis to the catalog size, at most 64 points; the points are sampled for drawing, so the
//! two hulls can differ by a few millimetres), as a `TRIANGLE_LIST`: a few hundred triangles where the mesh has 16,384, so an
//! order's marker array stays small (~10 KB an object).

use catalog::ObjectSpec;
use parry3d::math::Vector3;
use std::path::Path;

/// Points the hull is made of, at most.
pub const HULL_POINTS: usize = 64;

/// The hull of an object's mesh as a triangle list (three points a triangle), in the object's
/// frame, or None if the folder has no usable mesh for it.
pub fn hull_of(dir: &Path, spec: &ObjectSpec) -> Option<Vec<[f64; 3]>> {
    let text = std::fs::read_to_string(boxed::dataset::mesh_file(dir, &spec.name)?).ok()?;
    // `101 Bread` is modelled y-up; the others z-up.
    hull_triangles(&text, spec.size, spec.name.starts_with("101 "))
}

/// The hull of the vertices of an OBJ text, centred on their bounding box and scaled per axis to
/// `size`, as a triangle list.
pub fn hull_triangles(obj: &str, size: [f64; 3], y_up: bool) -> Option<Vec<[f64; 3]>> {
    let mut points: Vec<[f64; 3]> = obj
        .lines()
        .filter_map(|l| l.strip_prefix("v "))
        .filter_map(|l| {
            let v: Vec<f64> = l
                .split_whitespace()
                .take(3)
                .filter_map(|t| t.parse().ok())
                .collect();
            (v.len() == 3).then(|| {
                if y_up {
                    [v[0], -v[2], v[1]]
                } else {
                    [v[0], v[1], v[2]]
                }
            })
        })
        .collect();
    if points.len() < 4 {
        return None;
    }
    let mut lo = points[0];
    let mut hi = points[0];
    for p in &points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    if (0..3).any(|k| hi[k] - lo[k] <= 0.0) {
        return None;
    }
    for p in &mut points {
        for k in 0..3 {
            p[k] = (p[k] - (hi[k] + lo[k]) / 2.0) / (hi[k] - lo[k]) * size[k];
        }
    }
    let sampled = farthest_points(&points, HULL_POINTS);
    let input: Vec<Vector3> = sampled
        .iter()
        .map(|p| Vector3::new(p[0] as f32, p[1] as f32, p[2] as f32))
        .collect();
    let (vertices, faces) = parry3d::transformation::convex_hull(&input);
    if faces.is_empty() {
        return None;
    }
    Some(
        faces
            .iter()
            .flat_map(|f| f.iter().map(|&i| vertices[i as usize]))
            .map(|v| [f64::from(v.x), f64::from(v.y), f64::from(v.z)])
            .collect(),
    )
}

/// Up to `n` points spread over the set: the first extreme point (lowest x), then repeatedly the
/// point farthest from those already taken. Deterministic.
fn farthest_points(points: &[[f64; 3]], n: usize) -> Vec<[f64; 3]> {
    if points.len() <= n {
        return points.to_vec();
    }
    let d2 = |a: &[f64; 3], b: &[f64; 3]| (0..3).map(|k| (a[k] - b[k]).powi(2)).sum::<f64>();
    let first = (0..points.len())
        .min_by(|&a, &b| points[a][0].total_cmp(&points[b][0]))
        .unwrap_or(0);
    let mut taken = vec![points[first]];
    let mut nearest: Vec<f64> = points.iter().map(|p| d2(p, &points[first])).collect();
    while taken.len() < n {
        let Some(next) = (0..points.len()).max_by(|&a, &b| nearest[a].total_cmp(&nearest[b]))
        else {
            break;
        };
        if nearest[next] <= 0.0 {
            break;
        }
        taken.push(points[next]);
        for (i, p) in points.iter().enumerate() {
            nearest[i] = nearest[i].min(d2(p, &points[next]));
        }
    }
    taken
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube's eight corners (and its centre, inside the hull), as OBJ.
    const CUBE: &str =
        "# cube\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0 0 1\nv 1 0 1\nv 0 1 1\nv 1 1 1\n\
                        v 0.5 0.5 0.5\nf 1 2 3\n";

    #[test]
    fn a_mesh_becomes_its_hull_scaled_to_the_catalog_size_and_centred() {
        let triangles = hull_triangles(CUBE, [0.1, 0.2, 0.3], false).unwrap();
        assert_eq!(triangles.len() % 3, 0);
        assert_eq!(triangles.len() / 3, 12, "a box's hull: 12 triangles");
        for k in 0..3 {
            let hi = triangles.iter().map(|p| p[k]).fold(f64::MIN, f64::max);
            let lo = triangles.iter().map(|p| p[k]).fold(f64::MAX, f64::min);
            let size = [0.1, 0.2, 0.3][k];
            assert!((hi - size / 2.0).abs() < 1e-6 && (lo + size / 2.0).abs() < 1e-6);
        }
        // y-up: the model's y becomes z.
        let turned = hull_triangles(CUBE, [0.1, 0.2, 0.3], true).unwrap();
        let z = turned.iter().map(|p| p[2]).fold(f64::MIN, f64::max);
        assert!((z - 0.15).abs() < 1e-6);
    }

    #[test]
    fn too_few_or_flat_points_are_no_mesh() {
        assert!(hull_triangles("v 0 0 0\nv 1 0 0\nv 0 1 0\n", [0.1; 3], false).is_none());
        assert!(hull_triangles("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n", [0.1; 3], false).is_none());
    }

    #[test]
    fn farthest_points_keep_the_extremes() {
        let line: Vec<[f64; 3]> = (0..=100).map(|i| [i as f64, 0.0, 0.0]).collect();
        let taken = farthest_points(&line, 3);
        assert_eq!(
            taken,
            [[0.0, 0.0, 0.0], [100.0, 0.0, 0.0], [50.0, 0.0, 0.0]]
        );
    }

    #[test]
    fn boxed_meshes_are_small_hulls_when_the_dataset_is_there() {
        let Some(dir) = boxed::dataset::default_meshes_dir() else {
            eprintln!("skipped: no BoxED meshes (BOXED_MESHES, or shared/boxed/meshes above here)");
            return;
        };
        let catalog = catalog::Catalog::builtin();
        let spec = catalog.lookup("apple").unwrap();
        let triangles = hull_of(&dir, spec).unwrap();
        assert!(
            triangles.len() / 3 <= 2 * HULL_POINTS,
            "{}",
            triangles.len()
        );
        let top = triangles.iter().map(|p| p[2]).fold(f64::MIN, f64::max);
        assert!((top - spec.size[2] / 2.0).abs() < 0.01, "{top}");
    }
}
