//! Where to put the next object in the box: a height-map heuristic with parry3d overlap checks and
//! fragile-load limits.
//!
//! 1. The box floor is rasterised in 5 mm cells; each cell's height is a ray cast straight down
//!    against the objects already in the box (their real, settled poses), and remembers which object
//!    it hit.
//! 2. Candidates: the object in its rest orientation at yaw 0 or 90 degrees (box frame), its footprint
//!    slid over the floor in 1 cm steps inside the walls. It would rest at the highest cell under its
//!    footprint; candidates whose top would stand above the rim are dropped (box full).
//! 3. Cost: snug first (least mean gap left under the object), then low, then the far side of the
//!    box (away from the arm) first, then one side (left, +y) first, as people pack; poorly
//!    supported spots cost extra (weights `W_*`).
//! 4. Loads: the new object's weight is shared among the objects under it (by supporting cells) and
//!    passed down through what supports them; a candidate is safe if every fragile object stays below
//!    [`SAFETY`] of its load limit. Unsafe candidates are used only when there is no safe one (the
//!    violation then shows in the measured loads).
//! 5. The best candidates are checked with parry3d against the objects and the box walls; the first
//!    that does not intersect (lifted by up to 9 mm) wins.

use crate::cell::Cell;
use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::parry::query::Ray;

/// Height-map cell size (m).
pub const CELL: f64 = 0.005;
/// Candidate position step (m).
pub const STEP: f64 = 0.005;
/// Share of a load limit the heuristic allows itself.
pub const SAFETY: f64 = 0.6;
/// Gap left between an object's footprint and the walls (m).
pub const WALL_GAP: f64 = 0.003;
/// Cost weights: mean gap (m) left under the object, resting height (m), far side first and
/// left side first (0..1 across the box), unsupported share of the underside.
pub const W_GAP: f64 = 1.0;
pub const W_BASE: f64 = 0.3;
pub const W_FAR: f64 = 0.02;
pub const W_SIDE: f64 = 0.005;
pub const W_SUPPORT: f64 = 0.03;

/// Least share of the footprint that must rest on something (off the floor).
pub const MIN_SUPPORT: f64 = 0.3;
/// How far above its resting height an object is released (m).
pub const CLEARANCE: f64 = 0.004;
/// How far an object may stand above the rim and still count as in the box (m).
pub const RIM_TOLERANCE: f64 = 0.01;

/// Heights over the box floor (box frame, z = 0 on the floor).
#[derive(Debug, Clone)]
pub struct HeightMap {
    pub nx: usize,
    pub ny: usize,
    /// Box-frame (x, y) of cell (0, 0)'s centre.
    pub origin: [f64; 2],
    pub height: Vec<f64>,
    /// Object whose surface the cell's height is (None: the floor).
    pub owner: Vec<Option<usize>>,
}

impl HeightMap {
    /// Rasterises the objects `placed` (cell indices) inside the box.
    pub fn measure(cell: &Cell, placed: &[usize]) -> HeightMap {
        let (hx, hy, depth) = cell.box_inner();
        let nx = (2.0 * hx / CELL).floor() as usize;
        let ny = (2.0 * hy / CELL).floor() as usize;
        let origin = [-hx + CELL / 2.0, -hy + CELL / 2.0];
        let mut height = vec![0.0; nx * ny];
        let mut owner = vec![None; nx * ny];
        let start_z = depth + 0.5;
        let shapes: Vec<(usize, Pose, rapier3d::parry::bounding_volume::Aabb)> = placed
            .iter()
            .map(|&i| {
                let pose = cell.box_frame.inv_mul(&cell.shape_pose(i));
                (i, pose, cell.objects[i].shape.compute_aabb(&pose))
            })
            .collect();
        for ix in 0..nx {
            for iy in 0..ny {
                let x = (origin[0] + ix as f64 * CELL) as Real;
                let y = (origin[1] + iy as f64 * CELL) as Real;
                let ray = Ray::new(
                    Vector::new(x, y, start_z as Real),
                    Vector::new(0.0, 0.0, -1.0),
                );
                let k = ix * ny + iy;
                for (i, pose, aabb) in &shapes {
                    if x < aabb.mins.x || x > aabb.maxs.x || y < aabb.mins.y || y > aabb.maxs.y {
                        continue;
                    }
                    if let Some(toi) =
                        cell.objects[*i]
                            .shape
                            .cast_ray(pose, &ray, start_z as Real + 1.0, true)
                    {
                        let z = start_z - toi as f64;
                        if z > height[k] {
                            height[k] = z;
                            owner[k] = Some(*i);
                        }
                    }
                }
            }
        }
        HeightMap {
            nx,
            ny,
            origin,
            height,
            owner,
        }
    }
}

