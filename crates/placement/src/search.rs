//! Where to put the next object in the box: a height-map search over the object's orientations,
//! scored like the strongest published placers, then checked in rapier itself.
//!
//! 1. The box floor is rasterised in 5 mm cells ([`CELL`]); each cell's height is a ray cast
//!    straight down against the objects already in the box (their real, settled poses), and
//!    remembers which object it hit ([`HeightMap`]).
//! 2. Orientations: the object's stable resting poses times yaws that a top-down grasp can hold
//!    ([`crate::orient`]). For each, its underside is sampled on the same grid ([`Profile`]), so at a
//!    grid position the object rests at the largest difference between box height and underside
//!    height under its footprint: it sinks until some part touches (fruit settles between cans).
//! 3. Candidate positions, as Wang & Hauser (ICRA 2019) and Zhao et al. (TOG 2023) take them: the
//!    footprint against a wall or against a step of the height map (where an equal-height region
//!    ends), on either side of it, and a finger's width away from it; every combination of such x
//!    and y positions inside the walls (3 mm gap, [`WALL_GAP`]).
//! 4. Kept when the top stands at most `max_above_rim` over the rim and the fingers fit: the
//!    strips where they pass down beside the object (12 mm thick, 20 mm wide, to 3 cm below its
//!    top) are clear of neighbours and walls. Stable by the map (on the floor, or its centre of
//!    mass over what it touches with at least [`MIN_SUPPORT`] of its flat underside supported)
//!    comes first; a place the map calls unstable is still tried after every stable one, since
//!    the drop test has the last word (bread lying over fruit often stays put).
//! 5. Score ([`Weights`]), lower first: deepest bottom first with least gap left under it
//!    (height-map minimisation), a low top (below the rim if it can be), the far end of the box
//!    (as far as the arm reaches in that pose; a pose it does not carry to the far wall, a tall
//!    item standing, from the arm's wall out) and its left side first (people start in a corner
//!    and fill along the long side; in a pose that reaches only near the arm's wall, its centre
//!    nearest the left wall); poorly
//!    supported spots, footprints that waste the corners of their bounding rectangle (a box
//!    turned 45 degrees), large footprints (a tall item standing leaves floor for the rest), steps
//!    between its top and the surface around it (a level surface leaves room for wide flat things
//!    packed last, as bread and bananas are), a round thing resting with its centre above the rim
//!    (it rolls off what it tops) and regrasps cost extra; and `pose` adds the share of people's
//!    releases that had another face up ([`crate::people_faces`]): a bleach cleanser lying
//!    flat leaves a level surface, but people stood it upright 95% of the time, and the floor it
//!    would take is what the rest of the order needs.
//!    A place an object fell out of before is not chosen for it again ([`Placer::fell_from`]).
//! 6. Loads: the object's weight is shared among the objects under it and passed down through what
//!    supports them ([`LoadBook`]); a candidate is safe if every fragile object stays below
//!    [`SAFETY`] of its load limit; unsafe ones come after every safe one.
//!    The arm must reach the place: carried out from the base along the place's bearing with its
//!    bottom 2 cm over the rim, over what stands between the arm's wall and the place
//!    ([`HeightMap::approach`]) and over what stands within 1 cm of it, the TCP has to be within
//!    reach ([`cell_world::reach::reaches`]), so tall objects go nearer the arm.
//! 7. Lookahead ([`LOOKAHEAD`] best distinct candidates, and the best safe, stable one of each
//!    other face up): one that takes the last place of an object still on the table goes after
//!    those that do not. Each robust object that has a place now must still have one with the
//!    candidate's footprint raised to its top; the fragile ones, which go on top last, must fit
//!    together over what the robust ones will fill (their volume poured into the lowest cells,
//!    [`HeightMap::pour`]), each taking its best place in turn. The greedy score alone gave the
//!    last flat patch to whatever came first, and the bread, banana or egg carton packed last
//!    found nothing ("too high everywhere"); two bleach cleansers standing, as people stand them,
//!    leave no room above the rim for two egg cartons, lying down they do.
//! 8. Candidates in that order are checked with parry3d against the objects and walls (at least
//!    2 mm from each, lifted by up to 9 mm); one that does not rest flat on the floor is then
//!    dropped in a copy of the world
//!    ([`verify`]): accepted if it moved less than 2 cm, tilted less than 15 degrees, is in the box,
//!    overloads nothing fragile (its peak load, averaged as the episode averages it, within
//!    [`verify::PEAK_SHARE`] of the limit and the load it is left carrying within
//!    [`verify::END_SHARE`], or no more than before the drop; one already over its limit only if
//!    the drop adds to it) and knocks nothing out of the box; otherwise the next (at most
//!    `verify_budget` drops a placement; when all fail, the first that at least stayed in the
//!    box, did no harm and ended on nothing fragile that its whole weight would load past
//!    [`verify::END_SHARE`] of its limit).

