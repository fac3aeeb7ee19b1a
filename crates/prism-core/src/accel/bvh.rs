//! The 8-wide BVH: the binary SAH tree collapsed into nodes of up to
//! eight children (spread by least SAH cost, computed during the build) whose boxes are stored as arrays, so
//! one SIMD slab test covers all of them. Leaves are ranges (at most
//! `MAX_LEAF` long) of the primitive order the build returns; what a
//! primitive is stays with the caller's `Visitor`.

pub use super::build::LeafCost;
#[cfg(test)]
use super::build::MAX_LEAF;
use super::build::{build_binary, Built, MAX_DEPTH};
#[cfg(target_arch = "x86_64")]
use crate::kernels::cpu::has_avx2;
use crate::kernels::pages::huge_page_vec;
#[cfg(test)]
use crate::kernels::simd::Portable;
use crate::kernels::simd::{Boxes8, Kernel, RayBoxes, FAR_SCALE, LANES};

/// The kernel of a query when AVX2 is not there: SIMD128 in the browser
/// build (compiled in, every engine has it), else the portable one. The
/// kernels agree bit for bit.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
type Fallback = crate::kernels::simd::Simd128;
#[cfg(not(all(target_arch = "wasm32", target_feature = "simd128")))]
type Fallback = crate::kernels::simd::Portable;
use crate::kernels::{Aabb, Ray};
use rayon::prelude::*;
use std::mem::MaybeUninit;

/// A child reference: a node index, or `LEAF | start << 3 | (count - 1)`.
type Ref = u32;
const LEAF: Ref = 1 << 31;
/// Primitives an order can hold with leaf starts fitting a `Ref`.
pub const MAX_PRIMITIVES: usize = 1 << 28;
/// Each level of a traversal pushes at most seven children.
const STACK: usize = (LANES - 1) * MAX_DEPTH + 1;

fn leaf_ref(start: usize, count: usize) -> Ref {
    LEAF | (start as u32) << 3 | (count as u32 - 1)
}

fn leaf_range(r: Ref) -> (u32, u32) {
    ((r & !LEAF) >> 3, (r & 7) + 1)
}

/// `(start, count)` when `r` is a leaf reference, for `accel::packet`.
pub(super) fn leaf_of(r: u32) -> Option<(u32, u32)> {
    (r & LEAF != 0).then(|| leaf_range(r))
}

/// 256 bytes: the children's boxes (empty slots hold empty boxes and are
/// masked out by `valid`), their references.
#[derive(Clone, Copy, Debug)]
#[repr(C, align(64))]
struct Node {
    boxes: Boxes8,
    child: [Ref; LANES],
    valid: u32,
}

const _: () = assert!(std::mem::size_of::<Node>() == 256);
const _: () = assert!(super::build::WIDTH == LANES);

impl Node {
    /// The node as it reads `offset` places further on in the array: its
    /// children's node references moved as much (leaves and unused lanes
    /// stay).
    fn moved_by(mut self, offset: Ref) -> Node {
        for c in &mut self.child[..self.valid.count_ones() as usize] {
            if *c & LEAF == 0 {
                *c += offset;
            }
        }
        self
    }
}

/// Trees of at least this many primitives collapse their top
/// `PARALLEL_COLLAPSE_LEVELS` levels of wide nodes in parallel.
const PARALLEL_COLLAPSE: usize = 1 << 16;
const PARALLEL_COLLAPSE_LEVELS: usize = 2;

