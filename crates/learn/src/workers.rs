//! The worker threads of a run: a local rayon pool (the binary keeps the global one at a
//! single thread for candle's small kernels), and the deterministic way every part of the
//! learning layer uses it: a fixed list of jobs, each result returned in job order, so that
//! what a run computes depends on how the work is cut, never on which thread ran a job.

/// The most worker threads a run or an evaluation may ask for.
pub const MAX_THREADS: usize = 1024;

/// The cores this machine offers (1 when the count cannot be read).
pub fn available_cores() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// `threads`, or one per core for 0 (what `--threads` defaults to).
pub fn or_every_core(threads: usize) -> usize {
    if threads == 0 {
        available_cores()
    } else {
        threads
    }
}

/// A pool of `threads` workers, one per core for 0; the error says why it cannot start.
pub fn thread_pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(or_every_core(threads))
        .build()
        .map_err(|e| e.to_string())
}

/// `threads` workers: the calling thread and a pool of the others (none for one thread).
pub struct Workers {
    threads: usize,
    pool: Option<rayon::ThreadPool>,
}

impl std::fmt::Debug for Workers {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workers")
            .field("threads", &self.threads)
            .finish()
    }
}

impl Workers {
    pub fn new(threads: usize) -> Result<Workers, String> {
        let threads = threads.max(1);
        let pool = if threads > 1 {
            Some(thread_pool(threads - 1)?)
        } else {
            None
        };
        Ok(Workers { threads, pool })
    }

    pub fn threads(&self) -> usize {
        self.threads
    }

    /// `f` of every job, at once where there are threads; the results in job order. The
    /// calling thread runs the first job itself rather than sleep while the pool works: a
    /// PPO update hands out 17 batches of jobs, and waking the caller after each took
    /// `train --threads 2 --env-steps 3000000` from 15.1 s to 16.6 s (single runs).
    pub fn map<T: Send, R: Send>(&self, jobs: Vec<T>, f: impl Fn(T) -> R + Sync) -> Vec<R> {
        let Some(pool) = self.pool.as_ref().filter(|_| jobs.len() > 1) else {
            return jobs.into_iter().map(f).collect();
        };
        let mut results: Vec<Option<R>> = jobs.iter().map(|_| None).collect();
        let mut jobs = jobs.into_iter();
        let first = jobs.next();
        let (head, tail) = results.split_at_mut(1);
        let f = &f;
        pool.in_place_scope(|scope| {
            for (job, slot) in jobs.zip(tail) {
                scope.spawn(move |_| *slot = Some(f(job)));
            }
            head[0] = first.map(f);
        });
        results
            .into_iter()
            .map(|r| r.expect("the scope ran every job"))
            .collect()
    }
}

/// `total` items cut into at most `parts` consecutive blocks that differ in size by at
/// most one, the larger first; no block is empty.
pub fn block_sizes(total: usize, parts: usize) -> Vec<usize> {
    let parts = parts.clamp(1, total.max(1));
    let (base, extra) = (total / parts, total % parts);
    (0..parts).map(|i| base + usize::from(i < extra)).collect()
}

/// `items` cut into the consecutive blocks of [`block_sizes`].
pub fn split_blocks<T>(items: &[T], parts: usize) -> Vec<&[T]> {
    let mut rest = items;
    block_sizes(items.len(), parts)
        .into_iter()
        .map(|len| {
            let (block, tail) = rest.split_at(len);
            rest = tail;
            block
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blocks_cover_the_items_evenly() {
        assert_eq!(block_sizes(64, 2), [32, 32]);
        assert_eq!(block_sizes(7, 3), [3, 2, 2]);
        assert_eq!(block_sizes(2, 4), [1, 1], "never an empty block");
        assert_eq!(block_sizes(5, 1), [5]);
        assert_eq!(split_blocks(&[1, 2, 3, 4, 5], 2), [&[1, 2, 3][..], &[4, 5]]);
    }

    #[test]
    fn results_come_back_in_job_order_on_any_pool() {
        for threads in [1, 2, 3] {
            let workers = Workers::new(threads).unwrap();
            let squares = workers.map((0..50u64).collect(), |i| i * i);
            assert_eq!(squares, (0..50u64).map(|i| i * i).collect::<Vec<_>>());
        }
    }
}
