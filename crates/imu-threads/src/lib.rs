//! # imu-threads
//!
//! Independent pieces of work on scoped threads, the results in the pieces' order. Where the
//! system refuses a thread (a limit on processes or threads, or no memory for its stack),
//! its piece is done on the calling thread instead: a constrained machine makes a run slower,
//! never a failure. `std::thread::scope`'s `spawn` panics in that case, and
//! `Builder::spawn_scoped` drops the closure it was given, so each piece waits in a slot of
//! its own that its thread, or else the calling thread, takes it from.
//!
//! Every piece is done exactly once, by its own thread or by the calling thread, so the
//! results do not depend on which threads started. A panic in a piece is resumed on the
//! calling thread once every thread has ended.
//!
//! ```
//! let mut data = vec![1.0_f64; 1000];
//! let sums = imu_threads::map(data.chunks_mut(250).collect(), |chunk| {
//!     chunk.iter_mut().for_each(|v| *v *= 2.0);
//!     chunk.iter().sum::<f64>()
//! });
//! assert_eq!(sums, [500.0; 4]);
//! assert!(data.iter().all(|v| *v == 2.0));
//! ```

use std::sync::{Mutex, PoisonError};
use std::thread::{Builder, ScopedJoinHandle};

/// `work` on every item, the first on the calling thread and each other on a scoped thread
/// of its own (where the system refuses one, on the calling thread); the results in the
/// items' order.
///
/// ```
/// let squares = imu_threads::map(vec![1, 2, 3], |k| k * k);
/// assert_eq!(squares, [1, 4, 9]);
/// assert!(imu_threads::map(Vec::<u8>::new(), |k| k).is_empty());
/// ```
pub fn map<T: Send, R: Send>(mut items: Vec<T>, work: impl Fn(T) -> R + Sync) -> Vec<R> {
    if items.len() <= 1 {
        return items.into_iter().map(work).collect();
    }
    let first = items.remove(0);
    let (r, mut rest) = map_beside(items, &work, || work(first));
    rest.insert(0, r);
    rest
}

/// `work` on every item, each on a scoped thread of its own, while `here` runs on the
/// calling thread; the items whose thread the system refused are then worked on the calling
/// thread. Returns what `here` returned and the items' results in their order.
///
/// ```
/// let mut total = 0;
/// let (here, doubled) = imu_threads::map_beside(vec![1, 2, 3], |k| 2 * k, || {
///     total += 10;
///     "done here"
/// });
/// assert_eq!((here, total), ("done here", 10));
/// assert_eq!(doubled, [2, 4, 6]);
/// ```
pub fn map_beside<T: Send, R: Send, H>(
    items: Vec<T>,
    work: impl Fn(T) -> R + Sync,
    here: impl FnOnce() -> H,
) -> (H, Vec<R>) {
    map_beside_with(Builder::new, items, work, here)
}

/// [`map_beside`] with the threads made by `builder` (the tests give one that the system
/// refuses).
fn map_beside_with<T: Send, R: Send, H>(
    builder: impl Fn() -> Builder,
    items: Vec<T>,
    work: impl Fn(T) -> R + Sync,
    here: impl FnOnce() -> H,
) -> (H, Vec<R>) {
    let slots: Vec<Mutex<Option<T>>> = items.into_iter().map(|t| Mutex::new(Some(t))).collect();
    let take = |slot: &Mutex<Option<T>>| slot.lock().unwrap_or_else(PoisonError::into_inner).take();
    std::thread::scope(|s| {
        let (work, take) = (&work, &take);
        // `None` where the system refused the thread: its item stays in its slot.
        let handles: Vec<Option<ScopedJoinHandle<'_, Option<R>>>> = slots
            .iter()
            .map(|slot| builder().spawn_scoped(s, move || take(slot).map(work)).ok())
            .collect();
        let h = here();
        let results = slots
            .iter()
            .zip(handles)
            .map(|(slot, handle)| {
                let done = match handle {
                    Some(t) => t.join().unwrap_or_else(|p| std::panic::resume_unwind(p)),
                    None => None,
                };
                // A started thread took its item; one that did not start left it here.
                done.or_else(|| take(slot).map(work))
                    .expect("every item is worked once, by its thread or here")
            })
            .collect();
        (h, results)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};

    /// A builder whose threads the system refuses: a stack larger than any address space.
    fn refused() -> Builder {
        Builder::new().stack_size(1 << 46)
    }

    #[test]
    fn the_refused_builder_is_refused() {
        // What the other tests rely on: this builder's thread does not start.
        std::thread::scope(|s| assert!(refused().spawn_scoped(s, || ()).is_err()));
    }

    #[test]
    fn refused_threads_leave_their_work_to_the_calling_thread() {
        let caller = std::thread::current().id();
        let worked = AtomicUsize::new(0);
        let mut data: Vec<u64> = (0..100).collect();
        let (here, sums) = map_beside_with(
            refused,
            data.chunks_mut(10).collect(),
            |c| {
                assert_eq!(std::thread::current().id(), caller);
                worked.fetch_add(1, Ordering::Relaxed);
                c.iter_mut().for_each(|v| *v += 1);
                c.iter().sum::<u64>()
            },
            || 7,
        );
        assert_eq!(here, 7);
        assert_eq!(worked.load(Ordering::Relaxed), 10);
        let want: Vec<u64> = (0..10).map(|k| (10 * k + 1..=10 * k + 10).sum()).collect();
        assert_eq!(sums, want);
        assert_eq!(data, (1..=100).collect::<Vec<u64>>());
    }

    #[test]
    fn started_threads_work_their_items_apart_from_the_caller() {
        let caller = std::thread::current().id();
        let ids = map_beside(vec![(); 3], |()| std::thread::current().id(), || ());
        assert!(ids.1.iter().all(|id| *id != caller));
        // Each item once, in order, the first on the calling thread.
        let r = map((0..17).collect(), |k: usize| {
            (k, std::thread::current().id())
        });
        assert_eq!(
            r.iter().map(|(k, _)| *k).collect::<Vec<_>>(),
            (0..17).collect::<Vec<_>>()
        );
        assert_eq!(r[0].1, caller);
    }

    #[test]
    #[should_panic(expected = "piece 2")]
    fn a_panic_in_a_piece_reaches_the_caller() {
        map(vec![0, 1, 2, 3], |k| {
            if k == 2 {
                panic!("piece {k}");
            }
            k
        });
    }
}
