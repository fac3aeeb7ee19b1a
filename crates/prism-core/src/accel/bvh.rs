//! A bounding volume hierarchy over primitive bounds: binned SAH build
//! (16 bins on each axis), in parallel with rayon for large inputs,
//! flattened depth-first into 32-byte nodes with compact leaves (a range of
//! the primitive order). The traversals only see primitive indices; what a
//! primitive is stays with the caller, so a wider node layout (8-wide SIMD)
//! can replace this one behind the same two traversal functions.

use crate::geometry::{Aabb, Ray};
use glam::{Vec3, Vec3A};

const BINS: usize = 16;
/// Leaves never hold more primitives than this (unless they all share one
/// centroid and the median split cannot separate them either).
const MAX_LEAF: usize = 8;
/// Below this many primitives a subtree is built on the current thread.
const PARALLEL_THRESHOLD: usize = 4096;
/// Beyond this depth splits are object medians, which bounds the depth.
const SAH_DEPTH: usize = 48;
/// Traversal stack size: SAH_DEPTH + log2 of any primitive count, rounded up.
const STACK: usize = 96;
/// Cost of visiting a node relative to intersecting a primitive.
const TRAVERSAL_COST: f32 = 1.0;

/// A flattened node, 32 bytes. Interior nodes have their first child right
/// after them and `offset` = the second child; leaves have `count > 0`
/// primitives starting at `offset` in `Bvh::order`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct Node {
    min: [f32; 3],
    offset: u32,
    max: [f32; 3],
    count: u32,
}

const _: () = assert!(std::mem::size_of::<Node>() == 32);

#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
}

