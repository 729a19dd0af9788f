//! Eight f32 lanes, two ways: [`Portable`] (plain arrays, element-wise loops, any CPU) and, on
//! x86-64, [`Avx2`] (one 256-bit register, AVX2 intrinsics). The CPU kernels are written once,
//! generic over [`Lanes`], and compiled for each; the AVX2 one runs only where the CPU has it.
//!
//! Masks are lanes too: all bits set (true) or all clear (false), combined with `and`.
//! Everything is `#[inline(always)]` and free of closures, so that the AVX2 intrinsics inline
//! into the kernel compiled for AVX2 (a closure would not inherit its target features).

// lane loops index several arrays with one lane number, on purpose
#![allow(clippy::needless_range_loop)]

use std::ops::{Add, Div, Mul, Neg, Sub};

pub const LANES: usize = 8;

/// Eight floats in memory, 32-byte aligned (multipliers, rest lengths).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct F8(pub [f32; LANES]);

impl F8 {
    pub const ZERO: F8 = F8([0.0; LANES]);
}

/// A particle as the kernels read it: position and inverse mass, or velocity and 0 (16 bytes).
pub type P4 = [f32; 4];

pub trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f32, Output = Self>
    + Mul<f32, Output = Self>
{
    fn splat(a: f32) -> Self;
    fn load(f: &F8) -> Self;
    fn store(self, f: &mut F8);
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    fn min(self, o: Self) -> Self;
    fn max(self, o: Self) -> Self;
    /// Mask of `self > a`.
    fn gt(self, a: f32) -> Self;
    /// Mask of `self >= a`.
    fn ge(self, a: f32) -> Self;
    /// `self` where `mask`, else 0 (also the logical and of two masks).
    fn and(self, mask: Self) -> Self;
    /// `t` where `mask`, else `f`.
    fn select(mask: Self, t: Self, f: Self) -> Self;
    /// +1 or -1 with the sign bit of each lane (so ±0 keep their sign).
    fn sign_one(self) -> Self;
    /// Components of particles `idx[l]` of `p`: x, y, z, w (one value per lane each).
    ///
    /// # Safety
    /// Every `idx[l]` is below `p.len()` (not checked: the kernels check their index sets once).
    unsafe fn gather(p: &[P4], idx: &[u32; LANES]) -> [Self; 4];
    /// Adds lane `l` of `d` to particle `idx[l]` of `acc`, lane after lane (a particle in
    /// several lanes gets every one).
    ///
    /// # Safety
    /// Every `idx[l]` is below `acc.len()`.
    unsafe fn scatter_add(acc: &mut [P4], idx: &[u32; LANES], d: [Self; 3]);
    /// The eight particles of `p` (exactly eight) as four components.
    fn load4(p: &[P4]) -> [Self; 4];
    /// Writes four components into the eight particles of `p` (exactly eight).
    fn store4(p: &mut [P4], d: [Self; 4]);
    /// Rounds to the nearest integer (ties to even).
    fn round(self) -> Self;
    /// `2^self` for integral lanes in [-126, 127].
    fn pow2i(self) -> Self;

    /// e^x to about one ulp (Cephes' expf: 2^k times a degree-6 polynomial); arguments are
    /// clamped to [-87, 88], where f32 neither underflows nor overflows.
    #[inline(always)]
    fn exp(self) -> Self {
        let x = self.max(Self::splat(-87.0)).min(Self::splat(88.0));
        let k = (x * std::f32::consts::LOG2_E).round();
        let r = x - k * 0.693_359_4 - k * -2.121_944_4e-4;
        let mut p = Self::splat(1.987_569_1e-4);
        for c in [
            1.398_199_9e-3,
            8.333_452e-3,
            4.166_579_6e-2,
            0.166_666_65,
            0.5,
        ] {
            p = p * r + c;
        }
        (p * r * r + r + 1.0) * k.pow2i()
    }

    /// `1 / self` where `mask`, else 0 (no division by zero in masked-off lanes).
    #[inline(always)]
    fn recip_where(self, mask: Self) -> Self {
        (Self::splat(1.0) / Self::select(mask, self, Self::splat(1.0))).and(mask)
    }
    /// arccos to float precision without libm (Abramowitz and Stegun 4.4.46, |error| <= 2e-8
    /// rad, as [`crate::vec::acos`]).
    #[inline(always)]
    fn acos(self) -> Self {
        let x = self.max(Self::splat(-1.0)).min(Self::splat(1.0));
        let a = x.abs();
        let mut p = Self::splat(-0.001_262_491);
        for c in [
            0.006_670_09,
            -0.017_088_1,
            0.030_891_88,
            -0.050_174_3,
            0.088_978_99,
            -0.214_598_8,
            std::f32::consts::FRAC_PI_2,
        ] {
            p = p * a + c;
        }
        let r = (Self::splat(1.0) - a).sqrt() * p;
        Self::select(x.ge(0.0), r, Self::splat(std::f32::consts::PI) - r)
    }
}

