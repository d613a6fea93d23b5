//! Vector code chosen at run time (decision 0010). Where the CPU has AVX2, the hot loops run
//! in functions compiled for it: the explicit kernels (`hertz::pairs`, the surface terms,
//! `friction::contacts::pairs`, `friction::surface::drift_block`) and the per-cell,
//! per-run and per-row kernels of the force pass, the drift and the neighbour scan (each a
//! struct whose body is `#[inline(always)]` into an entry with `#[target_feature]`, so that
//! it is compiled for AVX2 whatever the optimiser decides elsewhere). The operations are IEEE's either way, in
//! the same order and without fused multiply-adds, so the results are the same bits;
//! `tests/vector_paths.rs` grows a colony both ways and compares every bit.

use std::sync::atomic::{AtomicBool, Ordering};

static SCALAR_ONLY: AtomicBool = AtomicBool::new(false);

/// Whether the vector paths are taken: the CPU has AVX2 and [`set_scalar_only`] is off.
#[inline]
pub fn avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        !SCALAR_ONLY.load(Ordering::Relaxed) && std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Forces the scalar paths (tests compare them with the vector ones; results never depend
/// on it).
pub fn set_scalar_only(on: bool) {
    SCALAR_ONLY.store(on, Ordering::Relaxed);
}
