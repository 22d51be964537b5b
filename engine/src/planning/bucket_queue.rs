//! Dial's bucket queue: the planner's queue when every step costs at least some minimum.
//!
//! Costs are sorted into buckets of a fixed width, at most half the cheapest step. Every cell
//! in the current bucket then has its final cost already: a cheaper way to it would come from
//! a cell at least one cheapest step earlier, in an earlier bucket, already expanded. So
//! within a bucket the order does not matter, a push and a pop are one vector operation each,
//! and nothing is sorted. The buckets form a ring as wide as the dearest step.
//!
//! A push into the current bucket or an earlier one (a step cheaper than promised, or a cost
//! so large that float rounding eats the step) breaks that argument: `push` then refuses, and
//! the caller falls back to a heap.

/// Entries are a cost's bits above a cell index; the cost is kept to recognise entries made
/// stale by a later, cheaper push.
#[derive(Debug, Clone, Default)]
pub struct BucketQueue {
    inv_width: f64,
    buckets: Vec<Vec<u64>>,
    /// `buckets.len() - 1`; the length is a power of two.
    mask: u64,
    /// Absolute number of the bucket being emptied.
    current: u64,
    len: usize,
}

/// Rings longer than this are not worth it: the costs are too spread for buckets.
const MAX_BUCKETS: usize = 1 << 16;

impl BucketQueue {
    /// Empties the queue for costs whose steps are at least `min_step` and at most
    /// `max_step`, and puts `index` in it at cost 0. False, and the queue unusable, when no
    /// bucket width fits those steps.
    pub fn start(&mut self, min_step: f64, max_step: f64, index: u32) -> bool {
        let width = min_step / 2.0;
        let count = max_step / width + 2.0;
        if !(width > 0.0 && count.is_finite() && count < MAX_BUCKETS as f64) {
            return false;
        }
        let count = (count as usize + 1).next_power_of_two();
        self.inv_width = 1.0 / width;
        self.buckets
            .resize_with(count.max(self.buckets.len()), Vec::new);
        for b in &mut self.buckets {
            b.clear();
        }
        self.buckets.truncate(count);
        self.mask = count as u64 - 1;
        self.current = 0;
        self.buckets[0].push(u64::from(index));
        self.len = 1;
        true
    }

    /// Empties the queue for steps of `min_step` to `max_step` from seeds of costs up to
    /// `max_seed` (pushed with [`BucketQueue::seed`]). False, and the queue unusable, when no
    /// bucket width fits.
    pub fn start_seeded(&mut self, min_step: f64, max_step: f64, max_seed: f64) -> bool {
        if !self.start(min_step, max_step + max_seed.max(0.0), 0) {
            return false;
        }
        self.buckets[0].clear();
        self.len = 0;
        true
    }

    /// Adds a seed `index` at `cost` before the first pop; false (and nothing added) past the
    /// ring.
    pub fn seed(&mut self, cost: f32, index: u32) -> bool {
        let bucket = (f64::from(cost) * self.inv_width) as u64;
        let usable = cost.is_finite() && cost >= 0.0;
        if !usable || bucket < self.current || bucket - self.current > self.mask {
            return false;
        }
        self.buckets[(bucket & self.mask) as usize]
            .push((u64::from(cost.to_bits()) << 32) | u64::from(index));
        self.len += 1;
        true
    }

    /// Adds `index` at `cost`; false (and nothing added) when the cost falls in the current
    /// bucket or before it, or past the ring.
    #[inline]
    pub fn push(&mut self, cost: f32, index: u32) -> bool {
        let bucket = (f64::from(cost) * self.inv_width) as u64;
        if bucket <= self.current || bucket - self.current > self.mask {
            return false;
        }
        self.buckets[(bucket & self.mask) as usize]
            .push((u64::from(cost.to_bits()) << 32) | u64::from(index));
        self.len += 1;
        true
    }

    /// Below this cost a float's rounding is at most a sixteenth of a bucket, so no push from
    /// a cell this cheap is refused, and once popped such a cell is final: anything pushed
    /// later lands a bucket or more above it.
    pub fn exact_below(&self) -> f64 {
        // A cost's unit in the last place is 2^-23 of it; 2^19 buckets keep it below 1/16.
        f64::from(1u32 << 19) / self.inv_width
    }

    /// An entry of the lowest non-empty bucket, as (cost, index).
    #[inline]
    pub fn pop(&mut self) -> Option<(f32, u32)> {
        if self.len == 0 {
            return None;
        }
        loop {
            if let Some(e) = self.buckets[(self.current & self.mask) as usize].pop() {
                self.len -= 1;
                return Some((f32::from_bits((e >> 32) as u32), e as u32));
            }
            self.current += 1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pops_bucket_by_bucket_and_refuses_what_would_break_the_order() {
        let mut q = BucketQueue::default();
        assert!(q.start(1.0, 3.0, 7));
        assert_eq!(q.pop(), Some((0.0, 7)));
        // Buckets are 0.5 wide; the current one is bucket 0.
        assert!(!q.push(0.4, 1), "the current bucket");
        assert!(q.push(1.2, 2));
        assert!(q.push(0.6, 3));
        assert!(q.push(3.1, 4));
        assert!(!q.push(100.0, 5), "past the ring");
        assert_eq!(q.pop(), Some((0.6, 3)));
        assert!(!q.push(0.9, 6), "now the current bucket");
        assert_eq!(q.pop(), Some((1.2, 2)));
        assert_eq!(q.pop(), Some((3.1, 4)));
        assert_eq!(q.pop(), None);
        assert!(q.start(1.0, 3.0, 9), "reusable");
        assert_eq!(q.pop(), Some((0.0, 9)));
        assert_eq!(q.pop(), None);
    }

    #[test]
    fn unusable_step_bounds_are_refused() {
        let mut q = BucketQueue::default();
        assert!(!q.start(0.0, 1.0, 0));
        assert!(!q.start(1.0, f64::INFINITY, 0));
        assert!(!q.start(1e-9, 1.0, 0));
        assert!(!q.start(f64::NAN, 1.0, 0));
    }

    #[test]
    fn seeds_go_in_at_any_cost_up_to_the_ring_and_pop_in_bucket_order() {
        let mut q = BucketQueue::default();
        assert!(q.start_seeded(1.0, 3.0, 10.0));
        assert!(q.seed(0.0, 1));
        assert!(q.seed(7.3, 2));
        assert!(q.seed(0.2, 3));
        assert!(!q.seed(-1.0, 4));
        assert!(!q.seed(1e6, 5), "past the ring");
        let mut popped = vec![];
        while let Some((_, i)) = q.pop() {
            popped.push(i);
        }
        // Bucket 0 holds 1 and 3 (in any order), then 2.
        assert_eq!(popped.len(), 3);
        assert_eq!(popped[2], 2);
    }
}
