//! Independent jobs (the fits of one run, the poses to denoise) on several threads with the
//! `parallel` feature (rayon), one after the other without it. Each job's result depends on
//! its input alone, so the results are the same, bit for bit, whatever the thread count.

/// Runs `work` on every job, the costliest first (by `cost`), on up to `threads` threads
/// (default: the available cores); the results come back in the jobs' order. The jobs
/// `large` names (those that hold memory in proportion to the samples) run one at a time,
/// beside the others, so that no two of them add up to the peak.
#[cfg(feature = "parallel")]
pub(crate) fn run<J: Sync, T: Send>(
    jobs: &[J],
    threads: Option<usize>,
    cost: impl Fn(&J) -> usize,
    large: impl Fn(&J) -> bool,
    work: impl Fn(&J) -> T + Sync + Send,
) -> Vec<T> {
    use rayon::prelude::*;
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(cost(&jobs[i])));
    let (one_at_a_time, others): (Vec<usize>, Vec<usize>) =
        order.iter().partition(|&&i| large(&jobs[i]));
    let threads = threads_for(threads, jobs.len());
    let compute = || -> Vec<(usize, T)> {
        let (mut a, b) = rayon::join(
            || {
                one_at_a_time
                    .iter()
                    .map(|&i| (i, work(&jobs[i])))
                    .collect::<Vec<_>>()
            },
            || {
                others
                    .par_iter()
                    .with_max_len(1)
                    .map(|&i| (i, work(&jobs[i])))
                    .collect::<Vec<_>>()
            },
        );
        a.extend(b);
        a
    };
    let done = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(compute),
        // No threads to be had: the calling thread does it all.
        Err(_) => order.iter().map(|&i| (i, work(&jobs[i]))).collect(),
    };
    in_order(jobs.len(), done)
}

/// Runs `work` on every item, which it may change, the costliest first (by `cost`), on up
/// to `threads` threads (default: the available cores); the results come back in the
/// items' order.
#[cfg(feature = "parallel")]
pub(crate) fn run_mut<J: Send, T: Send>(
    items: &mut [J],
    threads: Option<usize>,
    cost: impl Fn(&J) -> usize,
    work: impl Fn(&mut J) -> T + Sync + Send,
) -> Vec<T> {
    use rayon::prelude::*;
    let n = items.len();
    let mut order: Vec<(usize, &mut J)> = items.iter_mut().enumerate().collect();
    order.sort_by_key(|(_, j)| std::cmp::Reverse(cost(j)));
    let threads = threads_for(threads, n);
    let done: Vec<(usize, T)> = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(|| {
            order
                .into_par_iter()
                .with_max_len(1)
                .map(|(i, j)| (i, work(j)))
                .collect()
        }),
        // No threads to be had: the calling thread does it all.
        Err(_) => order.into_iter().map(|(i, j)| (i, work(j))).collect(),
    };
    in_order(n, done)
}

/// The threads for `jobs` jobs: those asked for (default: the available cores), at least
/// one, at most one a job.
#[cfg(feature = "parallel")]
fn threads_for(threads: Option<usize>, jobs: usize) -> usize {
    threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, jobs.max(1))
}

/// The results of `n` jobs, each given with its job's index, in the jobs' order.
#[cfg(feature = "parallel")]
fn in_order<T>(n: usize, done: Vec<(usize, T)>) -> Vec<T> {
    let mut slots: Vec<Option<T>> = (0..n).map(|_| None).collect();
    for (i, t) in done {
        slots[i] = Some(t);
    }
    slots.into_iter().flatten().collect()
}

/// Runs `work` on every item in order (built without the `parallel` feature).
#[cfg(not(feature = "parallel"))]
pub(crate) fn run_mut<J: Send, T: Send>(
    items: &mut [J],
    _threads: Option<usize>,
    _cost: impl Fn(&J) -> usize,
    work: impl Fn(&mut J) -> T + Sync + Send,
) -> Vec<T> {
    items.iter_mut().map(work).collect()
}

