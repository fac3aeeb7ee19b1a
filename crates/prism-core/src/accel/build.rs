//! The binary BVH the 8-wide one is collapsed from: binned SAH (16 bins
//! on each axis), built in parallel with rayon for large inputs. Leaves are
//! ranges of the primitive order the build leaves behind.

use crate::geometry::Aabb;
use glam::Vec3;

const BINS: usize = 16;
/// Leaves never hold more primitives than this, so a leaf fits one 8-lane
/// triangle test and its count fits three bits of a child reference.
pub const MAX_LEAF: usize = 8;
/// Below this many primitives a subtree is built on the current thread.
const PARALLEL_THRESHOLD: usize = 4096;
/// Beyond this depth splits are object medians, which bounds the depth.
const SAH_DEPTH: usize = 48;
/// No binary node is deeper than this: SAH_DEPTH SAH levels, then median
/// splits halving at most 2^32 primitives.
pub const MAX_DEPTH: usize = SAH_DEPTH + 33;
/// Cost of visiting a node, the unit of `LeafCost`.
const TRAVERSAL_COST: f32 = 1.0;

/// What testing a leaf costs: primitives are tested `block` at a time (8
/// for SIMD triangles, 1 for analytic shapes), each block costing `block`
/// node visits' worth.
#[derive(Clone, Copy, Debug)]
pub struct LeafCost {
    pub block: usize,
    pub block_cost: f32,
}

impl LeafCost {
    fn of(&self, n: usize) -> f32 {
        n.div_ceil(self.block) as f32 * self.block_cost
    }
}

pub enum Built {
    Leaf {
        bounds: Aabb,
        start: usize,
        count: usize,
    },
    Interior {
        bounds: Aabb,
        children: Box<(Built, Built)>,
    },
}

impl Built {
    pub fn bounds(&self) -> Aabb {
        match self {
            Built::Leaf { bounds, .. } | Built::Interior { bounds, .. } => *bounds,
        }
    }
}

/// A primitive during the build: its index, bounds and centroid.
#[derive(Clone, Copy)]
struct Item {
    index: u32,
    bounds: Aabb,
    centroid: Vec3,
}

/// The binary tree over `bounds[i]` for primitive `i` and the primitive
/// order its leaves index; empty or non-finite bounds are left out (they
/// can never be hit). `None` when nothing is left.
pub fn build_binary(bounds: &[Aabb], cost: LeafCost) -> Option<(Built, Vec<u32>)> {
    let mut items: Vec<Item> = bounds
        .iter()
        .enumerate()
        .filter(|(_, b)| !b.is_empty() && b.min.is_finite() && b.max.is_finite())
        .map(|(i, b)| Item {
            index: i as u32,
            bounds: *b,
            centroid: b.center(),
        })
        .collect();
    if items.is_empty() {
        return None;
    }
    let root = build_range(&mut items, 0, 0, cost);
    Some((root, items.iter().map(|it| it.index).collect()))
}

fn build_range(items: &mut [Item], start: usize, depth: usize, cost: LeafCost) -> Built {
    let bounds = items.iter().fold(Aabb::EMPTY, |b, it| b.union(it.bounds));
    let count = items.len();
    if count == 1 {
        return Built::Leaf {
            bounds,
            start,
            count,
        };
    }
    let centroids = items.iter().fold(Aabb::EMPTY, |b, it| b.grow(it.centroid));
    let split = if depth < SAH_DEPTH {
        sah_split(items, &bounds, &centroids, cost)
    } else {
        None
    };
    let widest = centroids.extent().max_position();
    let leaf = Built::Leaf {
        bounds,
        start,
        count,
    };
    let mid = match split {
        Some(Decision::Leaf) => return leaf,
        Some(Decision::Split(axis, bin)) => {
            let mid = partition(items, |it| bin_of(&centroids, axis, it.centroid) < bin);
            if mid == 0 || mid == count {
                median_split(items, widest)
            } else {
                mid
            }
        }
        None if count <= MAX_LEAF => return leaf,
        None => median_split(items, widest),
    };
    let (left, right) = items.split_at_mut(mid);
    let (a, b) = if count >= PARALLEL_THRESHOLD {
        rayon::join(
            || build_range(left, start, depth + 1, cost),
            || build_range(right, start + mid, depth + 1, cost),
        )
    } else {
        (
            build_range(left, start, depth + 1, cost),
            build_range(right, start + mid, depth + 1, cost),
        )
    };
    Built::Interior {
        bounds,
        children: Box::new((a, b)),
    }
}

