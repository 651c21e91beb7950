//! When a search must answer: by a time, or at once when the node serving it stops. A search
//! that never reaches its deadline answers exactly as one without any, bit for bit.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A time to answer by and a flag that ends the search early (set when the node stops).
#[derive(Debug, Clone, Default)]
pub struct Deadline {
    at: Option<Instant>,
    stop: Option<Arc<AtomicBool>>,
}

impl Deadline {
    /// No deadline: the search runs to its end.
    pub fn none() -> Deadline {
        Deadline::default()
    }

    /// `within` from now.
    pub fn after(within: Duration) -> Deadline {
        Deadline {
            at: Instant::now().checked_add(within),
            stop: None,
        }
    }

    /// The same deadline, also ended at once when `stop` is set.
    pub fn or_stop(self, stop: Arc<AtomicBool>) -> Deadline {
        Deadline {
            stop: Some(stop),
            ..self
        }
    }

    /// The time is up, or the search was told to stop.
    pub fn passed(&self) -> bool {
        self.stopped() || self.at.is_some_and(|at| Instant::now() >= at)
    }

    /// The search was told to stop (its answer is not wanted).
    pub fn stopped(&self) -> bool {
        self.stop
            .as_ref()
            .is_some_and(|s| s.load(Ordering::Relaxed))
    }

    /// A deadline `share` of the way from now to this one (the same stop flag): the part of the
    /// time one stage of the search may take.
    pub fn share(&self, share: f64) -> Deadline {
        let now = Instant::now();
        Deadline {
            at: self.at.map(|at| {
                now + at
                    .saturating_duration_since(now)
                    .mul_f64(share.clamp(0.0, 1.0))
            }),
            stop: self.stop.clone(),
        }
    }

    /// Time left (None: no deadline).
    pub fn left(&self) -> Option<Duration> {
        self.at
            .map(|at| at.saturating_duration_since(Instant::now()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_deadline_never_passes_until_stopped() {
        let stop = Arc::new(AtomicBool::new(false));
        let d = Deadline::none().or_stop(stop.clone());
        assert!(!d.passed() && !d.share(0.5).passed() && d.left().is_none());
        stop.store(true, Ordering::Relaxed);
        assert!(d.passed() && d.stopped() && d.share(0.5).passed());
    }

    #[test]
    fn a_deadline_passes_when_its_time_is_up_and_a_share_before_it() {
        let d = Deadline::after(Duration::from_secs(3600));
        assert!(!d.passed() && !d.stopped());
        assert!(!d.share(0.5).passed() && d.share(0.0).passed());
        assert!(d.left().is_some_and(|t| t > Duration::from_secs(3000)));
        assert!(Deadline::after(Duration::ZERO).passed());
    }
}
