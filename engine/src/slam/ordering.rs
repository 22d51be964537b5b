//! A fill-reducing elimination order for the optimiser's sparse Cholesky: minimum degree on
//! the graph of poses (one vertex per 3×3 block). The block Cholesky factors in the order it
//! is given; a pose graph in time order with loop closures fills in along every loop, and
//! eliminating the least-connected pose first keeps the factor close to the graph's size.

use std::collections::BTreeSet;

/// The order in which to eliminate `n` vertices joined by `edges` (pairs of vertex indices,
/// each below `n`): at every step the vertex of least degree (ties: the lowest index, so the
/// order is deterministic), whose neighbours then become a clique.
pub fn minimum_degree(n: usize, edges: impl IntoIterator<Item = (usize, usize)>) -> Vec<usize> {
    let mut adjacent: Vec<BTreeSet<usize>> = vec![BTreeSet::new(); n];
    for (a, b) in edges {
        if a != b && a < n && b < n {
            adjacent[a].insert(b);
            adjacent[b].insert(a);
        }
    }
    // (degree, vertex) of every vertex not yet eliminated.
    let mut queue: BTreeSet<(usize, usize)> = (0..n).map(|v| (adjacent[v].len(), v)).collect();
    let mut order = Vec::with_capacity(n);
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
}
