#!/usr/bin/env python3
"""How far can a plan agree with people (Kendall tau) and still look human (two-sample test)?

A check of the evaluator's two targets that pull apart, independent of the Rust code: orders are
drawn from a pairwise-logit model P(order) ~ exp(beta * sum over ordered pairs of
log(n[a<b] / n[b<a])), with pair counts n from the training folds (what a model can know) or
from the held-out people themselves (an oracle no model has). beta -> infinity is the consensus
(Kemeny) order; beta ~ 1 draws orders as varied as people. Prints tau and c2st per beta.

    python3 -m venv .venv && .venv/bin/pip install numpy
    .venv/bin/python crates/sequence_research/docs/frontier.py [train|oracle] [beta ...]

Dataset: BOXED_DATASET or ../shared/boxed/Dataset (beside the project). Participants are split
round-robin into 5 folds (not the Rust evaluator's split); tau and c2st are defined as there.
"""
import collections
import glob
import itertools
import json
import math
import os
import random
import re
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
DATASET = os.environ.get(
    "BOXED_DATASET", os.path.join(HERE, "..", "..", "..", "..", "shared", "boxed", "Dataset")
)


def object_name(instance_id):
    return re.split(r"[(-]", instance_id)[0].strip()


def load_scenes():
    scenes = []
    for folder in sorted(glob.glob(os.path.join(DATASET, "p*_s*"))):
        participant = int(re.search(r"p(\d+)_s\d+$", folder).group(1))
        with open(os.path.join(folder, "PickPlace_dataset.json")) as f:
            placements = json.load(f)
        seen, order = set(), []
        for p in placements:  # a re-placed instance counts at its first placement
            if p["id"] not in seen:
                seen.add(p["id"])
                order.append(object_name(p["id"]))
        scenes.append((participant, order))
    if not scenes:
        sys.exit(f"no BoxED scenes under {DATASET}: set BOXED_DATASET")
    return scenes


def items(order):
    copies = collections.Counter()
    out = []
    for o in order:
        out.append((o, copies[o]))
        copies[o] += 1
    return out


def kendall_tau(pred, truth):
    """k-th copy matched to k-th copy, pairs of the same object ignored."""
    pos = {it: i for i, it in enumerate(items(pred))}
    true_pos = {it: i for i, it in enumerate(items(truth))}
    agree = disagree = 0
    for a, b in itertools.combinations(true_pos, 2):
        if a[0] != b[0]:
            s = (pos[a] - pos[b]) * (true_pos[a] - true_pos[b])
            agree += s > 0
            disagree += s < 0
    return (agree - disagree) / max(1, agree + disagree)


def pair_counts(orders):
    """n[(a, b)] = orders in which a's first copy comes before b's."""
    n = collections.Counter()
    for order in orders:
        first = {}
        for t, o in enumerate(order):
            first.setdefault(o, t)
        for a in first:
            for b in first:
                if first[a] < first[b]:
                    n[(a, b)] += 1
    return n


def draw(order, n, beta, rng, sweeps=30):
    """Metropolis over object orders with adjacent swaps; copies kept together."""
    objs = sorted(set(order), key=lambda o: rng.random())
    logodds = lambda a, b: math.log((n[(a, b)] + 1.0) / (n[(b, a)] + 1.0))
    for _ in range(sweeps * len(objs) if len(objs) > 1 else 0):
        k = rng.randrange(len(objs) - 1)
        a, b = objs[k], objs[k + 1]
        gain = beta * (logodds(b, a) - logodds(a, b))
        if gain >= 0 or rng.random() < math.exp(gain):
            objs[k], objs[k + 1] = b, a
    copies = collections.Counter(order)
    return [o for o in objs for _ in range(copies[o])]


def pair_features(order, index):
    first = {}
    for t, o in enumerate(order):
        first.setdefault(index[o], t)
    f = [1.0]
    for i, j in itertools.combinations(range(len(index)), 2):
        f.append(0.0 if i not in first or j not in first else (1.0 if first[i] < first[j] else -1.0))
    return f


def logistic_regression(x, y, l2=1.0):
    """L2-penalised (intercept free), by Newton's method."""
    w = np.zeros(x.shape[1])
    s = 2 * y - 1
    penalty = l2 * np.eye(len(w))
    penalty[0, 0] = 0
    for _ in range(30):
        sig = 1 / (1 + np.exp(s * (x @ w)))
        grad = x.T @ (-s * sig) + penalty @ w
        hess = (x * (sig * (1 - sig))[:, None]).T @ x + penalty + 1e-9 * np.eye(len(w))
        step = np.linalg.solve(hess, grad)
        w -= step
        if np.abs(step).max() < 1e-8:
            break
    return w


def c2st(real, fake, folds, k, index):
    fr = np.array([pair_features(o, index) for o in real])
    ff = np.array([pair_features(o, index) for o in fake])
    folds = np.array(folds)
    accuracy = []
    for f in range(k):
        train, test = folds != f, folds == f
        w = logistic_regression(
            np.vstack([fr[train], ff[train]]), np.r_[np.ones(train.sum()), np.zeros(train.sum())]
        )
        zr, zf = fr[test] @ w, ff[test] @ w
        right = np.where(zr == 0, 0.5, zr > 0).sum() + np.where(zf == 0, 0.5, zf < 0).sum()
        accuracy.append(right / (2 * test.sum()))
    return float(np.mean(accuracy))


def main():
    source = sys.argv[1] if len(sys.argv) > 1 else "train"
    betas = [float(b) for b in sys.argv[2:]] or [0.5, 0.7, 1.0, 3.0, 100.0]
    scenes = load_scenes()
    k = 5
    people = sorted({p for p, _ in scenes})
    fold_of = {p: i % k for i, p in enumerate(people)}
    index = {o: i for i, o in enumerate(sorted({o for _, order in scenes for o in order}))}
    for beta in betas:
        real, fake, folds, taus = [], [], [], []
        for f in range(k):
            test = [o for p, o in scenes if fold_of[p] == f]
            known = test if source == "oracle" else [o for p, o in scenes if fold_of[p] != f]
            n = pair_counts(known)
            for i, order in enumerate(test):
                plan = draw(order, n, beta, random.Random(f * 100_000 + i))
                real.append(order)
                fake.append(plan)
                folds.append(f)
                taus.append(kendall_tau(plan, order))
        print(f"{source} beta {beta:g}: tau {np.mean(taus):.3f}  c2st {c2st(real, fake, folds, k, index):.3f}")


if __name__ == "__main__":
    main()
