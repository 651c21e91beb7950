//! A pool of placer workers: many callers at once, each answered by its deadline.
//!
//! - Full requests go to `workers` threads, quick ones to a lane of their own, so a quick answer
//!   never waits behind a full search.
//! - A request's deadline counts from when it is taken ([`Workers::take`]), waiting in the queue
//!   included: by then it is answered, with the best place tested or with `DEADLINE`.
//! - The same request again while it is computed (a caller sending it again) joins it: the
//!   placer is stateless, so an answer depends on its request alone. Nothing is kept once
//!   answered: a request asked again is computed again.
//! - [`Workers::stop`] ends every search at its next check, so the node stops at once.
//!
//! Each worker has a placer of its own (their caches are not shared between threads).

use crate::wire;
use futures::channel::mpsc::{unbounded, UnboundedReceiver, UnboundedSender};
use packing_msgs::srv::{PlaceObjectRequest, PlaceObjectResponse};
use placement::service::Placer;
use placement::Deadline;
use std::collections::HashMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Receiver, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What the pool needs to know.
#[derive(Debug, Clone)]
pub struct PoolConfig {
    /// Threads for full requests (at least 1); quick requests have one more of their own.
    pub workers: usize,
    /// Time a request has when it says none.
    pub deadline: Duration,
}

/// A request waiting for a worker.
struct Task {
    key: String,
    request: PlaceObjectRequest,
    deadline: Deadline,
    taken: Instant,
}

/// An answer for one caller.
#[derive(Debug)]
pub struct Answer<T> {
    pub caller: T,
    pub response: PlaceObjectResponse,
    /// From when the request was taken to its answer, and the part of it computing.
    pub took: Duration,
    pub computing: Duration,
}

/// Requests queued or being computed, each with the callers waiting for it.
struct Book<T> {
    waiting: HashMap<String, Vec<T>>,
}

/// The pool. `T` is what a caller's answer goes back with (the DDS request id).
pub struct Workers<T> {
    config: PoolConfig,
    book: Arc<Mutex<Book<T>>>,
    full: Sender<Task>,
    quick: Sender<Task>,
    stop: Arc<AtomicBool>,
}

