//! A* for deterministic worlds: unit step cost, Φ as the heuristic, an expansion cap.
//!
//! Φ is admissible and consistent (see `enact-vfsm`), so a plan found is a shortest one. When
//! the cap is reached first, the plan leads to the most promising node seen (lowest Φ, then
//! fewest steps), so that an executor that replans every step still makes progress; such a
//! plan has `reaches_goal = false`. Violated nodes are never expanded.

use crate::{Mdp, Plan};
use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashSet};

/// A*'s settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AstarConfig {
    /// Most nodes expanded per search (the paper: 10,000).
    pub max_expansions: u64,
    /// Deepest plan considered (the execution's remaining steps).
    pub max_depth: u32,
}

impl Default for AstarConfig {
    fn default() -> Self {
        AstarConfig {
            max_expansions: 10_000,
            max_depth: 30,
        }
    }
}

struct SearchNode<N> {
    node: N,
    parent: usize,
    action: u32,
    g: u32,
    h: u32,
}

/// Searches from the model's root.
pub fn astar<M: Mdp>(model: &mut M, config: AstarConfig) -> Result<Plan, M::Error> {
    let root = model.root();
    let Some(h0) = model.heuristic(root)? else {
        return Ok(Plan {
            actions: vec![],
            expanded: 0,
            reaches_goal: false,
        });
    };
    let actions = model.action_count();
    let mut nodes = vec![SearchNode {
        node: root,
        parent: usize::MAX,
        action: 0,
        g: 0,
        h: h0,
    }];
    // Ordered by f, then h (deeper among equals), then insertion order.
    let mut open: BinaryHeap<Reverse<(u32, u32, usize)>> = BinaryHeap::new();
    open.push(Reverse((h0, h0, 0)));
    let mut seen: HashSet<u64> = HashSet::new();
    seen.insert(model.fingerprint(root)?);
    let mut best = 0usize;
    let mut expanded = 0u64;
    let plan_to = |nodes: &[SearchNode<M::Node>], mut i: usize| {
        let mut path = Vec::new();
        while nodes[i].parent != usize::MAX {
            path.push(nodes[i].action);
            i = nodes[i].parent;
        }
        path.reverse();
        path
    };
    while let Some(Reverse((_, _, i))) = open.pop() {
        if expanded >= config.max_expansions {
            break;
        }
        expanded += 1;
        if nodes[i].g >= config.max_depth {
            continue;
        }
        for a in 0..actions {
            let t = model.step(nodes[i].node, a, 0)?;
            let Some(h) = t.heuristic else { continue };
            if !seen.insert(model.fingerprint(t.next)?) {
                continue;
            }
            let g = nodes[i].g + 1;
            nodes.push(SearchNode {
                node: t.next,
                parent: i,
                action: a,
                g,
                h,
            });
            let j = nodes.len() - 1;
            if t.succeeded() {
                return Ok(Plan {
                    actions: plan_to(&nodes, j),
                    expanded,
                    reaches_goal: true,
                });
            }
            if (h, g) < (nodes[best].h, nodes[best].g) || best == 0 {
                best = j;
            }
            if !t.terminal {
                open.push(Reverse((g + h, h, j)));
            }
        }
    }
    Ok(Plan {
        actions: plan_to(&nodes, best),
        expanded,
        reaches_goal: false,
    })
}
