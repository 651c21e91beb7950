//! Candidate places for one object in the height map: positions against walls and steps, the
//! map checks (height, stability, fingers, reach, loads) and the score (`candidates`); why none
//! was left ([`Cause`]); each object's profiles ([`profiles_of`]).

use crate::height_map::{HeightMap, Profile, Sample};
use crate::load_book::LoadBook;
use crate::orient;
use crate::params::{
    PlaceParams, CELL, FINGER_THICKNESS, FINGER_WIDTH, MIN_SUPPORT, SAFETY, WALL_GAP,
};
use cell_world::cell::Cell;
use cell_world::reach::{self, GRASP_DEPTH};
use rapier3d::math::{Pose, Real, Vector};
use std::rc::Rc;

/// Cells (1 cm) around a place that a carried object's bottom clears as well, for its sway.
/// It comes in along the place's bearing, so neighbours beside the way are not passed over.
/// Clearance (m) of a carried object's bottom over the rim and what it passes.
pub const CARRY_CLEARANCE: f64 = 0.02;

/// The check that stopped an object's most promising places when none was left: the map checks
/// in the order they are made (a position that passes one goes on to the next), then parry3d and
/// the drop test. The bench counts these per object left out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    /// No graspable pose, or no footprint fits the inner walls at all.
    NoPose,
    /// Every position puts its top more than `max_above_rim` over the rim.
    TooHigh,
    /// Low enough somewhere, but never stable there.
    Unstable,
    /// Low and stable somewhere, but the fingers had no room beside it.
    Fingers,
    /// Passed the map checks somewhere, but out of the arm's reach there.
    Reach,
    /// Passed the map checks, but parry3d found it touching a neighbour or a wall.
    Overlap,
    /// Passed every check, but it moved, tipped or overloaded something when dropped.
    Drop,
    /// The deadline passed before any place passed its drop test.
    Deadline,
}

impl Cause {
    pub fn label(self) -> &'static str {
        match self {
            Cause::NoPose => "no pose fits",
            Cause::TooHigh => "too high everywhere",
            Cause::Unstable => "unstable",
            Cause::Fingers => "no room for the fingers",
            Cause::Reach => "out of reach",
            Cause::Overlap => "overlaps (parry3d)",
            Cause::Drop => "failed the drop test",
            Cause::Deadline => "no place tested in time",
        }
    }
}

/// Why a search found no place: the reason for people and the check that stopped it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NoPlace {
    pub reason: String,
    pub cause: Cause,
}

/// How much searching a call does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Search {
    /// Is there any place at all? Stops at the first candidate that passes the map checks.
    Any,
    /// The best place, checked with parry3d and, where needed, by a drop in rapier.
    Best,
}

/// Object `obj`'s profiles: one per orientation it may be packed in ([`orient::orientations`]
/// from its resting pose on the table). They depend only on its shape and that resting pose.
pub fn profiles_of(cell: &Cell, obj: usize) -> Vec<Profile> {
    let o = &cell.objects[obj];
    orient::orientations(o, o.rest)
        .into_iter()
        .map(|p| Profile::of(cell, obj, p.rest, p.yaw))
        .collect()
}

/// Where people put the objects of an order along the box's long side, by tenths of the order
/// (the k-th of n objects is in tenth 10 k / n): the median of BoxED's place positions
/// (`placeTranslation` x, over the inner half length; 4008 first placements of 228 scenes),
/// with the end people start from at -1. People start in a corner with the tall things (cracker
/// box, bleach, sugar box) and fill along the long side; this arm stands tall things only in the
/// half of the box nearer itself, so their end is the arm's (the box's -x).
pub const PEOPLE_ALONG: [f64; 10] = [
    -0.58, -0.47, -0.24, 0.04, 0.17, 0.34, 0.40, 0.45, 0.42, 0.42,
];

/// [`PEOPLE_ALONG`] at `progress` (share of the order packed, 0..1).
pub fn people_along(progress: f64) -> f64 {
    PEOPLE_ALONG[((progress * 10.0) as usize).min(9)]
}

/// Object `obj`'s weight (N).
pub(crate) fn weight_of(cell: &Cell, obj: usize) -> f64 {
    cell.objects[obj].spec.mass * crate::load_book::GRAVITY
}