/// Emits the binary subtree `node` as wide nodes at the end of `nodes`
/// and returns its reference; the binary tree is freed as it goes. The
/// order is pre-order: a node, then its children's subtrees in lane order.
/// For the first `levels` levels the children's subtrees are collapsed in
/// parallel, each into a vector of its own, and appended in lane order
/// with their references moved: the same array one thread would write. (A
/// million triangles' tree took 12-18 ms to collapse on one thread, the
/// cold boxes read one by one, and 5-19 ms more to free.)
fn collapse(nodes: &mut Vec<Node>, node: Built, levels: usize) -> Ref {
    if let Built::Leaf { start, count, .. } = node {
        return leaf_ref(start, count);
    }
    let kids = node.wide_children();
    let here = nodes.len();
    let empty = Aabb::EMPTY;
    let mut boxes = Boxes8 {
        b: [[0.0; LANES]; 6],
    };
    for (lane, b) in (0..LANES).map(|i| (i, kids.get(i).map_or(empty, |k| k.bounds()))) {
        for axis in 0..3 {
            boxes.b[2 * axis][lane] = b.min[axis];
            boxes.b[2 * axis + 1][lane] = b.max[axis];
        }
    }
    nodes.push(Node {
        boxes,
        child: [0; LANES],
        valid: (1 << kids.len()) - 1,
    });
    if levels == 0 {
        for (lane, kid) in kids.into_iter().enumerate() {
            nodes[here].child[lane] = collapse(nodes, kid, 0);
        }
    } else {
        let parts: Vec<(Ref, Vec<Node>)> = (kids.into_par_iter())
            .map(|kid| {
                let mut part = Vec::new();
                let r = collapse(&mut part, kid, levels - 1);
                (r, part)
            })
            .collect();
        for (lane, (r, part)) in parts.into_iter().enumerate() {
            let offset = nodes.len() as Ref;
            nodes.extend(part.into_iter().map(|n| n.moved_by(offset)));
            nodes[here].child[lane] = if r & LEAF != 0 { r } else { r + offset };
        }
    }
    here as Ref
}

/// What a query does with the primitives of a leaf: `order[start..start +
/// count]` of the order `Bvh::build` returned. `K` is the SIMD kernel the
/// traversal runs with, for the primitive tests.
pub trait Visitor {
    /// Closest-hit queries: tests the leaf, returns the new bound.
    fn closest<K: Kernel>(&mut self, start: u32, count: u32) -> f32;
    /// Any-hit queries: tests the leaf, returns `true` to stop.
    fn any<K: Kernel>(&mut self, start: u32, count: u32) -> bool;
}

#[derive(Clone, Debug)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// The root: a node, a leaf, or `None` for an empty tree.
    root: Option<Ref>,
    /// The union of the boxes of the primitives the tree holds (empty for
    /// an empty tree).
    bounds: Aabb,
}

impl Default for Bvh {
    fn default() -> Bvh {
        Bvh {
            nodes: Vec::new(),
            root: None,
            bounds: Aabb::EMPTY,
        }
    }
}

impl Bvh {
    /// Builds over `bounds[i]` for primitive `i`; see `build_by`.
    pub fn build(bounds: &[Aabb], cost: LeafCost) -> (Bvh, Vec<u32>) {
        Bvh::build_by(bounds.len(), |i| bounds[i], cost)
    }

    /// Builds over `bound(i)` for primitives `0..count` and returns the
    /// primitive order the leaves index. Empty or non-finite bounds are
    /// left out (they can never be hit); so is everything when there are
    /// more than `MAX_PRIMITIVES` (callers check first).
    pub fn build_by(
        count: usize,
        bound: impl Fn(usize) -> Aabb + Sync,
        cost: LeafCost,
    ) -> (Bvh, Vec<u32>) {
        if count > MAX_PRIMITIVES {
            return (Bvh::default(), Vec::new());
        }
        let Some((root, order)) = build_binary(count, bound, cost) else {
            return (Bvh::default(), Vec::new());
        };
        let mut bvh = Bvh {
            // About one wide node per 40 primitives (leaves of ~7, six
            // children per node); what is not used is given back.
            nodes: huge_page_vec(order.len() / 32 + 1),
            root: None,
            bounds: root.bounds(),
        };
        let levels = if order.len() >= PARALLEL_COLLAPSE {
            PARALLEL_COLLAPSE_LEVELS
        } else {
            0
        };
        bvh.root = Some(collapse(&mut bvh.nodes, root, levels));
        bvh.nodes.shrink_to_fit();
        (bvh, order)
    }

    /// The union of the boxes of the primitives the tree holds: of every
    /// box it was built over when none was left out.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Renumbers the leaves `0, 1, …` in the order of their starts and
    /// returns their former `(start, count)` in that order, so the caller
    /// can give every leaf a block of its own (leaf `k`'s visits then get
    /// `start = k`). A walk in lane order meets the leaves in that order:
    /// a node's children are its binary subtree's parts from left to
    /// right, and a left part's range lies below its right part's.
    pub fn renumber_leaves(&mut self) -> Vec<(u32, u32)> {
        let mut leaves = Vec::new();
        if let Some(root) = self.root {
            self.root = Some(self.renumber_below(root, &mut leaves));
        }
        leaves
    }

