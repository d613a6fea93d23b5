//! Vector code chosen at run time (decision 0010). Where the CPU has AVX2, the hot loops run
//! in functions compiled for it: the explicit kernels (`hertz::pairs`, the surface terms,
//! `friction::contacts::pairs`, `friction::surface::drift_block`) and the per-cell,
//! per-run and per-row kernels of the force pass, the drift, the neighbour scan and the
//! geometry's disc stamping (each a struct whose body is `#[inline(always)]` into an entry
//! with `#[target_feature]`, made by [`avx2_entry`], so that it is compiled for AVX2 whatever
//! the optimiser decides elsewhere). The operations are IEEE's either way, in the same order
//! and without fused multiply-adds, so the results are the same bits; `tests/vector_paths.rs`
//! grows a colony both ways and compares every bit.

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

/// Adds to an `impl` block `$on(&self, avx2, args…)`, which runs the method `$body(args…)`
/// compiled for AVX2 when `avx2` (from [`avx2`]) is true, and its AVX2 entry `$avx2`. The body
/// must be `#[inline(always)]`: inlined into the entry, which has the feature, it is compiled
/// for AVX2 whatever the optimiser decides (a closure handed to such an entry was compiled for
/// it only when the optimiser chose to inline it: decision 0010). With `flag`, the body takes
/// the choice as its first argument too (`true` in the entry).
macro_rules! avx2_entry {
    ($on:ident, $avx2:ident, $body:ident($($arg:ident: $ty:ty),*) -> $ret:ty) => {
        $crate::simd::avx2_entry!(@make $on, $avx2, $body, [], [], ($($arg: $ty),*) -> $ret);
    };
    (flag $on:ident, $avx2:ident, $body:ident($($arg:ident: $ty:ty),*) -> $ret:ty) => {
        $crate::simd::avx2_entry!(@make $on, $avx2, $body, [true,], [false,], ($($arg: $ty),*) -> $ret);
    };
    (@make $on:ident, $avx2:ident, $body:ident, [$($on_flag:tt)*], [$($off_flag:tt)*],
        ($($arg:ident: $ty:ty),*) -> $ret:ty) => {
        /// The body, compiled for AVX2 when `avx2` (from `simd::avx2`) is true.
        #[inline]
        fn $on(&self, avx2: bool, $($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            {
                if avx2 {
                    // SAFETY: `avx2` comes from `simd::avx2()`, which detected the feature.
                    return unsafe { self.$avx2($($arg),*) };
                }
            }
            let _ = avx2;
            self.$body($($off_flag)* $($arg),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2")]
        fn $avx2(&self, $($arg: $ty),*) -> $ret {
            self.$body($($on_flag)* $($arg),*)
        }
    };
}
pub(crate) use avx2_entry;