/// Each object's profiles ([`profiles_of`]), sampled once: they depend only on its shape and
/// resting pose.
#[derive(Default)]
pub(crate) struct ProfileCache(Vec<Option<Rc<[Profile]>>>);

impl ProfileCache {
    pub(crate) fn of(&mut self, cell: &Cell, obj: usize) -> Rc<[Profile]> {
        if self.0.len() < cell.objects.len() {
            self.0.resize(cell.objects.len(), None);
        }
        self.0[obj]
            .get_or_insert_with(|| profiles_of(cell, obj).into())
            .clone()
    }

    pub(crate) fn set(&mut self, obj: usize, profiles: Rc<[Profile]>) {
        if self.0.len() <= obj {
            self.0.resize(obj + 1, None);
        }
        self.0[obj] = Some(profiles);
    }
}

const CARRY_AROUND: i64 = 2;

pub(crate) struct Candidate {
    pub(crate) cost: f64,
    /// Index into the object's profiles.
    pub(crate) orientation: usize,
    pub(crate) x: f64,
    pub(crate) y: f64,
    pub(crate) base: f64,
    pub(crate) top: f64,
    pub(crate) supports: Vec<(usize, f64)>,
    pub(crate) excess: f64,
    pub(crate) overloads: Vec<usize>,
    /// Needs a drop test: it does not stand flat on the floor.
    pub(crate) check: bool,
    /// Stable by the map (on the floor, or enough support under its centre of mass).
    pub(crate) stable: bool,
    pub(crate) carry_bottom: f64,
}

/// Positions turned down by each map check (the first one each failed).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Rejections {
    too_high: usize,
    unstable: usize,
    fingers: usize,
    reach: usize,
}

impl Rejections {
    /// The furthest check some position got to and failed.
    pub(crate) fn cause(&self) -> Cause {
        if self.reach > 0 {
            Cause::Reach
        } else if self.fingers > 0 {
            Cause::Fingers
        } else if self.unstable > 0 {
            Cause::Unstable
        } else if self.too_high > 0 {
            Cause::TooHigh
        } else {
            Cause::NoPose
        }
    }
}

/// Raises `map` under candidate `c` (in pose `p`) to its top, as object `owner`.
pub(crate) fn raise(map: &mut HeightMap, p: &Profile, c: &Candidate, owner: usize) {
    let kx = ((c.x - map.origin[0]) / CELL).round() as i64;
    let ky = ((c.y - map.origin[1]) / CELL).round() as i64;
    let (nx, ny) = (map.nx as i64, map.ny as i64);
    for s in &p.samples {
        let (ix, iy) = (kx + s.mx as i64, ky + s.my as i64);
        if ix >= 0 && iy >= 0 && ix < nx && iy < ny {
            let i = (ix * ny + iy) as usize;
            if c.top > map.height[i] {
                map.height[i] = c.top;
                map.owner[i] = Some(owner);
            }
        }
    }
}

/// Every candidate for `obj` over its profiles, best first; whether any footprint fits the box at
/// all; and what the map checks turned down. `along`: where people put an object at this point
/// of the order ([`people_along`]).
#[allow(clippy::too_many_arguments)] // the search's inputs
pub(crate) fn candidates(
    cell: &Cell,
    obj: usize,
    profiles: &[Profile],
    map: &HeightMap,
    book: &LoadBook,
    params: &PlaceParams,
    search: Search,
    along: f64,
) -> (Vec<Candidate>, bool, Rejections) {
    let o = &cell.objects[obj];
    let box_ = BoxView::of(cell, map);
    let mut out = Vec::new();
    let mut fits_footprint = false;
    let mut dropped = Rejections::default();
    for (oi, p) in profiles.iter().enumerate() {
        let Some(pose) = PoseTerms::of(cell, map, obj, p, params, &box_) else {
            continue;
        };
        fits_footprint = true;
        for &kx in &pose.xs {
            for &ky in &pose.ys {
                let at = Spot { p, kx, ky };
                match candidate_at(cell, obj, map, book, params, &box_, &pose, at, along) {
                    Ok(mut c) => {
                        c.orientation = oi;
                        dropped.unstable += !c.stable as usize;
                        let done = search == Search::Any && c.excess == 0.0 && c.stable;
                        out.push(c);
                        if done {
                            return (out, true, dropped);
                        }
                    }
                    Err(Reject::TooHigh) => dropped.too_high += 1,
                    Err(Reject::Fingers { unstable }) => {
                        dropped.unstable += unstable as usize;
                        dropped.fingers += 1;
                    }
                    Err(Reject::Reach { unstable }) => {
                        dropped.unstable += unstable as usize;
                        dropped.reach += 1;
                    }
                }
            }
        }
    }
    log::debug!(
        "{}: {} candidates; dropped: {} too high, {} unstable, {} no room for the fingers, {} out of reach",
        o.id,
        out.len(),
        dropped.too_high,
        dropped.unstable,
        dropped.fingers,
        dropped.reach
    );
    sort_candidates(&mut out);
    if search == Search::Best && log::log_enabled!(log::Level::Trace) {
        trace_best_per_pose(&o.id, profiles, &out);
    }
    (out, fits_footprint, dropped)
}

