#!/usr/bin/env python3
"""A memory's round trip between the backends (docs/results/fleet.md): the ModelNet10 train split
taught into an SQLite file through a live daemon, copied with `orthonetd --copy-memory` into a
PostgreSQL database and back into a new SQLite file, then the test split recognized through a
daemon on each of the three; every answer (category, distance, nearest view id) must be the
same.

usage:
  tools/eval/copy_round_trip.py --postgres URI [--build DIR] [--manifest CSV] [--work DIR]
                                [-- ORTHONETD_FLAGS...]

  url=$(tools/scratch_postgres.sh start /tmp/pg)
  tools/eval/copy_round_trip.py --postgres "$url"
"""
import argparse
import csv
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
    ap.add_argument("--postgres", required=True, help="an empty orthonet database (libpq URI)")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--manifest", default="../shared/datasets/modelnet10/manifest.csv")
    ap.add_argument("--work", help="folder for the two SQLite files (default: a temporary one)")
    ap.add_argument("flags", nargs="*", help="orthonetd flags (after --)")
    a = ap.parse_args()
    sys.path.insert(0, os.path.join(a.build, "client/python"))
    import orthonet  # the thin client, generated into the build folder

    manifest = os.path.join(ROOT, a.manifest) if not os.path.isabs(a.manifest) else a.manifest
    base = os.path.dirname(manifest)
    rows = list(csv.DictReader(open(manifest)))
    test = [r for r in rows if r["split"] == "test"]
    work = a.work or tempfile.mkdtemp()
    robot, back = os.path.join(work, "robot.db"), os.path.join(work, "back.db")
    daemon = os.path.join(a.build, "server/orthonetd")

    with scratch_daemon(a.build, a.flags + ["--database", robot]) as target:
        t0 = time.time()
        subprocess.run([os.path.join(a.build, "client/orthonet"), "--target", target, "--timeout",
                        "300", "import", manifest, "--split", "train"], check=True, cwd=ROOT,
                       stdout=subprocess.DEVNULL)
        print(f"train split taught into {robot} in {time.time() - t0:.0f} s")
    for source, target in ((robot, a.postgres), (a.postgres, back)):
        t0 = time.time()
        out = subprocess.run([daemon, "--copy-memory", source, target], cwd=ROOT,
                             capture_output=True, text=True)
        if out.returncode != 0:
            sys.exit(out.stdout + out.stderr)
        print(f"--copy-memory {source} -> {target}: {time.time() - t0:.1f} s")
        print("  " + [l for l in (out.stdout + out.stderr).splitlines() if "copied" in l][-1])

    answers = {}
    for name, database in (("sqlite", robot), ("postgresql", a.postgres), ("sqlite copy", back)):
        with scratch_daemon(a.build, a.flags + ["--database", database]) as target:
            client = orthonet.Client(target, timeout=60, client_name="copy_round_trip")
            got, right, t0 = [], 0, time.time()
            for r in test:
                path = r["path"] if os.path.isabs(r["path"]) else os.path.join(base, r["path"])
                answer = client.recognize(orthonet.cloud_from_pcd_file(path))
                nearest = answer.candidates[0].nearest_view if answer.candidates else 0
                got.append((answer.category, answer.distance, nearest))
                right += answer.category == r["category"]
            answers[name] = got
            print(f"{name}: {len(test)} test objects in {time.time() - t0:.0f} s, "
                  f"AIA {right / len(test):.4f}")
    differ = {n: sum(x != y for x, y in zip(answers["sqlite"], g)) for n, g in answers.items()}
    print("answers that differ from the original memory's (category, distance, nearest view):",
          differ)
    sys.exit(1 if any(differ.values()) else 0)


if __name__ == "__main__":
    main()
