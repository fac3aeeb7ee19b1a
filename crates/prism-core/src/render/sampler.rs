//! Deterministic sample positions: every pixel owns a small random-number
//! generator seeded from its coordinates and a fixed seed, so a pixel's
//! samples are the same on every run and for every thread count (SPEC 1).

use glam::Vec2;

/// The fixed seed mixed into every pixel's generator.
const SEED: u64 = 0x7072_6973_6d5f_7274; // "prism_rt"

/// A SplitMix64 generator: tiny state, good enough for jitter.
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
}

impl Rng {
    /// The generator of pixel `(x, y)` (image coordinates, row 0 on top).
    pub fn for_pixel(x: u32, y: u32) -> Rng {
        let mut rng = Rng {
            state: SEED ^ ((x as u64) << 32 | y as u64),
        };
        // One step decorrelates neighbouring pixels, whose seeds differ by a bit.
        rng.next_u64();
        rng
    }

    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`: the top 24 bits, exactly representable in f32.
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 * (1.0 / (1u32 << 24) as f32)
    }
}

/// Sample `k` of `n` in the unit square, stratified: the square is cut into
/// `nx = ceil(√n)` columns and `ny = ceil(n / nx)` rows, sample `k` takes
/// cell `(k mod nx, k div nx)` and a random position inside it. When `n` is
/// not `nx·ny` the last row is only partly used (a choice: exact strata for
/// square counts, near-stratified otherwise). `n = 1` is the centre
/// `(0.5, 0.5)` exactly, drawing nothing from `rng`.
pub fn stratified(k: u32, n: u32, rng: &mut Rng) -> Vec2 {
    if n <= 1 {
        return Vec2::splat(0.5);
    }
    let (nx, ny) = strata(n);
    let cell = Vec2::new((k % nx) as f32, (k / nx) as f32);
    let jitter = Vec2::new(rng.next_f32(), rng.next_f32());
    let p = (cell + jitter) / Vec2::new(nx as f32, ny as f32);
    // Rounding can reach 1.0 for the last cell; stay inside the square.
    p.min(Vec2::splat(1.0 - f32::EPSILON / 2.0))
}

/// Columns and rows of the stratification grid for `n` samples.
fn strata(n: u32) -> (u32, u32) {
    let mut nx = (n as f64).sqrt().ceil() as u32;
    while nx > 1 && (nx - 1) * (nx - 1) >= n {
        nx -= 1;
    }
    let nx = nx.max(1);
    (nx, n.div_ceil(nx))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_sample_is_the_centre() {
        let mut rng = Rng::for_pixel(3, 4);
        assert_eq!(stratified(0, 1, &mut rng), Vec2::splat(0.5));
    }

    #[test]
    fn four_samples_take_one_quadrant_each() {
        let mut rng = Rng::for_pixel(0, 0);
        let cells: Vec<(u32, u32)> = (0..4)
            .map(|k| {
                let p = stratified(k, 4, &mut rng);
                assert!(p.x >= 0.0 && p.x < 1.0 && p.y >= 0.0 && p.y < 1.0);
                ((p.x * 2.0) as u32, (p.y * 2.0) as u32)
            })
            .collect();
        assert_eq!(cells, vec![(0, 0), (1, 0), (0, 1), (1, 1)]);
    }

    #[test]
    fn grid_sizes() {
        assert_eq!(strata(2), (2, 1));
        assert_eq!(strata(3), (2, 2));
        assert_eq!(strata(4), (2, 2));
        assert_eq!(strata(5), (3, 2));
        assert_eq!(strata(9), (3, 3));
        assert_eq!(strata(10), (4, 3));
    }

    #[test]
    fn pixels_have_fixed_distinct_streams() {
        let a: Vec<u64> = (0..3).map(|_| Rng::for_pixel(1, 2).next_u64()).collect();
        assert_eq!(a[0], a[1]);
        assert_eq!(a[1], a[2]);
        assert_ne!(
            Rng::for_pixel(1, 2).next_u64(),
            Rng::for_pixel(2, 1).next_u64()
        );
        let mut r = Rng::for_pixel(0, 0);
        for _ in 0..1000 {
            let v = r.next_f32();
            assert!((0.0..1.0).contains(&v));
        }
    }
}