/// What every candidate of a search needs of the box: its inner half size and depth, the
/// height limit, the map's steps and what stands on the way in from the base.
struct BoxView {
    hx: f64,
    hy: f64,
    depth: f64,
    col_steps: Vec<bool>,
    row_steps: Vec<bool>,
    /// For each map cell, the highest surface on the line from it towards the base.
    approach: Vec<f64>,
}

impl BoxView {
    fn of(cell: &Cell, map: &HeightMap) -> BoxView {
        let (hx, hy, depth) = cell.box_inner();
        let (col_steps, row_steps) = map.steps();
        // What an object carried out from the base along its place's bearing passes over.
        let base = cell.box_frame.inv_mul(&cell.arm.mount).translation;
        BoxView {
            hx,
            hy,
            depth,
            col_steps,
            row_steps,
            approach: map.approach([base.x as f64, base.y as f64]),
        }
    }
}

/// What a candidate's cost takes from its pose alone, and the positions tried in it.
struct PoseTerms {
    turned: bool,
    /// Share of people's releases with another face up.
    unlike_people: f64,
    rolls: bool,
    waste: f64,
    area: f64,
    /// How far the object hangs below the TCP.
    hang: f64,
    far_edge: f64,
    near_edge: f64,
    /// The arm does not carry it to the far wall in this pose.
    reach_limited: bool,
    xs: Vec<i64>,
    ys: Vec<i64>,
}

impl PoseTerms {
    /// `None` when the footprint does not fit inside the walls in this pose.
    fn of(
        cell: &Cell,
        map: &HeightMap,
        obj: usize,
        p: &Profile,
        params: &PlaceParams,
        b: &BoxView,
    ) -> Option<PoseTerms> {
        let o = &cell.objects[obj];
        let several_rests = orient::rests(o).len() > 1;
        let unlike_people = match params.faces.share(&o.spec.name, p.rest) {
            Some(share) if several_rests => 1.0 - share,
            _ => 0.0,
        };
        let rolls = match o.spec.shape {
            catalog::Shape::Sphere | catalog::Shape::Capsule => true,
            catalog::Shape::Cylinder => (p.rest * Vector::Z).z.abs() < 0.99,
            catalog::Shape::Box => false,
        };
        let rectangle = ((p.span[1] - p.span[0] + 1) * (p.span[3] - p.span[2] + 1)) as f64;
        let ((kx0, kx1), (ky0, ky1)) = k_ranges(map, p, b.hx, b.hy);
        if kx1 < kx0 || ky1 < ky0 {
            return None;
        }
        let finger_cells = ((FINGER_THICKNESS + 0.002) / CELL).ceil() as i64;
        // The far end the arm reaches in this pose (carried in over the rim, on the box's centre
        // line, where it reaches farthest): "far side first" counts from there, so a tall object
        // standing is not put off for lying flat farther out. A pose the arm does not carry to
        // the far wall (a tall item standing) fills from the arm's wall out instead, so the next
        // such item still finds a reachable place.
        let far_kx = farthest_reached(cell, map, p, kx0, kx1);
        Some(PoseTerms {
            turned: p.rest.angle_between(o.rest) > 1e-3,
            unlike_people,
            rolls,
            waste: 1.0 - p.samples.len() as f64 / rectangle.max(1.0),
            area: p.samples.len() as f64 / (map.nx * map.ny) as f64,
            hang: p.height - GRASP_DEPTH.min(p.height / 2.0),
            far_edge: map.origin[0] + far_kx as f64 * CELL + p.maxs[0],
            near_edge: map.origin[0] + kx0 as f64 * CELL + p.mins[0],
            reach_limited: far_kx < kx1,
            xs: positions(
                &b.col_steps,
                (kx0, kx1),
                (p.span[0], p.span[1]),
                finger_cells,
            ),
            ys: positions(
                &b.row_steps,
                (ky0, ky1),
                (p.span[2], p.span[3]),
                finger_cells,
            ),
        })
    }
}