/// Three coordinates of eight points.
#[derive(Clone, Copy)]
pub struct V8<L>(pub [L; 3]);

impl<L: Lanes> V8<L> {
    #[inline(always)]
    pub fn sub(self, o: Self) -> Self {
        V8([self.0[0] - o.0[0], self.0[1] - o.0[1], self.0[2] - o.0[2]])
    }
    #[inline(always)]
    pub fn add(self, o: Self) -> Self {
        V8([self.0[0] + o.0[0], self.0[1] + o.0[1], self.0[2] + o.0[2]])
    }
    #[inline(always)]
    pub fn scale(self, s: L) -> Self {
        V8([self.0[0] * s, self.0[1] * s, self.0[2] * s])
    }
    #[inline(always)]
    pub fn dot(self, o: Self) -> L {
        self.0[0] * o.0[0] + self.0[1] * o.0[1] + self.0[2] * o.0[2]
    }
    #[inline(always)]
    pub fn cross(self, o: Self) -> Self {
        let (a, b) = (self.0, o.0);
        V8([
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ])
    }
    #[inline(always)]
    pub fn norm(self) -> L {
        self.dot(self).sqrt()
    }
    /// Points `idx[l]` of `p` and their fourth components.
    ///
    /// # Safety
    /// As [`Lanes::gather`].
    #[inline(always)]
    pub unsafe fn gather(p: &[P4], idx: &[u32; LANES]) -> (Self, L) {
        // SAFETY: the caller keeps the indices in bounds (this function's contract)
        let [x, y, z, w] = unsafe { L::gather(p, idx) };
        (V8([x, y, z]), w)
    }
    /// # Safety
    /// As [`Lanes::scatter_add`].
    #[inline(always)]
    pub unsafe fn scatter_add(self, acc: &mut [P4], idx: &[u32; LANES]) {
        // SAFETY: the caller keeps the indices in bounds (this function's contract)
        unsafe { L::scatter_add(acc, idx, self.0) }
    }
}

/// Plain arrays: the compiler vectorises what it can for the baseline target.
#[derive(Clone, Copy, Debug)]
pub struct Portable(pub [f32; LANES]);

macro_rules! portable_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for Portable {
            type Output = Portable;
            #[inline(always)]
            fn $f(self, o: Portable) -> Portable {
                let mut r = [0.0; LANES];
                for l in 0..LANES {
                    r[l] = self.0[l] $op o.0[l];
                }
                Portable(r)
            }
        }
        impl $tr<f32> for Portable {
            type Output = Portable;
            #[inline(always)]
            fn $f(self, o: f32) -> Portable {
                let mut r = [0.0; LANES];
                for l in 0..LANES {
                    r[l] = self.0[l] $op o;
                }
                Portable(r)
            }
        }
    };
}
portable_op!(Add, add, +);
portable_op!(Sub, sub, -);
portable_op!(Mul, mul, *);
portable_op!(Div, div, /);

impl Neg for Portable {
    type Output = Portable;
    #[inline(always)]
    fn neg(self) -> Portable {
        let mut r = self.0;
        for v in &mut r {
            *v = -*v;
        }
        Portable(r)
    }
}

const TRUE_BITS: u32 = u32::MAX;

