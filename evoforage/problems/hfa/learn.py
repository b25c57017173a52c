"""Learning an automaton's transitions from demonstration (HiTAB; Luke & Ziparo 2010).

**Demonstration** (:func:`demonstrate`). A demonstrator automaton drives the robots; at each
step of a robot's root automaton its state ``s``, its features ``f`` (the same list evolved
trees read, :func:`~.features.gp_features`) and the next state ``s'`` are logged: at every
switch, and at non-switch steps with probability ``keep`` (the trainer's "keep doing this").
With ``noise`` > 0 a switch goes, with that probability, to a uniformly drawn other state
instead (a trainer's mistake): the robot makes it and the sample records it. Sub-automata
are trained on their own (train ``wander`` and ``goto`` first, then the forager on top):
only the root's transitions are logged.

**Learning** (:func:`learn_tree`). For each state, the samples ``f -> s'`` starting there are
a classification task; a decision tree (scikit-learn, seeded) is fitted and written as rules:
one ``if`` per leaf predicting another state, the conjunction of its path's tests
(``DistanceTo(resource) <= 0.3``; a boolean feature's ``<= 0.5`` is ``not F``). A leaf
predicting ``s`` itself needs no rule (a state stays when no rule holds). States never seen
in the samples are removed. The learned automaton keeps the skeleton's behaviours, is
written as YAML and loads like any other (``hfa simulate``, or as a library sub-automaton).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from evoforage.config import ConfigError
from evoforage.problems.hfa.automaton import Feature, parse_expression
from evoforage.problems.hfa.controller import AutomatonController
from evoforage.problems.hfa.features import gp_name


class DemonstrationController(AutomatonController):
    """An automaton that logs its root's transitions (Python reference only)."""

    def __init__(self, nodes, layout, features, rng, keep: float, noise: float):
        super().__init__(nodes, layout)
        self.features, self.sample_rng, self.keep, self.noise = features, rng, keep, noise
        self.samples: list = []

    def compiled_kernel(self):
        return None  # every transition is logged from Python

    def _next_state(self, i, n, row, cache) -> int:
        nxt = super()._next_state(i, n, row, cache)
        if n != 0:
            return nxt
        s = int(self.current[i, 0])
        n_states = len(self.nodes[0].behaviours)
        if nxt != s and self.noise and n_states > 2 and self.sample_rng.random() < self.noise:
            others = [k for k in range(n_states) if k not in (s, nxt)]
            nxt = others[int(self.sample_rng.integers(len(others)))]
        if nxt != s or self.sample_rng.random() < self.keep:
            f = [float(self._feature(feat, i, 0, row, cache)) for feat in self.features]
            self.samples.append([s, f, int(nxt)])
        return nxt


def demonstrate(nodes, layout, world, seeds: list[int], keep: float, noise: float,
                rng: np.random.Generator, features: list) -> list:
    """Samples ``[state, features, next state]`` of episodes ``seeds`` of ``world``."""
    samples = []
    for seed in seeds:
        c = DemonstrationController(nodes, layout, features, rng, keep, noise)
        world.run_episode(c, seed=seed)
        samples += c.samples
    return samples


def feature_text(name: str) -> str:
    """``CanSee_resource`` -> ``CanSee(resource)`` (the rule syntax)."""
    base, _, target = name.partition("_")
    return f"{base}({target})" if target else base


def load_samples(path: str) -> dict:
    try:
        data = json.loads(Path(path).read_text())
    except OSError as err:
        raise ConfigError(path, None, "", f"cannot read file: {err.strerror}") from None
    except json.JSONDecodeError as err:
        raise ConfigError(path, err.lineno, "", f"not a samples file (JSON): {err.msg}") from None
    if not isinstance(data, dict) or not {"states", "features", "samples", "skeleton"} <= set(data):
        raise ConfigError(path, None, "", "not a samples file of `evoforage hfa demo`")
    return data


def tree_rules(model, features: list[str], boolean: list[bool], state: int,
               classes: list[int]) -> list[tuple[str, int]]:
    """A fitted decision tree as ``(condition, next state)`` rules, one per leaf that
    predicts another state than ``state``."""
    t = model.tree_
    rules = []

    def walk(node, tests):
        if t.children_left[node] == -1:
            target = classes[int(np.argmax(t.value[node][0]))]
            if target != state:
                rules.append((" and ".join(tests) if tests else "True", target))
            return
        f, thr = int(t.feature[node]), float(t.threshold[node])
        name = feature_text(features[f])
        if boolean[f]:
            left, right = f"not {name}", name
        else:  # six significant digits (the tree splits halfway between samples)
            left, right = f"{name} <= {thr:.6g}", f"{name} > {thr:.6g}"
        walk(t.children_left[node], tests + [left])
        walk(t.children_right[node], tests + [right])

    walk(0, [])
    return rules