/// A profile at grid position (kx, ky).
#[derive(Clone, Copy)]
struct Spot<'a> {
    p: &'a Profile,
    kx: i64,
    ky: i64,
}

impl Spot<'_> {
    /// The map cell under sample `s`, if inside the map.
    fn cell_of(&self, map: &HeightMap, s: &Sample) -> Option<usize> {
        let (nx, ny) = (map.nx as i64, map.ny as i64);
        let (ix, iy) = (self.kx + s.mx as i64, self.ky + s.my as i64);
        (ix >= 0 && iy >= 0 && ix < nx && iy < ny).then(|| (ix * ny + iy) as usize)
    }

    /// Resting height of the lowest point: it sinks until some part touches. `None` when the
    /// footprint leaves the map or the top passes `limit`.
    fn base(&self, map: &HeightMap, limit: f64) -> Option<f64> {
        let mut base: f64 = 0.0;
        for s in &self.p.samples {
            let k = self.cell_of(map, s)?;
            base = base.max(map.height[k] - s.b);
            if base + self.p.height > limit {
                return None;
            }
        }
        Some(base)
    }

    /// What the underside touches resting at `base`.
    fn touch(&self, map: &HeightMap, base: f64) -> Touch {
        let mut t = Touch {
            touching: 0,
            owners: Vec::new(),
            lo: [f64::MAX; 2],
            hi: [f64::MIN; 2],
            gap: 0.0,
        };
        for s in &self.p.samples {
            let Some(k) = self.cell_of(map, s) else {
                continue;
            };
            t.gap += base + s.b - map.height[k];
            if map.height[k] - s.b >= base - 0.004 {
                t.touching += 1;
                let (dx, dy) = (s.mx as f64 * CELL, s.my as f64 * CELL);
                t.lo = [t.lo[0].min(dx), t.lo[1].min(dy)];
                t.hi = [t.hi[0].max(dx), t.hi[1].max(dy)];
                if let Some(owner) = map.owner[k] {
                    match t.owners.iter_mut().find(|(x, _)| *x == owner) {
                        Some(e) => e.1 += 1.0,
                        None => t.owners.push((owner, 1.0)),
                    }
                }
            }
        }
        t
    }

    /// Box-frame height its bottom clears carried in: over the rim, what stands within 1 cm of
    /// its footprint, and what stands between the arm's wall and the place (it comes in from
    /// the base along the place's bearing).
    fn carry_bottom(&self, map: &HeightMap, b: &BoxView) -> f64 {
        let (p, nx, ny) = (self.p, map.nx as i64, map.ny as i64);
        let around = CARRY_AROUND;
        let mut carry_bottom = b.depth;
        for ix in (self.kx + p.span[0] as i64 - around).max(0)
            ..=(self.kx + p.span[1] as i64 + around).min(nx - 1)
        {
            for iy in (self.ky + p.span[2] as i64 - around).max(0)
                ..=(self.ky + p.span[3] as i64 + around).min(ny - 1)
            {
                carry_bottom = carry_bottom.max(map.height[(ix * ny + iy) as usize]);
            }
        }
        let on_the_way = p
            .samples
            .iter()
            .filter_map(|s| self.cell_of(map, s))
            .fold(0.0, |m: f64, k| m.max(b.approach[k]));
        carry_bottom.max(on_the_way) + CARRY_CLEARANCE
    }

    /// Mean step between its top and the surface just around its footprint.
    fn bump(&self, map: &HeightMap, top: f64) -> f64 {
        let (p, nx, ny) = (self.p, map.nx as i64, map.ny as i64);
        let (mut steps, mut around) = (0.0, 0usize);
        let (x0, x1) = (
            self.kx + p.span[0] as i64 - 1,
            self.kx + p.span[1] as i64 + 1,
        );
        let (y0, y1) = (
            self.ky + p.span[2] as i64 - 1,
            self.ky + p.span[3] as i64 + 1,
        );
        let mut add = |ix: i64, iy: i64| {
            if ix >= 0 && iy >= 0 && ix < nx && iy < ny {
                steps += (top - map.height[(ix * ny + iy) as usize]).abs();
                around += 1;
            }
        };
        for iy in y0 + 1..y1 {
            add(x0, iy);
            add(x1, iy);
        }
        for ix in x0 + 1..x1 {
            add(ix, y0);
            add(ix, y1);
        }
        steps / around.max(1) as f64
    }
}

