//! The binary BVH the 8-wide one is collapsed from: binned SAH (16 bins
//! on each axis), built in parallel with rayon for large inputs. Leaves are
//! ranges of the primitive order the build leaves behind.

mod lanes;

use crate::kernels::lanes::truncate_lanes;
use crate::kernels::pages::huge_page_vec;
use crate::kernels::Aabb;
use glam::{BVec4A, Vec3, Vec4, Vec4Swizzles};
use lanes::Counts;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};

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
    #[inline(always)]
    fn of(&self, n: usize) -> f32 {
        // Every block size in use is a power of two: a shift instead of
        // the 64-bit division, which the SAH sweeps would otherwise wait
        // for twice per bin (the same integer either way).
        let blocks = if self.block.is_power_of_two() {
            (n + self.block - 1) >> self.block.trailing_zeros()
        } else {
            n.div_ceil(self.block)
        };
        blocks as f32 * self.block_cost
    }

    /// `of` for each lane of `n`: the same integers, converted and
    /// multiplied alike, so the same bits.
    #[inline(always)]
    fn of_lanes(&self, n: Counts) -> Vec4 {
        let blocks = if self.block.is_power_of_two() {
            n.plus_shifted(self.block as i32 - 1, self.block.trailing_zeros())
        } else {
            let [a, b, c, d] = n.0.map(|k| (k as u32).div_ceil(self.block as u32) as f32);
            Vec4::new(a, b, c, d)
        };
        blocks * self.block_cost
    }
}

/// Children of the wide nodes the binary tree is collapsed into.
pub const WIDTH: usize = 8;

pub enum Built {
    Leaf {
        bounds: Aabb,
        start: usize,
        count: usize,
        cost: f32,
    },
    Interior {
        bounds: Aabb,
        children: Box<(Built, Built)>,
        /// `slots[k - 1]`: the least SAH cost of this subtree given as at
        /// most `k` children of a wide node (itself as one wide node, or
        /// its parts spread over the slots), see `Built::spread`.
        slots: [f32; WIDTH],
    },
}

impl Built {
    pub fn bounds(&self) -> Aabb {
        match self {
            Built::Leaf { bounds, .. } | Built::Interior { bounds, .. } => *bounds,
        }
    }

    /// Least cost of the subtree in at most `k` slots (`1..=WIDTH`).
    fn cost_in(&self, k: usize) -> f32 {
        match self {
            Built::Leaf { cost, .. } => *cost,
            Built::Interior { slots, .. } => slots[k - 1],
        }
    }

    fn interior(bounds: Box4, a: Built, b: Built) -> Built {
        let mut slots = [0.0; WIDTH];
        // As one wide node: a visit, plus its children spread over WIDTH
        // slots.
        let own = bounds.area() * TRAVERSAL_COST + best_split(&a, &b, WIDTH).1;
        slots[0] = own;
        for k in 2..=WIDTH {
            slots[k - 1] = own.min(best_split(&a, &b, k).1);
        }
        Built::Interior {
            bounds: bounds.aabb(),
            children: Box::new((a, b)),
            slots,
        }
    }

    /// The subtree's parts to place in at most `k` slots of a wide node
    /// (cheapest choice, by the costs computed during the build): either
    /// itself, or its two children's parts in `j` and `k - j` slots. The
    /// interior nodes passed over are freed on the way, so that collapsing
    /// the tree frees it too.
    fn spread(self, k: usize, out: &mut Vec<Built>) {
        match self {
            Built::Interior {
                children, slots, ..
            } if k >= 2 && slots[k - 1] < slots[0] => {
                let (a, b) = *children;
                let (j, _) = best_split(&a, &b, k);
                a.spread(j, out);
                b.spread(k - j, out);
            }
            node => out.push(node),
        }
    }

    /// The parts of an interior node's children, which become the
    /// children of its wide node (none for a leaf); the node itself is
    /// freed.
    pub fn wide_children(self) -> Vec<Built> {
        let mut out = Vec::with_capacity(WIDTH);
        if let Built::Interior { children, .. } = self {
            let (a, b) = *children;
            let (j, _) = best_split(&a, &b, WIDTH);
            a.spread(j, &mut out);
            b.spread(WIDTH - j, &mut out);
        }
        out
    }
}

