"""A planner in Python: for each action, simulate repeating it (up to the `depth` setting, 10
by default, and never past the steps left) and take the action whose run succeeds soonest, or
else ends at the lowest Φ, nearest first. A plain search over the host's combined model, so it
serves any world and any verb model; built into a component by componentize-py against wit/."""

from componentize_py_types import Err
from wit_world import exports
from wit_world.imports import combined_model, log
from wit_world.imports.types import PluginError_InvalidConfig
from wit_world.exports.planner import Plan

depth_setting = 10


def mix(seed, k):
    """A per-step seed: SplitMix64 of the search's seed and the step's number."""
    z = (seed + 0x9E3779B97F4A7C15 * (k + 1)) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    return z ^ (z >> 31)


class Planner(exports.Planner):
    def init(self, config):
        global depth_setting
        settings = dict(config)
        unknown = sorted(set(settings) - {"depth"})
        if unknown:
            raise Err(PluginError_InvalidConfig(f"unknown setting `{unknown[0]}` (known: depth)"))
        text = settings.get("depth", "10")
        if not text.isdigit() or int(text) == 0:
            raise Err(PluginError_InvalidConfig(f"setting `depth` = `{text}` is not a positive whole number"))
        depth_setting = int(text)
        log.log(log.Level.INFO, f"rollout-planner (Python): depth {depth_setting}")

    def recommend(self, seed, max_depth):
        root = combined_model.root()
        depth = min(depth_setting, max_depth)
        best, best_key, draws = None, None, 0
        for action in range(combined_model.action_count()):
            node, seen, key = root, [], None
            for k in range(depth):
                t = combined_model.step(node, action, mix(seed, draws))
                draws += 1
                seen.append(t.next)
                node = t.next
                if t.terminal:
                    # Success (reward 0) soonest is best; a violation is worst.
                    key = (0, k, 0) if t.reward == 0.0 else (3, 0, 0)
                    break
                phi = t.heuristic
                candidate = (1, phi, k) if phi is not None else (3, 0, 0)
                if key is None or candidate < key:
                    key = candidate
            combined_model.release(seen)
            if key is not None and (best_key is None or key < best_key):
                best, best_key = action, key
        if best is None:
            return Plan(actions=[], expanded=draws, reaches_goal=False)
        return Plan(actions=[best], expanded=draws, reaches_goal=best_key[0] == 0)