    /// `renumber_leaves` for the subtree `r`; returns its new reference.
    fn renumber_below(&mut self, r: Ref, leaves: &mut Vec<(u32, u32)>) -> Ref {
        if r & LEAF != 0 {
            let (start, count) = leaf_range(r);
            debug_assert!(leaves.last().is_none_or(|&(s, c)| s + c <= start));
            leaves.push((start, count));
            return leaf_ref(leaves.len() - 1, count as usize);
        }
        let node = r as usize;
        for lane in 0..self.nodes[node].valid.count_ones() as usize {
            let child = self.nodes[node].child[lane];
            self.nodes[node].child[lane] = self.renumber_below(child, leaves);
        }
        r
    }

    /// The root reference, for `accel::packet`'s traversal.
    pub(super) fn root_ref(&self) -> Option<u32> {
        self.root
    }

    /// A node's child boxes, child references and valid-lane mask, for
    /// `accel::packet`'s traversal (`r` a node reference, not a leaf).
    pub(super) fn node_parts(&self, r: u32) -> (&Boxes8, &[u32; LANES], u32) {
        let n = &self.nodes[r as usize];
        (&n.boxes, &n.child, n.valid)
    }

    pub fn node_count(&self) -> usize {
        self.nodes.len()
    }

    pub fn memory_bytes(&self) -> usize {
        self.nodes.capacity() * std::mem::size_of::<Node>()
    }

