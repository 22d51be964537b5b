//! A fill-reducing elimination order for the optimiser's sparse Cholesky: minimum degree on
//! the graph of poses (one vertex per 3×3 block). The block Cholesky factors in the order it
//! is given; a pose graph in time order with loop closures fills in along every loop, and
//! eliminating the least-connected pose first keeps the factor close to the graph's size.

use std::collections::BTreeSet;

/// The order in which to eliminate `n` vertices joined by `edges` (pairs of vertex indices,
/// each below `n`): at every step the vertex of least degree (ties: the lowest index, so the
/// order is deterministic), whose neighbours then become a clique.
pub fn minimum_degree(n: usize, edges: impl IntoIterator<Item = (usize, usize)>) -> Vec<usize> {
    // Sorted, deduplicated neighbour lists: merging them is what elimination does most, and
    // sorted vectors merge without the allocations of a set per vertex.
    let mut adjacent: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (a, b) in edges {
        if a != b && a < n && b < n {
            adjacent[a].push(b);
            adjacent[b].push(a);
        }
    }
    for list in &mut adjacent {
        list.sort_unstable();
        list.dedup();
    }
    // (degree, vertex) of every vertex not yet eliminated.
    let mut queue: BTreeSet<(usize, usize)> = (0..n).map(|v| (adjacent[v].len(), v)).collect();
    let mut order = Vec::with_capacity(n);
    let mut merged = Vec::new();
    while let Some((_, v)) = queue.pop_first() {
        order.push(v);
        let neighbours = std::mem::take(&mut adjacent[v]);
        for &a in &neighbours {
            queue.remove(&(adjacent[a].len(), a));
            // a's neighbours less v, and v's other neighbours: they become a clique.
            merge_without(&adjacent[a], &neighbours, [v, a], &mut merged);
            std::mem::swap(&mut adjacent[a], &mut merged);
            queue.insert((adjacent[a].len(), a));
        }
    }
    order
}

/// The sorted union of the sorted lists `a` and `b`, without the values in `skip`, into
/// `out` (cleared first).
fn merge_without(a: &[usize], b: &[usize], skip: [usize; 2], out: &mut Vec<usize>) {
    out.clear();
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        let next = match (a.get(i), b.get(j)) {
            (Some(&x), Some(&y)) if x == y => {
                i += 1;
                j += 1;
                x
            }
            (Some(&x), Some(&y)) if x < y => {
                i += 1;
                x
            }
            (Some(_), Some(&y)) => {
                j += 1;
                y
            }
            (Some(&x), None) => {
                i += 1;
                x
            }
            (None, Some(&y)) => {
                j += 1;
                y
            }
            (None, None) => break,
        };
        if !skip.contains(&next) {
            out.push(next);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_vertex_appears_once() {
        let order = minimum_degree(6, [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5), (5, 0)]);
        let mut sorted = order.clone();
        sorted.sort();
        assert_eq!(sorted, vec![0, 1, 2, 3, 4, 5]);
    }

    #[test]
    fn a_star_eliminates_its_leaves_before_its_hub() {
        let order = minimum_degree(5, [(0, 1), (0, 2), (0, 3), (0, 4)]);
        assert_ne!(
            order[0], 0,
            "the hub first would make its leaves a clique: {order:?}"
        );
    }

    #[test]
    fn out_of_range_edges_are_ignored() {
        assert_eq!(minimum_degree(2, [(0, 7), (1, 1)]).len(), 2);
    }

    #[test]
    fn merging_keeps_the_union_sorted_and_leaves_out_the_skipped() {
        let mut out = vec![99];
        merge_without(&[1, 3, 5, 7], &[2, 3, 6, 7, 9], [5, 9], &mut out);
        assert_eq!(out, vec![1, 2, 3, 6, 7]);
    }

    /// The set-based elimination of earlier versions, as the reference: the optimiser's
    /// results depend on the order to the last bit.
    fn reference(n: usize, edges: &[(usize, usize)]) -> Vec<usize> {
        let mut adjacent: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n];
        for &(a, b) in edges {
            if a != b && a < n && b < n {
                adjacent[a].insert(b);
                adjacent[b].insert(a);
            }
        }
        let mut queue: BTreeSet<(usize, usize)> = (0..n).map(|v| (adjacent[v].len(), v)).collect();
        let mut order = Vec::new();
        while let Some((_, v)) = queue.pop_first() {
            order.push(v);
            let neighbours: Vec<usize> = std::mem::take(&mut adjacent[v]).into_iter().collect();
            for &a in &neighbours {
                queue.remove(&(adjacent[a].len(), a));
                adjacent[a].remove(&v);
                for &b in &neighbours {
                    if b != a {
                        adjacent[a].insert(b);
                    }
                }
                queue.insert((adjacent[a].len(), a));
            }
        }
        order
    }

    #[test]
    fn the_order_is_the_set_based_elimination_s_on_pose_graphs() {
        let mut seed = 3u64;
        let mut next = |m: usize| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) as usize) % m
        };
        for n in [2, 8, 40, 300] {
            // A chain with closures between random earlier and later poses, and repeats.
            let mut edges: Vec<(usize, usize)> = (1..n).map(|i| (i - 1, i)).collect();
            for _ in 0..n / 4 + 1 {
                let (a, b) = (next(n), next(n));
                edges.push((a, b));
                edges.push((b, a));
            }
            assert_eq!(
                minimum_degree(n, edges.clone()),
                reference(n, &edges),
                "n = {n}"
            );
        }
    }
}