def learn_tree(data: dict, max_depth: int, seed: int, test_fraction: float) -> dict:
    """Per-state decision trees from the samples; returns the learned rules, the states
    kept, and the accuracy of the written rules on the held-out fraction (drawn with the
    seeded generator)."""
    from sklearn.tree import DecisionTreeClassifier

    states, features = data["states"], data["features"]
    boolean = data["boolean"]
    samples = data["samples"]
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(samples))
    n_test = int(round(test_fraction * len(samples))) if len(samples) > 1 else 0
    test = [samples[k] for k in order[:n_test]]
    train = [samples[k] for k in order[n_test:]]
    learned: dict[int, list] = {}
    models: dict[int, tuple] = {}
    for s in range(len(states)):
        rows = [r for r in train if r[0] == s]
        if not rows:
            continue
        X = np.array([r[1] for r in rows], dtype=float)
        y = np.array([r[2] for r in rows])
        classes = sorted(set(y.tolist()))
        if len(classes) == 1:
            learned[s] = [] if classes[0] == s else [("True", classes[0])]
            models[s] = (None, classes[0])
            continue
        model = DecisionTreeClassifier(max_depth=max_depth, random_state=seed).fit(X, y)
        learned[s] = tree_rules(model, features, boolean, s, [int(c) for c in model.classes_])
        models[s] = (model, None)
    parsed = {s: [(parse_expression(c) if c != "True" else None, t) for c, t in rules]
              for s, rules in learned.items()}
    correct = 0
    for s, f, nxt in test:
        values = dict(zip(features, f))
        guess = s
        for cond, target in parsed.get(s, []):
            if cond is None or holds(cond, values):
                guess = target
                break
        correct += guess == nxt
    used = {r[0] for r in train} | {r[2] for r in train} | {data["start"]}
    return {"rules": learned, "used": sorted(used),
            "accuracy": correct / len(test) if test else None, "train": len(train),
            "test": len(test)}


def holds(expr, values: dict) -> bool:
    """A parsed rule on a sample's features (by their :func:`gp_name`)."""
    kind = expr[0]
    if kind == "and":
        return all(holds(e, values) for e in expr[1])
    if kind == "or":
        return any(holds(e, values) for e in expr[1])
    if kind == "not":
        return not holds(expr[1], values)
    if kind == "cmp":
        a, b = _value(expr[2], values), _value(expr[3], values)
        return {"<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b, "==": a == b,
                "!=": a != b}[expr[1]]
    return bool(_value(expr, values))


def _value(expr, values):
    if expr[0] == "feature":
        return values[gp_name(expr[1])]
    return expr[1]


def learned_yaml(data: dict, result: dict, name: str) -> str:
    """The learned automaton as YAML text."""
    import yaml

    states = data["states"]
    keep = [s for s in range(len(states)) if s in result["used"]]
    out = {"name": name, "description": f"learned from {len(data['samples'])} samples of "
                                        f"{data['skeleton']} (decision trees)",
           "start": states[data["start"]], "states": {}}
    for s in keep:
        entry = dict(data["behaviours"][s])
        rules = []
        for cond, target in result["rules"].get(s, []):
            if target in keep:
                rules.append(f"if {cond}: {states[target]}" if cond != "True"
                             else f"else: {states[target]}")
        if rules:
            entry["transitions"] = rules
        out["states"][states[s]] = entry
    return yaml.safe_dump(out, sort_keys=False, width=120)


def skeleton_info(nodes) -> dict:
    root = nodes[0].automaton
    behaviours = []
    for name in root.state_names:
        st = root.states[name]
        behaviours.append({"behaviour": str(st.behaviour)} if st.behaviour is not None
                          else {"automaton": str(st.automaton)})
    return {"skeleton": root.name, "states": root.state_names,
            "start": root.index(root.start), "behaviours": behaviours}


def sample_file(nodes, features: list[Feature], samples: list, extra: dict) -> dict:
    return {**skeleton_info(nodes), "features": [gp_name(f) for f in features],
            "boolean": [f.boolean for f in features], "samples": samples, **extra}