use crate::deadline::Deadline;
use crate::height_map::{HeightMap, Profile, Sample};
use crate::load_book::LoadBook;
use crate::verify::{self, Verdict};

use crate::orient::{self, Orientation};
use cell_world::cell::Cell;
use cell_world::reach::{self, GRASP_DEPTH};
use rapier3d::math::{Pose, Real, Vector};
use std::rc::Rc;

/// Height-map cell size and candidate grid (m).
pub const CELL: f64 = 0.005;
/// Share of a load limit the placement allows itself.
pub const SAFETY: f64 = 0.6;
/// Gap left between an object's footprint and the walls (m).
pub const WALL_GAP: f64 = 0.003;
/// Least share of the flat underside that must rest on something (off the floor).
pub const MIN_SUPPORT: f64 = 0.3;
/// How far above its resting height an object is released (m).
pub const CLEARANCE: f64 = 0.004;
/// A finger: thickness across the jaws and width along them (m, `urdf/arm.urdf`).
pub const FINGER_THICKNESS: f64 = 0.012;
pub const FINGER_WIDTH: f64 = 0.02;

/// How many of the best distinct candidates the lookahead compares.
pub const LOOKAHEAD: usize = 8;

/// Cost weights. Lengths in metres, shares 0..1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Weights {
    /// Mean gap left under the object.
    pub gap: f64,
    /// Height of its lowest point (deepest first).
    pub base: f64,
    /// Height of its top.
    pub top: f64,
    /// How far its top stands above the rim.
    pub above: f64,
    /// Distance of its far side from the far wall (the box's long side runs away from the arm),
    /// over the box length.
    pub far: f64,
    /// Distance of its left side from the left wall, over the box width.
    pub side: f64,
    /// Unsupported share of its flat underside.
    pub support: f64,
    /// A pose that needs a regrasp.
    pub turn: f64,
    /// Share of the footprint's bounding rectangle the object does not cover (a box turned 45
    /// degrees wastes the corners around it).
    pub waste: f64,
    /// Share of the box floor the footprint covers (a tall item standing leaves room beside it).
    pub area: f64,
    /// Mean step (m) between its top and the surface just around its footprint (walls do not
    /// count): a level top surface leaves room for wide flat things later. (Counting a wall as
    /// standing to the rim kept tall items standing more often but packed less: 80.2% against
    /// 83.1% of the objects of 20 BoxED scenes in the box.)
    pub bump: f64,
    /// Share of people's releases of the product that had another face up than this resting
    /// pose ([`crate::people_faces`]; only for objects with more than one resting pose). 0.02
    /// on 50 BoxED scenes: 96.5% in the box, 86% completed, 1 of 317 fragile objects overloaded;
    /// 0: 96.9%, 86%, 3; 0.03: 95.4%, 84%, 3.
    pub pose: f64,
    /// For a round thing (fruit, a ball, a can lying down), how far (m) its centre rests above
    /// the rim: the walls no longer hold it when it rolls.
    pub roll: f64,
    /// Distance along the long side (over the half length) of its centre from where people put
    /// an object at this point of the order ([`people_along`]).
    pub people: f64,
}

impl Default for Weights {
    fn default() -> Self {
        Weights {
            gap: 1.0,
            base: 0.3,
            top: 0.02,
            above: 0.02,
            far: 0.02,
            side: 0.005,
            support: 0.03,
            turn: 0.003,
            waste: 0.01,
            area: 0.03,
            bump: 0.15,
            people: 0.0,
            pose: 0.02,
            roll: 1.0,
        }
    }
}

impl Weights {
    /// Sets weights from `name=value` pairs separated by commas (`top=0.05,far=0.01`), for the
    /// bench's comparisons.
    pub fn set(&mut self, text: &str) -> Result<(), String> {
        for pair in text.split(',').filter(|p| !p.trim().is_empty()) {
            let (k, v) = pair
                .split_once('=')
                .ok_or_else(|| format!("weight `{pair}` is not name=value"))?;
            let v: f64 = v
                .trim()
                .parse()
                .map_err(|_| format!("weight `{pair}`: not a number"))?;
            let slot = match k.trim() {
                "gap" => &mut self.gap,
                "base" => &mut self.base,
                "top" => &mut self.top,
                "above" => &mut self.above,
                "far" => &mut self.far,
                "side" => &mut self.side,
                "support" => &mut self.support,
                "turn" => &mut self.turn,
                "waste" => &mut self.waste,
                "area" => &mut self.area,
                "bump" => &mut self.bump,
                "people" => &mut self.people,
                "pose" => &mut self.pose,
                "roll" => &mut self.roll,
                other => return Err(format!("unknown weight `{other}`")),
            };
            *slot = v;
        }
        Ok(())
    }
}

