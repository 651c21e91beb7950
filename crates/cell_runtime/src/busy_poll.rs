//! An executor that keeps polling for a short window after each wake-up instead of sleeping.
//!
//! On a virtual machine a sleeping thread or vCPU takes tens of microseconds to wake, and one
//! service round trip crosses several threads. Staying awake for a moment after work arrives lets
//! the next request of a burst (an executor calling `/next_object` before every pick) be taken
//! without a wake-up; an idle node still sleeps.

use std::future::Future;
use std::pin::pin;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::task::{Context, Poll, Wake, Waker};
use std::thread::Thread;
use std::time::{Duration, Instant};

struct Unpark {
    thread: Thread,
    woken: AtomicBool,
}

impl Wake for Unpark {
    fn wake(self: Arc<Self>) {
        self.wake_by_ref();
    }
    fn wake_by_ref(self: &Arc<Self>) {
        self.woken.store(true, Ordering::Release);
        self.thread.unpark();
    }
}

/// Runs `work` to completion on this thread. After every wake-up it keeps re-polling for
/// `window()` (asked at each wake-up, so it can be a run-time parameter) before parking;
/// `Duration::ZERO` behaves like a plain `block_on`.
pub fn block_on_busy<F: Future>(work: F, window: impl Fn() -> Duration) -> F::Output {
    let unpark = Arc::new(Unpark {
        thread: std::thread::current(),
        woken: AtomicBool::new(false),
    });
    let waker = Waker::from(unpark.clone());
    let mut context = Context::from_waker(&waker);
    let mut work = pin!(work);
    let mut awake_until = Instant::now();
    loop {
        if let Poll::Ready(output) = work.as_mut().poll(&mut context) {
            return output;
        }
        if unpark.woken.swap(false, Ordering::Acquire) {
            awake_until = Instant::now() + window();
            continue;
        }
        if Instant::now() < awake_until {
            std::thread::yield_now();
            continue;
        }
        std::thread::park();
        unpark.woken.store(false, Ordering::Release);
        awake_until = Instant::now() + window();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finishes_work_woken_from_another_thread_with_and_without_a_window() {
        for window in [Duration::ZERO, Duration::from_millis(1)] {
            let (sender, receiver) = smol::channel::bounded::<u32>(1);
            let sending = std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(5));
                sender.send_blocking(7).unwrap();
            });
            assert_eq!(block_on_busy(receiver.recv(), || window), Ok(7));
            sending.join().unwrap();
        }
    }
}