/// The cheapest way to give `a` and `b` together `k >= 2` slots: (slots
/// for `a`, cost).
fn best_split(a: &Built, b: &Built, k: usize) -> (usize, f32) {
    let mut best = (1, a.cost_in(1) + b.cost_in(k - 1));
    for j in 2..k {
        let c = a.cost_in(j) + b.cost_in(k - j);
        if c < best.1 {
            best = (j, c);
        }
    }
    best
}

/// A primitive during the build, 32 bytes of SIMD vectors: its box, with
/// its index in the `w` lane of `min` (as bits; indices stay far below the
/// NaN patterns) and zero in `max.w`. `min + max` is twice the centroid.
#[derive(Clone, Copy)]
struct Item {
    min: Vec4,
    max: Vec4,
}

impl Item {
    fn index(&self) -> u32 {
        self.min.w.to_bits()
    }

    fn centroid2(&self) -> Vec4 {
        self.min + self.max
    }
}

/// A box during the build (the `w` lanes are meaningless).
#[derive(Clone, Copy)]
struct Box4 {
    min: Vec4,
    max: Vec4,
}

impl Box4 {
    const EMPTY: Box4 = Box4 {
        min: Vec4::splat(f32::INFINITY),
        max: Vec4::splat(f32::NEG_INFINITY),
    };

