//! How many cores a one-off job (a reproduction, a study's training, a replayed study job)
//! may use for its independent simulations: the two targets side by side when at least two
//! cores are free to this process (its CPU affinity counts, so `taskset -c 0` means one).

/// `--threads`: 1 (one after the other) or 2 (A and B side by side).
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct ThreadsArgs {
    /// Threads for the independent simulations: 2 runs targets A and B side by side, 1 one
    /// after the other (the same results either way); default 2 when this process has two
    /// or more cores
    #[arg(long, value_parser = clap::value_parser!(u8).range(1..=2))]
    threads: Option<u8>,
}

impl ThreadsArgs {
    /// The threads to use.
    pub fn threads(&self) -> usize {
        self.threads.map_or_else(default_threads, usize::from)
    }
}

/// 2 when this process may run on two or more cores, else 1.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get().min(2))
}
