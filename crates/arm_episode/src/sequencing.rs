//! Which object to pack next: the planner's choice, or, when that fits nowhere now, the next one
//! of the planner's remaining order that does; an object that found no room is tried again once
//! something new is in the box.
//!
//! An object whose every place would take the last place of another still on the table yields
//! its turn to that one ([`Attempt::Yield`]), then is tried again without yielding.
//!
//! An object knocked out of the box onto the table by a later placement is picked and packed
//! again ([`Packer::fallen`]); one left sticking out of the box is put in again
//! ([`Packer::straighten`]). Once the last object is in, the pile is let come to rest
//! ([`Packer::settle`]) and both are done again before the order ends.
//!
//! The loop asks the planner ([`NextObject`]) with what is actually in the box, so a deviation
//! from its plan is seen at the next call and it re-plans what is left. The order ends DONE when
//! everything is in the box, and FAILED when nothing left fits anywhere (with the objects left
//! out), when the planner errs or names an object that is not on the table, or when the arm fails.
//! The physics sits behind [`Packer`], so the loop is tested without it.

use crate::next_object::NextObject;
use crate::outcome::{BoxFull, OrderFailure};
use catalog::Catalog;
use placement::NoPlace;

/// What one try to pack an object did.
#[derive(Debug, Clone, PartialEq)]
pub enum Attempt {
    /// It is in the box.
    Packed,
    /// No room for it now (why); it is still on the table.
    NoRoom(NoPlace),
    /// It would take the last place of object `j`, which fits now: pack `j` first (it is still
    /// on the table).
    Yield(usize),
}

/// The part of the cell the loop drives.
pub trait Packer {
    /// Catalog name and id (`<name> #k`) of every object of the order.
    fn objects(&self) -> Vec<(String, String)>;
    /// Tries to pack object `i`; `Err` ends the order (the arm failed). `may_yield`: it may
    /// answer [`Attempt::Yield`].
    fn try_pack(&mut self, i: usize, may_yield: bool) -> Result<Attempt, OrderFailure>;
    /// Takes each packed object that sticks out of the box (over it, not in it) out and puts
    /// it in again, where the arm can; `Err` ends the order (the arm failed). They stay packed.
    fn straighten(&mut self) -> Result<(), OrderFailure> {
        Ok(())
    }
    /// Waits, up to a settling time, until every packed object is at rest: done before the
    /// order ends, so that what the pile's last movements leave sticking out or on the table
    /// is still packed again.
    fn settle(&mut self) {}
    /// Packed objects that have since fallen out of the box onto the table, where the arm can
    /// pick them again: they count as not packed from now on.
    fn fallen(&mut self) -> Vec<usize> {
        Vec::new()
    }
    /// Where each object was set down on the table before packing (world x, y), in the order
    /// of [`Packer::objects`]; nothing when not known or not to be told
    /// ([`crate::EpisodeConfig::send_layout`]).
    fn table(&self) -> Vec<[f64; 2]> {
        Vec::new()
    }
}