    /// Visits, nearest child first, every leaf whose box the ray meets
    /// before the current bound (what `visitor.closest` returned last,
    /// initially `t_max`). Children behind the bound are skipped when
    /// popped.
    #[inline]
    pub fn closest(&self, ray: &Ray, t_max: f32, visitor: &mut impl Visitor) {
        // An empty tree (a world of triangles has no shapes, and the other
        // way round) returns before the call: its frame alone costs more.
        let Some(root) = self.root else { return };
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { self.closest_avx2(root, ray, t_max, visitor) };
        }
        self.closest_with::<Fallback>(root, ray, t_max, visitor)
    }

    /// Visits every leaf the ray meets on `[0, t_max]` until
    /// `visitor.any` returns `true`.
    #[inline]
    pub fn any(&self, ray: &Ray, t_max: f32, visitor: &mut impl Visitor) {
        let Some(root) = self.root else { return };
        #[cfg(target_arch = "x86_64")]
        if has_avx2() {
            // SAFETY: the CPU has AVX2 and FMA.
            return unsafe { self.any_avx2(root, ray, t_max, visitor) };
        }
        self.any_with::<Fallback>(root, ray, t_max, visitor)
    }

    /// The portable traversals, for testing them on machines with AVX2.
    #[cfg(test)]
    pub(crate) fn closest_portable(&self, ray: &Ray, t_max: f32, visitor: &mut impl Visitor) {
        if let Some(root) = self.root {
            self.closest_with::<Portable>(root, ray, t_max, visitor)
        }
    }

    #[cfg(test)]
    pub(crate) fn any_portable(&self, ray: &Ray, t_max: f32, visitor: &mut impl Visitor) {
        if let Some(root) = self.root {
            self.any_with::<Portable>(root, ray, t_max, visitor)
        }
    }

    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA, the features this function is
    /// compiled with: `has_avx2` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn closest_avx2(&self, root: Ref, ray: &Ray, t_max: f32, visitor: &mut impl Visitor) {
        self.closest_with::<crate::kernels::simd::Avx2>(root, ray, t_max, visitor)
    }

    /// # Safety
    ///
    /// The CPU must support AVX2 and FMA, the features this function is
    /// compiled with: `has_avx2` (`is_x86_feature_detected!`) must have
    /// returned `true`.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    unsafe fn any_avx2(&self, root: Ref, ray: &Ray, t_max: f32, visitor: &mut impl Visitor) {
        self.any_with::<crate::kernels::simd::Avx2>(root, ray, t_max, visitor)
    }

    /// Starts loading node `r` (not a leaf), which the traversal has just
    /// put on top of its stack: the next pop often takes it, and by then
    /// its boxes are on their way (a hint only, no effect on results).
    #[inline(always)]
    #[cfg_attr(not(target_arch = "x86_64"), allow(unused_variables))]
    fn prefetch_node(&self, r: Ref) {
        #[cfg(target_arch = "x86_64")]
        if r & LEAF == 0 {
            use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
            let node = self.nodes.as_ptr().wrapping_add(r as usize).cast::<i8>();
            for line in 0..4 {
                // SAFETY: prefetching reads nothing and never faults.
                unsafe { _mm_prefetch::<_MM_HINT_T0>(node.wrapping_add(64 * line)) };
            }
        }
    }

    #[inline(always)]
    fn closest_with<K: Kernel>(
        &self,
        root: Ref,
        ray: &Ray,
        t_max: f32,
        visitor: &mut impl Visitor,
    ) {
        let mut at = root;
        let r = K::ray(&RayBoxes::new(ray.origin, ray.dir));
        let mut bound = t_max;
        let mut slots = stack_slots();
        let mut stack = Stack::<(Ref, f32)>::new(&mut slots);
        loop {
            if at & LEAF != 0 {
                let (start, count) = leaf_range(at);
                bound = visitor.closest::<K>(start, count);
            } else {
                let node = &self.nodes[at as usize];
                let mut near = [0.0; LANES];
                let mut mask = K::boxes(&node.boxes, &r, bound, &mut near) & node.valid;
                if mask != 0 {
                    let first = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    if mask == 0 {
                        at = node.child[first];
                        continue;
                    }
                    let second = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    if mask == 0 {
                        // Two (the common case): the farther one waits.
                        let (a, b) = (node.child[first], node.child[second]);
                        let (ta, tb) = (near[first], near[second]);
                        let (next, far) = if tb < ta { (b, (a, ta)) } else { (a, (b, tb)) };
                        stack.push(far);
                        self.prefetch_node(far.0);
                        at = next;
                        continue;
                    }
                    mask |= 1 << second;
                    // Several: push them farthest first, go to the nearest.
                    let mut hits = [(0, 0.0f32); LANES];
                    hits[0] = (node.child[first], near[first]);
                    let mut n = 1;
                    while mask != 0 {
                        let i = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        hits[n] = (node.child[i], near[i]);
                        n += 1;
                    }
                    sort_far_to_near(&mut hits[..n]);
                    for &h in &hits[..n - 1] {
                        stack.push(h);
                    }
                    self.prefetch_node(hits[n - 2].0);
                    at = hits[n - 1].0;
                    continue;
                }
            }
            loop {
                let Some((next, t_enter)) = stack.pop() else {
                    return;
                };
                // The same slack as the box test: a triangle hit may lie
                // rounding errors outside its box.
                if t_enter <= bound * FAR_SCALE {
                    at = next;
                    break;
                }
            }
        }
    }

    #[inline(always)]
    fn any_with<K: Kernel>(&self, root: Ref, ray: &Ray, t_max: f32, visitor: &mut impl Visitor) {
        let mut at = root;
        let r = K::ray(&RayBoxes::new(ray.origin, ray.dir));
        let mut slots = stack_slots();
        let mut stack = Stack::<Ref>::new(&mut slots);
        loop {
            if at & LEAF != 0 {
                let (start, count) = leaf_range(at);
                if visitor.any::<K>(start, count) {
                    return;
                }
            } else {
                let node = &self.nodes[at as usize];
                let mut near = [0.0; LANES];
                let mut mask = K::boxes(&node.boxes, &r, t_max, &mut near) & node.valid;
                if mask != 0 {
                    // The highest lane next, the others waiting in the
                    // order they come off the stack (highest first): the
                    // order of pushing them all, without the round trip
                    // through the stack for the one taken.
                    let next = 31 - mask.leading_zeros() as usize;
                    mask &= !(1 << next);
                    while mask != 0 {
                        let i = mask.trailing_zeros() as usize;
                        mask &= mask - 1;
                        stack.push(node.child[i]);
                    }
                    at = node.child[next];
                    continue;
                }
            }
            match stack.pop() {
                Some(next) => at = next,
                None => return,
            }
        }
    }
}

