//! Merging rooms: a union-find over room labels, and relabelling the cells once all merges
//! are known. The lower label of a merged pair survives, so labels stay in `1..` with gaps
//! where rooms were merged away.

pub(super) struct RoomMerges {
    parent: Vec<u32>,
    merged: bool,
}

impl RoomMerges {
    /// For the labels present in `labels` (0 is no room).
    pub(super) fn new(labels: &[u32]) -> Self {
        let max_label = labels.iter().copied().max().unwrap_or(0);
        Self {
            parent: (0..=max_label).collect(),
            merged: false,
        }
    }

    /// Rooms `a` and `b` are one.
    pub(super) fn merge(&mut self, a: u32, b: u32) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.parent[a.max(b) as usize] = a.min(b);
            self.merged = true;
        }
    }

    /// Relabels `labels` with the merges; whether there were any.
    pub(super) fn apply(mut self, labels: &mut [u32]) -> bool {
        if self.merged {
            for l in labels.iter_mut() {
                if *l != 0 {
                    *l = self.find(*l);
                }
            }
        }
        self.merged
    }

    pub(super) fn find(&mut self, mut i: u32) -> u32 {
        while self.parent[i as usize] != i {
            self.parent[i as usize] = self.parent[self.parent[i as usize] as usize];
            i = self.parent[i as usize];
        }
        i
    }
}