    #[inline]
    fn union(self, o: Box4) -> Box4 {
        Box4 {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    #[inline]
    fn grow(self, p: Vec4) -> Box4 {
        Box4 {
            min: self.min.min(p),
            max: self.max.max(p),
        }
    }

    fn of(it: &Item) -> Box4 {
        Box4 {
            min: it.min,
            max: it.max,
        }
    }

    fn aabb(&self) -> Aabb {
        Aabb {
            min: self.min.truncate(),
            max: self.max.truncate(),
        }
    }

    /// Surface area, zero when empty: `2 (xy + yz + zx)` of the extent,
    /// the three products in one vector multiplication.
    #[inline]
    fn area(&self) -> f32 {
        let e = self.max - self.min;
        if e.cmplt(Vec4::ZERO).bitmask() & 0b111 != 0 {
            return 0.0;
        }
        let p = e * e.yzxw();
        2.0 * (p.x + p.y + p.z)
    }

    /// `area` of three boxes at once, lane `k` for box `k` (lane 3 is
    /// zero): the same operations in the same order, so the same bits.
    #[inline(always)]
    fn areas(boxes: &[Box4; 3]) -> Vec4 {
        let [e0, e1, e2] = boxes.map(|b| b.max - b.min);
        let x = Vec4::new(e0.x, e1.x, e2.x, 0.0);
        let y = Vec4::new(e0.y, e1.y, e2.y, 0.0);
        let z = Vec4::new(e0.z, e1.z, e2.z, 0.0);
        let empty = x.cmplt(Vec4::ZERO) | y.cmplt(Vec4::ZERO) | z.cmplt(Vec4::ZERO);
        let area = 2.0 * (x * y + y * z + z * x);
        Vec4::select(empty, Vec4::ZERO, area)
    }
}

/// The binary tree over `bound(i)` for primitives `0..count` and the
/// primitive order its leaves index; empty or non-finite bounds are left
/// out (they can never be hit). `None` when nothing is left. The boxes are
/// asked for once each, in parallel, straight into the build's items (a
/// million triangles' boxes kept apart first were 31 MB more to allocate,
/// write and read).
pub fn build_binary(
    count: usize,
    bound: impl Fn(usize) -> Aabb + Sync,
    cost: LeafCost,
) -> Option<(Built, Vec<u32>)> {
    // An indexed collect writes the items in place; filtering while
    // collecting would gather chunks and copy them once more, serially.
    // On huge pages: a million triangles' items are 42 MB, which every
    // level of the build streams through twice.
    let mut items: Vec<Item> = huge_page_vec(count);
    let unhittable = AtomicBool::new(false);
    items.par_extend((0..count).into_par_iter().map(|i| {
        let b = bound(i);
        if !can_be_hit(&b) {
            unhittable.store(true, Ordering::Relaxed);
        }
        Item {
            min: b.min.extend(f32::from_bits(i as u32)),
            max: b.max.extend(0.0),
        }
    }));
    if unhittable.into_inner() {
        items.retain(|it| can_be_hit(&Box4::of(it).aabb()));
    }
    if items.is_empty() {
        return None;
    }
    let (bounds, centroids) = bounds_of(&items);
    let root = build_range(
        &mut items,
        Range {
            start: 0,
            depth: 0,
            bounds,
            centroids,
        },
        cost,
    );
    // In parallel: on one thread, reading a million items' indices out
    // took 15 ms, all of the other thread idle.
    Some((root, items.par_iter().map(Item::index).collect()))
}

/// Empty or non-finite boxes are left out of the tree.
fn can_be_hit(b: &Aabb) -> bool {
    !b.is_empty() && b.min.is_finite() && b.max.is_finite()
}

/// The items' box and the box of their (doubled) centroids, in parallel
/// for large ranges.
fn bounds_of(items: &[Item]) -> (Box4, Box4) {
    let fold = |items: &[Item]| {
        items.iter().fold((Box4::EMPTY, Box4::EMPTY), |(b, c), it| {
            (b.union(Box4::of(it)), c.grow(it.centroid2()))
        })
    };
    if items.len() < PARALLEL_BINNING {
        return fold(items);
    }
    items.par_chunks(PARALLEL_BINNING / 2).map(fold).reduce(
        || (Box4::EMPTY, Box4::EMPTY),
        |a, b| (a.0.union(b.0), a.1.union(b.1)),
    )
}

/// Ranges at least this long are bounded and binned in parallel chunks.
const PARALLEL_BINNING: usize = 1 << 15;

/// Where a subtree's items sit and what they span.
struct Range {
    start: usize,
    depth: usize,
    bounds: Box4,
    /// Box of the doubled centroids.
    centroids: Box4,
}

fn build_range(items: &mut [Item], r: Range, cost: LeafCost) -> Built {
    let count = items.len();
    let leaf = Built::Leaf {
        bounds: r.bounds.aabb(),
        start: r.start,
        count,
        cost: r.bounds.area() * cost.of(count),
    };
    if count == 1 {
        return leaf;
    }
    let binning = Binning::new(&r.centroids, count);
    let split = if r.depth < SAH_DEPTH {
        sah_split(items, &r.bounds, &binning, cost)
    } else {
        None
    };
    let widest = (r.centroids.max - r.centroids.min)
        .truncate()
        .max_position();
    let sides = match split {
        Some(Decision::Leaf) => return leaf,
        Some(Decision::Split(axis, bin)) => {
            let left = binning.below(axis, bin);
            let (mid, sides) = partition(items, |it| left(it.centroid2()));
            if mid == 0 || mid == count {
                median_split(items, widest)
            } else {
                (mid, sides)
            }
        }
        None if count <= MAX_LEAF => return leaf,
        None => median_split(items, widest),
    };
    let (mid, [(lb, lc), (rb, rc)]) = sides;
    let (left, right) = items.split_at_mut(mid);
    let depth = r.depth + 1;
    let lr = Range {
        start: r.start,
        depth,
        bounds: lb,
        centroids: lc,
    };
    let rr = Range {
        start: r.start + mid,
        depth,
        bounds: rb,
        centroids: rc,
    };
    let (a, b) = if count >= PARALLEL_THRESHOLD {
        rayon::join(
            || build_range(left, lr, cost),
            || build_range(right, rr, cost),
        )
    } else {
        (build_range(left, lr, cost), build_range(right, rr, cost))
    };
    Built::interior(r.bounds, a, b)
}

enum Decision {
    Leaf,
    /// Split on `axis`: bins below the index go left.
    Split(usize, usize),
}

/// Centroid to bin along each axis: a multiplication by a precomputed
/// scale (zero on axes where all centroids coincide).
struct Binning {
    lo: Vec4,
    scale: Vec4,
    /// Bins in use: at most `BINS`, fewer for small ranges (whose sweeps
    /// would otherwise cost more than their binning).
    bins: usize,
}

impl Binning {
    fn new(centroids: &Box4, count: usize) -> Binning {
        let bins = count.clamp(2, BINS);
        let e = (centroids.max - centroids.min).truncate();
        let scale = Vec3::select(e.cmpgt(Vec3::ZERO), bins as f32 / e, Vec3::ZERO);
        Binning {
            lo: centroids.min,
            scale: scale.extend(0.0),
            bins,
        }
    }

    /// The bin of `c` on each axis. `c >= lo` lane by lane (`lo` is the
    /// minimum over all centroids) and the scale is finite and at most
    /// BINS / extent, so every lane is finite and in [0, BINS] (plus
    /// rounding). Clamped to the last bin before truncating, which gives
    /// the same integers as clamping after (the bound is whole), so that
    /// all lanes convert at once.
    #[inline]
    fn bins(&self, c: Vec4) -> [usize; 3] {
        let b = ((c - self.lo) * self.scale).min(Vec4::splat((self.bins - 1) as f32));
        let b = truncate_lanes(b);
        // `& (BINS - 1)` changes nothing (every lane is below BINS) but
        // lets the compiler drop the bounds checks of the bin arrays.
        [0, 1, 2].map(|a| b[a] as usize & (BINS - 1))
    }

    /// Whether a centroid's bin on `axis` is below `bin` (`1..bins`), as
    /// `bins` would place it: the scaled coordinate against the bin's
    /// start, without converting it (`trunc(x) < k` exactly when `x < k`
    /// for `x >= 0` and whole `k`; the clamp to the last bin cannot change
    /// the answer, as `bin` is at most the last bin).
    fn below(&self, axis: usize, bin: usize) -> impl Fn(Vec4) -> bool {
        let (lo, scale, start) = (self.lo, self.scale, Vec4::splat(bin as f32));
        move |c| ((c - lo) * scale).cmplt(start).bitmask() >> axis & 1 == 1
    }
}

const _: () = assert!(BINS.is_power_of_two());

/// Per axis and bin: the box of the items binned there; per bin, the
/// counts of the three axes as the lanes of one vector (lane 3 unused),
/// which the SAH sweeps add and compare lane by lane.
#[derive(Clone, Copy)]
struct Bins {
    bounds: [[Box4; BINS]; 3],
    counts: [Counts; BINS],
}

impl Bins {
    const EMPTY: Bins = Bins {
        bounds: [[Box4::EMPTY; BINS]; 3],
        counts: [Counts([0; 4]); BINS],
    };

    #[inline(always)]
    fn add(&mut self, it: &Item, binning: &Binning) {
        let b = binning.bins(it.centroid2());
        let item = Box4::of(it);
        for (axis, &bin) in b.iter().enumerate() {
            self.bounds[axis][bin] = self.bounds[axis][bin].union(item);
            self.counts[bin].0[axis] += 1;
        }
    }

    fn merge(&mut self, o: &Bins) {
        for bin in 0..BINS {
            for axis in 0..3 {
                self.bounds[axis][bin] = self.bounds[axis][bin].union(o.bounds[axis][bin]);
            }
            self.counts[bin] = self.counts[bin].add(o.counts[bin]);
        }
    }
}

/// Ranges at least this long are binned into two sets of bins, even and
/// odd items apart, merged at the end: consecutive items often fall into
/// the same bins, and one set would make each update wait for the last.
const INTERLEAVED_BINNING: usize = 256;

/// Adds `items` to `bins` (filled in place: a returned set would be
/// copied, and for small ranges that copy costs as much as the binning).
fn bin_items(items: &[Item], binning: &Binning, bins: &mut Bins) {
    if items.len() < INTERLEAVED_BINNING {
        for it in items {
            bins.add(it, binning);
        }
        return;
    }
    let mut odd = Bins::EMPTY;
    let pairs = items.chunks_exact(2);
    for it in pairs.remainder() {
        bins.add(it, binning);
    }
    for pair in pairs {
        bins.add(&pair[0], binning);
        odd.add(&pair[1], binning);
    }
    bins.merge(&odd);
}

/// The cheapest binned SAH split over the three axes (binned in one pass
/// over the items), or `Leaf` when no split beats a leaf; `None` when all
/// centroids coincide.
fn sah_split(items: &[Item], bounds: &Box4, binning: &Binning, leaf: LeafCost) -> Option<Decision> {
    let mut bins = Bins::EMPTY;
    if items.len() < PARALLEL_BINNING {
        bin_items(items, binning, &mut bins);
    } else {
        bins = items
            .par_chunks(PARALLEL_BINNING / 2)
            .map(|chunk| {
                let mut part = Bins::EMPTY;
                bin_items(chunk, binning, &mut part);
                part
            })
            .reduce_with(|mut a, b| {
                a.merge(&b);
                a
            })?;
    }
    // Both sweeps take the three axes side by side, each bin's areas,
    // counts and costs in the lanes of one vector: an area is a chain of
    // dependent operations, paid once per bin instead of once per bin and
    // axis. The lanes are the scalar operations in the same order (the
    // same bits), and the costs are then compared in the order of a sweep
    // axis by axis, so ties go the same way.
    let nb = binning.bins;
    let mut right_area = [Vec4::ZERO; BINS];
    let mut right_n = [Counts::default(); BINS];
    let mut acc = [Box4::EMPTY; 3];
    let mut n = Counts::default();
    for i in (1..nb).rev() {
        for (axis, a) in acc.iter_mut().enumerate() {
            *a = a.union(bins.bounds[axis][i]);
        }
        n = n.add(bins.counts[i]);
        right_area[i] = Box4::areas(&acc);
        right_n[i] = n;
    }
    let mut costs = [Vec4::ZERO; BINS];
    // Lane `axis` of `valid[i]`: both sides of the split before bin `i`
    // hold items, and the axis is binned at all.
    let mut valid = [BVec4A::FALSE; BINS];
    let binned = binning.scale.cmpne(Vec4::ZERO);
    let mut lanes = LaneBest::NONE;
    let mut left = [Box4::EMPTY; 3];
    let mut left_n = Counts::default();
    for i in 1..nb {
        for (axis, l) in left.iter_mut().enumerate() {
            *l = l.union(bins.bounds[axis][i - 1]);
        }
        left_n = left_n.add(bins.counts[i - 1]);
        let left_area = Box4::areas(&left);
        valid[i] = binned & left_n.positive() & right_n[i].positive();
        costs[i] = left_area * leaf.of_lanes(left_n) + right_area[i] * leaf.of_lanes(right_n[i]);
        lanes.offer(costs[i], valid[i], i);
    }
    let best = if lanes.saw_nan() {
        cheapest_in_order(&costs[..nb], &valid[..nb])
    } else {
        lanes.best()
    };
    let (cost, axis, bin) = best?;
    let parent = bounds.area();
    let split_cost = TRAVERSAL_COST + if parent > 0.0 { cost / parent } else { 0.0 };
    if items.len() <= MAX_LEAF && split_cost >= leaf.of(items.len()) {
        Some(Decision::Leaf)
    } else {
        Some(Decision::Split(axis, bin))
    }
}

/// The cheapest split of each axis so far, lane by lane: its cost and its
/// bin (a float lane, exact for bins below 2^24), the first of equal costs
/// kept, as the sweep in bin order keeps it.
struct LaneBest {
    cost: Vec4,
    bin: Vec4,
    found: BVec4A,
    nan: BVec4A,
}

impl LaneBest {
    const NONE: LaneBest = LaneBest {
        cost: Vec4::INFINITY,
        bin: Vec4::ZERO,
        found: BVec4A::FALSE,
        nan: BVec4A::FALSE,
    };

    /// Bin `i`'s costs, lanes outside `valid` ignored.
    #[inline(always)]
    fn offer(&mut self, cost: Vec4, valid: BVec4A, i: usize) {
        let take = valid & (cost.cmplt(self.cost) | !self.found);
        self.cost = Vec4::select(take, cost, self.cost);
        self.bin = Vec4::select(take, Vec4::splat(i as f32), self.bin);
        self.found |= take;
        self.nan |= valid & cost.is_nan_mask();
    }

    /// Whether a valid cost was NaN: then `cheapest_in_order` must decide
    /// (its answer is a minimum, which the lanes can find apart, only
    /// when no cost is NaN).
    fn saw_nan(&self) -> bool {
        self.nan.any()
    }

    /// `(cost, axis, bin)` of the cheapest split, ties going to the lower
    /// axis and then the lower bin (`None`: no valid split):
    /// `cheapest_in_order`'s answer unless `saw_nan`.
    fn best(&self) -> Option<(f32, usize, usize)> {
        let found = self.found.bitmask();
        let mut best: Option<(f32, usize, usize)> = None;
        for axis in (0..3).filter(|a| found >> a & 1 == 1) {
            let cost = self.cost[axis];
            if best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, axis, self.bin[axis] as usize));
            }
        }
        best
    }
}

