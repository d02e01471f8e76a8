//! The E-step on AVX2 and FMA (x86 only), through `pulp`: `V3` is the proof that the CPU has the features
//! (its `try_new` detects them at run time), and `V3::vectorize` runs the body compiled with them enabled,
//! so that this file needs no `unsafe`.
//!
//! A second implementation rather than the `wide` one run under [`super::super::simd::vectorized`]:
//! `wide` picks its instructions at compile time (SSE2 on the x86-64 baseline), so the same code under
//! AVX2 still runs two 128-bit instructions per f64x4 operation; the run-time path needs its own 256-bit
//! vector type. Measured (callgrind, `frame_profile cpd 20 6`): the E-step's 54.0 M instructions become
//! 27.5 M; the crate README has the figures.

use pulp::x86::V3;
use pulp::{cast, f64x4, m64x4, u64x4};

use super::{outlier_constant, Posterior, Soa, EXP_CUTOFF, LANES, PAD_M};

/// Scratch of the AVX2 E-step: the same buffers as the baseline's, in `pulp`'s vector type.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scratch {
    t: Vec<[f64x4; 3]>,
    d2: Vec<f64x4>,
    active: Vec<usize>,
    k: Vec<f64x4>,
    acc: Vec<[f64x4; 4]>,
}

/// The E-step of [`super::e_step_with`] (Myronenko and Song 2010, the non-rigid E-step) with the body
/// compiled for AVX2 and FMA.
pub(crate) fn e_step(
    simd: V3,
    x: &[[f64; 3]],
    t: &Soa,
    sigma2: f64,
    w: f64,
    post: &mut Posterior,
    s: &mut Scratch,
) {
    simd.vectorize(
        #[inline(always)]
        || body(simd, x, t, sigma2, w, post, s),
    )
}

/// (l0 + l1) + (l2 + l3), the order of `wide`'s `reduce_add` on SSE2.
#[inline(always)]
fn reduce_add(v: f64x4) -> f64 {
    (v.0 + v.1) + (v.2 + v.3)
}

/// The loops of the baseline E-step, operation for operation, with its two changes: one 256-bit
/// instruction per f64x4 operation, and fused multiply-adds in exp and in the P X accumulation (not in
/// the squared distances, which stay bit-identical to the baseline's so that both drop the same terms).
#[inline(always)]
fn body(
    simd: V3,
    x: &[[f64; 3]],
    t: &Soa,
    sigma2: f64,
    w: f64,
    post: &mut Posterior,
    s: &mut Scratch,
) {
    let (m, n) = (t.len(), x.len());
    let c = outlier_constant(sigma2, w, m, n);
    let inv_2s2 = 1.0 / (2.0 * sigma2);
    let vectors = m.div_ceil(LANES);
    let zero = simd.splat_f64x4(0.0);
    s.t.clear();
    s.t.extend((0..vectors).map(|v| {
        let lane = |d: usize, l: usize| t.c[d].get(v * LANES + l).copied().unwrap_or(PAD_M);
        std::array::from_fn(|d| f64x4(lane(d, 0), lane(d, 1), lane(d, 2), lane(d, 3)))
    }));
    for buf in [&mut s.d2, &mut s.k] {
        buf.clear();
        buf.resize(vectors, zero);
    }
    s.acc.clear();
    s.acc.resize(vectors, [zero; 4]);
    post.pt1.clear();
    post.pt1.resize(n, 0.0);
    post.np = 0.0;
    let (inv_2s2_v, cutoff_v) = (simd.splat_f64x4(inv_2s2), simd.splat_f64x4(EXP_CUTOFF));
    for (xn, pt1) in x.iter().zip(&mut post.pt1) {
        let xv = xn.map(|v| simd.splat_f64x4(v));
        let mut min_v = simd.splat_f64x4(f64::INFINITY);
        for (d, tv) in s.d2.iter_mut().zip(&s.t) {
            let dx = simd.sub_f64x4(xv[0], tv[0]);
            let dy = simd.sub_f64x4(xv[1], tv[1]);
            let dz = simd.sub_f64x4(xv[2], tv[2]);
            let dxy = simd.add_f64x4(simd.mul_f64x4(dx, dx), simd.mul_f64x4(dy, dy));
            *d = simd.add_f64x4(dxy, simd.mul_f64x4(dz, dz));
            min_v = simd.min_f64x4(min_v, *d);
        }
        let d2_min = [min_v.0, min_v.1, min_v.2, min_v.3]
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        let d2_min_v = simd.splat_f64x4(d2_min);
        s.active.clear();
        let mut den_v = zero;
        for (i, (d, k)) in s.d2.iter().zip(&mut s.k).enumerate() {
            let e = simd.mul_f64x4(simd.sub_f64x4(*d, d2_min_v), inv_2s2_v);
            let keep: m64x4 = simd.cmp_le_f64x4(e, cutoff_v);
            if simd.avx._mm256_movemask_pd(cast(keep)) == 0 {
                continue;
            }
            s.active.push(i);
            *k = simd.select_f64x4(keep, exp_neg(simd, simd.min_f64x4(e, cutoff_v)), zero);
            den_v = simd.add_f64x4(den_v, *k);
        }
        let mut den = reduce_add(den_v);
        // c exp(d2_min / 2 s2): the outlier term on the same scale (0 when w = 0).
        if c > 0.0 {
            den += c * (d2_min * inv_2s2).exp();
        }
        if !den.is_finite() {
            continue;
        }
        let inv_den = simd.splat_f64x4(1.0 / den);
        let mut row_v = zero;
        for &i in &s.active {
            let p = simd.mul_f64x4(s.k[i], inv_den);
            let acc = &mut s.acc[i];
            acc[0] = simd.add_f64x4(acc[0], p);
            acc[1] = simd.mul_add_f64x4(p, xv[0], acc[1]);
            acc[2] = simd.mul_add_f64x4(p, xv[1], acc[2]);
            acc[3] = simd.mul_add_f64x4(p, xv[2], acc[3]);
            row_v = simd.add_f64x4(row_v, p);
        }
        *pt1 = reduce_add(row_v);
        post.np += *pt1;
    }
    let lanes = |j: usize| {
        s.acc
            .iter()
            .flat_map(move |a| [a[j].0, a[j].1, a[j].2, a[j].3])
            .take(m)
    };
    post.p1.clear();
    post.p1.extend(lanes(0));
    for (d, out) in post.px.c.iter_mut().enumerate() {
        out.clear();
        out.extend(lanes(d + 1));
    }
}