/// Insertion sort by entry distance, descending (at most eight entries).
#[inline(always)]
pub(super) fn sort_far_to_near(hits: &mut [(Ref, f32)]) {
    for i in 1..hits.len() {
        let h = hits[i];
        let mut j = i;
        while j > 0 && hits[j - 1].1 < h.1 {
            hits[j] = hits[j - 1];
            j -= 1;
        }
        hits[j] = h;
    }
}

/// The slots of a traversal stack, left uninitialised (zeroing a few
/// kilobytes per ray would cost more than most traversals).
pub(super) type StackSlots<T> = [MaybeUninit<T>; STACK];

/// The uninitialised slots a `Stack` borrows.
#[inline(always)]
pub(super) fn stack_slots<T>() -> StackSlots<T> {
    [const { MaybeUninit::uninit() }; STACK]
}

/// The traversal stack over borrowed slots. Its length is kept apart from
/// the slots so that it lives in a register: inside one struct with them,
/// every push stored it and loaded it back (the compiler cannot tell that a
/// slot written at a run-time index is not the length). It cannot
/// overflow: each of at most `MAX_DEPTH` levels pushes at most seven
/// entries.
pub(super) struct Stack<'s, T: Copy> {
    items: &'s mut StackSlots<T>,
    len: usize,
}

impl<'s, T: Copy> Stack<'s, T> {
    #[inline(always)]
    pub(super) fn new(items: &'s mut StackSlots<T>) -> Self {
        Stack { items, len: 0 }
    }

    #[inline(always)]
    pub(super) fn push(&mut self, v: T) {
        if let Some(slot) = self.items.get_mut(self.len) {
            slot.write(v);
            self.len += 1;
        }
    }

    #[inline(always)]
    pub(super) fn pop(&mut self) -> Option<T> {
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        // SAFETY: every slot below `len` was written by `push`.
        Some(unsafe { self.items[self.len].assume_init() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    const SCALAR: LeafCost = LeafCost {
        block: 1,
        block_cost: 1.0,
    };

    fn unit_box(at: Vec3) -> Aabb {
        Aabb {
            min: at - Vec3::splat(0.5),
            max: at + Vec3::splat(0.5),
        }
    }

    /// Records the primitives of the leaves it is shown.
    struct Record<'a> {
        order: &'a [u32],
        seen: Vec<u32>,
    }

    impl Visitor for Record<'_> {
        fn closest<K: Kernel>(&mut self, start: u32, count: u32) -> f32 {
            let s = start as usize;
            self.seen.extend(&self.order[s..s + count as usize]);
            f32::INFINITY
        }
        fn any<K: Kernel>(&mut self, start: u32, count: u32) -> bool {
            self.closest::<K>(start, count);
            false
        }
    }

    /// (closest, any) visits, sorted, for both kernels (which must agree).
    fn visits(bvh: &Bvh, order: &[u32], ray: &Ray) -> (Vec<u32>, Vec<u32>) {
        let run = |f: &dyn Fn(&mut Record)| {
            let mut r = Record {
                order,
                seen: Vec::new(),
            };
            f(&mut r);
            r.seen.sort();
            r.seen
        };
        let closest = run(&|r| bvh.closest(ray, f32::INFINITY, r));
        let any = run(&|r| bvh.any(ray, f32::INFINITY, r));
        assert_eq!(
            closest,
            run(&|r| bvh.closest_portable(ray, f32::INFINITY, r))
        );
        assert_eq!(any, run(&|r| bvh.any_portable(ray, f32::INFINITY, r)));
        (closest, any)
    }

    fn leaves(bvh: &Bvh) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        let mut todo: Vec<Ref> = bvh.root.into_iter().collect();
        while let Some(r) = todo.pop() {
            if r & LEAF != 0 {
                out.push(leaf_range(r));
            } else {
                let n = &bvh.nodes[r as usize];
                todo.extend(&n.child[..n.valid.count_ones() as usize]);
            }
        }
        out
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
        let (bvh, order) = Bvh::build(&boxes, SCALAR);
        let mut seen = order.clone();
        seen.sort();
        assert_eq!(seen, (0..1000).collect::<Vec<u32>>());
        let mut covered: Vec<u32> = leaves(&bvh).iter().flat_map(|&(s, c)| s..s + c).collect();
        covered.sort();
        assert_eq!(covered, (0..1000).collect::<Vec<u32>>());
        assert!(leaves(&bvh).iter().all(|&(_, c)| c as usize <= MAX_LEAF));
        // Wide nodes, spread by SAH cost: nearly full (1000 leaves need at
        // least 143 nodes of eight; the binary tree has 999).
        assert!(bvh.node_count() < 200, "{}", bvh.node_count());
    }

