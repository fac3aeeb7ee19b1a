//! Which SIMD kernels the CPU can run, detected at run time: the AVX2
//! kernels of `simd` (AVX2 and FMA) and the AVX-512 packet kernels of
//! `accel::ray_lanes512` (AVX-512F as well). Every `unsafe` entry into a
//! function compiled with those features is guarded by one of these.

use std::sync::atomic::{AtomicU8, Ordering};

/// Whether the AVX2 kernels can run here: detected once, then one load
/// (every query asks two or three times, and `std`'s cache takes a load and
/// two tests per feature).
#[inline]
pub fn has_avx2() -> bool {
    match AVX2.load(Ordering::Relaxed) {
        YES => true,
        NO => false,
        _ => detect_avx2(),
    }
}

const NO: u8 = 0;
const YES: u8 = 1;
/// `NO`, `YES`, or any other value until the first detection.
static AVX2: AtomicU8 = AtomicU8::new(u8::MAX);

#[cold]
fn detect_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    let found = is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma");
    #[cfg(not(target_arch = "x86_64"))]
    let found = false;
    AVX2.store(if found { YES } else { NO }, Ordering::Relaxed);
    found
}

/// Whether the AVX-512 packet kernels can run here.
#[cfg(target_arch = "x86_64")]
#[inline]
pub fn has_avx512() -> bool {
    is_x86_feature_detected!("avx512f") && has_avx2()
}
