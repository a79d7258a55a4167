//! Fixed-order parallel reductions: sums over fixed chunks, then the chunk sums
//! in order, so results do not depend on the thread count or on scheduling.

use rayon::prelude::*;

const CHUNK: usize = 4096;

/// Sum of f(i) for i in 0..n, bit-for-bit repeatable.
pub fn fixed_order_sum<F: Fn(usize) -> f64 + Sync>(n: usize, f: F) -> f64 {
    let chunks: Vec<f64> = (0..n.div_ceil(CHUNK)).into_par_iter().map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum::<f64>()).collect();
    chunks.iter().sum()
}

/// Largest f(i) (max is exact and order-free).
pub fn max_of<F: Fn(usize) -> f64 + Sync>(n: usize, f: F) -> f64 {
    (0..n).into_par_iter().with_min_len(CHUNK).map(&f).reduce(|| 0.0, f64::max)
}

/// The smallest index i with pred(i), if any.
pub fn first_index<F: Fn(usize) -> bool + Sync>(n: usize, pred: F) -> Option<usize> {
    (0..n).into_par_iter().with_min_len(CHUNK).position_first(&pred)
}