impl<T: Send + 'static> Workers<T> {
    /// Starts the threads, each with the placer `make` builds (a worker whose placer cannot be
    /// built refuses each request with why); answers come out of the receiver, each with its
    /// caller's `T`.
    pub fn start(
        config: PoolConfig,
        make: impl Fn() -> Result<Placer, String> + Send + Sync + 'static,
    ) -> (Workers<T>, UnboundedReceiver<Answer<T>>) {
        let (answers, out) = unbounded();
        let book = Arc::new(Mutex::new(Book {
            waiting: HashMap::new(),
        }));
        let make = Arc::new(make);
        let spawn = |tasks: Receiver<Task>, n: usize| {
            let tasks = Arc::new(Mutex::new(tasks));
            for _ in 0..n {
                let (tasks, book, answers, make) =
                    (tasks.clone(), book.clone(), answers.clone(), make.clone());
                std::thread::spawn(move || match make() {
                    Ok(placer) => serve(&tasks, &book, &answers, |task| {
                        wire::respond_by(&placer, &task.request, task.deadline.clone())
                    }),
                    Err(e) => serve(&tasks, &book, &answers, |_| PlaceObjectResponse {
                        ok: false,
                        error: format!("this placer's worker could not start: {e}"),
                        ..Default::default()
                    }),
                });
            }
        };
        let (full, full_tasks) = channel();
        let (quick, quick_tasks) = channel();
        spawn(full_tasks, config.workers.max(1));
        spawn(quick_tasks, 1);
        let workers = Workers {
            config,
            book,
            full,
            quick,
            stop: Arc::new(AtomicBool::new(false)),
        };
        (workers, out)
    }

    /// Takes a caller's request: joined to the same request queued or being computed, else
    /// queued with its deadline starting now.
    pub fn take(&self, caller: T, request: PlaceObjectRequest) {
        let key = format!("{request:?}");
        let mut book = lock(&self.book);
        if let Some(callers) = book.waiting.get_mut(&key) {
            callers.push(caller);
            return;
        }
        book.waiting.insert(key.clone(), vec![caller]);
        drop(book);
        let lane = if request.quick {
            &self.quick
        } else {
            &self.full
        };
        let task = Task {
            deadline: Deadline::after(self.deadline_of(&request)).or_stop(self.stop.clone()),
            key,
            request,
            taken: Instant::now(),
        };
        let _ = lane.send(task);
    }

    /// The request's own deadline, else the pool's (a bad one is refused by the placer).
    fn deadline_of(&self, request: &PlaceObjectRequest) -> Duration {
        match request.deadline {
            s if s > 0.0 && s <= 3600.0 => Duration::from_secs_f64(s),
            _ => self.config.deadline,
        }
    }

    /// Ends every search at its next check; their answers are no longer sent.
    pub fn stop(&self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

impl<T> Drop for Workers<T> {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

fn lock<U>(m: &Mutex<U>) -> std::sync::MutexGuard<'_, U> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// A worker: takes tasks until the pool is gone, answering every caller waiting for each.
fn serve<T>(
    tasks: &Mutex<Receiver<Task>>,
    book: &Mutex<Book<T>>,
    answers: &UnboundedSender<Answer<T>>,
    answer_of: impl Fn(&Task) -> PlaceObjectResponse,
) {
    loop {
        let Ok(task) = lock(tasks).recv() else {
            return;
        };
        let started = Instant::now();
        let response = answer_of(&task);
        if task.deadline.stopped() {
            return;
        }
        let callers = lock(book).waiting.remove(&task.key).unwrap_or_default();
        for caller in callers {
            let _ = answers.unbounded_send(Answer {
                caller,
                response: response.clone(),
                took: task.taken.elapsed(),
                computing: started.elapsed(),
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use futures::StreamExt;
    use placement::service::{Frame, Item, PlaceRequest};

    fn pool(workers: usize) -> (Workers<u32>, UnboundedReceiver<Answer<u32>>) {
        let config = PoolConfig {
            workers,
            deadline: Duration::from_secs(600),
        };
        Workers::start(config, || {
            Placer::new(
                catalog::Catalog::builtin(),
                Default::default(),
                Default::default(),
            )
            .map_err(|e| e.to_string())
        })
    }

    /// A pudding box for a box with a can in it, the apple still to come.
    fn request(quick: bool) -> PlaceObjectRequest {
        let at = |x: f64, z: f64| cell_world::convert::FramePose {
            position: [x, 0.0, z],
            orientation: [0.0, 0.0, 0.0, 1.0],
        };
        let item = |name: &str, x: f64, z: f64| Item {
            name: name.into(),
            pose: at(x, z),
        };
        wire::message_of(&PlaceRequest {
            object: item("008 pudding box", 0.0, -0.45),
            frame: Frame::Box,
            contents: vec![item("007 tuna fish can", 0.1, 0.0165)],
            to_come: vec![item("013 apple", 0.2, -0.45)],
            avoid: Vec::new(),
            max_above_rim: None,
            drop_tests: None,
            quick,
            shapes: None,
            deadline: None,
        })
    }

    #[test]
    fn every_caller_of_the_same_request_gets_its_answer_and_a_quick_one_its_own() {
        let (workers, mut answers) = pool(1);
        for caller in 0..3 {
            workers.take(caller, request(false));
        }
        workers.take(9, request(true));
        let got: Vec<Answer<u32>> = smol::block_on(answers.by_ref().take(4).collect());
        let mut callers: Vec<u32> = got.iter().map(|a| a.caller).collect();
        callers.sort();
        assert_eq!(callers, [0, 1, 2, 9]);
        let full: Vec<&PlaceObjectResponse> = got
            .iter()
            .filter(|a| a.caller < 9)
            .map(|a| &a.response)
            .collect();
        assert!(full
            .iter()
            .all(|a| a.ok && a.result == PlaceObjectResponse::PLACED));
        assert!(full.windows(2).all(|w| w[0] == w[1]));
        // Asked again: computed again, the same.
        workers.take(4, request(false));
        let again = smol::block_on(answers.next()).expect("an answer");
        assert_eq!((again.caller, &again.response), (4, full[0]));
    }

    #[test]
    fn a_request_past_its_deadline_is_answered_deadline() {
        let (workers, mut answers) = pool(1);
        let mut late = request(false);
        late.deadline = 1e-9;
        workers.take(1, late.clone());
        let answer = smol::block_on(answers.next()).expect("an answer").response;
        assert!(answer.ok, "{answer:?}");
        assert_eq!(answer.result, PlaceObjectResponse::DEADLINE, "{answer:?}");
    }
}
