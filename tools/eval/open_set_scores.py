#!/usr/bin/env python3
"""Compares open-set ("unknown") scores on CNN descriptors that orthonet-eval has cached.

Reads the train split's feature cache of `orthonet-eval offline --encoder cnn --augment-signs
--cache F` (F.train: per object, its stored frames x 3 views x the CNN's features) and runs the
open-set validation protocol of docs/results/sensor_views.md on train objects only: per seed,
5 categories taught with 30 objects each (every stored frame kept, as the daemon does), 20 other
objects of each of the 10 categories asked in their own frame. Prints the AUROC between the
taught and the new categories' objects for each score. Needs numpy (Debian: python3-numpy).

  tools/eval/open_set_scores.py /tmp/up.cache.train [--pooling concat|max] [--seeds 1,2,3]
                                [--query-frames own|all]

As the daemon does, a taught object counts once, at its nearest stored frame, and the category
scale asks each taught object in its own frame of the others; it samples 32 views per category
for that, this script all of them. Paths are taken as CATEGORY/SPLIT/FILE (the shared manifest's).
"""
import argparse
import struct

import numpy as np

VIEWS, FEATURES = 3, 1280


def read_cache(path):
    data = open(path, "rb").read()
    off = 0

    def u64():
        nonlocal off
        (v,) = struct.unpack_from("<Q", data, off)
        off += 8
        return v

    def text():
        nonlocal off
        n = u64()
        off += n
        return data[off - n:off].decode()

    text()  # the encoder's fingerprint
    paths, rows = [], []
    for _ in range(u64()):
        paths.append(text())
        n = u64()
        rows.append(np.frombuffer(data, np.float32, n, off))
        off += 4 * n + 40  # features, then five timings
    return paths, rows


def chi2(queries, memory):
    out = np.empty((len(queries), len(memory)), np.float32)
    for i, q in enumerate(queries):
        s, d = q + memory, q - memory
        out[i] = 0.5 * np.where(s > 0, d * d / np.maximum(s, 1e-30), 0).sum(1)
    return out


def auroc(known, new):
    k, n = np.asarray(known)[None, :], np.asarray(new)[:, None]
    return (n > k).mean() + 0.5 * (n == k).mean()


def squared_euclidean(queries, memory):
    return (queries**2).sum(1)[:, None] + (memory**2).sum(1)[None, :] - 2 * queries @ memory.T


def gaussian(rows, shrink):
    """Mean, principal axes and variances of rows, with a variance floor of shrink x the mean
    variance along the axes the rows span (a covariance of rank <= rows is not invertible)."""
    mean = rows.mean(0)
    _, s, axes = np.linalg.svd(rows - mean, full_matrices=False)
    var = s**2 / len(rows)
    return mean, axes, var, shrink * var.mean()


def mahalanobis(points, model):
    mean, axes, var, floor = model
    r = points - mean
    p = r @ axes.T
    return (p**2 / (var + floor)).sum(1) + ((r**2).sum(1) - (p**2).sum(1)) / floor


def softmax_head(memory, labels, classes, queries, steps=300, rate=0.05, l2=1e-3):
    """Logits of a linear softmax trained on the taught views (standardised, full-batch descent)."""
    mean, sd = memory.mean(0), memory.std(0) + 1e-6
    z, q = (memory - mean) / sd, (queries - mean) / sd
    w, b, onehot = np.zeros((z.shape[1], classes)), np.zeros(classes), np.eye(classes)[labels]
    for _ in range(steps):
        logits = z @ w + b
        p = np.exp(logits - logits.max(1, keepdims=True))
        g = (p / p.sum(1, keepdims=True) - onehot) / len(z)
        w -= rate * (z.T @ g + l2 * w)
        b -= rate * g.sum(0)
    return q @ w + b