/// Packs an order to its end: `Ok` when everything is in the box, else the reason it failed.
/// `placed` receives the packed objects in packing order.
pub fn pack(
    packer: &mut dyn Packer,
    next: &mut dyn NextObject,
    catalog: &Catalog,
    placed: &mut Vec<usize>,
) -> Result<(), OrderFailure> {
    let objects = packer.objects();
    let table = packer.table();
    let n = objects.len();
    // For each object that found no room: how many were packed then, and why.
    let mut no_room: Vec<Option<(usize, NoPlace)>> = vec![None; n];
    loop {
        tidy(packer, placed, &mut no_room)?;
        let names: Vec<String> = placed.iter().map(|&i| objects[i].0.clone()).collect();
        let answer = next.next_object(&names, &table).map_err(|e| match e {
            OrderFailure::Planner(e) => OrderFailure::Planner(format!("next_object failed: {e}")),
            other => other,
        })?;
        let left: Vec<usize> = (0..n).filter(|i| !placed.contains(i)).collect();
        let Some(typed) = answer.object else {
            if left.is_empty() {
                packer.settle();
                if tidy(packer, placed, &mut no_room)? {
                    continue;
                }
                return Ok(());
            }
            let ids: Vec<&str> = left.iter().map(|&i| objects[i].1.as_str()).collect();
            return Err(OrderFailure::Planner(format!(
                "the planner ended the order with {} object(s) still on the table: {}",
                ids.len(),
                ids.join(", ")
            )));
        };
        let spec = catalog.lookup(&typed).ok_or_else(|| {
            OrderFailure::Planner(format!(
                "the planner asked for `{typed}`, which is not in the catalog"
            ))
        })?;
        let first = *left
            .iter()
            .find(|&&i| objects[i].0 == spec.name)
            .ok_or_else(|| {
                OrderFailure::Planner(format!(
                    "the planner asked for {}, but none is left on the table",
                    spec.name
                ))
            })?;
        // The planner's object, then its remaining order, then anything it did not mention.
        let mut order = vec![first];
        for name in &answer.remaining {
            let Some(spec) = catalog.lookup(name) else {
                continue;
            };
            if let Some(&i) = left
                .iter()
                .find(|&&i| objects[i].0 == spec.name && !order.contains(&i))
            {
                order.push(i);
            }
        }
        order.extend(
            left.iter()
                .filter(|i| !order.contains(i))
                .collect::<Vec<_>>(),
        );
        let mut packed = false;
        // Objects that yielded their turn this round: tried again after the one they yielded
        // to, then without yielding.
        let mut yielded: Vec<usize> = Vec::new();
        let mut k = 0;
        while k < order.len() {
            let i = order[k];
            k += 1;
            // Nothing new in the box since it found no room: it would not find any now.
            if no_room[i]
                .as_ref()
                .is_some_and(|(at, _)| *at == placed.len())
            {
                continue;
            }
            match packer.try_pack(i, !yielded.contains(&i))? {
                Attempt::Packed => {
                    placed.push(i);
                    no_room[i] = None;
                    packed = true;
                    break;
                }
                Attempt::NoRoom(why) => no_room[i] = Some((placed.len(), why)),
                Attempt::Yield(j) => {
                    yielded.push(i);
                    let rest: Vec<usize> = order[k..].iter().copied().filter(|&x| x != j).collect();
                    order.truncate(k);
                    order.extend([j, i]);
                    order.extend(rest.into_iter().filter(|&x| x != i));
                }
            }
        }
        if !packed {
            return Err(box_full(&left, &objects, &no_room, placed.len()));
        }
    }
}

/// The order's end when none of `left` found room: each one's id and cause, the reasons other
/// than no room (once each, in turn), and how many are packed.
fn box_full(
    left: &[usize],
    objects: &[(String, String)],
    no_room: &[Option<(usize, NoPlace)>],
    packed: usize,
) -> OrderFailure {
    let why = |i: usize| no_room[i].as_ref().map(|(_, no)| no);
    let mut other_reasons: Vec<String> = left
        .iter()
        .filter_map(|&i| why(i))
        .filter(|no| !no.cause.box_full())
        .map(|no| no.reason.clone())
        .collect();
    other_reasons.dedup();
    OrderFailure::BoxFull(BoxFull {
        left_out: left
            .iter()
            .map(|&i| (objects[i].1.clone(), why(i).map(|no| no.cause)))
            .collect(),
        other_reasons,
        packed,
        total: objects.len(),
    })
}