enum Built {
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
    fn bounds(&self) -> Aabb {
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

impl Bvh {
    /// Builds over `bounds[i]` for primitive `i`; empty bounds are left out
    /// (they can never be hit).
    pub fn build(bounds: &[Aabb]) -> Bvh {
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
            return Bvh::default();
        }
        let root = build_range(&mut items, 0, 0);
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * items.len()),
            order: items.iter().map(|it| it.index).collect(),
        };
        bvh.flatten(&root);
        bvh
    }

    fn flatten(&mut self, root: &Built) {
        // Explicit stack: (node, index of its parent waiting for a second
        // child offset, or u32::MAX).
        let mut stack = vec![(root, u32::MAX)];
        while let Some((node, parent)) = stack.pop() {
            let here = self.nodes.len() as u32;
            if parent != u32::MAX {
                self.nodes[parent as usize].offset = here;
            }
            let b = node.bounds();
            let mut flat = Node {
                min: b.min.to_array(),
                offset: 0,
                max: b.max.to_array(),
                count: 0,
            };
            match node {
                Built::Leaf { start, count, .. } => {
                    flat.offset = *start as u32;
                    flat.count = *count as u32;
                    self.nodes.push(flat);
                }
                Built::Interior { children, .. } => {
                    self.nodes.push(flat);
                    // First child is popped first and lands right after us.
                    stack.push((&children.1, here));
                    stack.push((&children.0, u32::MAX));
                }
            }
        }
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node>() + self.order.capacity() * 4
    }

    /// Visits, nearest subtree first, every primitive whose leaf box the ray
    /// meets before the current bound; `visit(prim)` returns the new bound
    /// (the closest hit so far, inclusive, so ties can be decided). Both
    /// children are tested at their parent; the farther one waits on the
    /// stack with its entry distance and is skipped if the bound has since
    /// moved in front of it.
    #[inline]
    pub fn closest(&self, ray: &Ray, t_max: f32, mut visit: impl FnMut(u32) -> f32) {
        let slab = Slab::new(ray);
        let mut bound = t_max;
        match self.nodes.first() {
            Some(root) if slab.enter(root, bound).is_some() => {}
            _ => return,
        }
        let mut stack = [(0u32, 0f32); STACK];
        let mut top = 0;
        let mut at = 0u32;
        loop {
            let node = &self.nodes[at as usize];
            if node.count > 0 {
                let start = node.offset as usize;
                for &prim in &self.order[start..start + node.count as usize] {
                    bound = visit(prim);
                }
            } else {
                let (a, b) = (at + 1, node.offset);
                let ta = slab.enter(&self.nodes[a as usize], bound);
                let tb = slab.enter(&self.nodes[b as usize], bound);
                match (ta, tb) {
                    (Some(ta), Some(tb)) => {
                        let (near, far, t_far) = if tb < ta { (b, a, ta) } else { (a, b, tb) };
                        if top < STACK {
                            stack[top] = (far, t_far);
                            top += 1;
                        }
                        at = near;
                        continue;
                    }
                    (Some(_), None) => {
                        at = a;
                        continue;
                    }
                    (None, Some(_)) => {
                        at = b;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            loop {
                if top == 0 {
                    return;
                }
                top -= 1;
                let (next, t_enter) = stack[top];
                if t_enter <= bound {
                    at = next;
                    break;
                }
            }
        }
    }

    /// Visits every primitive whose leaf box the ray meets on `(0, t_max)`
    /// until `visit(prim)` returns `true` (stop).
    #[inline]
    pub fn any(&self, ray: &Ray, t_max: f32, mut visit: impl FnMut(u32) -> bool) {
        let slab = Slab::new(ray);
        let mut stack = [0u32; STACK];
        let mut top = 0;
        let mut at = 0u32;
        if self.nodes.is_empty() {
            return;
        }
        loop {
            let node = &self.nodes[at as usize];
            if slab.hits(node, t_max) {
                if node.count > 0 {
                    let start = node.offset as usize;
                    for &prim in &self.order[start..start + node.count as usize] {
                        if visit(prim) {
                            return;
                        }
                    }
                } else if top < STACK {
                    stack[top] = node.offset;
                    top += 1;
                    at += 1;
                    continue;
                }
            }
            if top == 0 {
                return;
            }
            top -= 1;
            at = stack[top];
        }
    }
}

/// The ray prepared for slab tests (16-byte SIMD vectors).
struct Slab {
    origin: Vec3A,
    inv_dir: Vec3A,
}

/// Widens the far slab distance by 2γ(3) (pbrt-v4 6.8.2) so rounding never
/// culls a box the ray touches.
const FAR_SCALE: f32 = 1.0 + 2.0 * 3.0 * f32::EPSILON * 0.5 / (1.0 - 3.0 * f32::EPSILON * 0.5);

impl Slab {
    fn new(ray: &Ray) -> Slab {
        Slab {
            origin: ray.origin.into(),
            inv_dir: Vec3A::from(ray.dir).recip(),
        }
    }

    #[inline]
    fn hits(&self, node: &Node, t_max: f32) -> bool {
        self.enter(node, t_max).is_some()
    }

    /// Where the ray enters the node's box on `[0, t_max]`, if it does.
    #[inline]
    fn enter(&self, node: &Node, t_max: f32) -> Option<f32> {
        let t0 = (Vec3A::from_array(node.min) - self.origin) * self.inv_dir;
        let t1 = (Vec3A::from_array(node.max) - self.origin) * self.inv_dir;
        let near = t0.min(t1).max_element().max(0.0);
        let far = t0.max(t1).min_element().min(t_max) * FAR_SCALE;
        (near <= far).then_some(near)
    }
}

fn build_range(items: &mut [Item], start: usize, depth: usize) -> Built {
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
        sah_split(items, &bounds, &centroids)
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
            || build_range(left, start, depth + 1),
            || build_range(right, start + mid, depth + 1),
        )
    } else {
        (
            build_range(left, start, depth + 1),
            build_range(right, start + mid, depth + 1),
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
fn sah_split(items: &[Item], bounds: &Aabb, centroids: &Aabb) -> Option<Decision> {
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
            let cost = area(&left) * left_n as f32 + right_area[i] * right_n[i] as f32;
            match best {
                Some((c, _, _)) if c <= cost => {}
                _ => best = Some((cost, axis, i)),
            }
        }
    }
    let (cost, axis, bin) = best?;
    let parent = area(bounds);
    let split_cost = TRAVERSAL_COST + if parent > 0.0 { cost / parent } else { 0.0 };
    if items.len() <= MAX_LEAF && split_cost >= items.len() as f32 {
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

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box(at: Vec3) -> Aabb {
        Aabb {
            min: at - Vec3::splat(0.5),
            max: at + Vec3::splat(0.5),
        }
    }

    fn visited_closest(bvh: &Bvh, ray: &Ray) -> Vec<u32> {
        let mut v = Vec::new();
        bvh.closest(ray, f32::INFINITY, |p| {
            v.push(p);
            f32::INFINITY
        });
        v.sort();
        v
    }

    #[test]
    fn every_primitive_sits_in_exactly_one_leaf() {
        let boxes: Vec<Aabb> = (0..1000)
            .map(|i| {
                unit_box(Vec3::new(
                    (i % 10) as f32 * 2.0,
                    (i / 10 % 10) as f32 * 2.0,
                    (i / 100) as f32 * 2.0,
                ))
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        let mut seen = bvh.order.clone();
        seen.sort();
        assert_eq!(seen, (0..1000).collect::<Vec<u32>>());
        let leaves: usize = bvh.nodes.iter().map(|n| n.count as usize).sum();
        assert_eq!(leaves, 1000);
        assert!(bvh.nodes.iter().all(|n| n.count as usize <= MAX_LEAF));
    }

    #[test]
    fn a_ray_visits_the_boxes_it_crosses() {
        let boxes: Vec<Aabb> = (0..100)
            .map(|i| unit_box(Vec3::new(i as f32 * 2.0, 0.0, 0.0)))
            .collect();
        let bvh = Bvh::build(&boxes);
        let along = Ray::new(Vec3::new(-5.0, 0.0, 0.0), Vec3::X);
        assert_eq!(
            visited_closest(&bvh, &along),
            (0..100).collect::<Vec<u32>>()
        );
        let across = Ray::new(Vec3::new(20.0, -5.0, 0.0), Vec3::Y);
        assert_eq!(visited_closest(&bvh, &across), vec![10]);
        let mut any = Vec::new();
        bvh.any(&across, f32::INFINITY, |p| {
            any.push(p);
            false
        });
        assert_eq!(any, vec![10]);
        let miss = Ray::new(Vec3::new(20.0, 5.0, 0.0), Vec3::Y);
        assert!(visited_closest(&bvh, &miss).is_empty());
    }

    #[test]
    fn identical_centroids_still_give_bounded_leaves() {
        let boxes = vec![unit_box(Vec3::ZERO); 100];
        let bvh = Bvh::build(&boxes);
        assert!(bvh.nodes.iter().all(|n| n.count as usize <= MAX_LEAF));
        assert_eq!(bvh.order.len(), 100);
    }
}
