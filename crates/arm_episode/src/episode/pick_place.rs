//! Packing one object: pick it up, ask where it goes, regrasp it if its pose must change,
//! carry it in over the rim, lower, release, back out.

use super::*;

impl Run<'_> {
    /// Packs object `i`: `NoRoom` (and the object where it was) when it fits nowhere now; with
    /// `may_yield`, `Yield(j)` (and it where it was) when its place takes the last of object j.
    pub(super) fn pick_and_place(
        &mut self,
        i: usize,
        may_yield: bool,
    ) -> Result<Attempt, OrderFailure> {
        self.note_leavers(false);
        let id = self.cell.objects[i].id.clone();
        // Room at all? Asked before the arm moves, so an object that fits nowhere costs no motion.
        if let Err(no) = self.place(i, true)? {
            self.failure[i] = Some(Failure::NoPlace(no.cause));
            return Ok(Attempt::NoRoom(no));
        }
        let PickedUp {
            plan,
            above_pick,
            lift,
            mut joint,
            mut obj_in_tcp,
        } = self.pick_up(i, &id)?;

        // Where to? The box has settled while the arm was away.
        self.tell_settled();
        let place = match self.place(i, false)? {
            Ok(p) if !may_yield || p.displaces.is_empty() => p,
            result => {
                // Put it back where it was.
                self.move_to(plan.tcp, PathKind::Line, &id)?;
                grasp::release(&mut self.cell, i, joint);
                self.held = None;
                self.finger = plan.open;
                self.move_to(above_pick, PathKind::Line, &id)?;
                return Ok(match result {
                    Ok(p) => {
                        // Not empty: the arm above takes the others.
                        let j = p.displaces[0];
                        log::debug!("{id} yields to {}", self.cell.objects[j].id);
                        Attempt::Yield(j)
                    }
                    Err(no) => {
                        self.failure[i] = Some(Failure::NoPlace(no.cause));
                        Attempt::NoRoom(no)
                    }
                });
            }
        };
        if place.turned {
            (joint, obj_in_tcp) = self.regrasp(i, joint, &place, lift, &id)?;
            self.turned.push(i);
        }
        let (place, tcp_place, above_place) = self.lower_onto(i, place, obj_in_tcp, &id)?;
        let held = self.cell.object_pose(i);
        grasp::release(&mut self.cell, i, joint);
        self.held = None;
        self.finger = plan.open;
        self.wait(0.05);
        self.log_placed(i, &id, &place, held);
        self.failure[i] = None;
        self.cell.objects[i].rest = place.rest;
        self.placed.push(i);
        self.placed_pose.push(place.pose);
        self.back_out(tcp_place, above_place)?;
        Ok(Attempt::Packed)
    }

    /// Approaches object `i` from above, grasps it and lifts it clear of the table.
    pub(super) fn pick_up(&mut self, i: usize, id: &str) -> Result<PickedUp, OrderFailure> {
        let axis = self.cell.arm.mount.translation;
        let tcp_now = motion::tcp_pose(&self.cell);
        let plan = grasp::plan(&self.cell, i, grasp::tool_yaw(&tcp_now));
        let lift = self.lift_bottom(i);
        let above_pick = self.raised(plan.tcp, lift + self.hang(i, plan.tcp.translation.z as f64));
        self.finger = plan.open;
        self.move_to(above_pick, PathKind::Arc { axis }, id)?;
        self.move_to(plan.tcp, PathKind::Line, id)?;
        self.finger = plan.closed;
        self.wait(0.1);
        let (joint, obj_in_tcp) = grasp::attach(&mut self.cell, i);
        self.held = Some((i, obj_in_tcp));
        self.move_to(above_pick, PathKind::Line, id)?;
        Ok(PickedUp {
            plan,
            above_pick,
            lift,
            joint,
            obj_in_tcp,
        })
    }

    /// Carries held object `i` (at `obj_in_tcp`) in and lowers it onto `place`; if it touches
    /// something on the way (a neighbour moved since the plan), it is let go there. Blocked more
    /// than [`BLOCKED_HIGH`] above the place, it goes back up and is lowered once onto the
    /// placer's next place instead, when that one is held the same way. Returns the place it is
    /// let go at, the TCP's pose there and above it.
    pub(super) fn lower_onto(
        &mut self,
        i: usize,
        mut place: Chosen,
        obj_in_tcp: Pose,
        id: &str,
    ) -> Result<(Chosen, Pose, Pose), OrderFailure> {
        let mut tried_again = false;
        loop {
            let tcp_place = place.pose * obj_in_tcp.inverse();
            // Carried in with its bottom at `carry_bottom` over the box floor.
            let above_place = placement::carried_above(
                &self.cell,
                i,
                &place.pose,
                &tcp_place,
                place.carry_bottom,
            );
            self.carry_in(i, tcp_place, above_place, id)?;
            let from = motion::tcp_pose(&self.cell);
            let descend = Move::new(from, tcp_place, PathKind::Line, self.config.speeds);
            let collider = Some(self.cell.objects[i].collider);
            let left = self.follow_until(&descend, &format!("the place of {id}"), collider)?;
            if tried_again || left <= BLOCKED_HIGH {
                return Ok((place, tcp_place, above_place));
            }
            tried_again = true;
            log::debug!("{id}: blocked {left:.3} m above its place; going back up");
            self.move_to(above_place, PathKind::Line, id)?;
            self.fell_from.push((i, place.pose));
            match self.place(i, false)? {
                Ok(next) if next.rest.angle_between(place.rest) < 1e-3 => place = next,
                _ => {
                    self.fell_from.pop();
                }
            }
        }
    }

    /// Carries held object `i` in to `above_place` (the TCP there; at release `tcp_place`).
    pub(super) fn carry_in(
        &mut self,
        i: usize,
        tcp_place: Pose,
        above_place: Pose,
        id: &str,
    ) -> Result<(), OrderFailure> {
        let axis = self.cell.arm.mount.translation;
        // Carried in along the place's bearing: drawn in towards the base to [`TURN_RADIUS`],
        // turned round the base there above what the turn passes, then out to above the place.
        // On the way out it passes over only what stands between the arm's wall and the place,
        // which `carry_bottom` clears (the placement made sure the arm reaches that high
        // there): tall things beside the way are not swept over, as a direct arc from the table
        // swept over them. Near the base the arm reaches highest, and the reach falls off
        // concavely with the radius, so it reaches every point of the line out.
        let hang = self.hang(i, motion::tcp_pose(&self.cell).translation.z as f64);
        let inner = self.move_to_radius(TURN_RADIUS, id)?;
        let inner_place = Pose::from_parts(
            motion::at_radius(
                axis,
                tcp_place.translation,
                TURN_RADIUS,
                inner.translation.z,
            ),
            tcp_place.rotation,
        );
        let turn_z = (motion::Sweep::of(&self.cell, i)
            .top(inner.translation, inner_place.translation)
            + placement::CARRY_CLEARANCE
            + hang)
            .max(above_place.translation.z as f64);
        let high = self.raised(inner, turn_z);
        if high.translation.z > inner.translation.z + 1e-4 {
            self.move_to(high, PathKind::Line, id)?;
        }
        self.move_to(
            self.raised(inner_place, turn_z),
            PathKind::Arc { axis },
            &format!("the box with {id}"),
        )?;
        self.move_to(above_place, PathKind::Line, &format!("the box with {id}"))
    }

    /// Back the way it came from `tcp_place`: up, then in towards the base, clear of what
    /// stands beside the way.
    pub(super) fn back_out(
        &mut self,
        tcp_place: Pose,
        above_place: Pose,
    ) -> Result<(), OrderFailure> {
        let axis = self.cell.arm.mount.translation;
        let up = self.raised(
            tcp_place,
            above_place
                .translation
                .z
                .max(tcp_place.translation.z + 0.08) as f64,
        );
        self.move_to(up, PathKind::Line, "above the box")?;
        let back = Pose::from_parts(
            motion::at_radius(axis, up.translation, TURN_RADIUS, up.translation.z),
            up.rotation,
        );
        self.move_to(back, PathKind::Line, "above the box")
    }

    /// Debugging: where object `i` was held at release, where it went, what is out of the box.
    pub(super) fn log_placed(&self, i: usize, id: &str, place: &Chosen, held: Pose) {
        log::debug!(
            "{id}: target {:?} held {:?} (err {:.4} m) after release {:?}; {:?}",
            place.pose.translation,
            held.translation,
            (held.translation - place.pose.translation).length(),
            self.cell.object_pose(i).translation,
            place.drop
        );
        if log::log_enabled!(log::Level::Debug) {
            let now = self.cell.object_pose(i);
            let moved: Vec<String> = self
                .placed
                .iter()
                .filter(|&&j| !box_fit::in_box(&self.cell, j, self.config.place.max_above_rim))
                .map(|&j| self.cell.objects[j].id.clone())
                .collect();
            log::debug!(
                "{id} placed at t {:.2}: yaw {:.2} turned {} top {:+.3} over the rim at {:.3?}, released {:.3?}; out of the box now: {moved:?}",
                self.cell.time,
                place.yaw,
                place.turned,
                place.top_above_rim,
                place.pose.translation,
                now.translation
            );
        }
    }

    /// Asks the placer where object `i` goes (`quick`: only whether it fits anywhere now).
    /// `Err`: the placer refused the request or did not answer, and the order ends.
    pub(super) fn place(
        &mut self,
        i: usize,
        quick: bool,
    ) -> Result<Result<Chosen, NoPlace>, OrderFailure> {
        let avoid: Vec<Pose> = self
            .fell_from
            .iter()
            .filter(|(j, _)| *j == i)
            .map(|&(_, p)| p)
            .collect();
        let max = self.config.place.max_above_rim;
        let (request, to_come) = place::request(&self.cell, i, &self.placed, &avoid, max, quick);
        let answer = place::ask(self.placer, &request)?;
        Ok(answer.map(|p| Chosen::of(&p, &to_come)))
    }

    /// How far (m) object i's bottom hangs below a TCP at height `tcp_z` holding it as it is now.
    pub(super) fn hang(&self, i: usize, tcp_z: f64) -> f64 {
        tcp_z
            - self.cell.objects[i]
                .shape
                .compute_aabb(&self.cell.shape_pose(i))
                .mins
                .z as f64
    }

    /// Turns held object `i` into the resting pose of `place` and holds it the way that pose is
    /// grasped top-down. Modelled, not simulated: a real cell would set it down on a regrasp
    /// station (or tip it against a fixture) and pick it again; here, above where it was picked
    /// and high enough for its new pose, the arm holds still for [`REGRASP_TIME`] while the object
    /// turns smoothly under the gripper (on `/tf`), touching nothing. `lift`: the height its
    /// bottom must clear there. Returns the new joint and the object's pose in the TCP frame.
    pub(super) fn regrasp(
        &mut self,
        i: usize,
        joint: ImpulseJointHandle,
        place: &Chosen,
        lift: f64,
        id: &str,
    ) -> Result<(ImpulseJointHandle, Pose), OrderFailure> {
        let tcp = motion::tcp_pose(&self.cell);
        let world_yaw = convert::yaw(self.cell.box_frame.rotation) + place.yaw;
        let (new_rel, closed) = grasp::hold_in(
            &self.cell.objects[i],
            place.rest,
            world_yaw,
            grasp::tool_yaw(&tcp),
        );
        let old_rel = tcp.inv_mul(&self.cell.object_pose(i));
        // High enough that the object clears everything in its old and its new pose.
        let new_hang = {
            let o = &self.cell.objects[i];
            let aabb = o.shape.compute_aabb(&(tcp * new_rel * o.shape_local));
            tcp.translation.z as f64 - aabb.mins.z as f64
        };
        let old_hang = self.hang(i, tcp.translation.z as f64);
        let mut here = tcp;
        // Where the arm does not reach that high, it first draws the object in towards the
        // base: turned low, the object would end up inside its neighbours on the table.
        let clear = lift + new_hang.max(old_hang);
        if clear > self.reach_z(tcp.translation) {
            here = self.draw_in(clear, id)?;
        }
        let high = self.raised(here, clear);
        if high.translation.z > here.translation.z + 1e-4 {
            self.move_to(high, PathKind::Line, id)?;
            here = motion::tcp_pose(&self.cell);
        }
        grasp::release(&mut self.cell, i, joint);
        touch::set_touches_nothing(&mut self.cell, i);
        let body = self.cell.objects[i].body;
        self.cell.world.bodies[body].set_body_type(RigidBodyType::KinematicPositionBased, true);
        let n = ((REGRASP_TIME / self.cell.dt).ceil() as usize).max(1);
        for k in 1..=n {
            let s = k as f64 / n as f64;
            let s = (s * s * (3.0 - 2.0 * s)) as Real;
            let rel = Pose::from_parts(
                old_rel.translation.lerp(new_rel.translation, s),
                old_rel.rotation.slerp(new_rel.rotation, s),
            );
            self.cell.world.bodies[body].set_next_kinematic_position(here * rel);
            self.step_to(&here);
        }
        let b = &mut self.cell.world.bodies[body];
        b.set_body_type(RigidBodyType::Dynamic, true);
        b.set_position(here * new_rel, true);
        b.set_linvel(Vector::ZERO, true);
        b.set_angvel(Vector::ZERO, true);
        let (joint, rel) = grasp::attach(&mut self.cell, i);
        self.held = Some((i, rel));
        self.finger = closed;
        Ok((joint, rel))
    }
}