/// What an underside touches at its resting height.
struct Touch {
    /// Samples touching, and how many of them each object owns.
    touching: usize,
    owners: Vec<(usize, f64)>,
    /// Bounds of the touching samples relative to the body origin.
    lo: [f64; 2],
    hi: [f64; 2],
    /// Sum of the gaps left under the samples.
    gap: f64,
}

/// Why a position is not a candidate (`unstable`: it was not stable by the map either).
enum Reject {
    TooHigh,
    Fingers { unstable: bool },
    Reach { unstable: bool },
}

/// The candidate at `at`, or the map check it fails (its orientation index is set by the caller).
#[allow(clippy::too_many_arguments)] // the search's inputs and the position
fn candidate_at(
    cell: &Cell,
    obj: usize,
    map: &HeightMap,
    book: &LoadBook,
    params: &PlaceParams,
    b: &BoxView,
    pose: &PoseTerms,
    at: Spot,
    along: f64,
) -> Result<Candidate, Reject> {
    let p = at.p;
    let limit = b.depth + params.max_above_rim - 0.001;
    let base = at.base(map, limit).ok_or(Reject::TooHigh)?;
    let top = base + p.height;
    let x = map.origin[0] + at.kx as f64 * CELL;
    let y = map.origin[1] + at.ky as f64 * CELL;
    let t = at.touch(map, base);
    let support = (t.touching as f64 / p.flat as f64).min(1.0);
    let on_floor = base < 0.003;
    // Stable: on the floor, or the centre of mass over what it touches, enough support. Not
    // stable by the map: tried only after every stable place, and dropped in physics first,
    // which has the last word (bread over fruit often stays put).
    let m = CELL / 2.0;
    let stable = on_floor
        || (support >= MIN_SUPPORT
            && p.com[0] >= t.lo[0] - m
            && p.com[0] <= t.hi[0] + m
            && p.com[1] >= t.lo[1] - m
            && p.com[1] <= t.hi[1] + m);
    if !fingers_fit(map, p, x, y, top, b.depth, b.hx, b.hy) {
        return Err(Reject::Fingers { unstable: !stable });
    }
    // The arm must reach the TCP carried in there (tall objects go nearer the arm).
    let carry_bottom = at.carry_bottom(map, b);
    let tcp = cell.box_frame
        * Vector::new(
            (x + p.grip_centre[0]) as Real,
            (y + p.grip_centre[1]) as Real,
            (carry_bottom + pose.hang) as Real,
        );
    if !reach::reaches(cell, tcp) {
        return Err(Reject::Reach { unstable: !stable });
    }
    let n = t.touching.max(1) as f64;
    let supports: Vec<(usize, f64)> = t.owners.iter().map(|(w, c)| (*w, c / n)).collect();
    let (excess, overloads) = overloads(cell, book, &supports, weight_of(cell, obj));
    let w = params.weights;
    let bump = if w.bump != 0.0 {
        at.bump(map, top)
    } else {
        0.0
    };
    let (hx, hy, depth) = (b.hx, b.hy, b.depth);
    let far = if pose.reach_limited {
        ((x + p.mins[0]) - pose.near_edge).max(0.0) / (2.0 * hx)
    } else {
        (pose.far_edge - (x + p.maxs[0])).max(0.0) / (2.0 * hx)
    };
    let people = ((x + (p.mins[0] + p.maxs[0]) / 2.0) / hx - along).abs();
    // A pose the arm reaches only near its wall fills that wall from the left corner by its
    // centre, not its far side: a tall item stands along the side wall and leaves the arm's
    // wall to the next one (a cracker box across it takes all the reachable standing room of
    // p11_s1's two bleach cleansers).
    let side = if pose.reach_limited {
        (hy - (y + (p.mins[1] + p.maxs[1]) / 2.0)) / (2.0 * hy)
    } else {
        (hy - (y + p.maxs[1])) / (2.0 * hy)
    };
    let gap = t.gap / p.samples.len() as f64;
    let cost = w.gap * gap
        + w.base * base
        + w.top * top
        + w.above * (top - depth).max(0.0)
        + w.far * far
        + w.side * side
        + w.support * (1.0 - support)
        + w.waste * pose.waste
        + w.area * pose.area
        + w.bump * bump
        + w.people * people
        + w.pose * pose.unlike_people
        + if pose.rolls {
            w.roll * (base + p.height / 2.0 - depth).max(0.0)
        } else {
            0.0
        }
        + if pose.turned { w.turn } else { 0.0 };
    Ok(Candidate {
        cost,
        orientation: 0,
        x,
        y,
        base,
        top,
        supports,
        excess,
        overloads,
        check: !(on_floor && p.flat_bottom),
        stable,
        carry_bottom,
    })
}

