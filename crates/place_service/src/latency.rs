//! How long the placer took to answer: kept per answer, said once when the node stops.

use std::time::Duration;

/// Every answer's time from request to answer, and how many said `DEADLINE`.
#[derive(Debug, Default, Clone)]
pub struct Latencies {
    took: Vec<Duration>,
    deadline: usize,
}

impl Latencies {
    pub fn record(&mut self, took: Duration, deadline_passed: bool) {
        self.took.push(took);
        self.deadline += deadline_passed as usize;
    }

    /// The share `q` (0..=1) of answers took at most this long (nearest rank).
    pub fn quantile(&self, q: f64) -> Duration {
        let mut sorted = self.took.clone();
        sorted.sort();
        match sorted.len() {
            0 => Duration::ZERO,
            n => sorted[((n as f64 * q).ceil() as usize).clamp(1, n) - 1],
        }
    }

    /// One line: `answered N requests: p50 … ms, p99 … ms, max … ms; over 1 s: K; DEADLINE: D`.
    pub fn summary(&self) -> String {
        let ms = |d: Duration| d.as_secs_f64() * 1e3;
        let over = self
            .took
            .iter()
            .filter(|t| **t > Duration::from_secs(1))
            .count();
        format!(
            "answered {} requests: p50 {:.0} ms, p99 {:.0} ms, max {:.0} ms; over 1 s: {over}; DEADLINE: {}",
            self.took.len(),
            ms(self.quantile(0.5)),
            ms(self.quantile(0.99)),
            ms(self.quantile(1.0)),
            self.deadline
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_summary_gives_nearest_rank_quantiles_and_counts_the_slow_and_the_late() {
        let mut l = Latencies::default();
        assert!(l.summary().starts_with("answered 0 requests: p50 0 ms"));
        for ms in 1..=100 {
            l.record(Duration::from_millis(ms * 20), ms == 100);
        }
        assert_eq!(l.quantile(0.5), Duration::from_millis(1000));
        assert_eq!(l.quantile(0.99), Duration::from_millis(1980));
        assert_eq!(
            l.summary(),
            "answered 100 requests: p50 1000 ms, p99 1980 ms, max 2000 ms; over 1 s: 50; DEADLINE: 1"
        );
    }
}