impl HeightMap {
    /// Heights in cm, one character a 2x2 block of cells (debugging).
    pub fn ascii(&self) -> String {
        let mut s = String::new();
        for iy in (0..self.ny).step_by(2).rev() {
            for ix in (0..self.nx).step_by(2) {
                let h = self.height[ix * self.ny + iy];
                s.push(char::from_digit(((h * 100.0) as u32 / 2).min(35), 36).unwrap_or('#'));
            }
            s.push('\n');
        }
        s
    }
}

/// Estimated static loads, kept across placements of an episode.
#[derive(Debug, Clone, Default)]
pub struct LoadBook {
    /// For each placed object (cell index), the objects it rests on and the share of its load each
    /// carries.
    supports: Vec<(usize, Vec<(usize, f64)>)>,
    /// Estimated weight (N) resting on each object.
    load: Vec<(usize, f64)>,
}

impl LoadBook {
    fn supports_of(&self, i: usize) -> &[(usize, f64)] {
        self.supports
            .iter()
            .find(|(o, _)| *o == i)
            .map_or(&[], |(_, s)| s.as_slice())
    }

    /// Estimated weight (N) on object i.
    pub fn load(&self, i: usize) -> f64 {
        self.load
            .iter()
            .find(|(o, _)| *o == i)
            .map_or(0.0, |(_, l)| *l)
    }

    /// Adds `w` newtons onto object `i` and everything under it; returns the per-object additions.
    fn spread(&self, supports: &[(usize, f64)], w: f64, out: &mut Vec<(usize, f64)>, depth: usize) {
        if depth > 32 {
            return;
        }
        for &(o, share) in supports {
            let add = w * share;
            match out.iter_mut().find(|(x, _)| *x == o) {
                Some(e) => e.1 += add,
                None => out.push((o, add)),
            }
            self.spread(self.supports_of(o), add, out, depth + 1);
        }
    }

    fn commit(&mut self, obj: usize, supports: Vec<(usize, f64)>, w: f64) {
        let mut adds = Vec::new();
        self.spread(&supports, w, &mut adds, 0);
        for (o, a) in adds {
            match self.load.iter_mut().find(|(x, _)| *x == o) {
                Some(e) => e.1 += a,
                None => self.load.push((o, a)),
            }
        }
        self.supports.push((obj, supports));
    }
}

/// One point of an object's underside: offset (m) from the body origin in the box frame, and how
/// far (m) the underside there is above the object's lowest point.
struct Sample {
    dx: f64,
    dy: f64,
    b: f64,
}

/// An object's underside at a yaw, sampled on the height-map grid (ray casts up at the shape).
struct Profile {
    samples: Vec<Sample>,
    /// Samples where the underside is flat (within 4 mm of the lowest point); at least 1.
    flat: usize,
    /// Footprint bounds relative to the body origin.
    mins: [f64; 2],
    maxs: [f64; 2],
    height: f64,
    /// Centre of mass (x, y) relative to the body origin.
    com: [f64; 2],
}

