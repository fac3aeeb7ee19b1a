//! The shapes' bounding balls (`solid::Ball`) in structure-of-arrays form,
//! so a leaf of the shape BVH rejects up to four shapes with one AVX2 test
//! of four f64 lanes instead of one scalar test each. The lanes perform the
//! same IEEE operations in the same order as `Ball::may_cross`, so the
//! answer is the scalar one bit for bit, and the portable path is that
//! scalar test itself.

use super::solid::Ball;
use glam::DVec3;

/// Balls tested per pass.
pub const BALL_LANES: usize = 4;

/// The balls in leaf order, padded with `BALL_LANES - 1` entries so that
/// four consecutive balls can be loaded from any position (a leaf's balls
/// are contiguous: one or two cache lines); padding lanes are masked off by
/// the caller's count.
#[derive(Clone, Debug, Default)]
pub struct BallLanes {
    balls: Vec<Ball>,
    len: usize,
}

impl BallLanes {
    pub fn new(balls: impl ExactSizeIterator<Item = Ball>) -> BallLanes {
        let len = balls.len();
        let mut padded = Vec::with_capacity(len + BALL_LANES - 1);
        padded.extend(balls);
        let filler = Ball {
            center: DVec3::ZERO,
            radius: 0.0,
        };
        padded.resize(len + BALL_LANES - 1, filler);
        BallLanes { balls: padded, len }
    }

    pub fn ball(&self, j: usize) -> &Ball {
        &self.balls[j]
    }

    pub fn memory_bytes(&self) -> usize {
        self.balls.capacity() * std::mem::size_of::<Ball>()
    }

    /// Bit `k` set when ball `start + k` (`k < count ≤ BALL_LANES`) may be
    /// crossed by the line `o + t·d` on `(lo, hi)`: `Ball::may_cross` for
    /// each. A single ball takes the scalar test (cheaper than filling the
    /// lanes for it); the answers are the same.
    #[inline(always)]
    pub fn may_cross(&self, start: usize, count: usize, line: &BallLine, lo: f64, hi: f64) -> u32 {
        self.may_cross_lanes_from(2, start, count, line, lo, hi)
    }

    /// The four-lane test whatever the count, for testing it.
    #[cfg(test)]
    fn may_cross_lanes(
        &self,
        start: usize,
        count: usize,
        line: &BallLine,
        lo: f64,
        hi: f64,
    ) -> u32 {
        self.may_cross_lanes_from(1, start, count, line, lo, hi)
    }

    /// `may_cross`, in the lanes when the CPU has them and there are at
    /// least `lanes_from` balls, else one ball at a time.
    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(unused_variables))]
    fn may_cross_lanes_from(
        &self,
        lanes_from: usize,
        start: usize,
        count: usize,
        line: &BallLine,
        lo: f64,
        hi: f64,
    ) -> u32 {
        debug_assert!(count <= BALL_LANES && start + count <= self.len);
        #[cfg(target_arch = "x86_64")]
        if line.avx2 && count >= lanes_from {
            // SAFETY: `line.avx2` is set only when the CPU has AVX2; the
            // slice below checks that four balls are there (the padding).
            return unsafe { may_cross_avx2(&self.balls[start..start + BALL_LANES], line, lo, hi) }
                & ((1 << count) - 1);
        }
        (0..count).fold(0, |mask, k| {
            let crosses = self.balls[start + k].may_cross(line.o, line.d, line.inv_dd, lo, hi);
            mask | (crosses as u32) << k
        })
    }
}

