//! Taking samples from a subscription with a bound on the wait.

use ros2_client::Subscription;
use std::time::{Duration, Instant};

/// Takes samples until `wanted` says yes (returns that sample) or `timeout` passes (None).
pub fn receive_until<T: serde::de::DeserializeOwned + 'static>(
    subscription: &Subscription<T>,
    timeout: Duration,
    mut wanted: impl FnMut(&T) -> bool,
) -> Option<T> {
    let deadline = Instant::now() + timeout;
    smol::block_on(async {
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return None;
            }
            let next = smol::future::or(async { Some(subscription.async_take().await) }, async {
                smol::Timer::after(left).await;
                None
            })
            .await;
            match next {
                Some(Ok((sample, _))) if wanted(&sample) => return Some(sample),
                Some(_) => {}
                None => return None,
            }
        }
    })
}
