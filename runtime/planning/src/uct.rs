//! UCT for stochastic worlds (Kocsis & Szepesvári 2006) with potential-based shaping.
//!
//! The tree is over action sequences from the root; every simulation re-samples the world
//! from the root with fresh seeds (drawn from the search's seed), so a search replays exactly.
//! Costs are shaped with Φ: a step costs `γ·Φ(s') − Φ(s) + 1` (0 once the verb succeeded), and a
//! violation costs [`UctConfig::violation_cost`] and ends the simulation. After a simulation
//! adds a node, a rollout keeps repeating the action that led there while Φ does not rise (at
//! most [`UctConfig::rollout_depth`] steps): the VFSM's Φ is flat within a stage, so without it
//! a search of 500 simulations (a few plies) cannot see a contact ten steps ahead, and dithers
//! between equally shaped plans. Bad directions end their rollout within a step or two.
//! Where a rollout stops short of success (Φ rose, or its budget ran out), the rest of the
//! horizon is valued as if the stage it stopped in were held to the end ([`held`]): valued at
//! zero instead, every direction that leaves a stage after a step or two looked cheaper than
//! driving on through a long stage to its goal (a target 2.5 m ahead was missed for it).
//! Selection minimises
//! `Q(s,a) − c·sqrt(ln n(s) / n(s,a))`; untried actions go first. The recommendation is the
//! root action with the lowest mean cost among the most visited ones.

use crate::{mix, Mdp, Plan};

/// UCT's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UctConfig {
    /// Simulations per decision (the paper: 500).
    pub iterations: u32,
    /// Discount (the paper: 0.8 for `go`, 0.9 for `go-via`).
    pub gamma: f64,
    /// Exploration constant `c`.
    pub exploration: f64,
    /// Deepest simulation.
    pub max_depth: u32,
    /// Cost of reaching a violation (ends the simulation).
    pub violation_cost: f64,
    /// Longest repeat-the-last-action rollout after a new node (0: none).
    pub rollout_depth: u32,
    /// How often a rollout may switch to another action where its own would raise Φ (0: it
    /// stops there).
    pub rollout_switches: u32,
    /// Seed of the search's draws.
    pub seed: u64,
}

impl Default for UctConfig {
    fn default() -> Self {
        UctConfig {
            iterations: 500,
            gamma: 0.8,
            exploration: 1.0,
            max_depth: 30,
            violation_cost: 10.0,
            rollout_depth: 15,
            rollout_switches: 3,
            seed: 0,
        }
    }
}

struct TreeNode {
    visits: u32,
    children: Vec<Option<usize>>,
    action_visits: Vec<u32>,
    action_cost: Vec<f64>,
}

impl TreeNode {
    fn new(actions: usize) -> Self {
        TreeNode {
            visits: 0,
            children: vec![None; actions],
            action_visits: vec![0; actions],
            action_cost: vec![0.0; actions],
        }
    }
}

/// Searches from the model's root.
pub fn uct<M: Mdp>(model: &mut M, config: UctConfig) -> Result<Plan, M::Error> {
    let root = model.root();
    let actions = model.action_count() as usize;
    let Some(phi_root) = model.heuristic(root)? else {
        return Ok(Plan {
            actions: vec![],
            expanded: 0,
            reaches_goal: false,
        });
    };
    let mut tree = vec![TreeNode::new(actions)];
    let mut draw = 0u64;
    let mut goal_seen = false;
    for _ in 0..config.iterations {
        // Selection and expansion, one new tree node per simulation.
        let mut path: Vec<(usize, usize, f64)> = Vec::new();
        let (mut t, mut node, mut phi) = (0usize, root, f64::from(phi_root));
        for depth in 0..config.max_depth {
            let n = &tree[t];
            let a = match n.action_visits.iter().position(|&v| v == 0) {
                Some(untried) => untried,
                None => {
                    let ln = f64::from(n.visits.max(1)).ln();
                    (0..actions)
                        .min_by(|&x, &y| {
                            let score = |a: usize| {
                                n.action_cost[a]
                                    - config.exploration
                                        * (ln / f64::from(n.action_visits[a])).sqrt()
                            };
                            score(x).total_cmp(&score(y))
                        })
                        .unwrap_or(0)
                }
            };
            draw += 1;
            let step = model.step(node, a as u32, mix(config.seed, draw))?;
            let (cost, stop) = match step.heuristic {
                None => (config.violation_cost, true),
                Some(h) => {
                    let h = f64::from(h);
                    let shaped = if step.succeeded() {
                        -phi
                    } else {
                        config.gamma * h - phi + 1.0
                    };
                    let out = (shaped, step.terminal);
                    phi = h;
                    out
                }
            };
            goal_seen |= step.succeeded();
            path.push((t, a, cost));
            if stop {
                break;
            }
            node = step.next;
            match tree[t].children[a] {
                Some(c) => t = c,
                None => {
                    tree.push(TreeNode::new(actions));
                    let c = tree.len() - 1;
                    tree[t].children[a] = Some(c);
                    let horizon_left = config.max_depth - depth - 1;
                    let budget = config.rollout_depth.min(horizon_left);
                    let tail = rollout(
                        model,
                        node,
                        (a as u32, phi),
                        (budget, horizon_left),
                        &config,
                        &mut draw,
                    )?;
                    if let Some(last) = path.last_mut() {
                        last.2 += config.gamma * tail;
                    }
                    break;
                }
            }
        }
        // Back-propagate discounted returns.
        let mut ret = 0.0;
        for &(t, a, cost) in path.iter().rev() {
            ret = cost + config.gamma * ret;
            let n = &mut tree[t];
            n.visits += 1;
            n.action_visits[a] += 1;
            n.action_cost[a] += (ret - n.action_cost[a]) / f64::from(n.action_visits[a]);
        }
    }
    // The intended branch: from the root, most visited actions (lowest mean cost on ties).
    let mut plan = Vec::new();
    let mut t = 0usize;
    while plan.len() < config.max_depth as usize {
        let n = &tree[t];
        if n.visits == 0 {
            break;
        }
        let a = (0..actions)
            .max_by(|&x, &y| {
                n.action_visits[x]
                    .cmp(&n.action_visits[y])
                    .then(n.action_cost[y].total_cmp(&n.action_cost[x]))
            })
            .unwrap_or(0);
        plan.push(a as u32);
        match n.children[a] {
            Some(c) => t = c,
            None => break,
        }
    }
    Ok(Plan {
        actions: plan,
        expanded: u64::from(config.iterations),
        reaches_goal: goal_seen,
    })
}