    /// The parallel collapse writes the array the serial one writes, node
    /// for node and bit for bit.
    #[test]
    fn a_parallel_collapse_is_the_serial_collapse() {
        let mut seed = 7u32;
        let mut coordinate = || {
            seed = seed.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (seed >> 8) as f32 / (1 << 24) as f32 * 100.0
        };
        let boxes: Vec<Aabb> = (0..20_000)
            .map(|_| unit_box(Vec3::new(coordinate(), coordinate(), coordinate())))
            .collect();
        let collapsed = |levels: usize| {
            let (root, order) = build_binary(boxes.len(), |i| boxes[i], SCALAR).unwrap();
            let mut nodes = Vec::new();
            let root = collapse(&mut nodes, root, levels);
            let bits: Vec<(Vec<u32>, [Ref; LANES], u32)> = (nodes.iter())
                .map(|n| {
                    let boxes = n.boxes.b.iter().flatten().map(|x| x.to_bits());
                    (boxes.collect(), n.child, n.valid)
                })
                .collect();
            (root, order, bits)
        };
        let serial = collapsed(0);
        // Three levels of wide nodes and more, so that two in parallel
        // nest and leave serial levels below them.
        assert!(serial.2.len() > 1 + 8 + 64, "{}", serial.2.len());
        for levels in 1..=3 {
            assert!(collapsed(levels) == serial, "{levels} levels");
        }
    }

    #[test]
    fn a_ray_visits_the_boxes_it_crosses() {
        let boxes: Vec<Aabb> = (0..100)
            .map(|i| unit_box(Vec3::new(i as f32 * 2.0, 0.0, 0.0)))
            .collect();
        let (bvh, order) = Bvh::build(&boxes, SCALAR);
        let along = Ray::new(Vec3::new(-5.0, 0.0, 0.0), Vec3::X);
        let all: Vec<u32> = (0..100).collect();
        assert_eq!(visits(&bvh, &order, &along), (all.clone(), all));
        // Leaves hold several boxes: the ones crossed are among them.
        let across = Ray::new(Vec3::new(20.0, -5.0, 0.0), Vec3::Y);
        let (c, a) = visits(&bvh, &order, &across);
        assert!(c.contains(&10) && c.len() <= MAX_LEAF, "{c:?}");
        assert_eq!(c, a);
        // Running exactly along box faces (zero direction components) does
        // not cull: NaN slab distances are ignored.
        let face = Ray::new(Vec3::new(20.5, -5.0, 0.5), Vec3::Y);
        assert!(visits(&bvh, &order, &face).0.contains(&10));
        let miss = Ray::new(Vec3::new(20.0, 5.0, 0.0), Vec3::Y);
        assert_eq!(visits(&bvh, &order, &miss), (vec![], vec![]));
    }

