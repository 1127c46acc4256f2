#!/usr/bin/env python3
"""The offline protocol (paper V-A) through a live orthonetd, as a robot would meet it: a fresh
daemon, its memory taught with the train split (`orthonet import`), then every test object
recognized through the Python client (client/python, Debian's python3-grpcio). Prints AIA, ACA
and per-class accuracy; the numbers must equal `orthonet-eval offline` with the same settings.

usage:
  tools/eval/daemon_offline.py [--build DIR] [--manifest CSV] [--json] [-- ORTHONETD_FLAGS...]

  tools/eval/daemon_offline.py -- --encoder cnn --cnn-model ../shared/models/mobilenetv2-12-int8-dequant-f32.onnx
"""
import argparse
import collections
import csv
import json
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from scratch_daemon import scratch_daemon  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--manifest", default="../shared/datasets/modelnet10/manifest.csv")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    ap.add_argument("flags", nargs="*", help="orthonetd flags (after --)")
    a = ap.parse_args()
    sys.path.insert(0, os.path.join(a.build, "client/python"))
    import orthonet  # the thin client, generated into the build folder

    manifest = os.path.join(ROOT, a.manifest) if not os.path.isabs(a.manifest) else a.manifest
    base = os.path.dirname(manifest)
    test = [r for r in csv.DictReader(open(manifest)) if r["split"] == "test"]
    with scratch_daemon(a.build, a.flags) as target:
        t0 = time.time()
        subprocess.run([os.path.join(a.build, "client/orthonet"), "--target", target, "--timeout",
                        "300", "import", manifest, "--split", "train"], check=True, cwd=ROOT,
                       stdout=subprocess.DEVNULL)
        teach_s = time.time() - t0
        client = orthonet.Client(target, timeout=60, client_name="daemon_offline")
        info = client.get_memory_info()
        per = collections.defaultdict(lambda: [0, 0])
        t0 = time.time()
        for r in test:
            path = r["path"] if os.path.isabs(r["path"]) else os.path.join(base, r["path"])
            answer = client.recognize(orthonet.cloud_from_pcd_file(path))
            per[r["category"]][0] += answer.category == r["category"]
            per[r["category"]][1] += 1
        recognize_s = time.time() - t0
    correct = sum(c for c, _ in per.values())
    result = {
        "flags": a.flags, "fingerprint": info.encoder_fingerprint, "views": info.views,
        "neighbours": info.neighbours, "vote_rule": info.vote_rule,
        "stored_frames": info.stored_frames, "test": len(test),
        "aia": correct / len(test), "aca": sum(c / n for c, n in per.values()) / len(per),
        "per_class": {k: c / n for k, (c, n) in sorted(per.items())},
        "teach_seconds": teach_s, "recognize_seconds": recognize_s,
    }
    if a.json:
        print(json.dumps(result, indent=1))
        return
    print(f"orthonetd {' '.join(a.flags)}\n  {info.encoder_fingerprint}, {info.views} views, "
          f"{info.vote_rule} of {info.neighbours}, stored frames {info.stored_frames}")
    print(f"  taught in {teach_s:.0f} s, {len(test)} recognized in {recognize_s:.0f} s: "
          f"AIA {result['aia']:.4f}, ACA {result['aca']:.4f}")
    for k, v in result["per_class"].items():
        print(f"  {k}: {v:.3f}")


if __name__ == "__main__":
    main()