enum Decision {
    Leaf,
    /// Split on `axis`: bins below the index go left.
    Split(usize, usize),
}

fn bin_of(centroids: &Aabb, axis: usize, c: Vec3) -> usize {
    let lo = centroids.min[axis];
    let extent = centroids.max[axis] - lo;
    let b = ((c[axis] - lo) / extent * BINS as f32) as usize;
    b.min(BINS - 1)
}

/// The cheapest binned SAH split over the three axes, or `Leaf` when no
/// split beats a leaf; `None` when all centroids coincide.
fn sah_split(items: &[Item], bounds: &Aabb, centroids: &Aabb, leaf: LeafCost) -> Option<Decision> {
    let mut best: Option<(f32, usize, usize)> = None;
    for axis in 0..3 {
        if centroids.extent()[axis] <= 0.0 {
            continue;
        }
        let mut bin_bounds = [Aabb::EMPTY; BINS];
        let mut bin_count = [0usize; BINS];
        for it in items {
            let b = bin_of(centroids, axis, it.centroid);
            bin_bounds[b] = bin_bounds[b].union(it.bounds);
            bin_count[b] += 1;
        }
        // Right-to-left sweep: cost of everything from bin i on.
        let mut right_area = [0.0f32; BINS];
        let mut acc = Aabb::EMPTY;
        let mut n = 0;
        let mut right_n = [0usize; BINS];
        for i in (1..BINS).rev() {
            acc = acc.union(bin_bounds[i]);
            n += bin_count[i];
            right_area[i] = area(&acc);
            right_n[i] = n;
        }
        let mut left = Aabb::EMPTY;
        let mut left_n = 0;
        for i in 1..BINS {
            left = left.union(bin_bounds[i - 1]);
            left_n += bin_count[i - 1];
            if left_n == 0 || right_n[i] == 0 {
                continue;
            }
            let cost = area(&left) * leaf.of(left_n) + right_area[i] * leaf.of(right_n[i]);
            match best {
                Some((c, _, _)) if c <= cost => {}
                _ => best = Some((cost, axis, i)),
            }
        }
    }
    let (cost, axis, bin) = best?;
    let parent = area(bounds);
    let split_cost = TRAVERSAL_COST + if parent > 0.0 { cost / parent } else { 0.0 };
    if items.len() <= MAX_LEAF && split_cost >= leaf.of(items.len()) {
        Some(Decision::Leaf)
    } else {
        Some(Decision::Split(axis, bin))
    }
}

fn area(b: &Aabb) -> f32 {
    if b.is_empty() {
        return 0.0;
    }
    let e = b.extent();
    2.0 * (e.x * e.y + e.y * e.z + e.z * e.x)
}

/// Reorders `items` so those with `left(item)` come first; returns their
/// count.
fn partition(items: &mut [Item], left: impl Fn(&Item) -> bool) -> usize {
    let mut mid = 0;
    for i in 0..items.len() {
        if left(&items[i]) {
            items.swap(i, mid);
            mid += 1;
        }
    }
    mid
}

/// Splits at the median centroid along `axis` (by index when all
/// centroids coincide).
fn median_split(items: &mut [Item], axis: usize) -> usize {
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |a, b| {
        a.centroid[axis]
            .total_cmp(&b.centroid[axis])
            .then(a.index.cmp(&b.index))
    });
    mid
}
