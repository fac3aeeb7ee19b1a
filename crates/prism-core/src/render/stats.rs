//! Ray counters. Each tile counts into its own [`RayStats`]; the tiles'
//! counters are summed once at the end, so the hot path has no atomics.

use std::iter::Sum;
use std::ops::{Add, AddAssign};

/// How many rays of each kind a render cast.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RayStats {
    /// Rays from the eye (one per pixel sample, plus one per pixel for an AOV).
    pub camera: u64,
    /// Rays toward lights (one per light per shaded point, `light_samples`
    /// for a sampled sphere light); lights that cannot contribute cast none.
    pub shadow: u64,
    /// Mirror rays spawned at hits (weight by `Ks`, SPEC 4).
    pub reflected: u64,
    /// Transmitted rays spawned at hits (straight through thin surfaces,
    /// refracted through closed ones).
    pub transmitted: u64,
}

impl RayStats {
    /// Rays of every kind.
    pub fn total(&self) -> u64 {
        self.camera + self.shadow + self.reflected + self.transmitted
    }
}

impl AddAssign for RayStats {
    fn add_assign(&mut self, o: RayStats) {
        self.camera += o.camera;
        self.shadow += o.shadow;
        self.reflected += o.reflected;
        self.transmitted += o.transmitted;
    }
}

impl Add for RayStats {
    type Output = RayStats;
    fn add(mut self, o: RayStats) -> RayStats {
        self += o;
        self
    }
}

impl Sum for RayStats {
    fn sum<I: Iterator<Item = RayStats>>(iter: I) -> RayStats {
        iter.fold(RayStats::default(), Add::add)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counters_add_field_by_field() {
        let a = RayStats {
            camera: 1,
            shadow: 2,
            reflected: 3,
            transmitted: 4,
        };
        let s: RayStats = [a, a, RayStats::default()].into_iter().sum();
        assert_eq!(
            s,
            RayStats {
                camera: 2,
                shadow: 4,
                reflected: 6,
                transmitted: 8
            }
        );
        assert_eq!(s.total(), 20);
    }
}
