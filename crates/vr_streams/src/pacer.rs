//! When to publish: [`Pacer`] decides, for each item of a scene's schedule, whether it is due
//! yet, and whether the recorder has kept up, and where the next scene's data time starts.
//!
//! - Timed ([`Pace::Speed`]): an item at data time `t` is due `t / factor` after the scene's
//!   `/demo/scene` went out; stamps count from the wall clock at the scene start.
//! - As fast as possible ([`Pace::AsFastAsPossible`]): every item is due at once; stamps run on
//!   in a simulated time, from scene to scene with `scene_gap` between them, and a `/clock` of
//!   the data time goes out before the first item of each instant.
//! - Waiting for the recorder ([`Window`]): at most `size` items in flight beyond what the
//!   recorder's status acknowledges for the scene, and each scene acknowledged whole before the
//!   next. A wait that lasts `timeout` gives up: a full window stops pacing on the recorder for
//!   the rest of the scene, an incomplete scene is reported and the next one starts.
//!
//! The pacer only decides; it is given the time and the recorder's count and sleeps for nothing,
//! so the node's loop (ask, sleep until the instant it names, ask again) is the only waiting.

use packing_msgs::builtin_interfaces::Time;
use std::time::{Duration, Instant};

/// How often a wait on the recorder looks at its status again.
pub const POLL: Duration = Duration::from_micros(500);

/// How fast to replay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pace {
    /// `factor` times real time (1 = as recorded).
    Speed(f64),
    /// As fast as the subscribers take it, with `/clock` giving the data's time.
    AsFastAsPossible,
}

impl std::str::FromStr for Pace {
    type Err = String;
    /// `1` (real time), `10` (ten times faster), `max` or `0` (as fast as possible).
    fn from_str(s: &str) -> Result<Pace, String> {
        let s = s.trim();
        if s.eq_ignore_ascii_case("max") || s == "0" {
            return Ok(Pace::AsFastAsPossible);
        }
        let s = s.trim_end_matches('x');
        match s.parse::<f64>() {
            Ok(f) if f > 0.0 && f.is_finite() => Ok(Pace::Speed(f)),
            Ok(0.0) => Ok(Pace::AsFastAsPossible),
            _ => Err(format!(
                "rate `{s}` is not a speed factor (1 = real time, 10 = ten times faster) or `max`"
            )),
        }
    }
}

impl Pace {
    /// Wall-clock nanoseconds after the scene start at which an item at data time `t` is due.
    pub fn due(&self, t: u64) -> Option<u64> {
        match self {
            Pace::Speed(f) => Some((t as f64 / f) as u64),
            Pace::AsFastAsPossible => None,
        }
    }
}

/// Pacing on the recorder: how many items may be in flight, and how long to wait for it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    pub size: u64,
    pub timeout: Duration,
}

/// How far behind the recorder was when a wait for it timed out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Behind {
    /// Items of the scene the recorder's status acknowledged ...
    pub acknowledged: u64,
    /// ... of those sent.
    pub sent: u64,
}

/// The pacer's answer: not yet, or now.
#[derive(Debug, Clone, PartialEq)]
pub enum Paced<T> {
    /// Not yet (an item's time has not come, the recorder's window is full, or the recorder
    /// has not acknowledged the whole scene): ask again then.
    WaitUntil(Instant),
    Ready(T),
}

/// Publish the next item now, after a `/clock` of `clock` when given.
#[derive(Debug, Clone, PartialEq)]
pub struct Publish {
    pub clock: Option<Time>,
    /// The window wait timed out: pacing on the recorder stops for the rest of the scene.
    pub gave_up: Option<Behind>,
}

/// The scene is over.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneDone {
    /// When to start the next scene (after the scene gap, at the pace).
    pub next: Instant,
    /// The wait for the recorder to acknowledge the scene timed out.
    pub short: Option<Behind>,
}

/// The pacing of one replay, scene after scene.
#[derive(Debug, Clone)]
pub struct Pacer {
    pace: Pace,
    clock: bool,
    window: Option<Window>,
    gap_ns: u64,
    /// Where the next scene's stamps start when replaying as fast as possible.
    sim_base: i64,
    // The current scene.
    base: i64,
    started: Option<Instant>,
    sent: u64,
    pacing: bool,
    last_clock: Option<u64>,
    waiting_since: Option<Instant>,
}

impl Pacer {
    /// A replay starting at wall time `wall` (ns since the epoch): at `pace`, with `/clock`
    /// when `clock` (as fast as possible only), on the recorder's `window` when given, and
    /// `gap_ns` of data time between scenes.
    pub fn new(pace: Pace, clock: bool, window: Option<Window>, gap_ns: u64, wall: i64) -> Pacer {
        Pacer {
            pace,
            clock,
            window,
            gap_ns,
            sim_base: wall,
            base: wall,
            started: None,
            sent: 0,
            pacing: false,
            last_clock: None,
            waiting_since: None,
        }
    }

