//! A float vector truncated to integers in one instruction, which glam's
//! `as_ivec4` is not (it converts lane by lane, each with its saturation
//! and NaN checks): SSE2 on x86_64 (part of the architecture, no
//! detection), a cast per lane elsewhere.

use glam::Vec4;

/// Each lane of `v` truncated towards zero (lanes in `i32` range).
#[inline(always)]
pub(crate) fn truncate_lanes(v: Vec4) -> [i32; 4] {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_cvttps_epi32, _mm_storeu_si128};
        let mut out = [0i32; 4];
        // SAFETY: SSE2 is part of x86_64; the store writes 16 bytes into
        // `out`, which has 16.
        unsafe { _mm_storeu_si128(out.as_mut_ptr().cast(), _mm_cvttps_epi32(v.into())) };
        out
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        v.to_array().map(|x| x as i32)
    }
}