    /// Both traversals, on both kernels, visit every box the ray meets by
    /// exact (f64) arithmetic, with origins near and far from the boxes'
    /// coordinates' zero, boxes touching the origin and zero direction
    /// components, where rounding and the NaN rule of the slab test matter.
    #[test]
    fn traversals_visit_every_box_the_ray_meets() {
        use crate::kernels::test_rng::Rng;
        let mut rng = Rng(0x853C49E6748FEA9B);
        for round in 0..200 {
            let scale = [1.0, 1e3, 1e5][round % 3];
            let centre = rng.vec(-3.0, 3.0) * scale;
            let o = centre + rng.tricky_vec(-0.5, 0.5) * scale * 0.1;
            let boxes: Vec<Aabb> = (0..300)
                .map(|i| {
                    let (a, b) = if i % 10 == 0 {
                        (o, o + rng.vec(-1.0, 1.0) * scale * 1e-3)
                    } else {
                        let a = centre + rng.vec(-1.0, 1.0) * scale;
                        (a, a + rng.vec(-0.1, 0.1) * scale)
                    };
                    Aabb::EMPTY.grow(a).grow(b)
                })
                .collect();
            let (bvh, order) = Bvh::build(&boxes, SCALAR);
            for _ in 0..20 {
                let mut d = rng.tricky_vec(-1.0, 1.0);
                if d == Vec3::ZERO {
                    d = Vec3::X;
                }
                let ray = Ray::new(o, d);
                let met: Vec<u32> = (0..boxes.len() as u32)
                    .filter(|&i| meets(&boxes[i as usize], o, d))
                    .collect();
                let (closest, any) = visits(&bvh, &order, &ray);
                for i in &met {
                    assert!(
                        closest.contains(i) && any.contains(i),
                        "round {round} box {i}"
                    );
                }
            }
        }
    }

    /// The f64 slab test of the ray `o + t·d`, `t ≥ 0`, against `b`.
    fn meets(b: &Aabb, o: Vec3, d: Vec3) -> bool {
        let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
        for a in 0..3 {
            let (o, d) = (o[a] as f64, d[a] as f64);
            let (min, max) = (b.min[a] as f64, b.max[a] as f64);
            if d == 0.0 {
                if o < min || o > max {
                    return false;
                }
                continue;
            }
            let (t0, t1) = ((min - o) / d, (max - o) / d);
            lo = lo.max(t0.min(t1));
            hi = hi.min(t0.max(t1));
        }
        lo <= hi
    }

    #[test]
    fn identical_centroids_still_give_bounded_leaves() {
        let boxes = vec![unit_box(Vec3::ZERO); 100];
        let (bvh, order) = Bvh::build(&boxes, SCALAR);
        assert!(leaves(&bvh).iter().all(|&(_, c)| c as usize <= MAX_LEAF));
        assert_eq!(order.len(), 100);
    }

    #[test]
    fn a_single_primitive_is_a_root_leaf_and_nothing_is_an_empty_tree() {
        let (bvh, order) = Bvh::build(&[unit_box(Vec3::ZERO)], SCALAR);
        assert_eq!((bvh.node_count(), order), (0, vec![0]));
        let ray = Ray::new(Vec3::new(0.0, 0.0, 5.0), Vec3::NEG_Z);
        assert_eq!(visits(&bvh, &[0], &ray).0, vec![0]);
        let (empty, order) = Bvh::build(&[Aabb::EMPTY], SCALAR);
        assert!(empty.root.is_none() && order.is_empty());
        assert_eq!(visits(&empty, &[], &ray).0, Vec::<u32>::new());
    }

    #[test]
    fn renumbered_leaves_count_up_in_order_of_their_old_starts() {
        let boxes: Vec<Aabb> = (0..300)
            .map(|i| unit_box(Vec3::new((i % 17) as f32, (i / 17) as f32 * 3.0, 0.0)))
            .collect();
        let (mut bvh, _) = Bvh::build(
            &boxes,
            LeafCost {
                block: 8,
                block_cost: 2.0,
            },
        );
        let before = leaves(&bvh);
        let old = bvh.renumber_leaves();
        let mut sorted = before.clone();
        sorted.sort();
        assert_eq!(old, sorted);
        // Old ranges tile the order; new starts are the ranks.
        let mut next = 0;
        for &(s, c) in &old {
            assert_eq!(s, next);
            next += c;
        }
        assert_eq!(next, 300);
        let mut after = leaves(&bvh);
        after.sort();
        let ranks: Vec<(u32, u32)> = old
            .iter()
            .enumerate()
            .map(|(k, &(_, c))| (k as u32, c))
            .collect();
        assert_eq!(after, ranks);
    }

    #[test]
    fn leaf_references_round_trip() {
        for (s, c) in [(0, 1), (5, 8), (MAX_PRIMITIVES - 8, 8)] {
            assert_eq!(leaf_range(leaf_ref(s, c)), (s as u32, c as u32));
        }
    }
}
