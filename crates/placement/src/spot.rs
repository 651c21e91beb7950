//! One position of an object's profile in the height map: the map checks a candidate place must
//! pass (height, fingers, reach) and its score ([`candidate_at`]), what every position of a
//! search shares ([`BoxView`], [`PoseTerms`]), and which positions are tried ([`positions`]).

use crate::height_map::{HeightMap, Profile, Sample};
use crate::load_book::{weight_of, LoadBook};
use crate::orient;
use crate::params::{
    PlaceParams, CARRY_CLEARANCE, CELL, FINGER_THICKNESS, FINGER_WIDTH, MIN_SUPPORT, SAFETY,
    WALL_GAP,
};
use cell_world::cell::Cell;
use cell_world::reach::{self, GRASP_DEPTH};
use rapier3d::math::{Real, Vector};

/// A candidate place of one object, with its cost and what it rests on.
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

/// Cells (1 cm) around a place that a carried object's bottom clears as well, for its sway.
/// It comes in along the place's bearing, so neighbours beside the way are not passed over.
const CARRY_AROUND: i64 = 2;

/// What every candidate of a search needs of the box: its inner half size and depth, the
/// height limit, the map's steps and what stands on the way in from the base.
pub(crate) struct BoxView {
    hx: f64,
    hy: f64,
    depth: f64,
    col_steps: Vec<bool>,
    row_steps: Vec<bool>,
    /// For each map cell, the highest surface on the line from it towards the base.
    approach: Vec<f64>,
}

impl BoxView {
    pub(crate) fn of(cell: &Cell, map: &HeightMap) -> BoxView {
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
pub(crate) struct PoseTerms {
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
    pub(crate) xs: Vec<i64>,
    pub(crate) ys: Vec<i64>,
    /// Each sample's map cell relative to the body origin's.
    cells: Vec<i64>,
}

impl PoseTerms {
    /// `None` when the footprint does not fit inside the walls in this pose.
    pub(crate) fn of(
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
            cells: (p.samples.iter())
                .map(|s| s.mx as i64 * map.ny as i64 + s.my as i64)
                .collect(),
        })
    }

    /// Profile `p` (the one these terms are of) at grid position (kx, ky).
    pub(crate) fn spot<'a>(&'a self, p: &'a Profile, kx: i64, ky: i64) -> Spot<'a> {
        Spot {
            p,
            cells: &self.cells,
            kx,
            ky,
        }
    }
}

/// A profile at grid position (kx, ky); `cells`: each sample's map cell relative to the body
/// origin's ([`PoseTerms::spot`]).
#[derive(Clone, Copy)]
pub(crate) struct Spot<'a> {
    pub(crate) p: &'a Profile,
    cells: &'a [i64],
    pub(crate) kx: i64,
    pub(crate) ky: i64,
}

