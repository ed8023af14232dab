/// How a kernel may use threads.
///
/// Every parallel routine of spm partitions its work into a fixed order of independent
/// pieces (one writer per output row, reductions in a fixed chunk order), so `Seq` and
/// `Rayon` give bit-identical results at any thread count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Par {
    /// Run on the calling thread.
    Seq,
    /// Run on rayon's current thread pool.
    #[default]
    Rayon,
}
