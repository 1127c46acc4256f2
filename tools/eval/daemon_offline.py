#!/usr/bin/env python3
"""The offline protocol (paper V-A) through a live orthonetd, as a robot would meet it: a fresh
daemon, its memory taught with the train split (`orthonet import`), then every test object
recognized through the Python client (client/python, Debian's python3-grpcio). Prints AIA, ACA
and per-class accuracy; the numbers must equal `orthonet-eval offline` with the same settings.

With --classifier the test split is recognized by the memory alone, then after TrainClassifier
(the classifier head, paper V-B) with each answer's decider counted. With --hold-out CATEGORY
that category is left out of the first teaching and taught after the training (its objects are
then the memory's to answer while the head answers the others), and the head is trained again on
the whole memory, as the offline protocol trains it.

usage:
  tools/eval/daemon_offline.py [--build DIR] [--manifest CSV] [--json] [--classifier]
                               [--hold-out CATEGORY] [-- ORTHONETD_FLAGS...]

  tools/eval/daemon_offline.py -- --encoder cnn --cnn-model ../shared/models/mobilenetv2-12-int8-dequant-f32.onnx
"""
import argparse
import collections
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from scratch_daemon import scratch_daemon  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--manifest", default="../shared/datasets/modelnet10/manifest.csv")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    ap.add_argument("--classifier", action="store_true",
                    help="also train the classifier head and recognize the test split again")
    ap.add_argument("--hold-out", help="with --classifier: teach this category after training")
    ap.add_argument("flags", nargs="*", help="orthonetd flags (after --)")
    a = ap.parse_args()
    sys.path.insert(0, os.path.join(a.build, "client/python"))
    import orthonet  # the thin client, generated into the build folder

    manifest = os.path.join(ROOT, a.manifest) if not os.path.isabs(a.manifest) else a.manifest
    base = os.path.dirname(manifest)
    rows = list(csv.DictReader(open(manifest)))
    test = [r for r in rows if r["split"] == "test"]

    def teach(target, keep):
        """`orthonet import` of the train rows whose category passes keep (a manifest of them)."""
        with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows({**r, "path": os.path.join(base, r["path"])} for r in rows
                        if r["split"] == "train" and keep(r["category"]))
        try:
            subprocess.run([os.path.join(a.build, "client/orthonet"), "--target", target,
                            "--timeout", "300", "import", f.name, "--split", "train"], check=True,
                           cwd=ROOT, stdout=subprocess.DEVNULL)
        finally:
            os.unlink(f.name)

    def recognize_all(client):
        """Per category [correct, total], per decider [answers], and the latencies (ms)."""
        per = collections.defaultdict(lambda: [0, 0])
        deciders = collections.Counter()
        took = []
        for r in test:
            path = r["path"] if os.path.isabs(r["path"]) else os.path.join(base, r["path"])
            cloud = orthonet.cloud_from_pcd_file(path)
            t = time.time()
            answer = client.recognize(cloud)
            took.append((time.time() - t) * 1000)
            per[r["category"]][0] += answer.category == r["category"]
            per[r["category"]][1] += 1
            decider = "head" if answer.decided_by == orthonet.pb.DECIDER_HEAD else "memory"
            deciders[(r["category"], decider)] += 1
        correct = sum(c for c, _ in per.values())
        took.sort()
        return {
            "aia": correct / len(test), "aca": sum(c / n for c, n in per.values()) / len(per),
            "per_class": {k: c / n for k, (c, n) in sorted(per.items())},
            "decided_by": {f"{c}/{d}": n for (c, d), n in sorted(deciders.items())},
            "latency_ms": {"p50": took[len(took) // 2], "p99": took[int(len(took) * 0.99)]},
        }

    with scratch_daemon(a.build, a.flags) as target:
        t0 = time.time()
        teach(target, lambda c: c != a.hold_out)
        teach_s = time.time() - t0
        client = orthonet.Client(target, timeout=60, client_name="daemon_offline")
        info = client.get_memory_info()
        t0 = time.time()
        memory = recognize_all(client)
        recognize_s = time.time() - t0
        result = {
            "flags": a.flags, "fingerprint": info.encoder_fingerprint, "views": info.views,
            "neighbours": info.neighbours, "vote_rule": info.vote_rule,
            "stored_frames": info.stored_frames, "test": len(test),
            "teach_seconds": teach_s, "recognize_seconds": recognize_s, **memory,
        }
        if a.classifier:
            def train():
                t0 = time.time()
                client.train_classifier(wait=False)
                while True:
                    time.sleep(1)
                    head = client.get_classifier_info()
                    if not head.training:
                        break
                if not head.ready:
                    sys.exit("the training gave no head: " + head.problem)
                return {"train_seconds": head.train_seconds, "report": head.report,
                        "categories": list(head.categories), "trained_views": head.trained_views,
                        "wall_seconds": time.time() - t0}

            result["head"] = {**train(), **recognize_all(client)}
            if a.hold_out:
                # The held-out category taught after the training: the memory's to answer.
                teach(target, lambda c: c == a.hold_out)
                result["head"]["then_taught"] = {"category": a.hold_out, **recognize_all(client)}
                # Trained again on the whole memory: what the offline protocol trains on.
                result["head_retrained"] = {**train(), **recognize_all(client)}
    if a.json:
        print(json.dumps(result, indent=1))
        return
    print(f"orthonetd {' '.join(a.flags)}\n  {info.encoder_fingerprint}, {info.views} views, "
          f"{info.vote_rule} of {info.neighbours}, stored frames {info.stored_frames}")
    print(f"  taught in {teach_s:.0f} s, {len(test)} recognized in {recognize_s:.0f} s: "
          f"AIA {result['aia']:.4f}, ACA {result['aca']:.4f}")
    for k, v in result["per_class"].items():
        print(f"  {k}: {v:.3f}")
    phases = [("head", result.get("head")),
              ("then taught " + str(a.hold_out), result.get("head", {}).get("then_taught")),
              ("head retrained", result.get("head_retrained"))]
    for name, h in phases:
        if not h:
            continue
        print(f"  {name}: AIA {h['aia']:.4f}, ACA {h['aca']:.4f}, Recognize p50 "
              f"{h['latency_ms']['p50']:.1f} ms (memory alone {result['latency_ms']['p50']:.1f} ms)")
        for k, v in h["decided_by"].items():
            print(f"    decided {k}: {v}")


if __name__ == "__main__":
    main()