/// What shapes the placement.
#[derive(Debug, Clone, PartialEq)]
pub struct PlaceParams {
    /// How far (m) a top may stand above the rim (placement and "in the box").
    pub max_above_rim: f64,
    pub weights: Weights,
    /// Drop candidates in a copy of the world before taking them.
    pub verify: bool,
    /// Most drops per placement: 20 placed 96.2% of the objects of the 50 development scenes in
    /// the box and overloaded 0.9% of their fragile ones, 10 placed 95.7% and overloaded 1.3%
    /// (more places that come to rest, fewer fallbacks), in about the same time.
    pub verify_budget: usize,
    /// Simulated settling time (s) of a drop.
    pub settle: f64,
    /// A drop is accepted if the object moved less than this (m) and tilted less than `max_tilt`.
    pub max_move: f64,
    pub max_tilt: f64,
    /// Put first the best candidates that take no remaining object's last place
    /// (`Placer::by_last_places`).
    pub lookahead: bool,
    /// Which way up people packed each product (the `pose` weight).
    pub faces: std::sync::Arc<crate::people_faces::PeopleFaces>,
    /// Report the object whose last place even the best candidate takes
    /// ([`Placement::displaces`]), so that the order loop lets it go first. Off: on 20 BoxED
    /// scenes it completed more orders (heuristic 15% -> 20-50%) but left more objects out of
    /// the box (85.6% -> 78.5-84.2%) and overloaded more fragile ones (0 -> 1.5-5.9%).
    pub yield_to_displaced: bool,
}

impl Default for PlaceParams {
    fn default() -> Self {
        PlaceParams {
            max_above_rim: 0.10,
            weights: Weights::default(),
            verify: true,
            verify_budget: 20,
            settle: 0.3,
            max_move: 0.02,
            max_tilt: 15f64.to_radians(),
            lookahead: true,
            faces: std::sync::Arc::new(crate::people_faces::PeopleFaces::builtin()),
            yield_to_displaced: false,
        }
    }
}

/// A chosen place.
#[derive(Debug, Clone)]
pub struct Placement {
    /// Body pose of the object at release, in the world.
    pub pose: Pose,
    pub orientation: Orientation,
    /// Height (box frame) of its lowest point and of its top when resting.
    pub base: f64,
    pub top: f64,
    /// Objects it rests on, with the share of its weight each carries.
    pub supports: Vec<(usize, f64)>,
    /// Fragile objects this placement is expected to overload (estimate), if no safe place existed.
    pub overloads: Vec<usize>,
    /// The drop test, when one was made.
    pub verdict: Option<Verdict>,
    /// Box-frame height its bottom must clear when carried out from the base to above the
    /// place: the rim, what stands between the arm's wall and the place and within 1 cm of it,
    /// plus [`CARRY_CLEARANCE`].
    pub carry_bottom: f64,
    /// With `yield_to_displaced`: objects still on the table that have a place now but none
    /// after this one, when every candidate the lookahead compared took some object's last
    /// place (those of the one taking the least) and this object would still have a safe place
    /// after the first of them; else empty.
    pub displaces: Vec<usize>,
}

/// Clearance (m) of a carried object's bottom over the rim and what it passes.
pub const CARRY_CLEARANCE: f64 = 0.02;

/// The TCP above the place while object `obj` is carried in: `tcp` (the TCP at its release,
/// the object at body pose `pose`) raised until the object's bottom is at `carry_bottom` (box
/// frame).
pub fn carried_above(cell: &Cell, obj: usize, pose: &Pose, tcp: &Pose, carry_bottom: f64) -> Pose {
    let o = &cell.objects[obj];
    let local = cell.box_frame.inv_mul(&(*pose * o.shape_local));
    let release_bottom = o.shape.compute_aabb(&local).mins.z as f64;
    Pose::from_parts(
        tcp.translation + Vector::new(0.0, 0.0, (carry_bottom - release_bottom) as Real),
        tcp.rotation,
    )
}
/// Cells (1 cm) around a place that a carried object's bottom clears as well, for its sway.
/// It comes in along the place's bearing, so neighbours beside the way are not passed over.
const CARRY_AROUND: i64 = 2;

