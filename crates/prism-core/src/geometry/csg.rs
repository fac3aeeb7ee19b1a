//! Constructive solid geometry on closed operands by interval
//! classification along the ray (SPEC 2).
//!
//! Every operand reports all crossings of the whole line, sorted, each
//! marked entering or leaving (a closed surface seen from `t = -∞` starts
//! outside). An operator merges its operands' crossings and sweeps them,
//! counting how many operands the point is inside; wherever the operator's
//! own inside/outside state changes, that crossing is one of its surface
//! crossings. Crossings at exactly equal `t` are applied together, so
//! coincident faces (two boxes sharing a face) leave no sliver. Surfaces of
//! subtracted operands have their normals flipped (the flip composes through
//! nested differences).

use super::solid::{Crossing, Solid, WorldSurface};
use super::Aabb;
use crate::scene::CsgOp;
use glam::DVec3;

/// Crossings one operator keeps per ray: more than this along one line are
/// dropped from the far end (only the nearest ones matter for hits).
const CAPACITY: usize = 32;

#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Event {
    pub t: f64,
    pub leaf: u32,
    pub part: u8,
    pub enter: bool,
    /// Which operand of the operator being evaluated it came from.
    source: u16,
}

#[derive(Clone, Copy)]
pub struct Events {
    len: usize,
    items: [Event; CAPACITY],
}

impl Default for Events {
    fn default() -> Events {
        Events {
            len: 0,
            items: [Event::default(); CAPACITY],
        }
    }
}

impl Events {
    pub fn as_slice(&self) -> &[Event] {
        &self.items[..self.len]
    }

    fn push(&mut self, e: Event) {
        if self.len < CAPACITY {
            self.items[self.len] = e;
            self.len += 1;
        }
    }

    /// Inserts keeping `t` order (stable for equal `t`); when full, the
    /// farthest crossing is dropped.
    fn insert_sorted(&mut self, e: Event) {
        if self.len == CAPACITY {
            if e.t >= self.items[CAPACITY - 1].t {
                return;
            }
            self.len -= 1;
        }
        let mut i = self.len;
        while i > 0 && self.items[i - 1].t > e.t {
            self.items[i] = self.items[i - 1];
            i -= 1;
        }
        self.items[i] = e;
        self.len += 1;
    }
}

#[derive(Clone, Debug)]
pub struct Leaf {
    pub solid: Solid,
    /// The surface faces into the result (a subtracted operand).
    pub flip: bool,
}

#[derive(Clone, Debug)]
pub enum CsgNode {
    Leaf(u32),
    Op {
        op: CsgOp,
        /// Range in `Csg::operands`.
        first: u32,
        count: u32,
    },
}

#[derive(Clone, Debug, Default)]
pub struct Csg {
    pub leaves: Vec<Leaf>,
    pub nodes: Vec<CsgNode>,
    pub operands: Vec<u32>,
    pub root: u32,
}

impl Csg {
    pub fn bounds(&self) -> Aabb {
        self.leaves
            .iter()
            .map(|l| l.solid.bounds())
            .fold(Aabb::EMPTY, Aabb::union)
    }

    pub fn memory_bytes(&self) -> usize {
        self.leaves.capacity() * std::mem::size_of::<Leaf>()
            + self.nodes.capacity() * std::mem::size_of::<CsgNode>()
            + self.operands.capacity() * 4
    }

    /// The crossings of the whole line `o + t·d` with the solid, sorted.
    pub fn events(&self, o: DVec3, d: DVec3) -> Events {
        let mut out = Events::default();
        if !self.nodes.is_empty() {
            self.node_events(self.root, o, d, &mut out);
        }
        out
    }

    fn node_events(&self, node: u32, o: DVec3, d: DVec3, out: &mut Events) {
        match self.nodes[node as usize] {
            CsgNode::Leaf(leaf) => {
                let crossings = self.leaves[leaf as usize].solid.crossings(o, d);
                for (i, c) in crossings.as_slice().iter().enumerate() {
                    out.push(Event {
                        t: c.t,
                        leaf,
                        part: c.part,
                        enter: i % 2 == 0,
                        source: 0,
                    });
                }
            }
            CsgNode::Op { op, first, count } => {
                let mut merged = Events::default();
                let operands = &self.operands[first as usize..(first + count) as usize];
                for (k, &child) in operands.iter().enumerate() {
                    let mut own = Events::default();
                    self.node_events(child, o, d, &mut own);
                    for e in own.as_slice() {
                        merged.insert_sorted(Event {
                            source: k as u16,
                            ..*e
                        });
                    }
                }
                sweep(op, count, &merged, out);
            }
        }
    }

    /// World surface of a crossing: the leaf's own, flipped when the leaf
    /// is subtracted.
    pub fn surface(
        &self,
        o: DVec3,
        d: DVec3,
        e: &Event,
        with_uv: impl Fn(u32) -> bool,
    ) -> (WorldSurface, u32) {
        let leaf = &self.leaves[e.leaf as usize];
        let mut s = leaf.solid.surface(
            o,
            d,
            Crossing {
                t: e.t,
                part: e.part,
            },
            with_uv(leaf.solid.material),
        );
        if leaf.flip {
            s.ng = -s.ng;
        }
        (s, leaf.solid.material)
    }

    pub fn material(&self, e: &Event) -> u32 {
        self.leaves[e.leaf as usize].solid.material
    }
}

/// Applies the operator to merged operand crossings: emits the crossings
/// where the result's state changes.
fn sweep(op: CsgOp, operands: u32, merged: &Events, out: &mut Events) {
    let inside = |first: bool, others: u32| match op {
        CsgOp::Union => first || others > 0,
        CsgOp::Intersection => first && others + 1 == operands,
        CsgOp::Difference => first && others == 0,
    };
    let (mut first_in, mut others_in) = (false, 0u32);
    let events = merged.as_slice();
    let mut i = 0;
    while i < events.len() {
        let was = inside(first_in, others_in);
        let t = events[i].t;
        let mut j = i;
        while j < events.len() && events[j].t == t {
            let e = &events[j];
            if e.source == 0 {
                first_in = e.enter;
            } else if e.enter {
                others_in += 1;
            } else {
                others_in = others_in.saturating_sub(1);
            }
            j += 1;
        }
        let now = inside(first_in, others_in);
        if now != was {
            // Report the crossing of an operand that changes the same way
            // as the result (its normal then points the right way).
            let group = &events[i..j];
            let subtracted = |e: &Event| op == CsgOp::Difference && e.source > 0;
            let pick = group
                .iter()
                .find(|e| (e.enter == now) != subtracted(e))
                .unwrap_or(&group[0]);
            out.push(Event {
                enter: now,
                ..*pick
            });
        }
        i = j;
    }
}

/// The first crossing with `t > 0` that is still below `limit` (as f32).
pub fn first_after_zero(events: &Events, limit: f32) -> Option<(f32, Event)> {
    let e = events.as_slice().iter().find(|e| e.t > 0.0)?;
    let t = e.t as f32;
    (t > 0.0 && t < limit).then_some((t, *e))
}