/// [`super::exp_neg`] (exp(-e) for e in [0, 708], Cody and Waite's reduction and the Taylor series to
/// r^13) with fused multiply-adds: in the reduction n = round(-e / ln 2), r = -e - n ln2_hi - n ln2_lo,
/// and in Horner's scheme. Within 2 ulp of `f64::exp` (checked in the tests).
#[inline(always)]
pub(super) fn exp_neg(simd: V3, e: f64x4) -> f64x4 {
    const SHIFT: f64 = 6_755_399_441_055_744.0; // 1.5 2^52
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // 1 / k!, k = 13 down to 2.
    const C: [f64; 12] = [
        1.0 / 6_227_020_800.0,
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
    ];
    let splat = |v: f64| simd.splat_f64x4(v);
    // t = -e log2(e) + SHIFT, whose low mantissa bits hold n; n = t - SHIFT.
    let t = simd.negate_mul_add_f64x4(e, splat(std::f64::consts::LOG2_E), splat(SHIFT));
    let n = simd.sub_f64x4(t, splat(SHIFT));
    // r = -e - n ln2_hi - n ln2_lo.
    let r = simd.negate_mul_sub_f64x4(n, splat(LN2_HI), e);
    let r = simd.negate_mul_add_f64x4(n, splat(LN2_LO), r);
    let mut p = splat(C[0]);
    for &c in &C[1..] {
        p = simd.mul_add_f64x4(p, r, splat(c));
    }
    let one = splat(1.0);
    let p = simd.mul_add_f64x4(simd.mul_add_f64x4(p, r, one), r, one);
    // 2^n has the biased exponent n + 1023.
    let t_bits: u64x4 = cast(t);
    let n_bits = simd.wrapping_add_u64x4(
        simd.wrapping_sub_u64x4(t_bits, simd.splat_u64x4(SHIFT.to_bits())),
        simd.splat_u64x4(1023),
    );
    let scale: f64x4 = cast(simd.shl_const_u64x4::<52>(n_bits));
    simd.mul_f64x4(p, scale)
}
