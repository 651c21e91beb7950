//! Calling a service the way the cell's services are meant to be called: they answer from the
//! request alone (idempotent), so a request lost to a server that has not matched yet (just
//! started, or restarted) is simply sent again.

use ros2_client::{Client, Message, Node};
use std::time::{Duration, Instant};

/// Why a call got no answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CallError {
    #[error("no answer within {} s", .0.as_secs_f64())]
    Timeout(Duration),
    #[error("call failed: {0}")]
    Failed(String),
}

/// Waits for `work` at most `timeout`; None when the time ran out.
pub fn within<T>(timeout: Duration, work: impl std::future::Future<Output = T>) -> Option<T> {
    smol::block_on(smol::future::or(async { Some(work.await) }, async {
        smol::Timer::after(timeout).await;
        None
    }))
}

/// Sends `request` (again every `retry_every`) until an answer comes or `timeout` has passed.
/// Blocks the calling thread.
pub fn call_until_answered<Req, Resp>(
    client: &Client<Req, Resp>,
    node: &Node,
    request: &Req,
    timeout: Duration,
    retry_every: Duration,
) -> Result<Resp, CallError>
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
{
    let deadline = Instant::now() + timeout;
    loop {
        let attempt = deadline
            .saturating_duration_since(Instant::now())
            .min(retry_every);
        let answer = within(attempt, async {
            client.wait_for_service(node).await;
            client.async_call_service(request.clone()).await
        });
        match answer {
            Some(Ok(response)) => return Ok(response),
            Some(Err(e)) => return Err(CallError::Failed(format!("{e:?}"))),
            None if Instant::now() >= deadline => return Err(CallError::Timeout(timeout)),
            None => {}
        }
    }
}
