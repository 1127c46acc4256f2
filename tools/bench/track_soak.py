#!/usr/bin/python3
"""Soak of the daemon's tracks: many clients each sending views under many track ids, with the
daemon's resident memory (VmRSS) and its own track accounting (GetMemoryInfo) read before and
after, to see that the tracks stay within track_max and track_memory_mb under load.

usage: PYTHONPATH=build/client/python track_soak.py HOST:PORT DAEMON_PID PCD [options]
  --tracks N     track ids (default 1000)
  --views V      views per track (default 3)
  --clients C    concurrent clients (default 4)
  --no-tracks    the same load without track ids (the baseline of the RSS)
Prints one JSON object.
"""
import argparse
import concurrent.futures
import json
import time

import orthonet


def rss_kib(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return -1


def track_info(client):
    i = client.get_memory_info()
    return {"tracks_held": i.tracks_held, "track_views_held": i.track_views_held,
            "track_bytes_held": i.track_bytes_held, "tracks_evicted": i.tracks_evicted,
            "track_max": i.track_max, "track_memory_bytes": i.track_memory_bytes}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("target")
    p.add_argument("pid", type=int)
    p.add_argument("pcd")
    p.add_argument("--tracks", type=int, default=1000)
    p.add_argument("--views", type=int, default=3)
    p.add_argument("--clients", type=int, default=4)
    p.add_argument("--no-tracks", action="store_true")
    a = p.parse_args()
    cloud = orthonet.cloud_from_pcd_file(a.pcd)
    with orthonet.Client(a.target, timeout=120, client_name="track-soak") as c:
        c.teach("soak", [cloud])
        c.recognize(cloud)  # warm
        before = {"rss_kib": rss_kib(a.pid), **track_info(c)}

    def worker(first):
        # Client k sends tracks k, k + C, k + 2C, ...
        with orthonet.Client(a.target, timeout=120, client_name="track-soak") as c:
            for track in range(first, a.tracks, a.clients):
                for _ in range(a.views):
                    c.recognize(cloud, track_id="" if a.no_tracks else f"soak-{track}")

    start = time.monotonic()
    with concurrent.futures.ThreadPoolExecutor(a.clients) as pool:
        list(pool.map(worker, range(a.clients)))
    seconds = time.monotonic() - start
    with orthonet.Client(a.target, timeout=120, client_name="track-soak") as c:
        after = {"rss_kib": rss_kib(a.pid), **track_info(c)}
        c.forget_category("soak")
    print(json.dumps({"tracks": 0 if a.no_tracks else a.tracks, "views": a.views, "clients": a.clients,
                      "seconds": round(seconds, 1),
                      "recognize_per_second": round(a.tracks * a.views / seconds, 1),
                      "before": before, "after": after}, indent=2))


if __name__ == "__main__":
    main()
