//! Dijkstra's queues, shared by the travel map and the coarse copy's passes: a bucket queue
//! (`bucket_queue.rs`) where the steps allow it, a binary heap where it must refuse an
//! entry, behind one trait so that one loop serves both.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::planning::bucket_queue::BucketQueue;

/// A heap entry: the cost's bits above the index. Costs are finite and not negative, so their
/// bits order as the costs do, and the key orders by cost, then by index: a deterministic
/// order, one integer compare.
#[inline]
pub fn key(cost: f32, index: usize) -> u64 {
    (u64::from(cost.to_bits()) << 32) | index as u64
}

/// Pops the cell (or block) to expand next, as (cost, index).
pub trait DijkstraQueue {
    /// False when the queue can not keep its order with this entry.
    fn push(&mut self, cost: f32, index: usize) -> bool;
    fn pop(&mut self) -> Option<(f32, usize)>;
    /// A cell popped at a lower cost is settled: nothing popped later changes its cost or
    /// parent, and no push before it was refused.
    fn settles_below(&self) -> f32;
}

/// Pops in exact (cost, index) order.
#[derive(Debug)]
pub struct Heap<'a>(pub &'a mut BinaryHeap<Reverse<u64>>);

impl DijkstraQueue for Heap<'_> {
    #[inline]
    fn push(&mut self, cost: f32, index: usize) -> bool {
        self.0.push(Reverse(key(cost, index)));
        true
    }

    #[inline]
    fn pop(&mut self) -> Option<(f32, usize)> {
        let Reverse(k) = self.0.pop()?;
        Some((
            f32::from_bits((k >> 32) as u32),
            (k & u64::from(u32::MAX)) as usize,
        ))
    }

    fn settles_below(&self) -> f32 {
        f32::INFINITY
    }
}

/// Pops by buckets of cost, in any order within one (see [`BucketQueue`]).
#[derive(Debug)]
pub struct Buckets<'a>(pub &'a mut BucketQueue);

impl DijkstraQueue for Buckets<'_> {
    #[inline]
    fn push(&mut self, cost: f32, index: usize) -> bool {
        self.0.push(cost, index as u32)
    }

    #[inline]
    fn pop(&mut self) -> Option<(f32, usize)> {
        self.0.pop().map(|(c, i)| (c, i as usize))
    }

    fn settles_below(&self) -> f32 {
        self.0.exact_below() as f32
    }
}

/// Both queues' memory, kept between passes.
#[derive(Debug, Clone, Default)]
pub struct Queues {
    pub buckets: BucketQueue,
    pub heap: BinaryHeap<Reverse<u64>>,
}