def scores_for(memory, memory_cat, frames, queries, known):
    """memory: the taught objects' rows, `frames` consecutive rows per object."""
    out = {}
    labels = np.array([list(known).index(c) for c in memory_cat])
    logits = softmax_head(memory, labels, len(known), queries)
    top = logits.max(1, keepdims=True)
    p = np.exp(logits - top)
    out["linear softmax on the taught views: 1 - max probability"] = (
        -(p / p.sum(1, keepdims=True)).max(1))
    out["linear softmax: energy (-logsumexp of the logits)"] = -(np.log(p.sum(1)) + top[:, 0])
    objects = len(memory) // frames
    object_cat = memory_cat[::frames]

    def per_object(distances):
        # As the daemon counts: each taught view once, at its nearest stored frame.
        return distances.reshape(len(distances), objects, frames).min(2)

    def mean_nearest(distances, cat, k=3):
        return np.sort(distances[:, object_cat == cat], 1)[:, :k].mean(1)

    d = per_object(chi2(queries, memory))
    mean3 = np.stack([mean_nearest(d, c) for c in known], 1)
    out["chi2 distance, nearest view"] = d.min(1)
    # The daemon's novelty: mean of 3 nearest over the category's leave-one-out median, each
    # taught view asked in its own frame of the others.
    dm = per_object(chi2(memory[::frames], memory))
    np.fill_diagonal(dm, np.inf)
    scale = [np.median(mean_nearest(dm[object_cat == c], c)) for c in known]
    novelty = mean3 / np.array(scale)[None, :]
    out["chi2 novelty (the daemon's rule)"] = novelty[np.arange(len(queries)), mean3.argmin(1)]
    for name, transform in [("l2-normalised", lambda a: a),
                            ("square root, l2-normalised", lambda a: np.sqrt(np.maximum(a, 0)))]:
        m = transform(memory)
        m = m / np.linalg.norm(m, axis=1, keepdims=True)
        q = transform(queries)
        q = q / np.linalg.norm(q, axis=1, keepdims=True)
        e = per_object(squared_euclidean(q, m))
        out[f"{name}: nearest view"] = e.min(1)
        out[f"{name}: mean of 3 nearest"] = np.sort(e, 1)[:, :3].mean(1)
        for shrink in (0.1, 0.5):
            means = {c: m[memory_cat == c].mean(0) for c in known}
            residual = m - np.stack([means[c] for c in memory_cat])
            _, axes, var, floor = gaussian(residual, shrink)
            per_cat = np.stack(
                [mahalanobis(q, (means[c], axes, var, floor)) for c in known], 1).min(1)
            out[f"{name}: Mahalanobis, tied, shrink {shrink}"] = per_cat
            background = gaussian(m, shrink)
            out[f"{name}: relative Mahalanobis, shrink {shrink}"] = (
                per_cat - mahalanobis(q, background))
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("train_cache")
    parser.add_argument("--pooling", choices=["concat", "max"], default="concat")
    parser.add_argument("--seeds", default="1,2,3")
    parser.add_argument("--query-frames", choices=["own", "all"], default="own")
    args = parser.parse_args()
    paths, rows = read_cache(args.train_cache)
    kept = [i for i, r in enumerate(rows) if len(r) > 0]  # objects that could not be encoded: none
    paths, rows = [paths[i] for i in kept], [rows[i] for i in kept]
    x = np.stack(rows).reshape(len(rows), -1, VIEWS, FEATURES)
    x = x.reshape(*x.shape[:2], -1) if args.pooling == "concat" else x.max(axis=2)
    names = sorted({p.split("/")[-3] for p in paths})
    cat = np.array([names.index(p.split("/")[-3]) for p in paths])
    frames = x.shape[1]
    table = {}
    seeds = [int(s) for s in args.seeds.split(",")]
    for seed in seeds:
        rng = np.random.default_rng(seed)
        known = rng.choice(len(names), 5, replace=False)
        taught, asked = [], []
        for c in range(len(names)):
            objects = rng.permutation(np.where(cat == c)[0])
            if c in known:
                taught += list(objects[:30])
                asked += list(objects[30:50])
            else:
                asked += list(objects[:20])
        taught, asked = np.array(taught), np.array(asked)
        memory = x[taught].reshape(len(taught) * frames, -1)
        memory_cat = cat[np.repeat(taught, frames)]
        # With --query-frames all: each score averaged over the query's stored frames.
        query_frames = range(frames) if args.query_frames == "all" else [0]
        per_frame = [scores_for(memory, memory_cat, frames, x[asked, f], known)
                     for f in query_frames]
        found = {name: np.mean([s[name] for s in per_frame], 0) for name in per_frame[0]}
        is_known = np.isin(cat[asked], known)
        for name, score in found.items():
            table.setdefault(name, []).append(auroc(score[is_known], score[~is_known]))
        print(f"seed {seed}: taught {', '.join(names[c] for c in known)}", flush=True)
    print(f"\n| score ({args.pooling}) | " + " | ".join(f"seed {s}" for s in seeds) + " | mean |")
    print("| --- |" + " --- |" * (len(seeds) + 1))
    for name, values in table.items():
        print(f"| {name} | " + " | ".join(f"{v:.3f}" for v in values) +
              f" | {np.mean(values):.3f} |")


if __name__ == "__main__":
    main()
