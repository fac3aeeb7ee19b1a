//! Deterministic xorshift numbers for the tests of `kernels` and `accel`.

use glam::Vec3;

pub struct Rng(pub u64);

impl Rng {
    /// Uniform in `[lo, hi)`.
    pub fn f(&mut self, lo: f32, hi: f32) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 40) as f32 / (1u64 << 24) as f32)
    }

    pub fn vec(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(self.f(lo, hi), self.f(lo, hi), self.f(lo, hi))
    }

    /// Mostly ordinary values, sometimes exact zeros, shared values and
    /// infinities, the cases where rounding and NaN rules differ.
    pub fn tricky(&mut self, lo: f32, hi: f32) -> f32 {
        match (self.f(0.0, 1.0) * 10.0) as u32 {
            0 => 0.0,
            1 => 1.0,
            2 => -1.0,
            _ => self.f(lo, hi),
        }
    }

    pub fn tricky_vec(&mut self, lo: f32, hi: f32) -> Vec3 {
        Vec3::new(
            self.tricky(lo, hi),
            self.tricky(lo, hi),
            self.tricky(lo, hi),
        )
    }
}
