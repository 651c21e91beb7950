//! The lookahead: of the best distinct candidates, those that take the last place of no object
//! still to come go first (`Lookahead::by_last_places`). Bounded by construction: at most
//! [`LOOKAHEAD`] candidates and the best of each other face up, each checked against at most
//! the request's objects still to come, within [`LOOKAHEAD_SHARE`] of the deadline.

use crate::candidates::{self, people_along, raise, ProfileCache, Search};
use crate::deadline::Deadline;
use crate::height_map::{HeightMap, Profile};
use crate::load_book::LoadBook;
use crate::params::PlaceParams;
use crate::spot::Candidate;
use cell_world::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, OnceLock};

/// How many of the best distinct candidates the lookahead compares.
pub const LOOKAHEAD: usize = 8;

/// What the lookahead looks at for every candidate: the objects still to come that fit now
/// (robust first, then the fragile ones largest first) with their profiles, which of them are
/// fragile, and the robust ones' volume.
struct Ahead<'a> {
    cell: &'a Cell,
    book: &'a LoadBook,
    params: &'a PlaceParams,
    along: f64,
    fitting: Vec<(usize, Arc<[Profile]>)>,
    fragile: Vec<usize>,
    robust_volume: f64,
}

/// Share of a deadline's time the lookahead may take; the drop tests have the rest.
pub const LOOKAHEAD_SHARE: f64 = 0.5;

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

/// What the lookahead works with: the search's profile cache, parameters and deadline.
pub(crate) struct Lookahead<'a> {
    pub(crate) cache: &'a mut ProfileCache,
    pub(crate) params: &'a PlaceParams,
    pub(crate) deadline: &'a Deadline,
}

