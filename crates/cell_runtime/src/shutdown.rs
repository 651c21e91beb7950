//! Clean shutdown on SIGINT / SIGTERM, as a future a node's main loop can race against.

use signal_hook::consts::{SIGINT, SIGTERM};
use std::future::Future;

/// Resolves when the process gets SIGINT or SIGTERM. Call once, early in `main`.
pub fn shutdown_signal() -> anyhow::Result<impl Future<Output = ()>> {
    let (sender, receiver) = smol::channel::bounded::<()>(1);
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM])?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if signals.forever().next().is_some() {
                let _ = sender.try_send(());
            }
        })?;
    Ok(async move {
        let _ = receiver.recv().await;
    })
}

/// A flag that turns true on SIGINT or SIGTERM, for work that runs synchronously (an episode)
/// and must notice the signal between steps. Call once, early in `main`.
pub fn shutdown_flag() -> anyhow::Result<std::sync::Arc<std::sync::atomic::AtomicBool>> {
    let flag = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for signal in [SIGINT, SIGTERM] {
        signal_hook::flag::register(signal, flag.clone())?;
    }
    Ok(flag)
}

/// Runs `work` until it ends or a shutdown signal arrives.
pub fn run_until_shutdown<F: Future>(work: F) -> anyhow::Result<Option<F::Output>> {
    run_until_shutdown_polling(work, || std::time::Duration::ZERO)
}

/// As `run_until_shutdown`, staying awake for `window()` after each wake-up (see `busy_poll`).
pub fn run_until_shutdown_polling<F: Future>(
    work: F,
    window: impl Fn() -> std::time::Duration,
) -> anyhow::Result<Option<F::Output>> {
    let shutdown = shutdown_signal()?;
    Ok(crate::busy_poll::block_on_busy(
        async {
            futures::pin_mut!(work);
            futures::pin_mut!(shutdown);
            match futures::future::select(work, shutdown).await {
                futures::future::Either::Left((output, _)) => Some(output),
                futures::future::Either::Right(_) => None,
            }
        },
        window,
    ))
}