/// How far the most loaded fragile object goes past [`SAFETY`] of its limit (0: none) with
/// `weight` added on `supports`, and which fragile objects go past it.
fn overloads(
    cell: &Cell,
    book: &LoadBook,
    supports: &[(usize, f64)],
    weight: f64,
) -> (f64, Vec<usize>) {
    let mut adds = Vec::new();
    book.spread(supports, weight, &mut adds, 0);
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
    (excess, overloads)
}

/// Safe candidates first (by cost); then the least overloading. The sort is stable and the
/// candidates come in a fixed order, so ties always break the same way.
fn sort_candidates(out: &mut [Candidate]) {
    out.sort_by(|a, b| {
        (a.excess > 0.0)
            .cmp(&(b.excess > 0.0))
            .then(b.stable.cmp(&a.stable))
            .then(a.excess.total_cmp(&b.excess))
            .then(a.cost.total_cmp(&b.cost))
    });
}

/// The best candidate of each pose, for comparing orientations (`--log trace`).
fn trace_best_per_pose(id: &str, profiles: &[Profile], out: &[Candidate]) {
    let mut seen: Vec<usize> = Vec::new();
    for c in out {
        if !seen.contains(&c.orientation) {
            seen.push(c.orientation);
            let p = &profiles[c.orientation];
            log::trace!(
                "{id}: best in pose {} ({:.3} m high): cost {:.4} at ({:.3}, {:.3}), top {:.3}, \
                 excess {:.2}, stable {}",
                c.orientation,
                p.height,
                c.cost,
                c.x,
                c.y,
                c.top,
                c.excess,
                c.stable
            );
        }
    }
}

/// Grid positions k of the body origin (at `map.origin + k * CELL`, so sample (mx, my) is cell
/// k + m) that keep the footprint inside the walls, along x and along y.
fn k_ranges(map: &HeightMap, p: &Profile, hx: f64, hy: f64) -> ((i64, i64), (i64, i64)) {
    let k_range = |origin: f64, half: f64, lo: f64, hi: f64| {
        let a = ((-half + WALL_GAP - lo - origin) / CELL - 1e-9).ceil() as i64;
        let b = ((half - WALL_GAP - hi - origin) / CELL + 1e-9).floor() as i64;
        (a, b)
    };
    (
        k_range(map.origin[0], hx, p.mins[0], p.maxs[0]),
        k_range(map.origin[1], hy, p.mins[1], p.maxs[1]),
    )
}

