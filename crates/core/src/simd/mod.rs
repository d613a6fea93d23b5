//! The home of the vector code chosen at run time (decision 0010): CPU detection, the
//! [`avx2_entry`] pattern, the lane types a law is written over once ([`lane`]: `f64` and
//! the AVX2 `F64x4`), and the explicit AVX2 kernels ([`hertz`], `neighbour`). The
//! operations are IEEE's either way, in the same order and without fused multiply-adds, so the
//! scalar and vector paths give the same bits; `tests/vector_paths.rs` grows a colony both
//! ways ([`crate::parallel::Execution::vector`]) and compares every bit.
//!
//! | path | vectorised | how, and why |
//! |---|---|---|
//! | Hertz pair pass (`passes::pairs`) | explicit gathers and transposes ([`hertz`]); the law over [`lane::F64x4`] | the compiler does not vectorise gathers |
//! | neighbour scan (`NeighbourList::build`) | explicit, 4 candidates | a compress of the kept lanes, which the compiler cannot write |
//! | per-cell force pass (`passes::cells`) | compiler, in an AVX2 entry | the surface terms' loops (glass sines, square roots, divisions) are independent per sphere |
//! | friction solve | no | Gauss–Seidel: each update depends on the one before |
//! | overdamped cells' factor, substitutions, band product (`integrator::overdamped::packs`) | compiler, in AVX2 entries | eight cells in lanes, each lane the scalar kernel's terms in its order (each cell's chain of substitutions is serial) |
//! | drift pass | no (baseline SSE2) | a stream through memory: nothing to gain |
//! | geometry disc stamping | compiler, in an AVX2 entry | independent per pixel row |
//! | measurements, growth events | no | not hot |
//!
//! An entry made by [`avx2_entry`] is a function with `#[target_feature(enable = "avx2")]`
//! into which an `#[inline(always)]` body is inlined, so that the body is compiled for AVX2
//! whatever the optimiser decides elsewhere (a closure handed to such an entry is compiled for
//! it only when the optimiser chooses to inline it).

#[cfg(target_arch = "x86_64")]
pub mod hertz;
pub mod lane;
pub(crate) mod neighbour;

/// Whether the CPU has AVX2 (the vector paths are taken where this holds and the run's
/// [`crate::parallel::Execution`] asks for them).
#[inline]
pub fn detected() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Adds to an `impl` block `$on(&self, avx2, args…)`, which runs the method `$body(args…)`
/// compiled for AVX2 when `avx2` (from `Execution::avx2`) is true, and its AVX2 entry `$avx2`. The body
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
        /// The body, compiled for AVX2 when `avx2` (from `Execution::avx2`) is true.
        #[inline]
        fn $on(&self, avx2: bool, $($arg: $ty),*) -> $ret {
            #[cfg(target_arch = "x86_64")]
            {
                if avx2 {
                    // SAFETY: `avx2` comes from `Execution::avx2()`, which detected the feature.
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