struct Candidate {
    cost: f64,
    /// Index into the object's profiles.
    orientation: usize,
    x: f64,
    y: f64,
    base: f64,
    top: f64,
    supports: Vec<(usize, f64)>,
    excess: f64,
    overloads: Vec<usize>,
    /// Needs a drop test: it does not stand flat on the floor.
    check: bool,
    /// Stable by the map (on the floor, or enough support under its centre of mass).
    stable: bool,
    carry_bottom: f64,
}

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

/// Positions turned down by each map check (the first one each failed).
#[derive(Debug, Clone, Copy, Default)]
struct Rejections {
    too_high: usize,
    unstable: usize,
    fingers: usize,
    reach: usize,
}

impl Rejections {
    /// The furthest check some position got to and failed.
    fn cause(&self) -> Cause {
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

/// How much searching a call does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Search {
    /// Is there any place at all? Stops at the first candidate that passes the map checks.
    Any,
    /// The best place, checked with parry3d and, where needed, by a drop in rapier.
    Best,
}

/// The placement search of one episode: parameters and each object's profiles (they depend only
/// on its shape, so they are sampled once).
pub struct Placer {
    pub params: PlaceParams,
    profiles: Vec<Option<Rc<[Profile]>>>,
    /// Places objects fell out of (object, body pose in the box frame): not taken again, in any
    /// orientation.
    fell_from: Vec<(usize, Pose)>,
    /// When [`Placer::choose`] must answer: the lookahead stops at [`LOOKAHEAD_SHARE`] of the
    /// time, the drop tests at the deadline.
    deadline: Deadline,
}

/// Share of a deadline's time the lookahead may take; the drop tests have the rest.
pub const LOOKAHEAD_SHARE: f64 = 0.5;

impl Placer {
    pub fn new(params: PlaceParams) -> Placer {
        Placer {
            params,
            profiles: Vec::new(),
            fell_from: Vec::new(),
            deadline: Deadline::none(),
        }
    }

    /// Searches from now on end by `deadline`: with the best place tested by then, or
    /// [`Cause::Deadline`].
    pub fn set_deadline(&mut self, deadline: Deadline) {
        self.deadline = deadline;
    }

    /// Object `obj` fell out of the box from its placement at world body pose `pose`: that
    /// place (within 2 cm) is not chosen for it again.
    pub fn fell_from(&mut self, cell: &Cell, obj: usize, pose: Pose) {
        self.fell_from.push((obj, cell.box_frame.inv_mul(&pose)));
    }