impl Lookahead<'_> {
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
    pub(crate) fn by_last_places(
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
        let mut ahead = Ahead {
            cell,
            book,
            params: &params,
            along,
            fitting: Vec::new(),
            fragile: Vec::new(),
            robust_volume: 0.0,
        };
        self.still_fitting(&mut ahead, obj, placed, map);
        if ahead.fitting.is_empty() {
            return (candidates, Vec::new());
        }
        let compared = compared(&candidates, profiles);
        let until = self.deadline.share(LOOKAHEAD_SHARE);
        let losses = losses(&ahead, (map, profiles, obj), &candidates, &compared, &until);
        if losses.len() < compared.len() && losses.last().is_none_or(|(_, v)| *v > 0.0) {
            log::debug!(
                "{}: lookahead cut short by the deadline",
                cell.objects[obj].id
            );
        }
        let picked: Vec<(usize, f64)> = (compared.iter().zip(&losses))
            .map(|(&k, (_, volume))| (k, *volume))
            .collect();
        log::debug!(
            "{}: last places taken (m^3) by the best distinct candidates: {:?}",
            cell.objects[obj].id,
            picked.iter().map(|&(_, v)| v).collect::<Vec<_>>()
        );
        reorder(&mut candidates, &picked, near);
        // What the least-taking candidate takes (the first of equals).
        let least = losses.iter().reduce(|a, b| if b.1 < a.1 { b } else { a });
        let mut displaces = least.map(|(d, _)| d.clone()).unwrap_or_default();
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

    /// Fills `ahead` with the objects still to come (not `obj`, not `placed`) that have a
    /// place in `map` now, robust first, then the fragile ones largest first.
    fn still_fitting(&mut self, ahead: &mut Ahead, obj: usize, placed: &[usize], map: &HeightMap) {
        let cell = ahead.cell;
        let mut fitting: Vec<(usize, Arc<[Profile]>)> = Vec::new();
        for f in (0..cell.objects.len()).filter(|i| *i != obj && !placed.contains(i)) {
            let prof = self.cache.of(cell, f);
            if fits(ahead, f, &prof, map) {
                fitting.push((f, prof));
            }
        }
        fitting.sort_by(|(a, _), (b, _)| {
            let (a, b) = (&cell.objects[*a].spec, &cell.objects[*b].spec);
            a.is_fragile()
                .cmp(&b.is_fragile())
                .then(b.volume().total_cmp(&a.volume()))
        });
        let fragile = |f: usize| cell.objects[f].spec.is_fragile();
        ahead.fragile = fitting
            .iter()
            .map(|(f, _)| *f)
            .filter(|&f| fragile(f))
            .collect();
        ahead.robust_volume = (fitting.iter())
            .filter(|(f, _)| !fragile(*f))
            .map(|(f, _)| cell.objects[*f].spec.volume())
            .sum();
        ahead.fitting = fitting;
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
        let prof = self.cache.of(cell, j);
        let Some(b) = candidates::best_safe(cell, j, &prof, map, book, &params, along) else {
            return false;
        };
        let mut after = map.clone();
        raise(&mut after, &prof[b.orientation], &b, j);
        let (mine, _, _) = candidates::candidates(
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
}

/// Two candidates the lookahead takes for one: same pose, within 2 cm.
fn near(a: &Candidate, b: &Candidate) -> bool {
    a.orientation == b.orientation && (a.x - b.x).abs() < 0.02 && (a.y - b.y).abs() < 0.02
}

/// The candidates the lookahead compares, in order: the best [`LOOKAHEAD`] distinct ones (none
/// near one before it), then the best safe, stable one of each other face up.
fn compared(candidates: &[Candidate], profiles: &[Profile]) -> Vec<usize> {
    let rest_of = |c: &Candidate| profiles[c.orientation].rest;
    let mut compared: Vec<usize> = Vec::new();
    for (k, c) in candidates.iter().enumerate() {
        // Past the best ones, each other face up still gets its best safe, stable candidate
        // looked at: a pose people seldom use (a bleach lying down) may be what leaves room.
        let new_rest = || {
            c.excess == 0.0
                && c.stable
                && (compared.iter())
                    .all(|&j| rest_of(&candidates[j]).angle_between(rest_of(c)) > 1e-3)
        };
        if compared.len() >= LOOKAHEAD && !new_rest() {
            continue;
        }
        if !compared.iter().any(|&j| near(&candidates[j], c)) {
            compared.push(k);
        }
    }
    compared
}

/// What each `compared` candidate (of object `obj`, in map and profiles `now`) takes: the
/// objects that lose their last place and their volume, in order, up to the first that takes
/// nothing or the deadline. Computed on every core: each is the same on any.
fn losses(
    ahead: &Ahead,
    now: (&HeightMap, &[Profile], usize),
    candidates: &[Candidate],
    compared: &[usize],
    until: &Deadline,
) -> Vec<(Vec<usize>, f64)> {
    let (map, profiles, obj) = now;
    let next = AtomicUsize::new(0);
    // Past the first that takes nothing (or is cut short), nothing more is started.
    let end = AtomicUsize::new(compared.len());
    let work = || {
        let mut done = Vec::new();
        loop {
            let i = next.fetch_add(1, Ordering::Relaxed);
            if i >= end.load(Ordering::Relaxed) {
                return done;
            }
            let c = &candidates[compared[i]];
            let lost = lost_after(ahead, (map, &profiles[c.orientation], c, obj), until);
            let volume = lost.as_ref().map(|l| volume_of(ahead.cell, l));
            if volume.is_none_or(|v| v == 0.0) {
                end.fetch_min(i + 1, Ordering::Relaxed);
            }
            done.push((i, lost.zip(volume)));
        }
    };
    let threads = cores().min(compared.len());
    let mut slots: Vec<Option<(Vec<usize>, f64)>> = vec![None; compared.len()];
    std::thread::scope(|scope| {
        let helpers: Vec<_> = (1..threads).map(|_| scope.spawn(work)).collect();
        let mine = work();
        let theirs = helpers
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_default());
        for (i, result) in mine.into_iter().chain(theirs) {
            slots[i] = result;
        }
    });
    let mut out = Vec::new();
    for slot in slots {
        let Some((lost, volume)) = slot else { break };
        out.push((lost, volume));
        if volume == 0.0 {
            break;
        }
    }
    out
}

/// The cores this process may use (asked once: on Linux it reads the cgroup's files).
fn cores() -> usize {
    static CORES: OnceLock<usize> = OnceLock::new();
    *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

fn volume_of(cell: &Cell, objects: &[usize]) -> f64 {
    objects.iter().map(|&f| cell.objects[f].spec.volume()).sum()
}

/// The objects still to come that lose every place once `obj` takes candidate `c`
/// (`after`: the map, its profile, the candidate, the object): a robust one needs a place of
/// its own; the fragile ones, which go on top last, need theirs together over what the
/// robust ones will fill, each taking its best place in turn, largest first. `None`: the
/// deadline passed before all were looked at.
fn lost_after(
    ahead: &Ahead,
    (map, profile, c, obj): (&HeightMap, &Profile, &Candidate, usize),
    until: &Deadline,
) -> Option<Vec<usize>> {
    let mut after = map.clone();
    raise(&mut after, profile, c, obj);
    let mut on_top: Option<HeightMap> = None;
    let mut lost = Vec::new();
    let (cell, book, params) = (ahead.cell, ahead.book, ahead.params);
    for (f, prof) in &ahead.fitting {
        if until.passed() {
            return None;
        }
        let f = *f;
        if ahead.fragile.contains(&f) {
            let on_top = on_top.get_or_insert_with(|| {
                let mut m = after.clone();
                m.pour(ahead.robust_volume);
                m
            });
            match candidates::best_safe(cell, f, prof, on_top, book, params, ahead.along) {
                Some(b) => raise(on_top, &prof[b.orientation], &b, f),
                None => lost.push(f),
            }
        } else if !fits(ahead, f, prof, &after) {
            lost.push(f);
        }
    }
    (!until.passed()).then_some(lost)
}

/// Object `f` (profiles `prof`) has some place in `map`.
fn fits(ahead: &Ahead, f: usize, prof: &[Profile], map: &HeightMap) -> bool {
    let (found, _, _) = candidates::candidates(
        ahead.cell,
        f,
        prof,
        map,
        ahead.book,
        ahead.params,
        Search::Any,
        ahead.along,
    );
    !found.is_empty()
}