/// Runs `work` on every job in order (built without the `parallel` feature).
#[cfg(not(feature = "parallel"))]
pub(crate) fn run<J: Sync, T: Send>(
    jobs: &[J],
    _threads: Option<usize>,
    _cost: impl Fn(&J) -> usize,
    _large: impl Fn(&J) -> bool,
    work: impl Fn(&J) -> T + Sync + Send,
) -> Vec<T> {
    jobs.iter().map(work).collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn results_come_back_in_the_jobs_order() {
        let jobs: Vec<u64> = (0..50).collect();
        for threads in [1, 2, 7] {
            let out = super::run(
                &jobs,
                Some(threads),
                |j| (*j % 7) as usize,
                |j| j.is_multiple_of(3),
                |j| j * j,
            );
            assert_eq!(out, jobs.iter().map(|j| j * j).collect::<Vec<_>>());
        }
    }

    #[test]
    fn changed_items_and_results_come_back_in_the_items_order() {
        for threads in [1, 2, 7] {
            let mut items: Vec<u64> = (0..50).collect();
            let out = super::run_mut(
                &mut items,
                Some(threads),
                |j| (*j % 7) as usize,
                |j| {
                    *j *= 3;
                    *j + 1
                },
            );
            assert_eq!(items, (0..50).map(|j| j * 3).collect::<Vec<_>>());
            assert_eq!(out, (0..50).map(|j| j * 3 + 1).collect::<Vec<_>>());
        }
    }

    /// With two threads the two costliest jobs run at the same time: the costliest waits
    /// (up to a minute) for the second to start, which only another thread can do.
    #[cfg(feature = "parallel")]
    #[test]
    fn two_threads_run_two_jobs_at_once() {
        use std::sync::Mutex;
        use std::sync::mpsc::channel;
        use std::time::Duration;
        let (started, wait) = channel::<()>();
        let (started, wait) = (Mutex::new(started), Mutex::new(wait));
        let jobs = [1u64, 5, 2, 9];
        let out = super::run(
            &jobs,
            Some(2),
            |j| *j as usize,
            |_| false,
            |j| match j {
                9 => wait
                    .lock()
                    .unwrap()
                    .recv_timeout(Duration::from_secs(60))
                    .is_ok(),
                5 => started.lock().unwrap().send(()).is_ok(),
                _ => true,
            },
        );
        assert_eq!(
            out,
            [true, true, true, true],
            "the costliest job never saw the second one start"
        );
    }

    /// The large jobs run one at a time, while the others still run beside them: each job
    /// notes how many large ones are running as it starts and ends.
    #[cfg(feature = "parallel")]
    #[test]
    fn large_jobs_never_run_at_the_same_time() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        use std::time::Duration;
        let running_large = AtomicUsize::new(0);
        let (most, beside) = (AtomicUsize::new(0), AtomicUsize::new(0));
        let jobs: Vec<u64> = (0..12).collect();
        let large = |j: &u64| j.is_multiple_of(3);
        let out = super::run(
            &jobs,
            Some(4),
            |j| *j as usize,
            large,
            |j| {
                if large(j) {
                    let now = running_large.fetch_add(1, Ordering::SeqCst) + 1;
                    most.fetch_max(now, Ordering::SeqCst);
                    std::thread::sleep(Duration::from_millis(30));
                    running_large.fetch_sub(1, Ordering::SeqCst);
                } else {
                    std::thread::sleep(Duration::from_millis(5));
                    beside.fetch_max(running_large.load(Ordering::SeqCst), Ordering::SeqCst);
                }
                j * 2
            },
        );
        assert_eq!(out, jobs.iter().map(|j| j * 2).collect::<Vec<_>>());
        assert_eq!(most.load(Ordering::SeqCst), 1, "two large jobs at once");
        assert_eq!(
            beside.load(Ordering::SeqCst),
            1,
            "no job ran beside a large one"
        );
    }

    /// Without the `parallel` feature every job runs on the calling thread, in order.
    #[cfg(not(feature = "parallel"))]
    #[test]
    fn without_threads_jobs_run_in_order_on_the_calling_thread() {
        use std::sync::Mutex;
        let me = std::thread::current().id();
        let seen = Mutex::new(Vec::new());
        let jobs = [3u64, 1, 2];
        super::run(
            &jobs,
            Some(4),
            |j| *j as usize,
            |_| false,
            |j| {
                assert_eq!(std::thread::current().id(), me);
                seen.lock().unwrap().push(*j);
            },
        );
        assert_eq!(*seen.lock().unwrap(), jobs);
    }
}
