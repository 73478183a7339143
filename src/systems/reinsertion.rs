//! The BVH build's second step, for [`super::collapse`]: obvhs'
//! reinsertion optimiser (Meister and Bittner 2018, "Parallel reinsertion
//! for bounding volume hierarchy optimization", as obvhs 0.4 runs it) over
//! the binary tree [`super::ploc`] built, with a faster search.
//!
//! It makes exactly the tree obvhs' `ReinsertionOptimizer::run` makes
//! (a test holds it to that, node for node). Each round takes the first
//! nodes of the array (the top of the tree) as candidates, sorted by
//! area with obvhs' own radix sort; finds, for each candidate on the
//! workers, the place in the tree where moving it saves the most area;
//! sorts the moves by what they save, with obvhs' comparison and
//! rayon's sort; and makes them in that order, one after another,
//! skipping any that touches a node an earlier move of the round
//! touched (obvhs' `reinsert_node` makes each move). The rounds take
//! 1, 1/3, 1/5 ... 1/31 of the batch.
//!
//! The search is where the time goes (nine-tenths of it on the
//! 940k-triangle mesh), and it is where this differs: a branch of the
//! search is cut as its two children are reached instead of as each is
//! taken off the stack. The children of a node share the bound that
//! cuts them, and the best saving found only grows, so a child cut on
//! the way in would have been cut on the way out: the same nodes are
//! visited in the same order, and the same move is found.

use obvhs::bvh2::Bvh2;
use obvhs::bvh2::node::Bvh2Node;
use obvhs::bvh2::reinsertion::{Reinsertion, reinsert_node};
use rayon::prelude::*;
use rdst::{RadixKey, RadixSort};

/// Reinsertion over `bvh`, as `ReinsertionOptimizer::default().run(bvh,
/// batch_size_ratio, None)`: `batch_size_ratio` is the share of the nodes
/// that are candidates in the first round.
pub fn optimize(bvh: &mut Bvh2, batch_size_ratio: f32) {
    if bvh.nodes.is_empty() || bvh.nodes[0].is_leaf() || batch_size_ratio <= 0.0 {
        return;
    }
    bvh.init_parents_if_uninit();
    bvh.children_are_ordered_after_parents = false;
    let mut touched = vec![false; bvh.nodes.len()];
    let mut candidates = Vec::new();
    let mut moves = Vec::new();
    for n in (1..32).step_by(2) {
        let ratio = 1.0 / n as f32;
        let batch = (((bvh.nodes.len() as f32 * batch_size_ratio) * ratio) as usize).max(1);
        let count = bvh.nodes.len().min(batch + 1);
        find_candidates(bvh, count, &mut candidates);
        let count = count - 1;

        moves.clear();
        moves.resize(count, Reinsertion::default());
        let tree = &*bvh;
        moves
            .par_iter_mut()
            .zip(&candidates[..count])
            .for_each_init(Vec::new, |stack, (m, c)| {
                *m = find_reinsertion(tree, c.node_id as usize, stack);
            });
        // Savings are never NaN and never -0.0 (a move is kept only where
        // it saves more than +0.0), so this orders them as obvhs'
        // `partial_cmp` does.
        moves.par_sort_unstable_by(|a, b| b.area_diff.total_cmp(&a.area_diff));

        touched.fill(false);
        for m in &moves {
            if m.area_diff <= 0.0 {
                continue;
            }
            let (from, to) = (m.from as usize, m.to as usize);
            let conflicts = [
                to,
                from,
                Bvh2Node::get_sibling_id(from),
                bvh.parents[to] as usize,
                bvh.parents[from] as usize,
            ];
            if conflicts.iter().any(|&i| touched[i]) {
                continue;
            }
            for i in conflicts {
                touched[i] = true;
            }
            reinsert_node(bvh, from, to);
        }
    }
}

/// A node that may be moved, keyed by its area as obvhs keys it.
#[derive(Clone, Copy)]
struct Candidate {
    node_id: u32,
    cost: f32,
}

impl RadixKey for Candidate {
    const LEVELS: usize = 4;

    #[inline]
    fn get_level(&self, level: usize) -> u8 {
        (-self.cost).get_level(level)
    }
}

/// The nodes `1..2 * count` of the array (nearest the root), largest first,
/// sorted as obvhs sorts them.
fn find_candidates(bvh: &Bvh2, count: usize, candidates: &mut Vec<Candidate>) {
    candidates.clear();
    candidates.extend(
        bvh.nodes
            .iter()
            .take(count * 2)
            .enumerate()
            .skip(1)
            .map(|(i, node)| Candidate {
                cost: node.aabb().half_area(),
                node_id: i as u32,
            }),
    );
    candidates.radix_sort_unstable();
}

/// The move of `node_id` that saves the most area: obvhs'
/// `find_reinsertion`, with a branch cut as it is reached (see the module
/// documentation). `stack` is scratch.
fn find_reinsertion(bvh: &Bvh2, node_id: usize, stack: &mut Vec<(f32, u32)>) -> Reinsertion {
    let nodes = &bvh.nodes[..];
    let parents = &bvh.parents[..];
    let mut best = Reinsertion {
        from: node_id as u32,
        to: 0,
        area_diff: 0.0,
    };
    let aabb = *nodes[node_id].aabb();
    let node_area = aabb.half_area();
    let parent_id = parents[node_id] as usize;
    // What removing the node saves, at each step up: its parent goes, and
    // each ancestor shrinks to what is left below it.
    let mut area_diff = nodes[parent_id].aabb().half_area();
    let mut sibling_id = Bvh2Node::get_sibling_id(node_id);
    let mut pivot_bbox = *nodes[sibling_id].aabb();
    let mut pivot_id = parent_id;
    loop {
        // Every place in the subtree beside the path: there the node's
        // box grows each ancestor, down to a new parent of it and `top`.
        stack.clear();
        stack.push((area_diff, sibling_id as u32));
        while let Some((top_area_diff, top)) = stack.pop() {
            if top_area_diff - node_area <= best.area_diff {
                // An entry pushed below was checked as it was pushed; a
                // better move found since may still cut it here.
                continue;
            }
            let dst = &nodes[top as usize];
            let merged_area = dst.aabb().union(&aabb).half_area();
            let reinsert_area = top_area_diff - merged_area;
            if reinsert_area > best.area_diff {
                best.to = top;
                best.area_diff = reinsert_area;
            }
            if !dst.is_leaf() {
                let child_area = reinsert_area + dst.aabb().half_area();
                if child_area - node_area > best.area_diff {
                    stack.push((child_area, dst.first_index));
                    stack.push((child_area, dst.first_index + 1));
                }
            }
        }
        if pivot_id != parent_id {
            pivot_bbox = pivot_bbox.union(nodes[sibling_id].aabb());
            area_diff += nodes[pivot_id].aabb().half_area() - pivot_bbox.half_area();
        }
        if pivot_id == 0 {
            break;
        }
        sibling_id = Bvh2Node::get_sibling_id(pivot_id);
        pivot_id = parents[pivot_id] as usize;
    }
    // A move to its own sibling or parent changes nothing.
    if best.to == Bvh2Node::get_sibling_id32(best.from) || best.to == parents[best.from as usize] {
        best = Reinsertion::default();
    }
    best
}
