//! Work split into chunks of a fixed length, run on the simulation's thread
//! pool or inline. Chunk boundaries never depend on the thread count, so
//! per-chunk partial sums, reduced in chunk order, are bit-identical for any
//! number of threads.

use rayon::prelude::*;

/// Particles per chunk.
pub(crate) const PARTICLE_CHUNK: usize = 256;
/// Pairs per chunk.
pub(crate) const PAIR_CHUNK: usize = 1024;

/// Applies `f` to every item, in parallel if a pool is given; results keep the items' order.
pub(crate) fn map_chunks<T: Send, R: Send>(
    pool: Option<&rayon::ThreadPool>,
    items: Vec<T>,
    f: impl Fn(T) -> R + Sync + Send,
) -> Vec<R> {
    match pool {
        Some(pool) if items.len() > 1 => pool.install(|| items.into_par_iter().map(f).collect()),
        _ => items.into_iter().map(f).collect(),
    }
}