impl Lanes for Portable {
    #[inline(always)]
    fn splat(a: f32) -> Self {
        Portable([a; LANES])
    }
    #[inline(always)]
    fn load(f: &F8) -> Self {
        Portable(f.0)
    }
    #[inline(always)]
    fn store(self, f: &mut F8) {
        f.0 = self.0;
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        let mut r = self.0;
        for v in &mut r {
            *v = v.sqrt();
        }
        Portable(r)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        let mut r = self.0;
        for v in &mut r {
            *v = v.abs();
        }
        Portable(r)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        let mut r = self.0;
        for l in 0..LANES {
            r[l] = if o.0[l] < r[l] { o.0[l] } else { r[l] };
        }
        Portable(r)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        let mut r = self.0;
        for l in 0..LANES {
            r[l] = if o.0[l] > r[l] { o.0[l] } else { r[l] };
        }
        Portable(r)
    }
    #[inline(always)]
    fn gt(self, a: f32) -> Self {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = f32::from_bits(if self.0[l] > a { TRUE_BITS } else { 0 });
        }
        Portable(r)
    }
    #[inline(always)]
    fn ge(self, a: f32) -> Self {
        let mut r = [0.0; LANES];
        for l in 0..LANES {
            r[l] = f32::from_bits(if self.0[l] >= a { TRUE_BITS } else { 0 });
        }
        Portable(r)
    }
    #[inline(always)]
    fn and(self, mask: Self) -> Self {
        let mut r = self.0;
        for l in 0..LANES {
            r[l] = f32::from_bits(r[l].to_bits() & mask.0[l].to_bits());
        }
        Portable(r)
    }
    #[inline(always)]
    fn select(mask: Self, t: Self, f: Self) -> Self {
        let mut r = f.0;
        for l in 0..LANES {
            if mask.0[l].to_bits() != 0 {
                r[l] = t.0[l];
            }
        }
        Portable(r)
    }
    #[inline(always)]
    fn sign_one(self) -> Self {
        let mut r = self.0;
        for v in &mut r {
            *v = 1.0f32.copysign(*v);
        }
        Portable(r)
    }
    #[inline(always)]
    unsafe fn gather(p: &[P4], idx: &[u32; LANES]) -> [Self; 4] {
        let mut r = [Portable([0.0; LANES]); 4];
        for l in 0..LANES {
            // SAFETY: the caller keeps the indices in bounds
            let q = unsafe { *p.get_unchecked(idx[l] as usize) };
            for c in 0..4 {
                r[c].0[l] = q[c];
            }
        }
        r
    }
    #[inline(always)]
    fn load4(p: &[P4]) -> [Self; 4] {
        let p: &[P4; LANES] = p.try_into().expect("eight particles");
        let mut r = [Portable([0.0; LANES]); 4];
        for l in 0..LANES {
            for c in 0..4 {
                r[c].0[l] = p[l][c];
            }
        }
        r
    }
    #[inline(always)]
    fn store4(p: &mut [P4], d: [Self; 4]) {
        let p: &mut [P4; LANES] = p.try_into().expect("eight particles");
        for l in 0..LANES {
            for c in 0..4 {
                p[l][c] = d[c].0[l];
            }
        }
    }
    #[inline(always)]
    fn round(self) -> Self {
        let mut r = self.0;
        for v in &mut r {
            *v = v.round_ties_even();
        }
        Portable(r)
    }
    #[inline(always)]
    fn pow2i(self) -> Self {
        let mut r = self.0;
        for v in &mut r {
            *v = f32::from_bits(((*v as i32 + 127) as u32) << 23);
        }
        Portable(r)
    }
    #[inline(always)]
    unsafe fn scatter_add(acc: &mut [P4], idx: &[u32; LANES], d: [Self; 3]) {
        for l in 0..LANES {
            // SAFETY: the caller keeps the indices in bounds
            let q = unsafe { acc.get_unchecked_mut(idx[l] as usize) };
            for c in 0..3 {
                q[c] += d[c].0[l];
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
pub use avx2::Avx2;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    //! SAFETY (every `unsafe` below): these functions only ever run inlined into a kernel
    //! compiled with `#[target_feature(enable = "avx2")]` that is entered only after
    //! `is_x86_feature_detected!("avx2")`; gathers and scatters rely on their callers' index
    //! checks, as their contracts say.
    #![allow(
        clippy::undocumented_unsafe_blocks,
        reason = "the module's SAFETY note covers every block"
    )]
    use super::{Lanes, F8, LANES, P4};
    use std::arch::x86_64::*;
    use std::ops::{Add, Div, Mul, Neg, Sub};

    #[derive(Clone, Copy, Debug)]
    pub struct Avx2(__m256);

    macro_rules! avx_op {
        ($tr:ident, $f:ident, $intr:ident) => {
            impl $tr for Avx2 {
                type Output = Avx2;
                #[inline(always)]
                fn $f(self, o: Avx2) -> Avx2 {
                    unsafe { Avx2($intr(self.0, o.0)) }
                }
            }
            impl $tr<f32> for Avx2 {
                type Output = Avx2;
                #[inline(always)]
                fn $f(self, o: f32) -> Avx2 {
                    unsafe { Avx2($intr(self.0, _mm256_set1_ps(o))) }
                }
            }
        };
    }
    avx_op!(Add, add, _mm256_add_ps);
    avx_op!(Sub, sub, _mm256_sub_ps);
    avx_op!(Mul, mul, _mm256_mul_ps);
    avx_op!(Div, div, _mm256_div_ps);

    impl Neg for Avx2 {
        type Output = Avx2;
        #[inline(always)]
        fn neg(self) -> Avx2 {
            unsafe { Avx2(_mm256_xor_ps(self.0, _mm256_set1_ps(-0.0))) }
        }
    }

    /// Eight particles (x, y, z, w each) to four lanes of x, of y, of z and of w.
    #[inline(always)]
    fn columns(a: [__m128; LANES]) -> [Avx2; 4] {
        unsafe {
            let r0 = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(a[0]), a[4]);
            let r1 = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(a[1]), a[5]);
            let r2 = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(a[2]), a[6]);
            let r3 = _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(a[3]), a[7]);
            // per 128-bit half: rows (lane 0..4 or 4..8) to columns (x, y, z, w)
            let t0 = _mm256_unpacklo_ps(r0, r1);
            let t1 = _mm256_unpackhi_ps(r0, r1);
            let t2 = _mm256_unpacklo_ps(r2, r3);
            let t3 = _mm256_unpackhi_ps(r2, r3);
            [
                Avx2(_mm256_shuffle_ps::<0b01_00_01_00>(t0, t2)),
                Avx2(_mm256_shuffle_ps::<0b11_10_11_10>(t0, t2)),
                Avx2(_mm256_shuffle_ps::<0b01_00_01_00>(t1, t3)),
                Avx2(_mm256_shuffle_ps::<0b11_10_11_10>(t1, t3)),
            ]
        }
    }

    /// The inverse of [`columns`]: four component lanes to eight particles.
    #[inline(always)]
    fn rows(d: [Avx2; 4]) -> [__m128; LANES] {
        unsafe {
            let t0 = _mm256_unpacklo_ps(d[0].0, d[1].0);
            let t1 = _mm256_unpackhi_ps(d[0].0, d[1].0);
            let t2 = _mm256_unpacklo_ps(d[2].0, d[3].0);
            let t3 = _mm256_unpackhi_ps(d[2].0, d[3].0);
            // r[k] holds particles k (low half) and k + 4 (high half)
            let r = [
                _mm256_shuffle_ps::<0b01_00_01_00>(t0, t2),
                _mm256_shuffle_ps::<0b11_10_11_10>(t0, t2),
                _mm256_shuffle_ps::<0b01_00_01_00>(t1, t3),
                _mm256_shuffle_ps::<0b11_10_11_10>(t1, t3),
            ];
            [
                _mm256_castps256_ps128(r[0]),
                _mm256_castps256_ps128(r[1]),
                _mm256_castps256_ps128(r[2]),
                _mm256_castps256_ps128(r[3]),
                _mm256_extractf128_ps::<1>(r[0]),
                _mm256_extractf128_ps::<1>(r[1]),
                _mm256_extractf128_ps::<1>(r[2]),
                _mm256_extractf128_ps::<1>(r[3]),
            ]
        }
    }

    impl Lanes for Avx2 {
        #[inline(always)]
        fn load4(p: &[P4]) -> [Self; 4] {
            let p: &[P4; LANES] = p.try_into().expect("eight particles");
            unsafe {
                let mut a = [_mm_setzero_ps(); LANES];
                for l in 0..LANES {
                    a[l] = _mm_loadu_ps(p[l].as_ptr());
                }
                columns(a)
            }
        }
        #[inline(always)]
        fn store4(p: &mut [P4], d: [Self; 4]) {
            let p: &mut [P4; LANES] = p.try_into().expect("eight particles");
            let r = rows(d);
            for l in 0..LANES {
                unsafe { _mm_storeu_ps(p[l].as_mut_ptr(), r[l]) };
            }
        }
        #[inline(always)]
        fn round(self) -> Self {
            unsafe {
                Avx2(_mm256_round_ps::<
                    { _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC },
                >(self.0))
            }
        }
        #[inline(always)]
        fn pow2i(self) -> Self {
            unsafe {
                let k = _mm256_cvtps_epi32(self.0);
                let e = _mm256_slli_epi32::<23>(_mm256_add_epi32(k, _mm256_set1_epi32(127)));
                Avx2(_mm256_castsi256_ps(e))
            }
        }
        #[inline(always)]
        fn splat(a: f32) -> Self {
            unsafe { Avx2(_mm256_set1_ps(a)) }
        }
        #[inline(always)]
        fn load(f: &F8) -> Self {
            unsafe { Avx2(_mm256_load_ps(f.0.as_ptr())) }
        }
        #[inline(always)]
        fn store(self, f: &mut F8) {
            unsafe { _mm256_store_ps(f.0.as_mut_ptr(), self.0) }
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            unsafe { Avx2(_mm256_sqrt_ps(self.0)) }
        }
        #[inline(always)]
        fn abs(self) -> Self {
            unsafe { Avx2(_mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0)) }
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            unsafe { Avx2(_mm256_min_ps(self.0, o.0)) }
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            unsafe { Avx2(_mm256_max_ps(self.0, o.0)) }
        }
        #[inline(always)]
        fn gt(self, a: f32) -> Self {
            unsafe { Avx2(_mm256_cmp_ps::<_CMP_GT_OQ>(self.0, _mm256_set1_ps(a))) }
        }
        #[inline(always)]
        fn ge(self, a: f32) -> Self {
            unsafe { Avx2(_mm256_cmp_ps::<_CMP_GE_OQ>(self.0, _mm256_set1_ps(a))) }
        }
        #[inline(always)]
        fn and(self, mask: Self) -> Self {
            unsafe { Avx2(_mm256_and_ps(self.0, mask.0)) }
        }
        #[inline(always)]
        fn select(mask: Self, t: Self, f: Self) -> Self {
            unsafe { Avx2(_mm256_blendv_ps(f.0, t.0, mask.0)) }
        }
        #[inline(always)]
        fn sign_one(self) -> Self {
            unsafe {
                let sign = _mm256_and_ps(self.0, _mm256_set1_ps(-0.0));
                Avx2(_mm256_or_ps(sign, _mm256_set1_ps(1.0)))
            }
        }
        /// One 16-byte load per particle and a transpose in registers.
        #[inline(always)]
        unsafe fn gather(p: &[P4], idx: &[u32; LANES]) -> [Self; 4] {
            unsafe {
                let mut a = [_mm_setzero_ps(); LANES];
                for l in 0..LANES {
                    a[l] = _mm_loadu_ps(p.get_unchecked(idx[l] as usize).as_ptr());
                }
                columns(a)
            }
        }
        /// The gather's transpose backwards, then one 16-byte add per particle.
        #[inline(always)]
        unsafe fn scatter_add(acc: &mut [P4], idx: &[u32; LANES], d: [Self; 3]) {
            unsafe {
                let lane = rows([d[0], d[1], d[2], Avx2(_mm256_setzero_ps())]);
                for l in 0..LANES {
                    let q = acc.get_unchecked_mut(idx[l] as usize);
                    _mm_storeu_ps(
                        q.as_mut_ptr(),
                        _mm_add_ps(_mm_loadu_ps(q.as_ptr()), lane[l]),
                    );
                }
            }
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    fn lanes<L: Lanes>(v: L) -> [f32; LANES] {
        let mut f = F8::ZERO;
        v.store(&mut f);
        f.0
    }

    /// Every operation of `L` against scalar arithmetic, masks and lane moves included.
    fn check<L: Lanes>() {
        let a = L::load(&F8([0.5, -0.25, 2.0, 3.0, -1.0, 0.0, -0.0, 7.5]));
        let av = lanes(a);
        for l in 0..LANES {
            assert_eq!(lanes(a + L::splat(2.0))[l], av[l] + 2.0);
            assert_eq!(lanes(a * 2.0)[l], av[l] * 2.0);
            assert_eq!(lanes(a / L::splat(2.0))[l], av[l] / 2.0);
            assert_eq!(lanes(-a)[l].to_bits(), (-av[l]).to_bits());
            assert_eq!(lanes(a.abs())[l], av[l].abs());
            assert_eq!(lanes(a.sign_one())[l], 1.0f32.copysign(av[l]));
            assert_eq!(
                lanes(L::splat(1.0).and(a.gt(0.0)))[l],
                (av[l] > 0.0) as u8 as f32
            );
            assert_eq!(
                lanes(L::splat(1.0).and(a.ge(0.0)))[l],
                (av[l] >= 0.0) as u8 as f32
            );
            let x = (av[l] / 8.0).clamp(-1.0, 1.0);
            let ac = lanes((a * 0.125).acos())[l];
            assert!((ac - x.acos()).abs() < 1e-6, "acos({x}) = {ac}");
        }
        for x in [-90.0f32, -20.5, -1.0, -1e-3, 0.0, 0.37, 5.0, 80.0] {
            let got = lanes(L::splat(x).exp())[0];
            let want = x.max(-87.0).exp();
            assert!(
                (got - want).abs() <= want * 3e-7,
                "exp({x}) = {got}, libm {want}"
            );
        }
        let block: Vec<P4> = (0..8)
            .map(|i| [i as f32, 2.0 * i as f32, -(i as f32), 0.5])
            .collect();
        let cols = L::load4(&block);
        assert_eq!(lanes(cols[1])[3], 6.0);
        let mut back = vec![[0.0f32; 4]; 8];
        L::store4(&mut back, cols);
        assert_eq!(back, block);
        let r = lanes(a.recip_where(a.gt(0.0)));
        assert_eq!(r, [2.0, 0.0, 0.5, 1.0 / 3.0, 0.0, 0.0, 0.0, 1.0 / 7.5]);
        let p: Vec<P4> = (0..5)
            .map(|i| [i as f32, 10.0 + i as f32, 20.0 + i as f32, -(i as f32)])
            .collect();
        let idx = [4, 0, 1, 1, 3, 2, 0, 4];
        // SAFETY: every index is below 5
        let g = unsafe { L::gather(&p, &idx) };
        for c in 0..4 {
            let got = lanes(g[c]);
            for l in 0..LANES {
                assert_eq!(got[l], p[idx[l] as usize][c]);
            }
        }
        let mut acc = vec![[0.0f32; 4]; 5];
        // SAFETY: every index is below 5
        unsafe { L::scatter_add(&mut acc, &idx, [g[0], g[1], g[2]]) };
        for (i, q) in acc.iter().enumerate() {
            let times = idx.iter().filter(|&&k| k as usize == i).count() as f32;
            assert_eq!(*q, [p[i][0] * times, p[i][1] * times, p[i][2] * times, 0.0]);
        }
    }

    #[test]
    fn portable_lanes_agree_with_scalar_math() {
        check::<Portable>();
    }

    /// Whether the AVX2 tests can run: the CPU has AVX2. An x86-64 CPU without it fails them
    /// unless GARMENTGEN_NO_AVX2 is set, so that they never pass without having run.
    #[cfg(target_arch = "x86_64")]
    pub(crate) fn avx2_or_acknowledged_skip() -> bool {
        if std::arch::is_x86_feature_detected!("avx2") {
            return true;
        }
        assert!(
            std::env::var_os("GARMENTGEN_NO_AVX2").is_some(),
            "this CPU has no AVX2, so the AVX2 kernels cannot be tested here; set \
             GARMENTGEN_NO_AVX2=1 to skip the AVX2 tests"
        );
        eprintln!("skipped: no AVX2 on this CPU (GARMENTGEN_NO_AVX2 is set)");
        false
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn avx2_lanes_agree_with_scalar_math() {
        #[target_feature(enable = "avx2")]
        fn run() {
            check::<Avx2>();
        }
        if avx2_or_acknowledged_skip() {
            // SAFETY: the CPU has AVX2
            unsafe { run() }
        }
    }
}
