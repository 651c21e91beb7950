//! How the arm moves during an episode: one tracked physics step, following a path (stopped
//! when it presses down or lags), waits, and the heights and radii it moves at.

use super::*;

impl Run<'_> {
    /// One physics step with the arm tracking `target`.
    pub(super) fn step_to(&mut self, target: &Pose) -> f64 {
        let err = motion::track(&mut self.cell, target, self.finger);
        self.cell.step();
        self.monitor.update(&self.cell);
        if self.cell.time + 1e-9 >= self.next_observe {
            self.observe();
        }
        err
    }

    /// Follows a move to its end; `Err` when the IK cannot keep the TCP on it.
    pub(super) fn follow(&mut self, mv: &Move, what: &str) -> Result<(), OrderFailure> {
        self.follow_until(mv, what, None).map(|_| ())
    }

    /// Follows a move, stopping early (after a short brake) once collider `touch` touches
    /// anything; how far (m) the TCP was from the move's end when it stopped.
    pub(super) fn follow_until(
        &mut self,
        mv: &Move,
        what: &str,
        touch: Option<ColliderHandle>,
    ) -> Result<f64, OrderFailure> {
        let n = (mv.duration / self.cell.dt).ceil() as usize;
        let mut worst: f64 = 0.0;
        for k in 1..=n {
            // Landed early (a neighbour moved since the plan): let go there. Only in the last
            // [`BLOCKED_HIGH`]: higher up, a touch is a neighbour brushed on the way down.
            let left = (motion::tcp_pose(&self.cell).translation - mv.to.translation).length();
            let left = left as f64;
            if let Some(c) = touch.filter(|_| left < BLOCKED_HIGH) {
                if grasp::rests_on_something(&self.cell, c) {
                    return Ok(left);
                }
            }
            if touch.is_some() && self.pressing_down() {
                log::debug!("{what}: the held object presses on what is below it");
                return Ok(left);
            }
            let target = mv.at(k as f64 * self.cell.dt);
            self.step_to(&target);
            if log::log_enabled!(log::Level::Debug) {
                self.watch(what);
            }
            if let (Some((o, rel)), true) = (self.held, log::log_enabled!(log::Level::Debug)) {
                let want = motion::tcp_pose(&self.cell) * rel;
                let a = want
                    .rotation
                    .angle_between(self.cell.object_pose(o).rotation);
                if a > 0.02 {
                    log::debug!("{what} step {k}/{n}: the held object is off by {a:.3} rad");
                }
            }
            let actual =
                (motion::tcp_pose(&self.cell).translation - target.translation).length() as f64;
            worst = worst.max(actual);
            if actual > self.config.max_tracking_error {
                log::debug!(
                    "{what}: tracking lost at step {k}/{n} of {:?} from {:?} to {:?}, at {:?}",
                    mv.kind,
                    mv.from.translation,
                    mv.to.translation,
                    target.translation
                );
                let p = mv.to.translation;
                return Err(OrderFailure::Arm(format!(
                    "cannot reach {what}: the arm cannot follow the path to ({:.3}, {:.3}, {:.3}) m (tracking error {:.1} mm)",
                    p.x,
                    p.y,
                    p.z,
                    actual * 1000.0
                )));
            }
        }
        Ok(0.0)
    }

    /// The held object presses on other objects with more than its weight and [`PRESS_LIMIT`]:
    /// the arm is pushing it into what is below it.
    pub(super) fn pressing_down(&self) -> bool {
        let Some((o, _)) = self.held else {
            return false;
        };
        let press: f64 = (0..self.cell.objects.len())
            .filter(|&f| f != o)
            .map(|f| loads::downward_force(&self.cell, f, o))
            .sum();
        press > self.cell.objects[o].spec.mass * cell_world::cell::GRAVITY + PRESS_LIMIT
    }

    /// Debugging: logs the first time a placed object has tilted by more than 0.2 rad from how it
    /// was placed, with the move under way.
    pub(super) fn watch(&mut self, what: &str) {
        for k in 0..self.placed.len() {
            let j = self.placed[k];
            let now = self.cell.object_pose(j).rotation;
            let Some(was) = self.placed_pose.get(k) else {
                continue;
            };
            let tilt = (now * Vector::Z).angle_between(was.rotation * Vector::Z);
            if tilt > 0.2 && !self.tipped.contains(&j) {
                self.tipped.push(j);
                log::debug!(
                    "t {:.2}: {} tipped ({tilt:.2} rad) while moving to {what}",
                    self.cell.time,
                    self.cell.objects[j].id
                );
            }
        }
    }

    /// Holds the arm still for `secs`, moving only the fingers to `finger`.
    pub(super) fn wait(&mut self, secs: f64) {
        let here = motion::tcp_pose(&self.cell);
        let n = (secs / self.cell.dt).ceil() as usize;
        for _ in 0..n {
            self.step_to(&here);
        }
    }

    pub(super) fn move_to(
        &mut self,
        to: Pose,
        kind: PathKind,
        what: &str,
    ) -> Result<(), OrderFailure> {
        let from = motion::tcp_pose(&self.cell);
        let mv = Move::new(from, to, kind, self.config.speeds);
        self.follow(&mv, what)
    }

    /// Height (world z) the bottom of object `i` must clear when lifted from the table: the rim
    /// (it is carried over the box wall next) and the objects on the table within 25 cm of it
    /// (lifted from the box: every object within 25 cm).
    pub(super) fn lift_bottom(&self, i: usize) -> f64 {
        let at = self.cell.object_pose(i).translation;
        let from_box = box_fit::over_the_box(&self.cell, i, box_fit::WALL_SLACK);
        let near = (0..self.cell.objects.len())
            .filter(|&j| j != i && (from_box || !self.placed.contains(&j)))
            .filter(|&j| {
                let d = self.cell.object_pose(j).translation - at;
                d.x * d.x + d.y * d.y < 0.25 * 0.25
            })
            .map(|j| {
                self.cell.objects[j]
                    .shape
                    .compute_aabb(&self.cell.shape_pose(j))
                    .maxs
                    .z as f64
            })
            .fold(self.cell.rim_z(), f64::max);
        near + placement::CARRY_CLEARANCE
    }

    /// Highest world z the TCP reaches pointing down at `p`'s horizontal position.
    pub(super) fn reach_z(&self, p: Vector) -> f64 {
        let r = motion::radius(&self.cell, p);
        motion::max_tool_down_z(&self.cell, r).map_or(p.z as f64, |m| m - motion::REACH_MARGIN)
    }

    /// Draws the held object in towards the base, at its height, until the arm reaches a TCP
    /// height of `z` (it reaches higher nearer in), or as near as [`motion::NEAREST`]. Returns
    /// the TCP pose there.
    pub(super) fn draw_in(&mut self, z: f64, what: &str) -> Result<Pose, OrderFailure> {
        let mut r_in = motion::radius(&self.cell, motion::tcp_pose(&self.cell).translation);
        while r_in > motion::NEAREST
            && motion::max_tool_down_z(&self.cell, r_in)
                .is_none_or(|top| top - motion::REACH_MARGIN < z)
        {
            r_in -= 0.01;
        }
        self.move_to_radius(r_in, what)
    }

    /// Moves the TCP straight towards or away from the base axis, at its height, to `r` from
    /// it (not at all if it is there). Returns the TCP pose there.
    pub(super) fn move_to_radius(&mut self, r: f64, what: &str) -> Result<Pose, OrderFailure> {
        let here = motion::tcp_pose(&self.cell);
        if (motion::radius(&self.cell, here.translation) - r).abs() < 1e-4 {
            return Ok(here);
        }
        let axis = self.cell.arm.mount.translation;
        let there = Pose::from_parts(
            motion::at_radius(axis, here.translation, r, here.translation.z),
            here.rotation,
        );
        self.move_to(there, PathKind::Line, what)?;
        Ok(motion::tcp_pose(&self.cell))
    }

    /// The TCP at `p` raised to world height `z`, or as high as the arm reaches there.
    pub(super) fn raised(&self, p: Pose, z: f64) -> Pose {
        let r = motion::radius(&self.cell, p.translation);
        let top = motion::max_tool_down_z(&self.cell, r).map_or(z, |m| m - motion::REACH_MARGIN);
        let z = z.min(top).max(p.translation.z as f64);
        Pose::from_parts(
            Vector::new(p.translation.x, p.translation.y, z as Real),
            p.rotation,
        )
    }

    /// Waits in steps of [`SETTLE_STEP`], `seconds` at most, while `moving` holds.
    pub(super) fn wait_while(&mut self, seconds: f64, moving: impl Fn(&Self) -> bool) {
        for _ in 0..(seconds / SETTLE_STEP).ceil() as usize {
            if !moving(self) {
                break;
            }
            self.wait(SETTLE_STEP);
        }
    }

    /// Moves the arm home, best effort (a failed move leaves it where it stopped).
    pub(super) fn go_home(&mut self) {
        let home = motion::home_pose(&self.cell);
        let axis = self.cell.arm.mount.translation;
        let _ = self.move_to(home, PathKind::Arc { axis }, "home");
    }
}