/// Repeats `action` from `node` (whose potential is `phi`) while Φ does not rise, for at most
/// `budget` of the `horizon_left` steps; returns the discounted shaped cost, the steps it did not
/// simulate valued by [`held`]. Where the repeated action would raise Φ, the rollout switches
/// (at most [`UctConfig::rollout_switches`] times) to the first other action, in an order drawn
/// from the search's seed, that does not: turning toward a target and then driving at it is one
/// rollout, where the tree alone needs three plies (9³ nodes) to find it.
fn rollout<M: Mdp>(
    model: &mut M,
    mut node: M::Node,
    (mut action, mut phi): (u32, f64),
    (budget, horizon_left): (u32, u32),
    config: &UctConfig,
    draw: &mut u64,
) -> Result<f64, M::Error> {
    let actions = model.action_count();
    let (mut total, mut discount) = (0.0, 1.0);
    let (mut taken, mut switches, mut progressed) = (0, 0, false);
    'steps: while taken < budget {
        *draw += 1;
        let mut step = model.step(node, action, mix(config.seed, *draw))?;
        if !step.succeeded() && step.heuristic.is_some_and(|h| f64::from(h) > phi) {
            // The action leaves the stage it brought the rollout to: try the others once
            // each, from a drawn offset. Only after progress: an action that has reached no
            // new stage is a bad direction, and its rollout ends here.
            if !progressed || switches == config.rollout_switches || actions < 2 {
                break 'steps;
            }
            switches += 1;
            progressed = false;
            *draw += 1;
            let offset = (mix(config.seed, *draw) % u64::from(actions)) as u32;
            let mut found = None;
            for k in 0..actions {
                let other = (offset + k) % actions;
                if other == action {
                    continue;
                }
                *draw += 1;
                let tried = model.step(node, other, mix(config.seed, *draw))?;
                let keeps =
                    tried.succeeded() || tried.heuristic.is_some_and(|h| f64::from(h) <= phi);
                if keeps {
                    found = Some((other, tried));
                    break;
                }
            }
            match found {
                Some((other, tried)) => (action, step) = (other, tried),
                None => break 'steps,
            }
        }
        let Some(h) = step.heuristic else {
            return Ok(total + discount * config.violation_cost);
        };
        let h = f64::from(h);
        if step.succeeded() {
            return Ok(total - discount * phi);
        }
        total += discount * (config.gamma * h - phi + 1.0);
        discount *= config.gamma;
        progressed |= h < phi;
        phi = h;
        node = step.next;
        taken += 1;
        if step.terminal {
            return Ok(total);
        }
    }
    Ok(total + discount * held(phi, horizon_left - taken, config.gamma))
}

/// The shaped cost of holding a stage of potential `phi` for `steps` steps without success:
/// `Σ_{k<steps} γ^k (γ·Φ − Φ + 1)`. What a cut-off rollout would still have paid had it found
/// nothing better; with it, a path that leaves a stage costs what staying in it would.
pub fn held(phi: f64, steps: u32, gamma: f64) -> f64 {
    let per_step = gamma * phi - phi + 1.0;
    let sum = if (1.0 - gamma).abs() < 1e-12 {
        f64::from(steps)
    } else {
        (1.0 - gamma.powi(steps as i32)) / (1.0 - gamma)
    };
    per_step * sum
}

#[cfg(test)]
mod tests {
    use super::held;

    #[test]
    fn holding_a_stage_costs_its_discounted_steps() {
        let by_sum = |phi: f64, steps: u32, gamma: f64| {
            (0..steps)
                .map(|k| gamma.powi(k as i32) * (gamma * phi - phi + 1.0))
                .sum::<f64>()
        };
        for (phi, steps, gamma) in [(2.0, 15, 0.8), (1.0, 0, 0.9), (3.0, 29, 0.9), (2.0, 7, 1.0)] {
            assert!((held(phi, steps, gamma) - by_sum(phi, steps, gamma)).abs() < 1e-9);
        }
        // Leaving a stage of potential 1 for one of potential 2 and holding that costs what
        // holding the first would have, but for the potential left at the horizon (γ^N·ΔΦ):
        // shaping makes no way of failing much cheaper than another.
        let gamma: f64 = 0.8;
        let leave = (gamma * 2.0 - 1.0 + 1.0) + gamma * held(2.0, 9, gamma);
        assert!((leave - held(1.0, 10, gamma) - gamma.powi(10) * (2.0 - 1.0)).abs() < 1e-9);
    }
}
