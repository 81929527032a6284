//! Geometric nested-dissection ordering of nodes on a structured node lattice (three dofs per
//! node).
//!
//! On a structured grid the graph of the tangent is known geometrically: two nodes couple
//! only if they belong to a common cell (or, with the ghost penalty, to two cells sharing a
//! face). A plane of nodes at a lattice index that is a multiple of the degree p (a plane of
//! cell faces) therefore separates the nodes on its two sides for the cell couplings. The
//! ordering recursively splits the active nodes' bounding box across its longest axis at
//! such a plane, numbers the two halves first (recursively) and the separator last
//! (George 1973, nested dissection on regular grids). Leaves of at most [`LEAF_NODES`] nodes
//! keep the lattice order. Each node's three dofs stay consecutive.
//!
//! The ghost penalty couples nodes across a face, two cells apart, so a plane no longer
//! separates there: [`nested_dissection`] takes these extra node couplings and moves
//! every node of the second half that couples to the first half into the separator (only
//! nodes next to cut cells are moved; the separator stays thin elsewhere).

/// Largest part that is not split further.
pub const LEAF_NODES: usize = 64;

/// The dof permutation `perm[new] = old` of nested dissection for the nodes whose lattice
/// indices are `nodes` (node rank r at `nodes[r]`, dofs 3r, 3r + 1, 3r + 2) of a grid of
/// degree `p` (nodes at multiples of p lie on cell faces), with extra node couplings `extra`
/// (pairs of node ranks, both ways) beyond those of the cells; pairs naming a rank beyond
/// the nodes are ignored.
pub fn nested_dissection(nodes: &[[usize; 3]], p: usize, extra: &[(usize, usize)]) -> Vec<usize> {
    let p = p.max(1);
    let n_nodes = nodes.len();
    let mut adjacency: Vec<Vec<u32>> = vec![Vec::new(); n_nodes];
    for &(a, b) in extra {
        if a < n_nodes && b < n_nodes && a != b {
            adjacency[a].push(b as u32);
            adjacency[b].push(a as u32);
        }
    }
    let mut graph = Extra {
        adjacency,
        side: vec![u8::MAX; n_nodes],
    };
    let mut nodes: Vec<(usize, [usize; 3])> = nodes.iter().copied().enumerate().collect();
    let mut order = Vec::with_capacity(nodes.len());
    dissect(&mut nodes, p, &mut graph, &mut order);
    order.iter().flat_map(|&r| [3 * r, 3 * r + 1, 3 * r + 2]).collect()
}

/// Extra couplings and a scratch side label per node rank.
struct Extra {
    adjacency: Vec<Vec<u32>>,
    side: Vec<u8>,
}

/// Orders `nodes` (rank, lattice index) into `out` (ranks).
fn dissect(nodes: &mut [(usize, [usize; 3])], p: usize, graph: &mut Extra, out: &mut Vec<usize>) {
    if nodes.len() <= LEAF_NODES {
        out.extend(nodes.iter().map(|n| n.0));
        return;
    }
    let mut lo = [usize::MAX; 3];
    let mut hi = [0usize; 3];
    for (_, m) in nodes.iter() {
        for a in 0..3 {
            lo[a] = lo[a].min(m[a]);
            hi[a] = hi[a].max(m[a]);
        }
    }
    // Longest axis that can hold a separator plane strictly inside the box.
    let mut axes = [0usize, 1, 2];
    axes.sort_by_key(|&a| std::cmp::Reverse(hi[a] - lo[a]));
    let split = axes.iter().find_map(|&a| {
        let mid = (lo[a] + hi[a]) / 2;
        let s = (mid / p) * p;
        let s = if s <= lo[a] { s + p } else { s };
        (s > lo[a] && s < hi[a]).then_some((a, s))
    });
    let Some((axis, s)) = split else {
        out.extend(nodes.iter().map(|n| n.0));
        return;
    };
    // Sides: 0 left, 1 right, 2 separator; right nodes coupled to left ones by an extra
    // coupling join the separator.
    for (rank, m) in nodes.iter() {
        graph.side[*rank] = match m[axis].cmp(&s) {
            std::cmp::Ordering::Less => 0,
            std::cmp::Ordering::Greater => 1,
            std::cmp::Ordering::Equal => 2,
        };
    }
    let mut moved = Vec::new();
    for (rank, _) in nodes.iter() {
        if graph.side[*rank] == 1 && graph.adjacency[*rank].iter().any(|&b| graph.side[b as usize] == 0) {
            moved.push(*rank);
        }
    }
    for rank in moved {
        graph.side[rank] = 2;
    }
    // Partition in place: [left | right | separator], each keeping lattice order.
    let side = &graph.side;
    nodes.sort_by_key(|(rank, m)| (side[*rank], m[2], m[1], m[0]));
    let n_left = nodes.iter().take_while(|(rank, _)| side[*rank] == 0).count();
    let n_right = nodes[n_left..].iter().take_while(|(rank, _)| side[*rank] == 1).count();
    // Only the current part may carry labels (a neighbour outside it must not count as
    // "left"), so they are cleared before recursing.
    for (rank, _) in nodes.iter() {
        graph.side[*rank] = u8::MAX;
    }
    let (left, rest) = nodes.split_at_mut(n_left);
    let (right, separator) = rest.split_at_mut(n_right);
    dissect(left, p, graph, out);
    dissect(right, p, graph, out);
    out.extend(separator.iter().map(|n| n.0));
}