impl Profile {
    fn of(cell: &Cell, obj: usize, yaw: f64) -> Profile {
        let o = &cell.objects[obj];
        let rot = Rotation::from_rotation_z(yaw as Real) * o.rest;
        let shape_pose = Pose::from_rotation(rot) * o.shape_local;
        let (mins, maxs) = o.aabb_at(yaw);
        let (mins, maxs) = (mins.as_dvec3(), maxs.as_dvec3());
        let mut samples = Vec::new();
        let kx = (
            (mins.x / CELL).ceil() as i64,
            (maxs.x / CELL).floor() as i64,
        );
        let ky = (
            (mins.y / CELL).ceil() as i64,
            (maxs.y / CELL).floor() as i64,
        );
        let below = mins.z - 0.1;
        for ix in kx.0..=kx.1 {
            for iy in ky.0..=ky.1 {
                let (dx, dy) = (ix as f64 * CELL, iy as f64 * CELL);
                let ray = Ray::new(
                    Vector::new(dx as Real, dy as Real, below as Real),
                    Vector::new(0.0, 0.0, 1.0),
                );
                if let Some(toi) = o.shape.cast_ray(&shape_pose, &ray, 1.0, true) {
                    samples.push(Sample {
                        dx,
                        dy,
                        b: (below + toi as f64 - mins.z).max(0.0),
                    });
                }
            }
        }
        if samples.is_empty() {
            samples.push(Sample {
                dx: 0.0,
                dy: 0.0,
                b: 0.0,
            });
        }
        let flat = samples.iter().filter(|s| s.b < 0.004).count().max(1);
        let com = Rotation::from_rotation_z(yaw as Real)
            * o.rest
            * cell.world.bodies[o.body]
                .mass_properties()
                .local_mprops
                .local_com;
        Profile {
            samples,
            flat,
            mins: [mins.x, mins.y],
            maxs: [maxs.x, maxs.y],
            height: maxs.z - mins.z,
            com: [com.x as f64, com.y as f64],
        }
    }
}

/// A chosen place.
#[derive(Debug, Clone)]
pub struct Placement {
    /// Body pose of the object at release, in the world.
    pub pose: Pose,
    /// Yaw in the box frame (0 or pi/2).
    pub yaw: f64,
    /// Height (box frame) of the surface it will rest on.
    pub base: f64,
    /// Objects it rests on, with the share of its weight each carries.
    pub supports: Vec<(usize, f64)>,
    /// Fragile objects this placement is expected to overload (estimate), if no safe place existed.
    pub overloads: Vec<usize>,
}

struct Candidate {
    cost: f64,
    yaw: f64,
    x: f64,
    y: f64,
    base: f64,
    supports: Vec<(usize, f64)>,
    excess: f64,
    overloads: Vec<usize>,
}

