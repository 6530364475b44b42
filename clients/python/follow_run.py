#!/usr/bin/env python3
"""Follows a live Enact run over zenoh and prints each step as it completes.

Only the official zenoh bindings (`eclipse-zenoh`, the version of `Cargo.lock`) and the JSON
wire format of docs/cosim.md: no code of Enact's. Start it once the coordinator listens (for
instance while `enact run GRAPH --transport zenoh --external planner` waits for its node):

    python3 clients/python/follow_run.py --connect tcp/127.0.0.1:7447 --run RUN_ID

`--json FILE` also writes the execution it assembled, in the shape of `enact run --json`
(the steps' states, fluents, relational states, active machine states, outcomes, Φ and
actions), when the coordinator sends `Stop`.
"""

import argparse
import json
import queue
import sys

import zenoh


def bits(words):
    """The indices set in a bitset's 64-bit words (bit i of word i // 64)."""
    return [w * 64 + b for w, word in enumerate(words) for b in range(64) if word >> b & 1]


class Run:
    """The messages of one run, by step, and the names declared at step 0."""

    def __init__(self):
        self.states, self.fluents, self.stages, self.actions, self.plans = {}, {}, {}, {}, {}
        self.label = None
        self.action_names, self.fluent_names, self.propositions = [], [], []

    def take(self, topic, message):
        """Files one data message (an envelope: its step and its body, tagged by kind)."""
        step = message["step"]
        ((kind, body),) = message["body"].items()
        if kind == "State":
            self.states[step] = body["state"]
            if body["vocabulary"] is not None:
                self.action_names = body["vocabulary"]["actions"]
        elif kind == "Fluents":
            self.fluents[step] = body["words"]
            if body["declared"] is not None:
                self.fluent_names = body["declared"]["names"]
        elif kind == "Stage":
            self.stages[step] = body
            if body["propositions"] is not None:
                self.propositions = body["propositions"]
        elif kind == "Action":
            self.actions[step] = body["action"]
        elif kind == "Plan":
            self.plans[step] = body
        elif kind == "Label":
            self.label = body["label"]
        else:
            print(f"{topic}: a message of unknown kind {kind}", file=sys.stderr)

    def step(self, j):
        """Step j (1-based): the action taken at step j - 1 and what followed, once all in."""
        action = self.actions.get(j - 1)
        needed = (self.plans.get(j - 1), self.states.get(j), self.fluents.get(j), self.stages.get(j))
        if action is None or any(part is None for part in needed):
            return None
        plan, state, fluents, stage = needed
        return {
            "step": j,
            "action": self.action_names[action],
            "planning_ms": plan["planning_ms"],
            "state": state,
            "fluents": [self.fluent_names[i] for i in bits(fluents)],
            "relational": sorted(self.propositions[i] for i in bits(stage["observed"])),
            "active": stage["active"],
            "outcome": stage["outcome"],
            "heuristic": stage["heuristic"],
        }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--connect", required=True, help="the coordinator's endpoint, tcp/HOST:PORT")
    parser.add_argument("--run", required=True, help="the run's id (`enact run` prints it)")
    parser.add_argument("--json", metavar="FILE", help="write the assembled execution here")
    args = parser.parse_args()

    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([args.connect]))
    inbox = queue.Queue()
    prefix = f"enact/{args.run}/"
    with zenoh.open(config) as session:
        # Every topic of the run: `control` and the data topics (`state`, `fluents`, ...).
        subscriber = session.declare_subscriber(
            prefix + "**",
            lambda sample: inbox.put((str(sample.key_expr), sample.payload.to_bytes())),
        )
        print(f"following run {args.run} at {args.connect}", flush=True)
        run, printed, stopping = Run(), 0, False
        while True:
            try:
                # After `Stop`, what is still on its way from other publishers is read too.
                key, payload = inbox.get(timeout=0.5 if stopping else None)
            except queue.Empty:
                break
            topic = key[len(prefix):]
            message = json.loads(payload)
            if topic == "control":
                stopping = stopping or message == "Stop"
                continue
            run.take(topic, message)
            while (s := run.step(printed + 1)) is not None:
                printed += 1
                print(f"step {s['step']:2}: {s['action']:<14} Φ={s['heuristic']} {s['outcome']:<10} "
                      f"{', '.join(s['relational'])}", flush=True)
        steps = [run.step(j) for j in range(1, printed + 1)]
        start = run.stages.get(0)
        execution = {
            "outcome": steps[-1]["outcome"] if steps else (start or {}).get("outcome"),
            "label": run.label,
            "start_state": run.states.get(0),
            "start_fluents": [run.fluent_names[i] for i in bits(run.fluents.get(0, []))],
            "start_relational": sorted(run.propositions[i] for i in bits(start["observed"])) if start else [],
            "steps": steps,
        }
        print(f"{execution['outcome']}" + (f" (teacher: {run.label})" if run.label else ""), flush=True)
        if args.json:
            with open(args.json, "w", encoding="utf-8") as out:
                json.dump(execution, out, indent=1)
        subscriber.undeclare()


if __name__ == "__main__":
    main()
