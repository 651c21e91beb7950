//! Calling a service the way the cell's services are meant to be called: they answer from the
//! request alone (idempotent), so a request lost to a server that has not matched yet (just
//! started, or restarted) is simply sent again.

use ros2_client::{Client, Message, Node, RmwRequestId};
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

/// Sends `request` and waits for its answer until `timeout` has passed; sends it again after
/// `retry_every`, then after twice as long each time (up to 8 `retry_every`), in case the first
/// was lost to a server that had not matched yet. An answer to any of the sends is taken: a
/// server slower than `retry_every` is still heard (a call abandoned at each retry never was, and
/// each retry queued one more computation behind the rest). Blocks the calling thread.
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
    let mut sent: Vec<RmwRequestId> = Vec::new();
    let mut wait = retry_every;
    loop {
        let attempt = deadline.saturating_duration_since(Instant::now()).min(wait);
        let answer = within(attempt, async {
            client.wait_for_service(node).await;
            let id = client
                .async_send_request(request.clone())
                .await
                .map_err(|e| CallError::Failed(format!("{e:?}")))?;
            sent.push(id);
            answer_to(client, &sent).await
        });
        match answer {
            Some(result) => return result,
            None if Instant::now() >= deadline => return Err(CallError::Timeout(timeout)),
            None => wait = (wait * 2).min(retry_every * 8),
        }
    }
}

/// The first answer to any of the requests `sent`.
async fn answer_to<Req, Resp>(
    client: &Client<Req, Resp>,
    sent: &[RmwRequestId],
) -> Result<Resp, CallError>
where
    Req: Message + 'static,
    Resp: Message + 'static,
{
    loop {
        match client.receive_response() {
            Ok(Some((id, response))) if sent.contains(&id) => return Ok(response),
            Ok(Some(_)) => {}
            Ok(None) => {
                smol::Timer::after(Duration::from_millis(1)).await;
            }
            Err(e) => return Err(CallError::Failed(format!("{e:?}"))),
        }
    }
}