/// Chooses where object `obj` goes, given the objects already in the box. `Err` says why nothing fits.
pub fn choose(
    cell: &Cell,
    obj: usize,
    placed: &[usize],
    book: &LoadBook,
) -> Result<Placement, String> {
    let (hx, hy, depth) = cell.box_inner();
    let map = HeightMap::measure(cell, placed);
    let o = &cell.objects[obj];
    let weight = o.spec.mass * 9.81;
    let mut candidates = Vec::new();
    let mut fits_footprint = false;
    for yaw in [0.0, std::f64::consts::FRAC_PI_2] {
        let profile = Profile::of(cell, obj, yaw);
        let (x0, x1) = (
            -hx + WALL_GAP - profile.mins[0],
            hx - WALL_GAP - profile.maxs[0],
        );
        let (y0, y1) = (
            -hy + WALL_GAP - profile.mins[1],
            hy - WALL_GAP - profile.maxs[1],
        );
        if x1 < x0 || y1 < y0 {
            continue;
        }
        fits_footprint = true;
        let nxs = ((x1 - x0) / STEP).floor() as usize + 1;
        let nys = ((y1 - y0) / STEP).floor() as usize + 1;
        for sx in 0..nxs {
            for sy in 0..nys {
                // Far side (+x) first: walk x down from x1, y down from y1 (left first).
                let x = x1 - sx as f64 * STEP;
                let y = y1 - sy as f64 * STEP;
                let index = |s: &Sample| {
                    let ix = ((x + s.dx - map.origin[0]) / CELL)
                        .round()
                        .clamp(0.0, (map.nx - 1) as f64) as usize;
                    let iy = ((y + s.dy - map.origin[1]) / CELL)
                        .round()
                        .clamp(0.0, (map.ny - 1) as f64) as usize;
                    ix * map.ny + iy
                };
                // Resting height of the object's lowest point: it sinks until some part touches.
                let base = profile
                    .samples
                    .iter()
                    .map(|s| map.height[index(s)] - s.b)
                    .fold(0.0, f64::max);
                let top = base + profile.height;
                if top > depth + RIM_TOLERANCE - 0.001 {
                    continue;
                }
                let mut touching = 0usize;
                let mut owners: Vec<(usize, f64)> = Vec::new();
                let (mut slo, mut shi) = ([f64::MAX; 2], [f64::MIN; 2]);
                let mut gap = 0.0;
                for smp in &profile.samples {
                    let k = index(smp);
                    gap += base + smp.b - map.height[k];
                    if map.height[k] - smp.b >= base - 0.004 {
                        touching += 1;
                        slo = [slo[0].min(smp.dx), slo[1].min(smp.dy)];
                        shi = [shi[0].max(smp.dx), shi[1].max(smp.dy)];
                        if let Some(w) = map.owner[k] {
                            match owners.iter_mut().find(|(x, _)| *x == w) {
                                Some(e) => e.1 += 1.0,
                                None => owners.push((w, 1.0)),
                            }
                        }
                    }
                }
                let support = (touching as f64 / profile.flat as f64).min(1.0);
                // Stable: on the floor, or the centre of mass over what it touches, enough support.
                let m = CELL / 2.0;
                let stable = base < 0.003
                    || (support >= MIN_SUPPORT
                        && profile.com[0] >= slo[0] - m
                        && profile.com[0] <= shi[0] + m
                        && profile.com[1] >= slo[1] - m
                        && profile.com[1] <= shi[1] + m);
                if !stable {
                    continue;
                }
                let n = touching.max(1) as f64;
                let supports: Vec<(usize, f64)> = owners.iter().map(|(w, c)| (*w, c / n)).collect();
                let mut adds = Vec::new();
                book.spread(&supports, weight, &mut adds, 0);
                let mut excess: f64 = 0.0;
                let mut overloads = Vec::new();
                for (f, add) in &adds {
                    if let Some(limit) = cell.objects[*f].spec.load_limit {
                        let after = book.load(*f) + add;
                        if after > SAFETY * limit {
                            excess = excess.max(after / limit);
                            overloads.push(*f);
                        }
                    }
                }
                let far = (x1 - x) / (2.0 * hx);
                let side = (y1 - y) / (2.0 * hy);
                let gap = gap / profile.samples.len() as f64;
                let cost = W_GAP * gap
                    + W_BASE * base
                    + W_FAR * far
                    + W_SIDE * side
                    + W_SUPPORT * (1.0 - support);
                candidates.push(Candidate {
                    cost,
                    yaw,
                    x,
                    y,
                    base,
                    supports,
                    excess,
                    overloads,
                });
            }
        }
    }
    if candidates.is_empty() {
        if std::env::var_os("ARM_SIM_DEBUG").is_some() {
            eprintln!("{}", map.ascii());
            eprintln!("{} aabb0 {:?} rest {:?}", o.id, o.aabb_at(0.0), o.rest);
        }
        return Err(if fits_footprint {
            format!("no room left in the box for {} (box full)", o.id)
        } else {
            format!("{} does not fit in the box", o.id)
        });
    }
    // Safe candidates first (by cost); then the least overloading.
    candidates.sort_by(|a, b| {
        let ka = (a.excess > 0.0, a.excess, a.cost);
        let kb = (b.excess > 0.0, b.excess, b.cost);
        ka.partial_cmp(&kb).unwrap_or(std::cmp::Ordering::Equal)
    });
    for c in candidates.iter().take(60) {
        for lift in 0..4 {
            let z = c.base + CLEARANCE + 0.003 * lift as f64;
            let pose = candidate_pose(cell, obj, c.x, c.y, z, c.yaw);
            if !intersects(cell, obj, &pose, placed) {
                if std::env::var_os("ARM_SIM_DEBUG").is_some() {
                    eprintln!(
                        "{}: yaw {} x {:.3} y {:.3} base {:.3} lift {lift} excess {:.2}\n{}",
                        o.id,
                        c.yaw,
                        c.x,
                        c.y,
                        c.base,
                        c.excess,
                        map.ascii()
                    );
                }
                return Ok(Placement {
                    pose,
                    yaw: c.yaw,
                    base: c.base,
                    supports: c.supports.clone(),
                    overloads: c.overloads.clone(),
                });
            }
        }
    }
    Err(format!(
        "no collision-free place in the box for {} (box full)",
        o.id
    ))
}