    /// A new scene, at wall time `now_ns`: returns the base its stamps count from.
    pub fn begin_scene(&mut self, now_ns: i64) -> i64 {
        self.base = match self.pace {
            Pace::AsFastAsPossible => self.sim_base,
            Pace::Speed(_) => now_ns,
        };
        self.started = None;
        self.sent = 0;
        self.pacing = self.window.is_some();
        self.last_clock = None;
        self.waiting_since = None;
        self.base
    }

    /// The scene's `/demo/scene` went out at `now`: its items are timed from here.
    pub fn announced(&mut self, now: Instant) {
        self.started = Some(now);
    }

    /// The items of this scene published so far (`/demo/scene` not counted).
    pub fn sent(&self) -> u64 {
        self.sent
    }

    /// The next item, at data time `t`, at `now`, with `acknowledged` items of this scene in
    /// the recorder's last status. A `Publish` counts the item as sent.
    pub fn next(&mut self, t: u64, now: Instant, acknowledged: u64) -> Paced<Publish> {
        if let (Some(due), Some(started)) = (self.pace.due(t), self.started) {
            let at = started + Duration::from_nanos(due);
            if at > now {
                return Paced::WaitUntil(at);
            }
        }
        let mut gave_up = None;
        if let Some(window) = self.window.filter(|_| self.pacing) {
            if self.sent >= acknowledged + window.size {
                if self.wait(now, window.timeout) {
                    return Paced::WaitUntil(now + POLL);
                }
                self.pacing = false;
                gave_up = Some(self.behind(acknowledged));
            }
        }
        self.waiting_since = None;
        let clock =
            (self.pace.due(t).is_none() && self.clock && self.last_clock != Some(t)).then(|| {
                self.last_clock = Some(t);
                Time::from_nanos(self.base + t as i64)
            });
        self.sent += 1;
        Paced::Ready(Publish { clock, gave_up })
    }

    /// The scene's items are all out; it lasted `duration` ns of data time. At `now`, with
    /// `acknowledged` items in the recorder's last status.
    pub fn end_scene(
        &mut self,
        duration: u64,
        now: Instant,
        acknowledged: u64,
    ) -> Paced<SceneDone> {
        let mut short = None;
        if let Some(window) = self.window {
            if acknowledged < self.sent {
                if self.wait(now, window.timeout) {
                    return Paced::WaitUntil(now + POLL);
                }
                short = Some(self.behind(acknowledged));
            }
        }
        self.waiting_since = None;
        self.sim_base = self.base + (duration + self.gap_ns) as i64;
        let gap = self
            .pace
            .due(self.gap_ns)
            .map_or(Duration::ZERO, Duration::from_nanos);
        Paced::Ready(SceneDone {
            next: now + gap,
            short,
        })
    }

    fn behind(&self, acknowledged: u64) -> Behind {
        Behind {
            acknowledged,
            sent: self.sent,
        }
    }