/// Puts in again what sticks out of the box, and counts what fell onto the table as not
/// packed (the planner re-plans with it left): true when something fell.
fn tidy(
    packer: &mut dyn Packer,
    placed: &mut Vec<usize>,
    no_room: &mut [Option<(usize, NoPlace)>],
) -> Result<bool, OrderFailure> {
    packer.straighten()?;
    let fell = packer.fallen();
    for &j in &fell {
        placed.retain(|&x| x != j);
        no_room[j] = None;
    }
    Ok(!fell.is_empty())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policy;

    /// A box of `slots` places where `needs` objects fit only once another object is in, and
    /// `yields` objects would take the last place of another still on the table.
    struct Fake {
        names: Vec<&'static str>,
        slots: usize,
        /// (object, object it needs in the box first).
        needs: Vec<(usize, usize)>,
        /// (object, object whose last place it would take).
        yields: Vec<(usize, usize)>,
        /// (object, object whose packing knocks it out onto the table).
        falls: Vec<(usize, usize)>,
        packed: Vec<usize>,
        tries: Vec<usize>,
        /// How many objects were packed at each call of `straighten`.
        straightened: Vec<usize>,
        /// Objects that fall onto the table when the pile comes to rest (`settle`).
        fall_when_settling: Vec<usize>,
        /// How many objects were packed at each call of `settle`.
        settled: Vec<usize>,
    }

    impl Packer for Fake {
        fn objects(&self) -> Vec<(String, String)> {
            self.names
                .iter()
                .enumerate()
                .map(|(i, n)| (n.to_string(), format!("{n} #{i}")))
                .collect()
        }
        fn try_pack(&mut self, i: usize, may_yield: bool) -> Result<Attempt, OrderFailure> {
            self.tries.push(i);
            if let Some(&(_, j)) = self
                .yields
                .iter()
                .find(|&&(o, j)| may_yield && o == i && !self.packed.contains(&j))
            {
                return Ok(Attempt::Yield(j));
            }
            let blocked = self
                .needs
                .iter()
                .any(|&(o, first)| o == i && !self.packed.contains(&first));
            if blocked || self.packed.len() >= self.slots {
                return Ok(Attempt::NoRoom(NoPlace {
                    reason: "no room (box full)".into(),
                    cause: placement::Cause::TooHigh,
                }));
            }
            self.packed.push(i);
            Ok(Attempt::Packed)
        }
        fn straighten(&mut self) -> Result<(), OrderFailure> {
            self.straightened.push(self.packed.len());
            Ok(())
        }
        fn settle(&mut self) {
            self.settled.push(self.packed.len());
        }
        fn fallen(&mut self) -> Vec<usize> {
            let last = self.packed.last().copied();
            let settling = self.settled.last() == Some(&self.packed.len());
            let mut out: Vec<usize> = self
                .falls
                .iter()
                .filter(|&&(o, by)| Some(by) == last && self.packed.contains(&o))
                .map(|&(o, _)| o)
                .collect();
            if settling {
                out.append(&mut self.fall_when_settling);
            }
            self.packed.retain(|p| !out.contains(p));
            self.falls.retain(|(o, _)| !out.contains(o));
            out
        }
    }

    fn fake(slots: usize, needs: Vec<(usize, usize)>) -> Fake {
        Fake {
            names: vec!["004 sugar box", "013 apple", "018 plum"],
            slots,
            needs,
            yields: Vec::new(),
            falls: Vec::new(),
            packed: Vec::new(),
            tries: Vec::new(),
            straightened: Vec::new(),
            fall_when_settling: Vec::new(),
            settled: Vec::new(),
        }
    }

    /// Packs the fake's objects in the planner order sugar box, apple, plum: the outcome and the
    /// objects placed.
    fn pack_in_order(packer: &mut Fake) -> (Result<(), OrderFailure>, Vec<usize>) {
        let mut planner = policy::scripted(vec![
            "004 sugar box".into(),
            "013 apple".into(),
            "018 plum".into(),
        ]);
        let mut placed = Vec::new();
        let out = pack(
            packer,
            &mut planner,
            &catalog::Catalog::builtin(),
            &mut placed,
        );
        (out, placed)
    }

    #[test]
    fn an_object_that_fits_nowhere_now_is_skipped_and_packed_later() {
        // The sugar box (planned first) fits only once the plum is in.
        let mut packer = fake(3, vec![(0, 2)]);
        let (out, placed) = pack_in_order(&mut packer);
        assert_eq!(out, Ok(()));
        // Sugar box: no room, so the apple (next in the remaining order) goes in; the planner
        // still says sugar box: tried again (the box changed), still no room, so the plum; then
        // the sugar box.
        assert_eq!(packer.tries, vec![0, 1, 0, 2, 0]);
        assert_eq!(placed, vec![1, 2, 0]);
    }

    #[test]
    fn what_sticks_out_is_put_in_again_after_every_placement_and_the_last() {
        let mut packer = fake(3, vec![]);
        let (out, _) = pack_in_order(&mut packer);
        assert_eq!(out, Ok(()));
        // The last twice: once as the last object is in, once after the pile came to rest.
        assert_eq!(packer.straightened, vec![0, 1, 2, 3, 3]);
    }

    #[test]
    fn the_pile_comes_to_rest_before_the_order_ends_and_what_falls_then_is_packed_again() {
        // The apple falls onto the table only as the full box comes to rest.
        let mut packer = fake(3, vec![]);
        packer.fall_when_settling = vec![1];
        let (out, placed) = pack_in_order(&mut packer);
        assert_eq!(out, Ok(()));
        assert_eq!(placed, vec![0, 2, 1]);
        // Once when the last object is in, and again after the apple is in again.
        assert_eq!(packer.settled, vec![3, 3]);
        // Each settle is followed by a look for what sticks out.
        assert_eq!(packer.straightened, vec![0, 1, 2, 3, 3, 2, 3, 3]);
    }

    #[test]
    fn an_object_that_would_take_the_last_place_of_another_lets_that_one_go_first() {
        // The sugar box (planned first) would take the plum's last place.
        let mut packer = fake(3, vec![]);
        packer.yields = vec![(0, 2)];
        let (out, placed) = pack_in_order(&mut packer);
        assert_eq!(out, Ok(()));
        assert_eq!(packer.tries, vec![0, 2, 0, 1]);
        assert_eq!(placed, vec![2, 0, 1]);
    }

    #[test]
    fn an_object_that_yielded_to_one_that_found_no_room_is_packed_after_all() {
        // The sugar box yields to the plum, which fits only once the apple is in.
        let mut packer = fake(3, vec![(2, 1)]);
        packer.yields = vec![(0, 2)];
        let (out, placed) = pack_in_order(&mut packer);
        assert_eq!(out, Ok(()));
        assert_eq!(placed, vec![0, 1, 2]);
        assert_eq!(packer.tries, vec![0, 2, 0, 1, 2]);
    }

    #[test]
    fn an_object_knocked_out_onto_the_table_is_packed_again() {
        // Packing the apple knocks the sugar box out of the box.
        let mut packer = fake(3, vec![]);
        packer.falls = vec![(0, 1)];
        let (out, placed) = pack_in_order(&mut packer);
        assert_eq!(out, Ok(()));
        assert_eq!(packer.tries, vec![0, 1, 0, 2]);
        assert_eq!(placed, vec![1, 0, 2]);
    }

    #[test]
    fn an_order_that_cannot_all_fit_fails_with_the_objects_left_out_and_the_rest_packed() {
        let mut packer = fake(2, vec![]);
        let (out, placed) = pack_in_order(&mut packer);
        assert_eq!(
            out,
            Err(OrderFailure::BoxFull(BoxFull {
                left_out: vec![("018 plum #2".into(), Some(placement::Cause::TooHigh))],
                other_reasons: Vec::new(),
                packed: 2,
                total: 3,
            }))
        );
        assert_eq!(placed, vec![0, 1]);
    }
}