    /// Puts first, of the best [`LOOKAHEAD`] distinct candidates and the best safe, stable one
    /// of each other face up, the ones that take the last place of no remaining object: in the
    /// height map with the candidate's footprint raised to its top, each robust object that has
    /// a place now (the map checks, as [`Search::Any`]) must still have one, and the fragile ones
    /// that have one now must fit together over the robust ones' volume poured into the lowest
    /// cells (each takes its best place in turn, largest first, and raises the map there). The
    /// candidate costs the volume of those that lost every place; it stops at the first that
    /// costs nothing. Each candidate's near neighbours (same pose, within 2 cm) go with it, the
    /// rest keeps its order after them. Also returns the objects whose last place even the best
    /// of them takes.
    #[allow(clippy::too_many_arguments)] // the search's inputs, as `candidates` takes them
    fn by_last_places(
        &mut self,
        cell: &Cell,
        obj: usize,
        placed: &[usize],
        profiles: &[Profile],
        map: &HeightMap,
        book: &LoadBook,
        mut candidates: Vec<Candidate>,
    ) -> (Vec<Candidate>, Vec<usize>) {
        let params = self.params.clone();
        let along = people_along(placed.len() as f64 / cell.objects.len().max(1) as f64);
        let fits = |placer: &mut Placer, f: usize, map: &HeightMap| {
            let prof = placer.profiles(cell, f);
            let (found, _, _) =
                self::candidates(cell, f, &prof, map, book, &params, Search::Any, along);
            !found.is_empty()
        };
        let fitting: Vec<usize> = (0..cell.objects.len())
            .filter(|i| *i != obj && !placed.contains(i))
            .filter(|&i| fits(self, i, map))
            .collect();
        if fitting.is_empty() {
            return (candidates, Vec::new());
        }
        // Robust first (each is checked on its own), then the fragile ones largest first.
        let mut fitting = fitting;
        fitting.sort_by(|&a, &b| {
            let (a, b) = (&cell.objects[a].spec, &cell.objects[b].spec);
            a.is_fragile()
                .cmp(&b.is_fragile())
                .then(b.volume().total_cmp(&a.volume()))
        });
        let fragile: Vec<usize> = fitting
            .iter()
            .copied()
            .filter(|&f| cell.objects[f].spec.is_fragile())
            .collect();
        let robust_volume: f64 = fitting
            .iter()
            .filter(|f| !fragile.contains(f))
            .map(|&f| cell.objects[f].spec.volume())
            .sum();
        let near = |a: &Candidate, b: &Candidate| {
            a.orientation == b.orientation && (a.x - b.x).abs() < 0.02 && (a.y - b.y).abs() < 0.02
        };
        let mut picked: Vec<(usize, f64)> = Vec::new();
        // What the least-taking candidate so far takes.
        let mut displaces: Option<(f64, Vec<usize>)> = None;
        // Past the best ones, each other face up still gets its best safe, stable candidate
        // looked at: a pose people seldom use (a bleach lying down) may be what leaves room.
        let rest_of = |c: &Candidate| profiles[c.orientation].rest;
        let until = self.deadline.share(LOOKAHEAD_SHARE);
        for (k, c) in candidates.iter().enumerate() {
            if until.passed() {
                log::debug!(
                    "{}: lookahead cut short by the deadline",
                    cell.objects[obj].id
                );
                break;
            }
            let new_rest = || {
                c.excess == 0.0
                    && c.stable
                    && picked
                        .iter()
                        .all(|&(j, _)| rest_of(&candidates[j]).angle_between(rest_of(c)) > 1e-3)
            };
            if picked.len() >= LOOKAHEAD && !new_rest() {
                continue;
            }
            if picked.iter().any(|&(j, _)| near(&candidates[j], c)) {
                continue;
            }
            let mut after = map.clone();
            raise(&mut after, &profiles[c.orientation], c, obj);
            // A robust object needs a place of its own; the fragile ones, which go on top last,
            // need theirs together over what the robust ones will fill: each takes its best
            // place in turn, largest first.
            let mut on_top: Option<HeightMap> = None;
            let mut lost = Vec::new();
            for &f in &fitting {
                if until.passed() {
                    break;
                }
                if fragile.contains(&f) {
                    let on_top = on_top.get_or_insert_with(|| {
                        let mut m = after.clone();
                        m.pour(robust_volume);
                        m
                    });
                    let prof = self.profiles(cell, f);
                    let (found, _, _) = self::candidates(
                        cell,
                        f,
                        &prof,
                        on_top,
                        book,
                        &params,
                        Search::Best,
                        along,
                    );
                    match found.iter().find(|b| b.excess == 0.0 && b.stable) {
                        Some(b) => raise(on_top, &prof[b.orientation], b, f),
                        None => lost.push(f),
                    }
                } else if !fits(self, f, &after) {
                    lost.push(f);
                }
            }
            if until.passed() {
                // Cut short: its figure is not known.
                break;
            }
            let lost_volume: f64 = lost.iter().map(|&f| cell.objects[f].spec.volume()).sum();
            if displaces.as_ref().is_none_or(|(v, _)| lost_volume < *v) {
                displaces = Some((lost_volume, lost.clone()));
            }
            let lost = lost_volume;
            picked.push((k, lost));
            if lost == 0.0 {
                break;
            }
        }
        log::debug!(
            "{}: last places taken (m^3) by the best distinct candidates: {:?}",
            cell.objects[obj].id,
            picked.iter().map(|&(_, v)| v).collect::<Vec<_>>()
        );
        reorder(&mut candidates, &picked, near);
        let mut displaces = displaces.map(|(_, d)| d).unwrap_or_default();
        // Letting the displaced one go first pays only if this one still has a safe, stable
        // place after it (else it would be left out, or overload the one let in).
        if !params.yield_to_displaced {
            displaces.clear();
        }
        if let Some(&j) = displaces.first() {
            if !self.room_after(cell, obj, profiles, map, book, j, along) {
                displaces.clear();
            }
        }
        (candidates, displaces)
    }

    /// Object `obj` still has a safe, stable place once object `j` has taken its best one.
    #[allow(clippy::too_many_arguments)] // the search's inputs and the one to go first
    fn room_after(
        &mut self,
        cell: &Cell,
        obj: usize,
        profiles: &[Profile],
        map: &HeightMap,
        book: &LoadBook,
        j: usize,
        along: f64,
    ) -> bool {
        let params = self.params.clone();
        let prof = self.profiles(cell, j);
        let (found, _, _) =
            self::candidates(cell, j, &prof, map, book, &params, Search::Best, along);
        let Some(b) = found.iter().find(|b| b.excess == 0.0 && b.stable) else {
            return false;
        };
        let mut after = map.clone();
        raise(&mut after, &prof[b.orientation], b, j);
        let (mine, _, _) = self::candidates(
            cell,
            obj,
            profiles,
            &after,
            book,
            &params,
            Search::Any,
            along,
        );
        mine.first().is_some_and(|c| c.excess == 0.0 && c.stable)
    }

