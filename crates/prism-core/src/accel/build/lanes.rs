//! Four-lane helpers of the SAH build that glam does not give as one
//! instruction: integer counts added, tested and converted lane by lane.
//! SSE2 on x86_64 (part of the architecture, no detection), the same
//! operations lane by lane elsewhere.

use glam::{BVec4A, Vec4};

/// Item counts of the three axes (lane 3 unused), added, tested and
/// converted lane by lane: in one SSE2 register on x86_64, where glam's
/// integer vectors would be handled a lane at a time. Counts stay below
/// `accel::MAX_PRIMITIVES` (2^28), so signed lanes hold them and convert to `f32`
/// as an unsigned conversion would.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(16))]
pub(crate) struct Counts(pub(crate) [i32; 4]);

impl Counts {
    /// Lanes above zero as a mask (the lanes converted to `f32`, exact
    /// below 2^24 and of the right sign beyond).
    #[inline(always)]
    pub(crate) fn positive(self) -> BVec4A {
        self.plus_shifted(0, 0).cmpgt(Vec4::ZERO)
    }
}

#[cfg(target_arch = "x86_64")]
mod sse2 {
    use super::Counts;
    use glam::Vec4;
    use std::arch::x86_64::*;

    // SAFETY (every function): SSE2 is part of x86_64, and `Counts` is
    // 16 bytes aligned to 16, the layout of `__m128i`.
    fn m(c: Counts) -> __m128i {
        unsafe { std::mem::transmute(c) }
    }
    fn c(m: __m128i) -> Counts {
        unsafe { std::mem::transmute(m) }
    }

    impl Counts {
        #[inline(always)]
        pub(crate) fn add(self, o: Counts) -> Counts {
            c(unsafe { _mm_add_epi32(m(self), m(o)) })
        }

        /// `(lane + add) >> shift` of each lane, as `f32`.
        #[inline(always)]
        pub(crate) fn plus_shifted(self, add: i32, shift: u32) -> Vec4 {
            unsafe {
                let n = _mm_add_epi32(m(self), _mm_set1_epi32(add));
                let n = _mm_srl_epi32(n, _mm_cvtsi32_si128(shift as i32));
                _mm_cvtepi32_ps(n).into()
            }
        }
    }
}

#[cfg(not(target_arch = "x86_64"))]
impl Counts {
    pub(crate) fn add(self, o: Counts) -> Counts {
        Counts([0, 1, 2, 3].map(|k| self.0[k] + o.0[k]))
    }

    pub(crate) fn plus_shifted(self, add: i32, shift: u32) -> Vec4 {
        Vec4::from_array(self.0.map(|k| ((k + add) >> shift) as f32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_add_and_test_lane_by_lane() {
        let a = Counts([0, 1, 1 << 27, 5]);
        let b = Counts([0, 2, (1 << 27) + 3, 0]);
        assert_eq!(a.add(b), Counts([0, 3, (1 << 28) + 3, 5]));
        assert_eq!(a.positive().bitmask(), 0b1110);
        assert_eq!(Counts::default().positive().bitmask(), 0);
        assert_eq!(
            a.plus_shifted(7, 3).to_array(),
            [0.0, 1.0, (1 << 24) as f32, 1.0]
        );
    }
}
