//! A fixed number of worker threads taking tasks from a shared queue; the calling thread gets
//! each result as it comes, in completion order.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

/// Runs `work` on every task with `jobs` threads (at least one, at most one per task) and
/// calls `done(index, result)` on the calling thread as each finishes. When `done` breaks, no
/// task is started any more; those under way still finish and are reported.
pub fn run<T: Sync, R: Send>(
    tasks: &[T],
    jobs: usize,
    work: impl Fn(&T) -> R + Sync,
    mut done: impl FnMut(usize, R) -> ControlFlow<()>,
) {
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let (tx, rx) = mpsc::channel::<(usize, R)>();
    std::thread::scope(|scope| {
        for _ in 0..jobs.clamp(1, tasks.len().max(1)) {
            let tx = tx.clone();
            let (next, stop, work) = (&next, &stop, &work);
            scope.spawn(move || {
                while !stop.load(Ordering::Relaxed) {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(task) = tasks.get(i) else { break };
                    if tx.send((i, work(task))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        for (i, result) in rx {
            if done(i, result).is_break() {
                stop.store(true, Ordering::Relaxed);
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_task_runs_once_whatever_the_number_of_jobs() {
        let tasks: Vec<u64> = (0..50).collect();
        for jobs in [1, 3, 200] {
            let mut seen = vec![0; tasks.len()];
            run(
                &tasks,
                jobs,
                |t| t * 2,
                |i, r| {
                    assert_eq!(r, tasks[i] * 2);
                    seen[i] += 1;
                    ControlFlow::Continue(())
                },
            );
            assert!(seen.iter().all(|&n| n == 1), "jobs {jobs}: {seen:?}");
        }
        run(&[] as &[u64], 4, |t| *t, |_, _| ControlFlow::Continue(()));
    }

    #[test]
    fn breaking_starts_no_more_tasks() {
        use std::time::{Duration, Instant};
        let tasks: Vec<u32> = (0..100).collect();
        let mut reported = 0;
        // Task 0 is done at once; the others wait until its report has broken the queue, so
        // that how soon the calling thread gets to that report (late on a loaded machine)
        // cannot let the workers run on through the queue meanwhile.
        let broke = AtomicBool::new(false);
        run(
            &tasks,
            2,
            |t| {
                if *t > 0 {
                    let start = Instant::now();
                    while !broke.load(Ordering::SeqCst) {
                        assert!(start.elapsed() < Duration::from_secs(60), "no report");
                        std::thread::sleep(Duration::from_millis(1));
                    }
                    std::thread::sleep(Duration::from_millis(30));
                }
                *t
            },
            |_, _| {
                reported += 1;
                broke.store(true, Ordering::SeqCst);
                ControlFlow::Break(())
            },
        );
        // The first report stops the queue: the tasks under way then (one per worker) are still
        // reported, the other 90-odd never start.
        assert!(reported < 10, "{reported}");
    }
}
