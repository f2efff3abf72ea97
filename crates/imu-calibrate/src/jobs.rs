//! Independent jobs (the fits of one run, the poses to denoise) on several threads with the
//! `parallel` feature (rayon), one after the other without it. Each job's result depends on
//! its input alone, so the results are the same, bit for bit, whatever the thread count.

/// Runs `work` on every job, the costliest first (by `cost`), on up to `threads` threads
/// (default: the available cores); the results come back in the jobs' order.
#[cfg(feature = "parallel")]
pub(crate) fn run<J: Sync, T: Send>(
    jobs: &[J],
    threads: Option<usize>,
    cost: impl Fn(&J) -> usize,
    work: impl Fn(&J) -> T + Sync + Send,
) -> Vec<T> {
    use rayon::prelude::*;
    let mut order: Vec<usize> = (0..jobs.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(cost(&jobs[i])));
    let threads = threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, jobs.len().max(1));
    let compute = || -> Vec<(usize, T)> {
        order
            .par_iter()
            .with_max_len(1)
            .map(|&i| (i, work(&jobs[i])))
            .collect()
    };
    let done = match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(compute),
        // No threads to be had: the calling thread does it all.
        Err(_) => order.iter().map(|&i| (i, work(&jobs[i]))).collect(),
    };
    let mut slots: Vec<Option<T>> = (0..jobs.len()).map(|_| None).collect();
    for (i, t) in done {
        slots[i] = Some(t);
    }
    slots.into_iter().flatten().collect()
}

/// Runs `work` on every job in order (built without the `parallel` feature).
#[cfg(not(feature = "parallel"))]
pub(crate) fn run<J: Sync, T: Send>(
    jobs: &[J],
    _threads: Option<usize>,
    _cost: impl Fn(&J) -> usize,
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
            let out = super::run(&jobs, Some(threads), |j| (*j % 7) as usize, |j| j * j);
            assert_eq!(out, jobs.iter().map(|j| j * j).collect::<Vec<_>>());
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
            |j| {
                assert_eq!(std::thread::current().id(), me);
                seen.lock().unwrap().push(*j);
            },
        );
        assert_eq!(*seen.lock().unwrap(), jobs);
    }
}