/// The farthest grid position along x in `kx0..=kx1` where the arm reaches the TCP of an object
/// in pose `p` carried in over the rim, on the box's centre line (where it reaches farthest);
/// `kx0` when it reaches none.
fn farthest_reached(cell: &Cell, map: &HeightMap, p: &Profile, kx0: i64, kx1: i64) -> i64 {
    let depth = cell.box_inner().2;
    let hang = p.height - GRASP_DEPTH.min(p.height / 2.0);
    let mut far_kx = kx1;
    while far_kx > kx0 {
        let x = map.origin[0] + far_kx as f64 * CELL + p.grip_centre[0];
        let tcp =
            cell.box_frame * Vector::new(x as Real, 0.0, (depth + CARRY_CLEARANCE + hang) as Real);
        if reach::reaches(cell, tcp) {
            break;
        }
        far_kx -= 1;
    }
    far_kx
}

/// Grid positions along one axis for a footprint whose samples span cells `span` of the body
/// origin: against either wall, and against each step of the height map from either side, touching
/// it or a finger's width (`finger` cells) away; sorted, without repeats, inside `range`.
fn positions(steps: &[bool], range: (i64, i64), span: (i32, i32), finger: i64) -> Vec<i64> {
    let (lo, hi) = range;
    let (m0, m1) = (span.0 as i64, span.1 as i64);
    let mut out = vec![lo, hi, lo + finger, hi - finger];
    for (c, _) in steps.iter().enumerate().filter(|(_, s)| **s) {
        let c = c as i64;
        // First footprint cell at c (the region right of the step), or last at c - 1 (left of it).
        out.extend([c - m0, c - m0 + finger, c - 1 - m1, c - 1 - m1 - finger]);
    }
    out.retain(|k| (lo..=hi).contains(k));
    out.sort_unstable();
    out.dedup();
    out
}

/// True when both fingers can pass down beside the object at box (x, y) with its top at `top`: the
/// strips they need (a finger's thickness beyond each face across the jaws, a finger's width
/// along them, down to the finger tips) hold nothing higher than the tips, inside the walls or
/// over their top.
#[allow(clippy::too_many_arguments)] // the candidate's numbers, each used once
fn fingers_fit(
    map: &HeightMap,
    p: &Profile,
    x: f64,
    y: f64,
    top: f64,
    depth: f64,
    hx: f64,
    hy: f64,
) -> bool {
    let tip = top - GRASP_DEPTH.min(p.height / 2.0);
    let (cx, cy) = (x + p.grip_centre[0], y + p.grip_centre[1]);
    let (ux, uy) = (p.jaw[0], p.jaw[1]);
    let (vx, vy) = (-uy, ux);
    for side in [-1.0, 1.0] {
        for t in [0.002, 0.007, FINGER_THICKNESS] {
            for s in [-FINGER_WIDTH / 2.0, 0.0, FINGER_WIDTH / 2.0] {
                let d = side * (p.half_width + t);
                let (px, py) = (cx + ux * d + vx * s, cy + uy * d + vy * s);
                let outside = px.abs() > hx || py.abs() > hy;
                let h = if outside {
                    depth
                } else {
                    map.at(px, py, depth)
                };
                if h > tip - 0.002 {
                    return false;
                }
            }
        }
    }
    true
}

/// World body pose with the profile's body origin at box (x, y) and its lowest point at box
/// height z.
pub(crate) fn candidate_pose(cell: &Cell, p: &Profile, x: f64, y: f64, z: f64) -> Pose {
    let local = Pose::from_parts(
        Vector::new(x as Real, y as Real, (z - p.mins[2]) as Real),
        orient::rotation(p.rest, p.yaw),
    );
    cell.box_frame * local
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn candidate_positions_are_walls_and_both_sides_of_each_step() {
        let mut steps = vec![false; 20];
        steps[10] = true;
        // Footprint cells -2..=2 of the origin, origin allowed at 2..=17, fingers 3 cells.
        let xs = positions(&steps, (2, 17), (-2, 2), 3);
        assert_eq!(xs, vec![2, 4, 5, 7, 12, 14, 15, 17]);
    }
}
