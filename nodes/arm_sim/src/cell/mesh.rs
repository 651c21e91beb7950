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

/// Convex hull of an object's mesh, in the catalog's upright frame: Y-up meshes (`101 Bread`) are
/// turned z-up, the points are centred on their bounding box and scaled per axis to the catalog
/// size, and the hull is simplified to at most 64 points (farthest-point sampling, deterministic).
pub fn hull_from_mesh(dir: &Path, spec: &ObjectSpec) -> Option<SharedShape> {
    let path = mesh_file(dir, spec)?;
    let text = std::fs::read_to_string(&path).ok()?;
    let y_up = spec.name.starts_with("101 ");
    let mut points: Vec<Vector> = text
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
    if points.len() < 4 {
        return None;
    }
    let (mut lo, mut hi) = (points[0], points[0]);
    for p in &points {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    let ext = hi - lo;
    if ext.min_element() <= 0.0 {
        return None;
    }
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
}