impl Spot<'_> {
    /// Box-frame (x, y) of the body origin.
    fn xy(&self, map: &HeightMap) -> [f64; 2] {
        [
            map.origin[0] + self.kx as f64 * CELL,
            map.origin[1] + self.ky as f64 * CELL,
        ]
    }

    /// The map cell of the body origin, when the cells of all samples are in the map (their
    /// span is).
    fn origin_cell(&self, map: &HeightMap) -> Option<i64> {
        let (nx, ny) = (map.nx as i64, map.ny as i64);
        let span = self.p.span.map(i64::from);
        let inside = self.kx + span[0] >= 0
            && self.kx + span[1] < nx
            && self.ky + span[2] >= 0
            && self.ky + span[3] < ny;
        inside.then_some(self.kx * ny + self.ky)
    }

    /// Each sample with its map cell, once [`Spot::origin_cell`] is known.
    fn under(&self, origin: i64) -> impl Iterator<Item = (usize, &Sample)> + '_ {
        let cells = self.cells.iter().map(move |c| (origin + c) as usize);
        cells.zip(&self.p.samples)
    }

    /// Resting height of the lowest point (it sinks until some part touches) and, up to
    /// rounding, the mean gap left under the samples resting there, in one pass of four
    /// independent sums. `None` when the footprint leaves the map or the top passes `limit`.
    fn base_and_gap(&self, map: &HeightMap, limit: f64) -> Option<(f64, f64)> {
        let origin = self.origin_cell(map)?;
        let (mut base, mut under) = ([0.0f64; 4], [0.0f64; 4]);
        for (i, (k, s)) in self.under(origin).enumerate() {
            let h = map.height[k];
            base[i % 4] = base[i % 4].max(h - s.b);
            under[i % 4] += s.b - h;
        }
        // The base only grows, so a top past the limit anywhere is past it at the end.
        let base = base.into_iter().fold(0.0, f64::max);
        if base + self.p.height > limit {
            return None;
        }
        let under: f64 = under.iter().sum();
        Some((base, base + under / self.p.samples.len() as f64))
    }

    /// What the underside touches resting at `base` (which [`Spot::base_and_gap`] gave: every
    /// sample is in the map).
    fn touch(&self, map: &HeightMap, base: f64) -> Touch {
        let mut t = Touch {
            touching: 0,
            owners: Vec::new(),
            lo: [f64::MAX; 2],
            hi: [f64::MIN; 2],
            gap: 0.0,
        };
        let Some(origin) = self.origin_cell(map) else {
            return t;
        };
        // Sums in locals: kept in registers, not in `t` behind the owners' vector.
        let (mut gap, mut touching, mut lo, mut hi) = (0.0, 0, t.lo, t.hi);
        for (k, s) in self.under(origin) {
            let h = map.height[k];
            gap += base + s.b - h;
            if h - s.b >= base - 0.004 {
                touching += 1;
                let (dx, dy) = (s.mx as f64 * CELL, s.my as f64 * CELL);
                lo = [lo[0].min(dx), lo[1].min(dy)];
                hi = [hi[0].max(dx), hi[1].max(dy)];
                if let Some(owner) = map.owner[k] {
                    match t.owners.iter_mut().find(|(x, _)| *x == owner) {
                        Some(e) => e.1 += 1.0,
                        None => t.owners.push((owner, 1.0)),
                    }
                }
            }
        }
        Touch {
            touching,
            lo,
            hi,
            gap,
            ..t
        }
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
            let row = (ix * ny) as usize;
            let y0 = (self.ky + p.span[2] as i64 - around).max(0) as usize;
            let y1 = (self.ky + p.span[3] as i64 + around).min(ny - 1) as usize;
            for &h in map.height.get(row + y0..=row + y1).unwrap_or(&[]) {
                carry_bottom = carry_bottom.max(h);
            }
        }
        let on_the_way = match self.origin_cell(map) {
            Some(origin) => self
                .under(origin)
                .fold(0.0, |m: f64, (k, _)| m.max(b.approach[k])),
            None => 0.0,
        };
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
pub(crate) enum Reject {
    TooHigh,
    Fingers {
        unstable: bool,
    },
    Reach {
        unstable: bool,
    },
    /// Not what the search wants ([`Want::SafeStable`]).
    Unwanted,
}

/// What every position of one object's search shares.
pub(crate) struct ObjectSearch<'a> {
    pub(crate) cell: &'a Cell,
    pub(crate) obj: usize,
    pub(crate) map: &'a HeightMap,
    pub(crate) book: &'a LoadBook,
    pub(crate) params: &'a PlaceParams,
    pub(crate) box_: BoxView,
    /// Where people put an object at this point of the order ([`crate::candidates::people_along`]).
    pub(crate) along: f64,
}

/// How far (m) the one-pass mean gap of [`Spot::base_and_gap`] may round above the measured one.
const GAP_ROUNDING: f64 = 1e-9;

impl<'a> ObjectSearch<'a> {
    pub(crate) fn new(
        (cell, obj): (&'a Cell, usize),
        (map, book): (&'a HeightMap, &'a LoadBook),
        params: &'a PlaceParams,
        along: f64,
    ) -> ObjectSearch<'a> {
        ObjectSearch {
            cell,
            obj,
            map,
            book,
            params,
            box_: BoxView::of(cell, map),
            along,
        }
    }

    /// The highest a top may stand (box frame).
    pub(crate) fn height_limit(&self) -> f64 {
        self.box_.depth + self.params.max_above_rim - 0.001
    }
}

/// Slack of a cost bound for rounding: a measured gap sums differences that may round a hair
/// below 0.
pub(crate) const BOUND_SLACK: f64 = 1e-9;

/// At most the cost of the candidate at `at` (within [`BOUND_SLACK`]), when all the weights of
/// gap, support and bump are at least 0: its cost with the mean gap under it, full support and
/// no bump, which are measured later and only add; and the resting height there. `None` where
/// [`candidate_at`] says too high.
pub(crate) fn cost_bound(s: &ObjectSearch, pose: &PoseTerms, at: Spot) -> Option<(f64, f64)> {
    let (base, gap) = at.base_and_gap(s.map, s.height_limit())?;
    Some((least_cost(s, pose, at, base, gap - GAP_ROUNDING), base))
}

/// The cost at `at` resting at `base` with mean gap `gap` (at least 0), full support and no
/// bump: what a bound takes for the terms it has not measured.
pub(crate) fn least_cost(s: &ObjectSearch, pose: &PoseTerms, at: Spot, base: f64, gap: f64) -> f64 {
    let mut terms = CostTerms::at(s, pose, at.p, at.xy(s.map), base);
    terms.gap = gap.max(0.0);
    terms.cost(s, pose, at.p)
}

/// Which candidates a search wants.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Want {
    Every,
    /// Only safe, stable ones: the others are `Reject::Unwanted` before the fingers and the
    /// reach are checked.
    SafeStable,
}