    fn profiles(&mut self, cell: &Cell, obj: usize) -> Rc<[Profile]> {
        if self.profiles.len() < cell.objects.len() {
            self.profiles.resize(cell.objects.len(), None);
        }
        self.profiles[obj]
            .get_or_insert_with(|| profiles_of(cell, obj).into())
            .clone()
    }

    /// Gives object `obj` the profiles [`profiles_of`] makes for it (sampled before, for an
    /// object of the same shape resting the same way on the table).
    pub fn set_profiles(&mut self, obj: usize, profiles: Rc<[Profile]>) {
        if self.profiles.len() <= obj {
            self.profiles.resize(obj + 1, None);
        }
        self.profiles[obj] = Some(profiles);
    }

    /// Chooses where object `obj` goes, given the objects already in the box. `Err` says why
    /// nothing fits.
    pub fn choose(
        &mut self,
        cell: &Cell,
        obj: usize,
        placed: &[usize],
        book: &LoadBook,
        search: Search,
    ) -> Result<Placement, NoPlace> {
        let params = self.params.clone();
        let profiles = self.profiles(cell, obj);
        let o = &cell.objects[obj];
        if profiles.is_empty() {
            return Err(NoPlace {
                reason: format!(
                    "{} cannot be grasped from the top in any pose (wider than the jaws open)",
                    o.id
                ),
                cause: Cause::NoPose,
            });
        }
        let map = HeightMap::measure(cell, placed);
        let (candidates, fits_footprint, rejections) =
            candidates(cell, obj, &profiles, &map, book, &params, search, {
                people_along(placed.len() as f64 / cell.objects.len().max(1) as f64)
            });
        if candidates.is_empty() {
            log::debug!("{}: no candidate\n{}", cell.objects[obj].id, map.ascii());
            return Err(NoPlace {
                reason: if fits_footprint {
                    format!("no room left in the box for {} (box full)", o.id)
                } else {
                    format!("{} does not fit in the box", o.id)
                },
                cause: rejections.cause(),
            });
        }
        let place = |c: &Candidate, pose: Pose, verdict: Option<Verdict>| {
            let p = &profiles[c.orientation];
            Placement {
                pose,
                orientation: Orientation {
                    rest: p.rest,
                    yaw: p.yaw,
                    turned: p.rest.angle_between(o.rest) > 1e-3,
                },
                base: c.base,
                top: c.top,
                supports: c.supports.clone(),
                overloads: c.overloads.clone(),
                verdict,
                carry_bottom: c.carry_bottom,
                displaces: Vec::new(),
            }
        };
        if search == Search::Any {
            let c = &candidates[0];
            let pose = candidate_pose(cell, &profiles[c.orientation], c.x, c.y, c.base);
            return Ok(place(c, pose, None));
        }
        let (candidates, displaces) = if params.lookahead {
            self.by_last_places(cell, obj, placed, &profiles, &map, book, candidates)
        } else {
            (candidates, Vec::new())
        };
        let place = |c: &Candidate, pose: Pose, verdict: Option<Verdict>| Placement {
            displaces: displaces.clone(),
            ..place(c, pose, verdict)
        };
        self.first_that_holds(cell, obj, placed, &profiles, &candidates, &place)
    }