/// `Ball::may_cross` of four balls in the lanes of f64 AVX2 registers.
///
/// # Safety
///
/// The CPU must support AVX2, the feature this function is compiled with:
/// `BallLine::new` checks it with `has_avx2` (`is_x86_feature_detected!`).
/// (`balls` is checked to hold at least `BALL_LANES` balls.)
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn may_cross_avx2(balls: &[Ball], line: &BallLine, lo: f64, hi: f64) -> u32 {
    use std::arch::x86_64::*;
    const _: () = assert!(std::mem::size_of::<Ball>() == 32);
    assert!(balls.len() >= BALL_LANES);
    // `Ball` is `repr(C)`: x, y, z, radius.
    let row = |k: usize| _mm256_loadu_pd(balls.as_ptr().add(k).cast::<f64>());
    // Rows (x, y, z, r) of four balls to columns of four lanes each.
    let (b0, b1, b2, b3) = (row(0), row(1), row(2), row(3));
    let (xz01, yr01) = (_mm256_unpacklo_pd(b0, b1), _mm256_unpackhi_pd(b0, b1));
    let (xz23, yr23) = (_mm256_unpacklo_pd(b2, b3), _mm256_unpackhi_pd(b2, b3));
    let cx = _mm256_permute2f128_pd::<0x20>(xz01, xz23);
    let cz = _mm256_permute2f128_pd::<0x31>(xz01, xz23);
    let cy = _mm256_permute2f128_pd::<0x20>(yr01, yr23);
    let radius = _mm256_permute2f128_pd::<0x31>(yr01, yr23);
    let splat = |v: f64| _mm256_set1_pd(v);
    let abs = |v: __m256d| _mm256_andnot_pd(splat(-0.0), v);
    let (o, d) = (line.o, line.d);
    let (dx, dy, dz) = (splat(d.x), splat(d.y), splat(d.z));
    let inv_dd = splat(line.inv_dd);
    // w = centre - o
    let wx = _mm256_sub_pd(cx, splat(o.x));
    let wy = _mm256_sub_pd(cy, splat(o.y));
    let wz = _mm256_sub_pd(cz, splat(o.z));
    // padded(): radius·(1 + 1e-9) + 1e-12·(|wx| + |wy| + |wz|)
    let spread = _mm256_add_pd(_mm256_add_pd(abs(wx), abs(wy)), abs(wz));
    let r = _mm256_add_pd(
        _mm256_mul_pd(radius, splat(1.0 + 1e-9)),
        _mm256_mul_pd(splat(1e-12), spread),
    );
    // t_center = (w·d) / d·d
    let wd = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(wx, dx), _mm256_mul_pd(wy, dy)),
        _mm256_mul_pd(wz, dz),
    );
    let t_center = _mm256_mul_pd(wd, inv_dd);
    // w × d as glam computes it, then its squared length
    let mx = _mm256_sub_pd(_mm256_mul_pd(wy, dz), _mm256_mul_pd(dy, wz));
    let my = _mm256_sub_pd(_mm256_mul_pd(wz, dx), _mm256_mul_pd(dz, wx));
    let mz = _mm256_sub_pd(_mm256_mul_pd(wx, dy), _mm256_mul_pd(dx, wy));
    let m2 = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(mx, mx), _mm256_mul_pd(my, my)),
        _mm256_mul_pd(mz, mz),
    );
    let miss_sq = _mm256_mul_pd(m2, inv_dd);
    let half_sq = _mm256_mul_pd(_mm256_sub_pd(_mm256_mul_pd(r, r), miss_sq), inv_dd);
    let (lo, hi) = (splat(lo), splat(hi));
    let misses = _mm256_cmp_pd::<_CMP_LT_OQ>(half_sq, splat(0.0));
    let past = _mm256_sub_pd(t_center, hi);
    let beyond = _mm256_and_pd(
        _mm256_cmp_pd::<_CMP_GT_OQ>(t_center, hi),
        _mm256_cmp_pd::<_CMP_GT_OQ>(_mm256_mul_pd(past, past), half_sq),
    );
    let ahead = _mm256_sub_pd(lo, t_center);
    let before = _mm256_and_pd(
        _mm256_cmp_pd::<_CMP_LT_OQ>(t_center, lo),
        _mm256_cmp_pd::<_CMP_GT_OQ>(_mm256_mul_pd(ahead, ahead), half_sq),
    );
    let rejected = _mm256_or_pd(_mm256_or_pd(misses, beyond), before);
    (!_mm256_movemask_pd(rejected) as u32) & ((1 << BALL_LANES) - 1)
}

/// A query's line as the ball tests want it, with the kernel chosen once.
pub struct BallLine {
    o: DVec3,
    d: DVec3,
    inv_dd: f64,
    /// Read only where the AVX2 kernel exists.
    #[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
    avx2: bool,
}

impl BallLine {
    /// For worlds without shapes, where no ball is ever tested.
    pub const UNSET: BallLine = BallLine {
        o: DVec3::ZERO,
        d: DVec3::ZERO,
        inv_dd: 0.0,
        avx2: false,
    };

    pub fn new(o: DVec3, d: DVec3) -> BallLine {
        BallLine {
            o,
            d,
            inv_dd: 1.0 / d.length_squared(),
            avx2: crate::kernels::cpu::has_avx2(),
        }
    }

    pub fn o(&self) -> DVec3 {
        self.o
    }

    pub fn d(&self) -> DVec3 {
        self.d
    }

    pub fn inv_dd(&self) -> f64 {
        self.inv_dd
    }

    #[cfg(test)]
    fn portable(o: DVec3, d: DVec3) -> BallLine {
        BallLine {
            avx2: false,
            ..BallLine::new(o, d)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::world_tests::Rng;

    fn random_ball(rng: &mut Rng) -> Ball {
        let radius = match (rng.next() * 10.0) as u32 {
            0 => f64::INFINITY,
            1 => 0.0,
            _ => rng.range(0.01, 3.0),
        };
        Ball {
            center: rng.vec(-10.0, 10.0),
            radius,
        }
    }

    #[test]
    fn lanes_give_the_scalar_answer_for_every_ball() {
        let mut rng = Rng::new(0x5eed_ba11);
        let balls: Vec<Ball> = (0..37).map(|_| random_ball(&mut rng)).collect();
        let lanes = BallLanes::new(balls.iter().copied());
        let mut seen = [0usize; 2];
        for _ in 0..4000 {
            let start = (rng.next() * balls.len() as f64) as usize;
            let count = (balls.len() - start).min(1 + (rng.next() * 4.0) as usize);
            let o = rng.vec(-20.0, 20.0);
            // Mostly aimed near a ball of the run, so both answers are common.
            let aim = start + (rng.next() * count as f64) as usize;
            let target = balls[aim].center + rng.vec(-1.5, 1.5);
            let d = match (rng.next() * 20.0) as u32 {
                0 => DVec3::ZERO,
                1 => rng.unit(),
                _ => (target - o) * rng.range(0.1, 3.0),
            };
            let lo = rng.range(0.0, 0.5);
            let hi = if rng.next() < 0.7 {
                f64::INFINITY
            } else {
                rng.range(0.0, 2.0)
            };
            let line = BallLine::new(o, d);
            let mask = lanes.may_cross_lanes(start, count, &line, lo, hi);
            assert_eq!(mask, lanes.may_cross(start, count, &line, lo, hi));
            assert_eq!(
                mask,
                lanes.may_cross(start, count, &BallLine::portable(o, d), lo, hi)
            );
            for k in 0..count {
                let scalar = balls[start + k].may_cross(o, d, 1.0 / d.length_squared(), lo, hi);
                assert_eq!(
                    mask >> k & 1 == 1,
                    scalar,
                    "ball {}, line {o} {d}",
                    start + k
                );
                seen[scalar as usize] += 1;
            }
        }
        assert!(
            seen[0] > 1000 && seen[1] > 1000,
            "both answers exercised: {seen:?}"
        );
    }
}
