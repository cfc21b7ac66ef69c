//! A small layered (Sugiyama-style) layout for netlists.
//!
//! A netlist is an *undirected* graph whose edges are connection sets of any
//! size (a hyperedge: `["hose.b", "chamber.port", "seal.port"]`), so the
//! directed-graph layout crates do not apply as they stand: they need an
//! orientation, and they place points, not ports. The steps here are the
//! classic ones on an orientation chosen from the physics:
//!
//! 1. **Layering.** Breadth-first distance from a root, per connected part
//!    of the graph: the root is a source (a signal generator, a pressure,
//!    force or motion source) when the part has one, else its first block.
//!    Every edge then joins equal or neighbouring layers, and a chain
//!    `source → line → chamber → piston` reads left to right.
//! 2. **Crossing reduction.** Barycentre sweeps (Sugiyama, Tagawa & Toda
//!    1981): each layer is sorted by the mean position of its neighbours in
//!    the layer before (downward sweep) or after (upward sweep); the order
//!    with the fewest crossings between neighbouring layers is kept.
//! 3. **Coordinates** are left to the caller (`mod.rs`), which knows the
//!    blocks' heights: it stacks each layer, pulling a block towards the
//!    mean height of its neighbours in the layer before.

/// The layer and the rank within the layer of every block, and which
/// connected part of the graph it belongs to.
#[derive(Clone, Debug, PartialEq)]
pub struct Layering {
    /// `layers[part][layer]` = the blocks of that layer, top to bottom.
    pub layers: Vec<Vec<Vec<usize>>>,
    /// `(part, layer, rank)` of each block.
    pub place: Vec<(usize, usize, usize)>,
}

/// Lay out `n` blocks joined by `edges` (pairs of block indices; repeated
/// pairs weigh more in the barycentres). `is_root[i]` marks blocks that
/// should start a chain.
pub fn layer(n: usize, edges: &[(usize, usize)], is_root: &[bool]) -> Layering {
    let mut adj = vec![Vec::new(); n];
    for &(a, b) in edges {
        if a != b {
            adj[a].push(b);
            adj[b].push(a);
        }
    }
    let mut depth = vec![usize::MAX; n];
    let mut part_of = vec![usize::MAX; n];
    let mut parts: Vec<Vec<Vec<usize>>> = Vec::new();
    for start in 0..n {
        if part_of[start] != usize::MAX {
            continue;
        }
        // the blocks of this part, to find its root
        let members = reach(start, &adj);
        let root = members
            .iter()
            .copied()
            .find(|&i| is_root[i])
            .unwrap_or(start);
        let p = parts.len();
        let mut layers: Vec<Vec<usize>> = Vec::new();
        let mut queue = std::collections::VecDeque::from([root]);
        depth[root] = 0;
        part_of[root] = p;
        while let Some(i) = queue.pop_front() {
            if layers.len() <= depth[i] {
                layers.push(Vec::new());
            }
            layers[depth[i]].push(i);
            for &j in &adj[i] {
                if part_of[j] == usize::MAX {
                    part_of[j] = p;
                    depth[j] = depth[i] + 1;
                    queue.push_back(j);
                }
            }
        }
        parts.push(layers);
    }
    for layers in &mut parts {
        reduce_crossings(layers, &adj);
    }
    let mut place = vec![(0, 0, 0); n];
    for (p, layers) in parts.iter().enumerate() {
        for (l, layer) in layers.iter().enumerate() {
            for (r, &i) in layer.iter().enumerate() {
                place[i] = (p, l, r);
            }
        }
    }
    Layering {
        layers: parts,
        place,
    }
}

fn reach(start: usize, adj: &[Vec<usize>]) -> Vec<usize> {
    let mut seen = vec![false; adj.len()];
    let mut stack = vec![start];
    let mut out = Vec::new();
    seen[start] = true;
    while let Some(i) = stack.pop() {
        out.push(i);
        for &j in &adj[i] {
            if !seen[j] {
                seen[j] = true;
                stack.push(j);
            }
        }
    }
    out.sort_unstable();
    out
}

