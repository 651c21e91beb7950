//! Waiting until DDS discovery has matched our endpoint with a peer's. ros2-client's own waits
//! hear of a match through an 8-deep event queue that drops events when it is full (many nodes
//! starting at once fill it), and then wait for ever; these look at the matched state again
//! and again instead.

use ros2_client::{Client, Message, Node, Publisher};
use std::time::{Duration, Instant};

/// How often the matched state is looked at again.
const RECHECK: Duration = Duration::from_millis(20);

/// How long one of ros2-client's service waits may run before it is started anew (each start
/// looks at the matched state first).
const SERVICE_RECHECK: Duration = Duration::from_millis(500);

/// True once `publisher` has matched a subscriber; false when `timeout` passed first.
pub async fn subscriber<T: serde::Serialize>(
    node: &Node,
    publisher: &Publisher<T>,
    timeout: Duration,
) -> bool {
    let deadline = Instant::now() + timeout;
    loop {
        if publisher.get_subscription_count(node) > 0 {
            return true;
        }
        if Instant::now() >= deadline {
            return false;
        }
        smol::Timer::after(RECHECK).await;
    }
}

/// True once `client` has matched a server (both its request and its response topic); false
/// when `timeout` passed first.
pub async fn server<Req, Resp>(node: &Node, client: &Client<Req, Resp>, timeout: Duration) -> bool
where
    Req: Message + 'static,
    Resp: Message + 'static,
{
    // The client's endpoints are private to ros2-client, so its own wait is started anew.
    let deadline = Instant::now() + timeout;
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return false;
        }
        let waited = smol::future::or(
            async {
                client.wait_for_service(node).await;
                true
            },
            async {
                smol::Timer::after(left.min(SERVICE_RECHECK)).await;
                false
            },
        )
        .await;
        if waited {
            return true;
        }
    }
}