/// The first cheapest valid split, axis by axis and bin by bin, a later
/// one taken only when the best so far is not at most its cost (NaN costs
/// are compared as they fall).
fn cheapest_in_order(costs: &[Vec4], valid: &[BVec4A]) -> Option<(f32, usize, usize)> {
    let mut best: Option<(f32, usize, usize)> = None;
    for axis in 0..3 {
        for (i, (cost, valid)) in costs.iter().zip(valid).enumerate().skip(1) {
            if !valid.test(axis) {
                continue;
            }
            match best {
                Some((c, _, _)) if c <= cost[axis] => {}
                _ => best = Some((cost[axis], axis, i)),
            }
        }
    }
    best
}

/// The split point and each side's (bounds, centroid bounds).
type Sides = (usize, [(Box4, Box4); 2]);

/// Reorders `items` so those with `left(item)` come first, bounding both
/// sides on the way (in registers: a side chosen by index would go
/// through memory, each item waiting for the previous one's store).
fn partition(items: &mut [Item], left: impl Fn(&Item) -> bool) -> Sides {
    let mut l = (Box4::EMPTY, Box4::EMPTY);
    let mut r = (Box4::EMPTY, Box4::EMPTY);
    let mut mid = 0;
    for i in 0..items.len() {
        let it = items[i];
        if left(&it) {
            l = (l.0.union(Box4::of(&it)), l.1.grow(it.centroid2()));
            items[i] = items[mid];
            items[mid] = it;
            mid += 1;
        } else {
            r = (r.0.union(Box4::of(&it)), r.1.grow(it.centroid2()));
        }
    }
    (mid, [l, r])
}

