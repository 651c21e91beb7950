//! Where packed objects ended and packing them again: on the table within reach, sticking out
//! of the box, still; taking one out and putting it back or in again; telling what settled and
//! who left the box.

use super::*;

impl Run<'_> {
    /// True when placed object `j` has come to rest on the table outside the box, where a
    /// top-down grasp reaches it as it lies.
    pub(super) fn lies_on_the_table_within_reach(&self, j: usize) -> bool {
        let o = &self.cell.objects[j];
        let aabb = o.shape.compute_aabb(&self.cell.shape_pose(j));
        let on_table = (aabb.mins.z as f64 - self.cell.table_top()).abs() < 0.01;
        on_table
            && !box_fit::box_fit(&self.cell, j).within_walls
            && self.still(j)
            && self.within_reach(j)
    }

    /// True when placed object `j` is out of the box but over it (leaning over a wall, or its
    /// top over the limit) with nothing resting on it, where a top-down grasp reaches it as it
    /// lies: taken out and put in again, it disturbs nothing else. It need not be at rest: the
    /// arm has waited for it, and one that still rocks (an egg carton wedged between a wall and
    /// a mug, turning at 1 rad/s for more than a minute) is taken as it is.
    pub(super) fn sticks_out_within_reach(&self, j: usize) -> bool {
        self.sticks_out(j) && loads::resting_on(&self.cell, j).is_empty() && self.within_reach(j)
    }

    /// True when placed object `j` is out of the box but over it.
    pub(super) fn sticks_out(&self, j: usize) -> bool {
        let max = self.config.place.max_above_rim;
        !box_fit::in_box(&self.cell, j, max)
            && box_fit::over_the_box(&self.cell, j, box_fit::WALL_SLACK)
    }

    pub(super) fn still(&self, j: usize) -> bool {
        let body = &self.cell.world.bodies[self.cell.objects[j].body];
        body.linvel().length() < 0.01 && body.angvel().length() < 0.1
    }

    /// True when a top-down grasp reaches object `j` as it lies.
    pub(super) fn within_reach(&self, j: usize) -> bool {
        let o = &self.cell.objects[j];
        let aabb = o.shape.compute_aabb(&self.cell.shape_pose(j));
        let top = Vector::new(
            (aabb.mins.x + aabb.maxs.x) * 0.5,
            (aabb.mins.y + aabb.maxs.y) * 0.5,
            aabb.maxs.z,
        );
        orient::graspable(o, self.lying(j).1) && motion::reaches(&self.cell, top)
    }

    /// Object `j`'s yaw and resting pose (before yaw) as it lies now: the yaw of its most
    /// nearly horizontal axis.
    pub(super) fn lying(&self, j: usize) -> (f64, Rotation) {
        cell_world::cell::yaw_and_rest(self.cell.object_pose(j).rotation)
    }

    /// Makes object `j`'s pose as it lies now its table pose, for the next pick.
    pub(super) fn reseat(&mut self, j: usize) {
        let (yaw, rest) = self.lying(j);
        let o = &mut self.cell.objects[j];
        o.table_yaw = yaw;
        o.rest = rest;
    }

    /// Takes placed object `j`, which sticks out of the box, out and packs it again (not at a
    /// place it was released at). No room for it now: it is left as it lies, as it was.
    pub(super) fn put_in_again(&mut self, j: usize) -> Result<(), OrderFailure> {
        let Some(k) = self.placed.iter().position(|&x| x == j) else {
            return Ok(());
        };
        log::debug!(
            "{} sticks out of the box: packed again",
            self.cell.objects[j].id
        );
        let taken = self.take_out(k);
        if self.pick_and_place(j, false)? != Attempt::Packed {
            self.put_back(taken);
        }
        Ok(())
    }

    /// True while object `j` has been picked again fewer than [`REPICKS`] times.
    pub(super) fn may_repick(&self, j: usize) -> bool {
        self.repicked.iter().filter(|&&x| x == j).count() < REPICKS
    }

    /// Counts `placed[k]` as not packed, to be picked again as it lies now, and not at
    /// the place it was released at. Returns what [`Run::put_back`] needs to undo it.
    pub(super) fn take_out(&mut self, k: usize) -> TakenOut {
        let j = self.placed.remove(k);
        let o = &self.cell.objects[j];
        let taken = TakenOut {
            j,
            k,
            released_at: self.placed_pose.remove(k),
            failure: self.failure[j].take(),
            turned: self.turned.contains(&j),
            table_pose: (o.table_yaw, o.rest),
        };
        self.settled = self.settled.min(k);
        self.fell_from.push((j, taken.released_at));
        self.turned.retain(|&x| x != j);
        self.repicked.push(j);
        self.reseat(j);
        taken
    }

    /// Undoes [`Run::take_out`] of the object last taken out (it stays as it lies, and is not
    /// picked again).
    pub(super) fn put_back(&mut self, t: TakenOut) {
        let j = t.j;
        if let Some(last) = self.fell_from.iter().rposition(|&(x, _)| x == j) {
            self.fell_from.remove(last);
        }
        self.placed.insert(t.k, j);
        self.placed_pose.insert(t.k, t.released_at);
        self.failure[j] = t.failure;
        if t.turned {
            self.turned.push(j);
        }
        let o = &mut self.cell.objects[j];
        (o.table_yaw, o.rest) = t.table_pose;
    }

    /// Tells the observer of each placed object not told yet how it lies now.
    pub(super) fn tell_settled(&mut self) {
        let max = self.config.place.max_above_rim;
        while self.settled < self.placed.len() {
            let i = self.placed[self.settled];
            let mut o = object_outcome(&self.cell, &self.monitor, i, true, max, |_| {
                self.failure[i].clone()
            });
            o.turned = self.turned.contains(&i);
            self.observer.settled(self.settled, &o);
            self.settled += 1;
        }
    }

    /// Notes the placed objects that have left the box since the last look, and why.
    pub(super) fn note_leavers(&mut self, final_settle: bool) {
        let max = self.config.place.max_above_rim;
        let cell = &self.cell;
        note_leavers(cell, &self.placed, &mut self.failure, final_settle, |j| {
            !box_fit::in_box(cell, j, max)
        });
    }
}