/// Rank of every block within its layer.
fn ranks(layers: &[Vec<usize>], n: usize) -> Vec<f64> {
    let mut r = vec![0.0; n];
    for layer in layers {
        for (k, &i) in layer.iter().enumerate() {
            r[i] = k as f64;
        }
    }
    r
}

/// Edge crossings between neighbouring layers: two edges (a→b), (c→d) between
/// layers l and l+1 cross when their ends are in opposite orders.
pub fn crossings(layers: &[Vec<usize>], adj: &[Vec<usize>]) -> usize {
    let r = ranks(layers, adj.len());
    let mut total = 0;
    for w in layers.windows(2) {
        let next: std::collections::HashSet<usize> = w[1].iter().copied().collect();
        let mut segs: Vec<(f64, f64)> = Vec::new();
        for &a in &w[0] {
            for &b in &adj[a] {
                if next.contains(&b) {
                    segs.push((r[a], r[b]));
                }
            }
        }
        for (k, s) in segs.iter().enumerate() {
            for t in &segs[k + 1..] {
                if (s.0 - t.0) * (s.1 - t.1) < 0.0 {
                    total += 1;
                }
            }
        }
    }
    total
}

fn reduce_crossings(layers: &mut [Vec<usize>], adj: &[Vec<usize>]) {
    let n = adj.len();
    let mut best = layers.to_vec();
    let mut best_count = crossings(layers, adj);
    for sweep in 0..12 {
        let down = sweep % 2 == 0;
        let order: Vec<usize> = if down {
            (1..layers.len()).collect()
        } else {
            (0..layers.len().saturating_sub(1)).rev().collect()
        };
        for l in order {
            let r = ranks(layers, n);
            let other = if down { l - 1 } else { l + 1 };
            let in_other: std::collections::HashSet<usize> =
                layers[other].iter().copied().collect();
            let key = |i: usize| {
                let ns: Vec<f64> = adj[i]
                    .iter()
                    .filter(|j| in_other.contains(j))
                    .map(|&j| r[j])
                    .collect();
                if ns.is_empty() {
                    r[i]
                } else {
                    ns.iter().sum::<f64>() / ns.len() as f64
                }
            };
            let mut keyed: Vec<(f64, usize)> = layers[l].iter().map(|&i| (key(i), i)).collect();
            keyed.sort_by(|a, b| a.0.total_cmp(&b.0));
            layers[l] = keyed.into_iter().map(|(_, i)| i).collect();
        }
        let c = crossings(layers, adj);
        if c < best_count {
            best_count = c;
            best = layers.to_vec();
        }
        if best_count == 0 {
            break;
        }
    }
    layers.clone_from_slice(&best);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_chain_reads_left_to_right_from_its_source() {
        // 3 - 1 - 0 - 2, with block 3 the source: layers 3 | 1 | 0 | 2
        let l = layer(4, &[(1, 0), (0, 2), (3, 1)], &[false, false, false, true]);
        assert_eq!(l.layers.len(), 1);
        assert_eq!(l.layers[0], vec![vec![3], vec![1], vec![0], vec![2]]);
    }

    #[test]
    fn barycentres_untangle_two_crossed_chains() {
        // 0 fans out to 1 and 2; 1 goes on to 4 and 2 to 3, but the last
        // layer is given as [3, 4]: one crossing, which a sweep removes
        let edges = [(0, 1), (0, 2), (1, 4), (2, 3)];
        let mut adj = vec![Vec::new(); 5];
        for &(a, b) in &edges {
            adj[a].push(b);
            adj[b].push(a);
        }
        let mut layers = vec![vec![0], vec![1, 2], vec![3, 4]];
        assert_eq!(crossings(&layers, &adj), 1);
        reduce_crossings(&mut layers, &adj);
        assert_eq!(crossings(&layers, &adj), 0);
    }

    #[test]
    fn disconnected_parts_are_laid_out_apart() {
        let l = layer(4, &[(0, 1), (2, 3)], &[false; 4]);
        assert_eq!(l.layers.len(), 2);
        assert_eq!(l.place[3].0, 1);
    }
}