    /// The first of `candidates` that holds: dropped in turn (those the object fell from
    /// before skipped, at most `verify_budget` drops) until one is accepted; when every drop
    /// fails, the first that stayed in the box, did no harm and ended on nothing fragile its
    /// weight could overload.
    fn first_that_holds(
        &self,
        cell: &Cell,
        obj: usize,
        placed: &[usize],
        profiles: &[Profile],
        candidates: &[Candidate],
        place: &dyn Fn(&Candidate, Pose, Option<Verdict>) -> Placement,
    ) -> Result<Placement, NoPlace> {
        let params = &self.params;
        let o = &cell.objects[obj];
        let mut drops = 0;
        // Where it fell from before counts as a failed drop.
        let mut failed: Vec<(usize, f64, f64)> = self
            .fell_from
            .iter()
            .filter(|(o, _)| *o == obj)
            .flat_map(|(_, at)| {
                (0..profiles.len()).map(|k| (k, at.translation.x as f64, at.translation.y as f64))
            })
            .collect();
        let mut drop_tests = verify::Drops::new(cell, obj, placed, params);
        let mut fallback: Option<Placement> = None;
        let weight = weight_of(cell, obj);
        let mut late = false;
        for c in candidates.iter().take(200) {
            if self.deadline.passed() {
                late = true;
                break;
            }
            let near = |f: &&(usize, f64, f64)| {
                f.0 == c.orientation && (f.1 - c.x).abs() < 0.02 && (f.2 - c.y).abs() < 0.02
            };
            if failed.iter().any(|f| near(&f)) {
                continue;
            }
            let Some(pose) = (0..4).find_map(|lift| {
                let z = c.base + CLEARANCE + 0.003 * lift as f64;
                let pose = candidate_pose(cell, &profiles[c.orientation], c.x, c.y, z);
                (!intersects(cell, obj, &pose, placed)).then_some(pose)
            }) else {
                continue;
            };
            if !params.verify || !c.check {
                return Ok(place(c, pose, None));
            }
            if drops >= params.verify_budget {
                continue;
            }
            drops += 1;
            let verdict = drop_tests.test(&pose);
            log::debug!(
                "{}: drop at ({:.3}, {:.3}) base {:.3}: {verdict:?}",
                o.id,
                c.x,
                c.y,
                c.base
            );
            if verdict.accepted(params) {
                return Ok(place(c, pose, Some(verdict)));
            }
            failed.push((c.orientation, c.x, c.y));
            // A fallback does not come to rest where it was released: it must not end on
            // anything fragile that its weight could overload as it goes on moving.
            if fallback.is_none() && verdict.fallback(weight) {
                fallback = Some(place(c, pose, Some(verdict)));
            }
        }
        fallback.ok_or_else(|| match late {
            true => NoPlace {
                reason: format!("no place for {} passed its drop test in time", o.id),
                cause: Cause::Deadline,
            },
            false => NoPlace {
                reason: format!("no stable place left in the box for {} (box full)", o.id),
                cause: if drops > 0 {
                    Cause::Drop
                } else {
                    Cause::Overlap
                },
            },
        })
    }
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

/// Raises `map` under candidate `c` (in pose `p`) to its top, as object `owner`.
fn raise(map: &mut HeightMap, p: &Profile, c: &Candidate, owner: usize) {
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

/// Reorders candidates by the lookahead's figure for each `picked` one (candidate index, volume
/// left out; lower first): each candidate goes with the first picked one it is `near`, those
/// near none after every group; safe before unsafe and stable before unstable as before, ties
/// in score order.
fn reorder(
    candidates: &mut Vec<Candidate>,
    picked: &[(usize, f64)],
    near: impl Fn(&Candidate, &Candidate) -> bool,
) {
    let keys: Vec<f64> = candidates
        .iter()
        .map(|c| {
            picked
                .iter()
                .find(|&&(j, _)| near(&candidates[j], c))
                .map_or(f64::INFINITY, |&(_, out)| out)
        })
        .collect();
    let mut order: Vec<usize> = (0..candidates.len()).collect();
    order.sort_by(|&a, &b| {
        (candidates[a].excess > 0.0)
            .cmp(&(candidates[b].excess > 0.0))
            .then(candidates[b].stable.cmp(&candidates[a].stable))
            .then(keys[a].total_cmp(&keys[b]))
    });
    let mut slots: Vec<Option<Candidate>> = candidates.drain(..).map(Some).collect();
    candidates.extend(order.into_iter().filter_map(|k| slots[k].take()));
}

/// Every candidate for `obj` over its profiles, best first; whether any footprint fits the box at
/// all; and what the map checks turned down. `along`: where people put an object at this point
/// of the order ([`people_along`]).
#[allow(clippy::too_many_arguments)] // the search's inputs
fn candidates(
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

/// Records a placement in the load book.
pub fn commit(book: &mut LoadBook, cell: &Cell, obj: usize, placement: &Placement) {
    book.commit(obj, placement.supports.clone(), weight_of(cell, obj));
}

/// Takes a placement's record out of the load book: object `obj` has left the box.
pub fn uncommit(book: &mut LoadBook, cell: &Cell, obj: usize) {
    book.remove(obj, weight_of(cell, obj));
}

/// Object `obj`'s weight (N).
fn weight_of(cell: &Cell, obj: usize) -> f64 {
    cell.objects[obj].spec.mass * crate::load_book::GRAVITY
}

/// World body pose with the profile's body origin at box (x, y) and its lowest point at box
/// height z.
fn candidate_pose(cell: &Cell, p: &Profile, x: f64, y: f64, z: f64) -> Pose {
    let local = Pose::from_parts(
        Vector::new(x as Real, y as Real, (z - p.mins[2]) as Real),
        orient::rotation(p.rest, p.yaw),
    );
    cell.box_frame * local
}

/// Least distance (m) a released object keeps from the objects and walls around it: the grid
/// places a footprint up to a cell off its true edge, and a held object that brushes a neighbour
/// on the way down pushes it.
pub const SIDE_CLEARANCE: f64 = 0.002;

/// parry3d check of object `obj` at body pose `pose` against the placed objects and the box:
/// true when it comes closer than [`SIDE_CLEARANCE`] to any.
pub fn intersects(cell: &Cell, obj: usize, pose: &Pose, placed: &[usize]) -> bool {
    let o = &cell.objects[obj];
    let shape_pose = *pose * o.shape_local;
    let hit = |p2: &Pose, s2: &dyn rapier3d::parry::shape::Shape| {
        parry3d::query::distance(&shape_pose, o.shape.as_ref(), p2, s2)
            .map(|d| (d.distance as f64) < SIDE_CLEARANCE)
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

#[cfg(test)]
mod tests {
    use super::*;
    use cell_world::cell::{Cell, CellConfig};

    #[test]
    fn height_map_sees_an_object_top() {
        let catalog = catalog::Catalog::builtin();
        let mut c = Cell::new(
            &CellConfig::default(),
            &catalog,
            &["006 mustard bottle".to_string()],
        )
        .expect("cell");
        let (mins, maxs) = c.objects[0].aabb_at(0.0);
        let pose =
            c.box_frame * Pose::from_parts(Vector::new(0.0, 0.0, -mins.z), c.objects[0].rest);
        c.world.bodies[c.objects[0].body].set_position(pose, true);
        c.world.step();
        let map = HeightMap::measure(&c, &[0]);
        let top = map.height.iter().cloned().fold(0.0, f64::max);
        assert!(
            (top - (maxs.z - mins.z) as f64).abs() < 0.003,
            "top {top} vs {}",
            maxs.z - mins.z
        );
    }

    /// The table is BoxED's: recomputed from the dataset when it is there.
    #[test]
    fn people_along_is_the_median_of_boxed_place_positions_by_tenth_of_the_order() {
        let Some(dir) = boxed::dataset::shared_for_tests() else {
            return;
        };
        let scenes =
            boxed::dataset::load_dataset(&dir, Default::default()).expect("the BoxED dataset");
        let mut tenths: Vec<Vec<f64>> = vec![Vec::new(); 10];
        for scene in &scenes {
            let order = scene.order_indices();
            for (k, &i) in order.iter().enumerate() {
                let tenth = (10 * k / order.len()).min(9);
                tenths[tenth].push(scene.placements[i].place.translation[0]);
            }
        }
        for (t, mut xs) in tenths.into_iter().enumerate() {
            xs.sort_by(f64::total_cmp);
            let median = xs[xs.len() / 2];
            assert!(
                (median - PEOPLE_ALONG[t]).abs() < 0.015,
                "tenth {t}: median {median:.3} against {}",
                PEOPLE_ALONG[t]
            );
        }
    }

    #[test]
    fn candidate_positions_are_walls_and_both_sides_of_each_step() {
        let mut steps = vec![false; 20];
        steps[10] = true;
        // Footprint cells -2..=2 of the origin, origin allowed at 2..=17, fingers 3 cells.
        let xs = positions(&steps, (2, 17), (-2, 2), 3);
        assert_eq!(xs, vec![2, 4, 5, 7, 12, 14, 15, 17]);
    }

    #[test]
    fn the_first_object_goes_into_the_far_left_corner() {
        let catalog = catalog::Catalog::builtin();
        let c = Cell::new(
            &CellConfig::default(),
            &catalog,
            &["008 pudding box".to_string()],
        )
        .expect("cell");
        let mut placer = Placer::new(PlaceParams::default());
        let p = placer
            .choose(&c, 0, &[], &LoadBook::default(), Search::Best)
            .expect("an empty box has room");
        let local = c.box_frame.inv_mul(&p.pose);
        let (hx, hy, _) = c.box_inner();
        // Far (+x) and left (+y): within a finger's clearance of both walls (a low box: the arm
        // reaches the far end).
        let aabb = c.objects[0]
            .shape
            .compute_aabb(&(local * c.objects[0].shape_local));
        assert!(hx - aabb.maxs.x as f64 <= 0.025, "far side {:?}", aabb);
        assert!(hy - aabb.maxs.y as f64 <= 0.025, "left side {:?}", aabb);
        assert!(p.base.abs() < 1e-9);
    }
}