/// The candidate at `at`, or the map check it fails (its orientation index is set by the caller).
pub(crate) fn candidate_at(
    s: &ObjectSearch,
    pose: &PoseTerms,
    at: Spot,
    want: Want,
) -> Result<Candidate, Reject> {
    let (base, _) = (at.base_and_gap(s.map, s.height_limit())).ok_or(Reject::TooHigh)?;
    candidate_resting_at(s, pose, at, base, want)
}

/// [`candidate_at`] with its resting height `base` known.
pub(crate) fn candidate_resting_at(
    s: &ObjectSearch,
    pose: &PoseTerms,
    at: Spot,
    base: f64,
    want: Want,
) -> Result<Candidate, Reject> {
    let (p, b, map) = (at.p, &s.box_, s.map);
    let [x, y] = at.xy(map);
    let mut terms = CostTerms::at(s, pose, p, [x, y], base);
    let top = terms.top;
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
    let loads = || {
        let n = t.touching.max(1) as f64;
        let supports: Vec<(usize, f64)> = t.owners.iter().map(|(w, c)| (*w, c / n)).collect();
        let (excess, overloads) = overloads(s.cell, s.book, &supports, weight_of(s.cell, s.obj));
        (supports, excess, overloads)
    };
    // Only a search that wants safe places pays for the loads before the fingers and reach.
    let early = (want == Want::SafeStable).then(loads);
    if early
        .as_ref()
        .is_some_and(|(_, excess, _)| !(stable && *excess == 0.0))
    {
        return Err(Reject::Unwanted);
    }
    if !fingers_fit(map, p, x, y, top, b.depth, b.hx, b.hy) {
        return Err(Reject::Fingers { unstable: !stable });
    }
    // The arm must reach the TCP carried in there (tall objects go nearer the arm).
    let carry_bottom = at.carry_bottom(map, b);
    let tcp = s.cell.box_frame
        * Vector::new(
            (x + p.grip_centre[0]) as Real,
            (y + p.grip_centre[1]) as Real,
            (carry_bottom + pose.hang) as Real,
        );
    if !reach::reaches(s.cell, tcp) {
        return Err(Reject::Reach { unstable: !stable });
    }
    let (supports, excess, overloads) = early.unwrap_or_else(loads);
    if s.params.weights.bump != 0.0 {
        terms.bump = at.bump(map, top);
    }
    terms.gap = t.gap / p.samples.len() as f64;
    terms.support = support;
    Ok(Candidate {
        cost: terms.cost(s, pose, p),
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

/// The terms of a candidate's cost that depend on where it is; `gap`, `support` and `bump`
/// start at what costs least (0, full support, 0) until they are measured.
struct CostTerms {
    gap: f64,
    base: f64,
    top: f64,
    far: f64,
    side: f64,
    support: f64,
    bump: f64,
    people: f64,
}

impl CostTerms {
    fn at(s: &ObjectSearch, pose: &PoseTerms, p: &Profile, [x, y]: [f64; 2], base: f64) -> Self {
        let (hx, hy) = (s.box_.hx, s.box_.hy);
        let far = if pose.reach_limited {
            ((x + p.mins[0]) - pose.near_edge).max(0.0) / (2.0 * hx)
        } else {
            (pose.far_edge - (x + p.maxs[0])).max(0.0) / (2.0 * hx)
        };
        // A pose the arm reaches only near its wall fills that wall from the left corner by its
        // centre, not its far side: a tall item stands along the side wall and leaves the arm's
        // wall to the next one (a cracker box across it takes all the reachable standing room of
        // p11_s1's two bleach cleansers).
        let side = if pose.reach_limited {
            (hy - (y + (p.mins[1] + p.maxs[1]) / 2.0)) / (2.0 * hy)
        } else {
            (hy - (y + p.maxs[1])) / (2.0 * hy)
        };
        CostTerms {
            gap: 0.0,
            base,
            top: base + p.height,
            far,
            side,
            support: 1.0,
            bump: 0.0,
            people: ((x + (p.mins[0] + p.maxs[0]) / 2.0) / hx - s.along).abs(),
        }
    }

    fn cost(&self, s: &ObjectSearch, pose: &PoseTerms, p: &Profile) -> f64 {
        let (w, depth) = (s.params.weights, s.box_.depth);
        w.gap * self.gap
            + w.base * self.base
            + w.top * self.top
            + w.above * (self.top - depth).max(0.0)
            + w.far * self.far
            + w.side * self.side
            + w.support * (1.0 - self.support)
            + w.waste * pose.waste
            + w.area * pose.area
            + w.bump * self.bump
            + w.people * self.people
            + w.pose * pose.unlike_people
            + if pose.rolls {
                w.roll * (self.base + p.height / 2.0 - depth).max(0.0)
            } else {
                0.0
            }
            + if pose.turned { w.turn } else { 0.0 }
    }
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
pub(crate) fn positions(
    steps: &[bool],
    range: (i64, i64),
    span: (i32, i32),
    finger: i64,
) -> Vec<i64> {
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