/// Records a placement in the load book.
pub fn commit(book: &mut LoadBook, cell: &Cell, obj: usize, placement: &Placement) {
    book.commit(
        obj,
        placement.supports.clone(),
        cell.objects[obj].spec.mass * 9.81,
    );
}

/// World body pose with the object's footprint origin at box (x, y) and its bottom at box height z.
fn candidate_pose(cell: &Cell, obj: usize, x: f64, y: f64, z: f64, yaw: f64) -> Pose {
    let o = &cell.objects[obj];
    let (mins, _) = o.aabb_at(yaw);
    let local = Pose::from_parts(
        Vector::new(x as Real, y as Real, (z - mins.z as f64) as Real),
        Rotation::from_rotation_z(yaw as Real) * o.rest,
    );
    cell.box_frame * local
}

/// parry3d check of object `obj` at body pose `pose` against the placed objects and the box.
pub fn intersects(cell: &Cell, obj: usize, pose: &Pose, placed: &[usize]) -> bool {
    let o = &cell.objects[obj];
    let shape_pose = *pose * o.shape_local;
    let hit = |p2: &Pose, s2: &dyn rapier3d::parry::shape::Shape| {
        parry3d::query::intersection_test(&shape_pose, o.shape.as_ref(), p2, s2)
            .map(|r| r.intersecting)
            .unwrap_or(true)
    };
    placed
        .iter()
        .any(|&i| hit(&cell.shape_pose(i), cell.objects[i].shape.as_ref()))
        || cell.box_colliders.iter().any(|&c| {
            let col = &cell.world.colliders[c];
            hit(col.position(), col.shape())
        })
}

/// True when object i's bounding box is inside the box (walls with 5 mm slack, top at most
/// [`RIM_TOLERANCE`] above the rim).
pub fn in_box(cell: &Cell, i: usize) -> bool {
    let (hx, hy, depth) = cell.box_inner();
    let local = cell.box_frame.inv_mul(&cell.shape_pose(i));
    let aabb = cell.objects[i].shape.compute_aabb(&local);
    let (lo, hi) = (aabb.mins.as_dvec3(), aabb.maxs.as_dvec3());
    let slack = 0.005;
    lo.x >= -hx - slack
        && hi.x <= hx + slack
        && lo.y >= -hy - slack
        && hi.y <= hy + slack
        && lo.z >= -slack
        && hi.z <= depth + RIM_TOLERANCE
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cell::{Cell, CellConfig};

    #[test]
    fn height_map_sees_an_object_top() {
        let catalog = catalog::Catalog::builtin();
        let mut c = Cell::new(
            &CellConfig::default(),
            &catalog,
            &["006 mustard bottle".to_string()],
        )
        .unwrap();
        let (mins, maxs) = c.objects[0].aabb_at(0.0);
        let pose =
            c.box_frame * Pose::from_parts(Vector::new(0.0, 0.0, -mins.z), c.objects[0].rest);
        c.world.bodies[c.objects[0].body].set_position(pose, true);
        c.world.step();
        let map = HeightMap::measure(&c, &[0]);
        let top = map.height.iter().cloned().fold(0.0, f64::max);
        eprintln!("{}", map.ascii());
        assert!(
            (top - (maxs.z - mins.z) as f64).abs() < 0.003,
            "top {top} vs {}",
            maxs.z - mins.z
        );
    }
}