/// Splits at the median centroid along `axis` (by index when all
/// centroids coincide).
fn median_split(items: &mut [Item], axis: usize) -> Sides {
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |a, b| {
        a.centroid2()[axis]
            .total_cmp(&b.centroid2()[axis])
            .then(a.index().cmp(&b.index()))
    });
    let (l, r) = items.split_at(mid);
    (mid, [bounds_of(l), bounds_of(r)])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lane choice of a split against the sequential one it stands
    /// for, on costs drawn from a few values (so ties are common) with
    /// infinities, NaNs and invalid lanes among them.
    #[test]
    fn the_lane_choice_of_a_split_is_the_sequential_choice() {
        let values = [0.0, 1.0, 2.5, 2.5, 7.0, f32::INFINITY, f32::NAN];
        let mut rng = crate::kernels::test_rng::Rng(17);
        let (mut nan_fallbacks, mut splits) = (0, 0);
        for _ in 0..20_000 {
            let nb = 2 + (rng.f(0.0, 15.0) as usize).min(BINS - 2);
            let nan_allowed = rng.f(0.0, 1.0) < 0.2;
            let mut costs = [Vec4::ZERO; BINS];
            let mut valid = [BVec4A::FALSE; BINS];
            let mut lanes = LaneBest::NONE;
            for i in 1..nb {
                let pick = |rng: &mut crate::kernels::test_rng::Rng| {
                    let k = rng.f(0.0, values.len() as f32 - 1.0 + nan_allowed as u8 as f32);
                    values[(k as usize).min(values.len() - 1)]
                };
                costs[i] = Vec4::new(pick(&mut rng), pick(&mut rng), pick(&mut rng), 0.0);
                let on = [0, 1, 2].map(|_| rng.f(0.0, 1.0) < 0.8);
                valid[i] = BVec4A::new(on[0], on[1], on[2], false);
                lanes.offer(costs[i], valid[i], i);
            }
            let sequential = cheapest_in_order(&costs[..nb], &valid[..nb]);
            if lanes.saw_nan() {
                nan_fallbacks += 1;
            } else {
                let best = lanes.best();
                let bits = |b: Option<(f32, usize, usize)>| b.map(|(c, a, i)| (c.to_bits(), a, i));
                assert_eq!(bits(best), bits(sequential), "{costs:?} {valid:?}");
                splits += best.is_some() as usize;
            }
        }
        assert!(
            nan_fallbacks > 100 && splits > 10_000,
            "{nan_fallbacks} {splits}"
        );
    }

    #[test]
    fn leaf_cost_counts_started_blocks() {
        let eights = LeafCost {
            block: 8,
            block_cost: 2.0,
        };
        let costs: Vec<f32> = [0, 1, 8, 9, 16, 17].map(|n| eights.of(n)).to_vec();
        assert_eq!(costs, [0.0, 2.0, 2.0, 4.0, 4.0, 6.0]);
        let ones = LeafCost {
            block: 1,
            block_cost: 2.2,
        };
        assert_eq!(ones.of(3), 3.0 * 2.2);
        // A block size that is not a power of two takes the division.
        let threes = LeafCost {
            block: 3,
            block_cost: 1.0,
        };
        assert_eq!([2, 3, 4, 7].map(|n| threes.of(n)), [1.0, 1.0, 2.0, 3.0]);
    }

    #[test]
    fn leaf_costs_of_lanes_are_each_lane_cost_bit_for_bit() {
        let counts = [0i32, 1, 7, 8, 9, 1000, (1 << 24) + 1, 123_456_789];
        for cost in [(8, 2.0), (1, 2.2), (4, 0.3), (3, 1.0)] {
            let leaf = LeafCost {
                block: cost.0,
                block_cost: cost.1,
            };
            for window in counts.windows(4) {
                let lanes = leaf.of_lanes(Counts(window.try_into().unwrap())).to_array();
                let each = [0, 1, 2, 3].map(|k| leaf.of(window[k] as usize).to_bits());
                assert_eq!(lanes.map(f32::to_bits), each, "{window:?} {cost:?}");
            }
        }
    }

    #[test]
    fn the_partition_sends_items_where_the_sweeps_binned_them() {
        // The sweeps bin with `bins`, the partition asks `below`: a
        // disagreement would send items to the wrong side of a split.
        let centroids = Box4 {
            min: Vec4::new(-1.0, 0.0, 1e-6, 0.0),
            max: Vec4::new(3.0, 1e-30, 1e6, 0.0),
        };
        for count in [2, 5, 16, 1000] {
            let binning = Binning::new(&centroids, count);
            let mut x = 0.123_f32;
            for _ in 0..2000 {
                // Points spread over the box, its corners included.
                x = (x * 3.7 + 0.31).fract();
                let t = Vec4::new(x, (x * 7.0).fract(), (x * 13.0).fract(), 0.0);
                let t = Vec4::select(t.cmplt(Vec4::splat(0.05)), Vec4::ZERO, t);
                let t = Vec4::select(t.cmpgt(Vec4::splat(0.95)), Vec4::ONE, t);
                let c = centroids.min + (centroids.max - centroids.min) * t;
                for (axis, bin) in binning.bins(c).into_iter().enumerate() {
                    assert!(bin < binning.bins);
                    for split in 1..binning.bins {
                        let below = binning.below(axis, split)(c);
                        assert_eq!(below, bin < split, "{c:?} {count} {axis} {split}");
                    }
                }
            }
        }
    }

    fn box4(min: [f32; 3], max: [f32; 3]) -> Box4 {
        Box4 {
            min: Vec3::from(min).extend(0.0),
            max: Vec3::from(max).extend(0.0),
        }
    }

    #[test]
    fn three_areas_at_once_are_each_box_area_bit_for_bit() {
        // 1x2x3: 2 (2 + 6 + 3) = 22; a flat box; the empty box; a box
        // inverted on one axis (no area); awkward values for rounding.
        let boxes = [
            box4([0.0; 3], [1.0, 2.0, 3.0]),
            box4([0.5, -1.0, 2.0], [0.5, 3.0, 7.0]),
            Box4::EMPTY,
            box4([0.0, 1.0, 0.0], [1.0, 0.0, 1.0]),
            box4([0.1, 0.2, 0.3], [0.7, 1.1, 1e-3]),
            box4([-1e-7, 1.0 / 3.0, 3.3e5], [1.7, 2.0 / 3.0, 3.3e5 + 0.125]),
        ];
        assert_eq!(boxes[0].area(), 22.0);
        assert_eq!(boxes[1].area(), 0.0 + 2.0 * 4.0 * 5.0);
        for window in [[0, 1, 2], [3, 4, 5], [5, 0, 3], [2, 2, 4]] {
            let three = window.map(|k| boxes[k]);
            let expected = three.map(|b| b.area().to_bits());
            let lanes = Box4::areas(&three).to_array();
            assert_eq!([0, 1, 2].map(|k| lanes[k].to_bits()), expected);
        }
    }
}
