//! The lane types a law is written over once: `f64` (one value, the scalar paths) and, on
//! x86-64, [`F64x4`] (four values in an AVX2 register). Each operation is the same IEEE
//! operation in both (no fused multiply-adds), so a law evaluated over either gives the same
//! bits lane by lane.

use std::ops::{Add, Div, Mul, Sub};

/// A value, or a group of values evaluated at once, that a law can be written over.
pub trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// A per-lane condition.
    type Mask: Copy;
    /// `x` in every lane, of the type of `self` (a value of it witnesses that the CPU has
    /// what the type needs).
    fn with(self, x: f64) -> Self;
    /// Correctly rounded square root.
    fn sqrt(self) -> Self;
    /// The larger of the two; `o` where `self` is NaN (`o` must not be NaN).
    fn max(self, o: Self) -> Self;
    /// self > o (false where either is NaN).
    fn gt(self, o: Self) -> Self::Mask;
    /// self where `m` holds, +0 elsewhere.
    fn or_zero(self, m: Self::Mask) -> Self;
}

impl Lane for f64 {
    type Mask = bool;
    #[inline(always)]
    fn with(self, x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn or_zero(self, m: bool) -> Self {
        if m {
            self
        } else {
            0.0
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx2::F64x4;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::Lane;
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Sub};

    /// Four f64 lanes in an AVX2 register. A value exists only where the CPU has AVX2 (its
    /// constructors are `unsafe`), which makes its safe operations sound; they are meant to be
    /// inlined into functions compiled for AVX2 (`#[target_feature(enable = "avx2")]`).
    #[derive(Clone, Copy)]
    pub struct F64x4(__m256d);

    impl F64x4 {
        /// # Safety
        /// The CPU must have AVX2.
        #[inline(always)]
        pub unsafe fn new(v: __m256d) -> Self {
            Self(v)
        }

        #[inline(always)]
        pub fn get(self) -> __m256d {
            self.0
        }
    }

    macro_rules! op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for F64x4 {
                type Output = Self;
                #[inline(always)]
                fn $f(self, o: Self) -> Self {
                    // SAFETY: a value of F64x4 exists only where the CPU has AVX2.
                    Self(unsafe { $intr(self.0, o.0) })
                }
            }
        };
    }
    op!(Add, add, _mm256_add_pd);
    op!(Sub, sub, _mm256_sub_pd);
    op!(Mul, mul, _mm256_mul_pd);
    op!(Div, div, _mm256_div_pd);

    // SAFETY (every `unsafe` block below): a value of F64x4 exists only where the CPU has AVX2.
    impl Lane for F64x4 {
        type Mask = __m256d;
        #[inline(always)]
        fn with(self, x: f64) -> Self {
            Self(unsafe { _mm256_set1_pd(x) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            Self(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            // maxpd returns its second operand where either is NaN, as f64::max does for a NaN
            // self and an `o` that is not NaN.
            Self(unsafe { _mm256_max_pd(self.0, o.0) })
        }
        #[inline(always)]
        fn gt(self, o: Self) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn or_zero(self, m: __m256d) -> Self {
            Self(unsafe { _mm256_and_pd(m, self.0) })
        }
    }
}