    /// Whether a wait that started (now, or earlier) is still within `timeout` at `now`.
    fn wait(&mut self, now: Instant, timeout: Duration) -> bool {
        let since = *self.waiting_since.get_or_insert(now);
        now < since + timeout
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const S: u64 = 1_000_000_000;
    const MS: Duration = Duration::from_millis(1);
    const WALL: i64 = 1_700_000_000 * S as i64;

    fn window(size: u64) -> Option<Window> {
        Some(Window {
            size,
            timeout: Duration::from_secs(30),
        })
    }

    /// A pacer whose first scene, begun at `WALL`, was announced at the instant returned.
    fn announced(pace: Pace, clock: bool, window: Option<Window>, gap: u64) -> (Pacer, Instant) {
        let mut p = Pacer::new(pace, clock, window, gap, WALL);
        p.begin_scene(WALL);
        let t0 = Instant::now();
        p.announced(t0);
        (p, t0)
    }

    fn published(next: Paced<Publish>) -> (Option<Time>, Option<Behind>) {
        match next {
            Paced::Ready(Publish { clock, gave_up }) => (clock, gave_up),
            other => panic!("expected Publish, got {other:?}"),
        }
    }

    fn done(next: Instant, short: Option<Behind>) -> Paced<SceneDone> {
        Paced::Ready(SceneDone { next, short })
    }

    #[test]
    fn pace_parses() {
        assert_eq!("1".parse::<Pace>().unwrap(), Pace::Speed(1.0));
        assert_eq!("10x".parse::<Pace>().unwrap(), Pace::Speed(10.0));
        assert_eq!("max".parse::<Pace>().unwrap(), Pace::AsFastAsPossible);
        assert_eq!("0".parse::<Pace>().unwrap(), Pace::AsFastAsPossible);
        assert!("-2".parse::<Pace>().is_err());
        assert!("fast".parse::<Pace>().is_err());
        assert_eq!(Pace::Speed(10.0).due(S), Some(S / 10));
    }

    #[test]
    fn at_real_time_an_item_waits_for_its_data_time_after_the_scene_start() {
        let (mut p, t0) = announced(Pace::Speed(1.0), true, None, S);
        assert_eq!(
            published(p.next(0, t0, 0)),
            (None, None),
            "no /clock when timed"
        );
        let two = t0 + Duration::from_secs(2);
        assert_eq!(p.next(2 * S, t0 + MS, 0), Paced::WaitUntil(two));
        assert_eq!(published(p.next(2 * S, two, 0)), (None, None));
        assert_eq!(p.sent(), 2);
        assert_eq!(
            p.begin_scene(WALL + 5),
            WALL + 5,
            "stamps from the wall clock"
        );
    }

    #[test]
    fn ten_times_faster_divides_the_waits_and_the_gap() {
        let (mut p, t0) = announced(Pace::Speed(10.0), true, None, S);
        let end = t0 + Duration::from_millis(300);
        assert_eq!(p.next(3 * S, t0, 0), Paced::WaitUntil(end));
        published(p.next(3 * S, end, 0));
        let gap = Duration::from_millis(100);
        assert_eq!(
            p.end_scene(3 * S, end, 0),
            done(end + gap, None),
            "the 1 s gap at 10x"
        );
    }

    #[test]
    fn as_fast_as_possible_sends_a_clock_per_instant_and_runs_the_data_time_on() {
        let (mut p, t0) = announced(Pace::AsFastAsPossible, true, None, S / 2);
        let clocks: Vec<Option<Time>> = [0, 0, 10, 10, 20]
            .into_iter()
            .map(|t| published(p.next(t, t0, 0)).0)
            .collect();
        let at = |t: i64| Some(Time::from_nanos(WALL + t));
        assert_eq!(clocks, [at(0), None, at(10), None, at(20)]);
        assert_eq!(p.end_scene(4 * S, t0, 0), done(t0, None), "no gap wait");
        let next = WALL + (4 * S + S / 2) as i64;
        assert_eq!(
            p.begin_scene(WALL + 999),
            next,
            "simulated time, not the wall clock"
        );
        let (mut quiet, t0) = announced(Pace::AsFastAsPossible, false, None, 0);
        assert_eq!(published(quiet.next(0, t0, 0)).0, None, "clock:=false");
    }

    #[test]
    fn a_full_window_waits_for_the_recorder_to_acknowledge() {
        let (mut p, t0) = announced(Pace::AsFastAsPossible, false, window(3), 0);
        for _ in 0..3 {
            published(p.next(0, t0, 0));
        }
        assert_eq!(p.next(0, t0, 0), Paced::WaitUntil(t0 + POLL), "3 in flight");
        assert_eq!(p.next(0, t0 + POLL, 0), Paced::WaitUntil(t0 + 2 * POLL));
        let one_acknowledged = p.next(0, t0 + 2 * POLL, 1);
        assert_eq!(published(one_acknowledged), (None, None));
        assert_eq!(p.sent(), 4);
        let full_again = p.next(0, t0 + 2 * POLL, 1);
        assert_eq!(full_again, Paced::WaitUntil(t0 + 3 * POLL));
    }

    #[test]
    fn a_recorder_silent_for_the_timeout_is_no_longer_waited_for_in_that_scene() {
        let (mut p, t0) = announced(Pace::AsFastAsPossible, false, window(1), 0);
        published(p.next(0, t0, 0));
        assert!(matches!(p.next(0, t0, 0), Paced::WaitUntil(_)));
        let late = t0 + Duration::from_secs(29);
        assert!(
            matches!(p.next(0, late, 0), Paced::WaitUntil(_)),
            "the wait goes on"
        );
        let timeout = t0 + Duration::from_secs(30);
        let behind = Behind {
            acknowledged: 0,
            sent: 1,
        };
        assert_eq!(published(p.next(0, timeout, 0)), (None, Some(behind)));
        assert_eq!(
            published(p.next(0, timeout, 0)),
            (None, None),
            "no longer pacing"
        );
        // The next scene paces again, with a fresh timeout.
        p.end_scene(0, timeout, 2);
        p.begin_scene(WALL);
        p.announced(timeout);
        published(p.next(0, timeout, 0));
        assert!(matches!(p.next(0, timeout, 0), Paced::WaitUntil(_)));
    }

    #[test]
    fn each_scene_is_acknowledged_whole_before_the_next_or_reported_short() {
        let (mut p, t0) = announced(Pace::Speed(1.0), false, window(100), S);
        published(p.next(0, t0, 0));
        published(p.next(0, t0, 0));
        assert_eq!(p.end_scene(0, t0, 1), Paced::WaitUntil(t0 + POLL));
        let later = t0 + MS;
        let gap = Duration::from_secs(1);
        assert_eq!(p.end_scene(0, later, 2), done(later + gap, None));

        p.begin_scene(WALL);
        p.announced(t0);
        published(p.next(0, t0, 0));
        assert!(matches!(p.end_scene(0, t0, 0), Paced::WaitUntil(_)));
        let timeout = t0 + Duration::from_secs(30);
        let short = Behind {
            acknowledged: 0,
            sent: 1,
        };
        assert_eq!(p.end_scene(0, timeout, 0), done(timeout + gap, Some(short)));
    }
}
