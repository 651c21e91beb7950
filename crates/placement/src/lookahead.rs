//! The lookahead: of the best distinct candidates, those that take the last place of no object
//! still to come go first (`Lookahead::by_last_places`). Bounded by construction: at most
//! [`LOOKAHEAD`] candidates and the best of each other face up, each checked against at most
//! the request's objects still to come, within [`LOOKAHEAD_SHARE`] of the deadline.

use crate::candidates::{self, people_along, raise, Candidate, ProfileCache, Search};
use crate::deadline::Deadline;
use crate::height_map::{HeightMap, Profile};
use crate::load_book::LoadBook;
use crate::params::PlaceParams;
use cell_world::cell::Cell;

/// How many of the best distinct candidates the lookahead compares.
pub const LOOKAHEAD: usize = 8;

/// What the lookahead looks at for every candidate: the objects still to come that fit now
/// (robust first, then the fragile ones largest first), which of them are fragile, and the
/// robust ones' volume.
struct Ahead<'a> {
    cell: &'a Cell,
    book: &'a LoadBook,
    params: &'a PlaceParams,
    along: f64,
    fitting: &'a [usize],
    fragile: &'a [usize],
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
            fitting: &[],
            fragile: &[],
            robust_volume: 0.0,
        };
        let fitting: Vec<usize> = (0..cell.objects.len())
            .filter(|i| *i != obj && !placed.contains(i))
            .filter(|&i| self.fits(&ahead, i, map))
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
        ahead.fitting = &fitting;
        ahead.fragile = &fragile;
        ahead.robust_volume = robust_volume;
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
            let after_c = (map, &profiles[c.orientation], c, obj);
            let Some(lost) = self.lost_after(&ahead, after_c, &until) else {
                // Cut short: its figure is not known.
                break;
            };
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

    /// The objects still to come that lose every place once `obj` takes candidate `c`
    /// (`after`: the map, its profile, the candidate, the object): a robust one needs a place of
    /// its own; the fragile ones, which go on top last, need theirs together over what the
    /// robust ones will fill, each taking its best place in turn, largest first. `None`: the
    /// deadline passed before all were looked at.
    fn lost_after(
        &mut self,
        ahead: &Ahead,
        (map, profile, c, obj): (&HeightMap, &Profile, &Candidate, usize),
        until: &Deadline,
    ) -> Option<Vec<usize>> {
        let mut after = map.clone();
        raise(&mut after, profile, c, obj);
        let mut on_top: Option<HeightMap> = None;
        let mut lost = Vec::new();
        for &f in ahead.fitting {
            if until.passed() {
                return None;
            }
            if ahead.fragile.contains(&f) {
                let on_top = on_top.get_or_insert_with(|| {
                    let mut m = after.clone();
                    m.pour(ahead.robust_volume);
                    m
                });
                let prof = self.cache.of(ahead.cell, f);
                let (cell, book, params) = (ahead.cell, ahead.book, ahead.params);
                match candidates::best_safe(cell, f, &prof, on_top, book, params, ahead.along) {
                    Some(b) => raise(on_top, &prof[b.orientation], &b, f),
                    None => lost.push(f),
                }
            } else if !self.fits(ahead, f, &after) {
                lost.push(f);
            }
        }
        (!until.passed()).then_some(lost)
    }

    /// Object `f` has some place in `map`.
    fn fits(&mut self, ahead: &Ahead, f: usize, map: &HeightMap) -> bool {
        let prof = self.cache.of(ahead.cell, f);
        let (found, _, _) = candidates::candidates(
            ahead.cell,
            f,
            &prof,
            map,
            ahead.book,
            ahead.params,
            Search::Any,
            ahead.along,
        );
        !found.is_empty()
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
