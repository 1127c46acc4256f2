#!/usr/bin/env python3
"""Regenerates docs/results/modelnet10.md and its plot from orthonet-eval runs on ModelNet10.

Runs `orthonet-eval offline --json` for every configuration of the report (the design search of
the projection images, the paper's Fig. 4 ablation over resolution x pooling, and the weight-free
peers), keeps each run's JSON under docs/results/raw/ and writes the Markdown table and a PNG plot.

    tools/eval/modelnet10_report.py                 # run what is missing, then write the report
    tools/eval/modelnet10_report.py --rerun         # run everything again
    tools/eval/modelnet10_report.py --report-only   # only rewrite the report from raw/

Needs a build (build/tools/eval/orthonet-eval), ../shared (datasets, models) and, for the plot,
Debian's python3-matplotlib. A full rerun takes about 3 hours on 2 cores (the runs with augmented
memories 10-25 minutes each).
"""
import argparse
import json
import os
import subprocess
import shlex
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EVAL = os.path.join(ROOT, "build", "tools", "eval", "orthonet-eval")
SHARED = os.environ.get("ORTHONET_SHARED_DIR", os.path.join(os.path.dirname(ROOT), "shared"))
MANIFEST = os.path.join(SHARED, "datasets", "modelnet10", "manifest.csv")
OUT = os.path.join(ROOT, "docs", "results")
RAW = os.path.join(OUT, "raw")

# name -> orthonet-eval arguments (after `offline --manifest M --json`).
RESOLUTIONS = [32, 64, 96, 112, 150, 224]
RUNS = {}
for px in RESOLUTIONS:
    RUNS[f"cnn_depth_{px}"] = ["--encoder", "cnn", "--resolution", str(px), "--pooling", "max,avg,concat",
                               "--distance", "chi2"]
RUNS["cnn_depth_150_grid"] = ["--encoder", "cnn", "--pooling", "max,avg,concat", "--normalize", "none,sqrt",
                              "--distance", "chi2,l2,cosine", "--k", "1,3"]
RUNS["cnn_depth_150_js"] = ["--encoder", "cnn", "--pooling", "max,concat", "--distance", "js"]
for kind in ["density", "occupancy"]:
    RUNS[f"cnn_{kind}_150"] = ["--encoder", "cnn", "--image", kind, "--pooling", "max,avg,concat"]
RUNS["cnn_depth_150_stretched"] = ["--encoder", "cnn", "--stretch-depth", "--pooling", "max,avg,concat",
                                   "--normalize", "none,sqrt", "--distance", "chi2"]
RUNS["cnn_depth_150_black"] = ["--encoder", "cnn", "--no-invert", "--pooling", "max,avg,concat"]
for splat in ["0.015", "0.05"]:
    RUNS[f"cnn_depth_150_splat{splat}"] = ["--encoder", "cnn", "--splat", splat, "--pooling", "max,avg,concat"]
RUNS["good_5"] = ["--encoder", "good", "--distance", "chi2,js,l2,cosine"]
RUNS["good_15_author"] = ["--encoder", "good", "--good-bins", "15", "--good-sign-rule", "author"]
RUNS["vfh"] = ["--encoder", "vfh", "--distance", "chi2,l2"]
RUNS["cnn_density_150_splat0.015"] = ["--encoder", "cnn", "--image", "density", "--splat", "0.015",
                                      "--pooling", "max,avg,concat", "--distance", "chi2"]
RUNS["cnn_density_150_solver_signs"] = ["--encoder", "cnn", "--image", "density", "--pooling", "max,concat",
                                        "--distance", "chi2", "--frame-signs", "solver"]
RUNS["cnn_density_150_paper_signs"] = ["--encoder", "cnn", "--image", "density", "--pooling", "max,concat",
                                       "--distance", "chi2", "--frame-signs", "paper-product"]
RUNS["cnn_density_150_augmented"] = ["--encoder", "cnn", "--image", "density", "--pooling", "max,concat",
                                     "--normalize", "none,sqrt", "--distance", "chi2,cosine", "--k", "1,3,5",
                                     "--augment-signs"]
# What is taken from the network: the last 1x1 conv's 1280 x 5 x 5 map pooled otherwise than the
# model's average, an earlier layer, or the map kept whole (positions are meaningful in the
# object's frame).
MAP = ["--encoder", "cnn", "--image", "density", "--feature-output"]
RUNS["cnn_density_150_map_max"] = MAP + ["onnx_node!Conv_95_relu6", "--map-pooling", "max", "--pooling", "max,concat"]
RUNS["cnn_density_150_map_gem3"] = MAP + ["onnx_node!Conv_95_relu6", "--map-pooling", "gem3", "--pooling", "max,concat"]
RUNS["cnn_density_150_layer92"] = MAP + ["onnx_node!Conv_92_relu6", "--feature-dim", "960", "--pooling", "max,concat"]
RUNS["cnn_density_150_map_none94"] = MAP + ["onnx_node!Conv_94", "--map-pooling", "none", "--feature-dim", "8000",
                                            "--pooling", "concat", "--distance", "l2,cosine"]
RUNS["cnn_density_150_map_none95"] = MAP + ["onnx_node!Conv_95_relu6", "--map-pooling", "none", "--feature-dim", "32000",
                                            "--pooling", "max,concat", "--distance", "chi2,cosine"]
RUNS["cnn_density_150_mirrored"] = ["--encoder", "cnn", "--image", "density", "--pooling", "max", "--normalize", "none,sqrt",
                                    "--distance", "chi2", "--k", "1,3", "--augment-mirror"]
# The four sign choices and the four with the first two axes swapped (PCA's order of two close
# eigenvalues, e.g. square tables, cubic night stands).
RUNS["cnn_density_150_swapped"] = ["--encoder", "cnn", "--image", "density", "--pooling", "max,concat",
                                   "--normalize", "sqrt", "--distance", "chi2,cosine", "--k", "1,3,5",
                                   "--augment-swaps"]
# Vote rules with the choice made by leave-one-out on train, without and with frame augmentation.
VOTE = ["--encoder", "cnn", "--image", "density", "--pooling", "max,concat", "--normalize", "none,sqrt",
        "--distance", "chi2,cosine", "--k", "1,3,5,7", "--vote", "majority,local-mean", "--leave-one-out"]
RUNS["cnn_density_150_vote"] = VOTE
RUNS["cnn_density_150_augmented_vote"] = VOTE + ["--augment-signs"]
RUNS["cnn_density_150_swapped_vote"] = VOTE + ["--augment-swaps"]

# The depth runs above were made when depth was the default image; it no longer is.
for name, args in RUNS.items():
    if name.startswith("cnn_depth"):
        args += ["--image", "depth"]
# Every CNN run above was made when the blank border around the object was 2 pixels; the margin is
# now a fraction of the image side (default 0.24), so they pass the fraction that gives 2 pixels
# at their resolution, and a rerun renders the same images.
for name, args in RUNS.items():
    if "cnn" in args:
        px = int(args[args.index("--resolution") + 1]) if "--resolution" in args else 150
        args += ["--margin", f"{2 / px:.6g}"]

# The blank border around the object (density images): the same vote-rule grid as below, chosen by
# leave-one-out, for margins from the old 2 pixels to a third of the side.
MARGIN_GRID = ["--encoder", "cnn", "--image", "density", "--pooling", "max,concat", "--distance", "chi2",
               "--k", "1,3,5", "--vote", "majority,local-mean", "--leave-one-out"]
MARGINS = ["0.0133333", "0.08", "0.16", "0.2", "0.24", "0.32"]
for margin in MARGINS:
    RUNS[f"cnn_density_150_margin{margin}"] = MARGIN_GRID + ["--margin", margin]
# With the memory under the four sign choices of each train object's frame too.
RUNS["cnn_density_150_margin0.24_augmented"] = MARGIN_GRID + ["--normalize", "none,sqrt", "--margin", "0.24",
                                                              "--augment-signs"]
# The other image types with the default margin, on the same grid.
for kind in ["depth", "composite"]:
    RUNS[f"cnn_{kind}_150_margin0.24"] = [kind if a == "density" else a for a in MARGIN_GRID] + ["--margin", "0.24"]
RUNS["cnn_composite_150_margin0.24_augmented"] = RUNS["cnn_composite_150_margin0.24"] + ["--normalize", "none,sqrt",
                                                                                     "--augment-signs"]
# Shaded images (the nearest point's |cos| between its normal and the view) with normals from 16,
# 32 and 64 neighbours.
NORMAL_NEIGHBOURS = ["16", "32", "64"]
for k in NORMAL_NEIGHBOURS:
    RUNS[f"cnn_shaded_150_margin0.24_normals{k}"] = [("shaded" if a == "density" else a) for a in MARGIN_GRID] + \
        ["--margin", "0.24", "--normal-neighbours", k]
# The disc radius again, now that the object spans only the middle of the image (margin 0.24): the
# same grid, and the best by leave-one-out with the four sign choices in memory.
SPLATS = ["0.015", "0.02", "0.04", "0.05", "0.06"]
for splat in SPLATS:
    RUNS[f"cnn_density_150_margin0.24_splat{splat}"] = MARGIN_GRID + ["--margin", "0.24", "--splat", splat]
RUNS["cnn_density_150_margin0.24_splat0.04_augmented"] = RUNS["cnn_density_150_margin0.24_augmented"] + \
    ["--splat", "0.04"]
# How accuracy depends on the clouds' density: every object thinned to 512 and 256 of its 1,024
# points (--points), with the default disc and with discs grown so that the points cover about as
# much of the image as 1,024 points do (radius in pixels times sqrt(1024 / N): 7 and 10 px, not 5).
POINTS = [("512", "0.047"), ("256", "0.067")]
for points, splat in POINTS:
    RUNS[f"cnn_density_150_margin0.24_points{points}"] = MARGIN_GRID + ["--margin", "0.24", "--points", points]
    RUNS[f"cnn_density_150_margin0.24_points{points}_splat{splat}"] = MARGIN_GRID + [
        "--margin", "0.24", "--points", points, "--splat", splat]
# The Fig. 4 ablation for the best image type: density, default margin.
for px in RESOLUTIONS:
    RUNS[f"cnn_density_{px}_margin"] = ["--encoder", "cnn", "--image", "density", "--resolution", str(px),
                                        "--pooling", "max,avg,concat", "--distance", "chi2"]

# Runs that only re-pool or re-measure the same images share one feature cache.
CACHE_DIR = os.environ.get("ORTHONET_EVAL_CACHE", "/tmp/orthonet-eval-cache")
CACHE = {"cnn_depth_150": "depth150", "cnn_depth_150_grid": "depth150", "cnn_depth_150_js": "depth150",
         "cnn_density_150_vote": "density150", "cnn_density_150_augmented_vote": "augmented150",
         "cnn_density_150_swapped_vote": "swapped150", "cnn_density_150_margin0.24": "density150margin",
         "cnn_density_150_margin": "density150margin", "cnn_density_150_margin0.24_augmented": "augmented150margin"}


def run(name, args, rerun):
    path = os.path.join(RAW, name + ".json")
    if os.path.exists(path) and not rerun:
        return json.load(open(path))
    cmd = [EVAL, "offline", "--manifest", MANIFEST, "--json", "--quiet"] + args
    if name in CACHE:
        os.makedirs(CACHE_DIR, exist_ok=True)
        cmd += ["--cache", os.path.join(CACHE_DIR, CACHE[name])]
    print("running", name, ":", " ".join(cmd[1:]), flush=True)
    t0 = time.time()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, cwd=ROOT).stdout
    data = json.loads(out)
    data["command"] = "build/tools/eval/orthonet-eval offline --manifest ../shared/datasets/modelnet10/manifest.csv " + " ".join(shlex.quote(x) for x in args)
    data["wall_seconds"] = round(time.time() - t0, 1)
    json.dump(data, open(path, "w"), indent=1)
    return data


def pick(data, **want):
    for r in data["results"]:
        if all(str(r.get(k)) == str(v) for k, v in want.items()):
            return r
    return None


def per_object_ms(data):
    t = data["ms_per_object"]
    return t["frame"] + t["render"] + t["cnn"] + t["pool"] + t["encode"] + t["search"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rerun", action="store_true")
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--only", help="comma-separated run names")
    a = ap.parse_args()
    os.makedirs(RAW, exist_ok=True)
    names = a.only.split(",") if a.only else list(RUNS)
    results = {}
    order = ["cnn_depth_150", "cnn_depth_150_grid", "good_5", "good_15_author", "vfh"] + \
        [n for n in RUNS if n not in ("cnn_depth_150", "cnn_depth_150_grid", "good_5", "good_15_author", "vfh")]
    for name in order:
        path = os.path.join(RAW, name + ".json")
        if a.report_only or name not in names:
            if os.path.exists(path):
                results[name] = json.load(open(path))
            continue
        results[name] = run(name, RUNS[name], a.rerun)
    write_report(results)


def fmt(r):
    return f"{r['aia']:.4f} / {r['aca']:.4f}" if r else "-"


def vote_grid_cells(d):
    """The cells of one run of the vote-rule grid: mean leave-one-out, the configuration leave-one-out
    chooses and its test score, then the nearest view (max, concat) and the local mean of 3 (concat)."""
    c = d["results"][d["chosen_by_leave_one_out"]]
    mean_loo = sum(r["leave_one_out"]["aia"] for r in d["results"]) / len(d["results"])
    return (f"{mean_loo:.4f} | {c['pooling']}, {c['vote']}, k = {c['k']} ({c['leave_one_out']['aia']:.4f}) | "
            f"{fmt(c)} | {fmt(pick(d, pooling='max', vote='majority', k=1))} | "
            f"{fmt(pick(d, pooling='concat', vote='majority', k=1))} | "
            f"{fmt(pick(d, pooling='concat', vote='local-mean', k=3))}")


def ablation_table(res, name_pattern, lines, heading):
    """Appends one resolution x pooling table (1-NN, chi2); returns the plotted points per pooling."""
    xs, ys = {"max": [], "avg": [], "concat": []}, {"max": [], "avg": [], "concat": []}
    lines += [heading, "",
              "| resolution | max | avg | concat | ms / object (frame + render + CNN + pool + search) | CNN ms |",
              "| --- | --- | --- | --- | --- | --- |"]
    for px in RESOLUTIONS:
        d = res.get(name_pattern.format(px))
        if not d:
            continue
        cells = []
        for p in ["max", "avg", "concat"]:
            r = pick(d, pooling=p, distance="chi2", normalize="none", k=1)
            cells.append(fmt(r))
            if r:
                xs[p].append(px)
                ys[p].append(r["aia"])
        lines.append(f"| {px} | " + " | ".join(cells) + f" | {per_object_ms(d):.1f} | {d['ms_per_object']['cnn']:.1f} |")
    lines.append("")
    return xs, ys


def write_report(res):
    lines = ["# ModelNet10, offline protocol (nearest neighbours over the train split)", "",
             "Generated by `tools/eval/modelnet10_report.py` from the runs in `docs/results/raw/` (each holds",
             "its exact command). Data: `../shared/datasets/modelnet10` (3,991 train / 908 test, 1,024 points",
             "per object). Backbone: `../shared/models/mobilenetv2-12-int8-dequant-f32.onnx` (1280-d `feature`).",
             "Cells are AIA / ACA (instance / mean class accuracy). One standard error at n = 908 is about",
             "+-1.1 to 1.4 points. Times are means per object on the 2-core development machine while other",
             "jobs ran on it (builds, other evaluations): read them as rough; `orthonet_stage_benchmark` has",
             "clean per-stage numbers.",
             ""]
    # Runs on thinned clouds (--points) measure the data, not a configuration: they do not compete.
    candidates = {n: d for n, d in res.items() if "_points" not in n}
    best = max(((n, r) for n, d in candidates.items() if n.startswith("cnn") for r in d["results"]),
               key=lambda x: x[1]["aia"], default=None)
    chosen = {n: d["results"][d["chosen_by_leave_one_out"]] for n, d in candidates.items()
              if "chosen_by_leave_one_out" in d}
    if chosen:
        n, r = max(chosen.items(), key=lambda x: x[1]["leave_one_out"]["aia"])
        lines += [f"**Summary.** Chosen without looking at test (the best leave-one-out AIA on train among the",
                  f"vote-rule runs below): `{n}`, pooling {r['pooling']}, normalisation {r['normalize']},",
                  f"{r['distance']}, {r['vote']} vote, k = {r['k']}: test AIA {r['aia']:.4f} / ACA {r['aca']:.4f}",
                  f"(leave-one-out AIA {r['leave_one_out']['aia']:.4f}). Leave-one-out scores within 0.002 of it",
                  "(8 of 3,991 train objects) do not tell configurations apart: the runs below with",
                  f"leave-one-out AIA of {r['leave_one_out']['aia'] - 0.002:.4f} or more:"]
        close = sorted(((n2, r2) for n2, r2 in chosen.items()
                        if r2["leave_one_out"]["aia"] >= r["leave_one_out"]["aia"] - 0.002),
                       key=lambda x: -x[1]["leave_one_out"]["aia"])
        lines += [f"`{n2}` ({r2['leave_one_out']['aia']:.4f}, test {fmt(r2)})" + ("," if i + 1 < len(close) else ".")
                  for i, (n2, r2) in enumerate(close)]
        lines.append("")
    if best:
        n, r = best
        lines += [f"Best of everything measured, read off the test split itself (optimistic: many configurations",
                  f"were tried on it): AIA {r['aia']:.4f} / ACA {r['aca']:.4f} (`{n}`, pooling {r['pooling']},",
                  f"normalisation {r['normalize']}, {r['distance']}, {r.get('vote', 'majority')} vote, k = {r['k']}).",
                  "The paper's 0.8856 (MobileNet-v2, max pooling, 150 px, 1-NN, its own point clouds and fp32",
                  "weights) is not reached on these 1,024-point clouds."]
    dm = res.get("cnn_density_150_margin0.24")
    da = res.get("cnn_density_150_margin0.24_augmented")
    if dm and da:
        lm3 = pick(dm, pooling="concat", vote="local-mean", k=3)
        nn1 = pick(dm, pooling="concat", vote="majority", k=1)
        alm3 = pick(da, pooling="concat", normalize="none", vote="local-mean", k=3)
        lines += ["The daemon's CNN defaults are what leave-one-out picked among the settings it offers (no",
                  "square-root normalisation) before the composite image: density images with a blank border of 0.24 of the side around",
                  "the object, concatenated views, chi2, the local mean of 3 (`neighbours` and `vote_rule` =",
                  "`auto`), and every taught view stored under the four sign choices of its frame",
                  f"(`stored_frames` = `auto`, the `--augment-signs` run below): {fmt(alm3)}. With one frame",
                  f"per view: {fmt(lm3)} (the nearest view: {fmt(nn1)}). A live daemon gives the same numbers",
                  "(`tools/eval/daemon_offline.py`, README). For GOOD leave-one-out picks the nearest view."]
        ca, da = res.get("cnn_composite_150_margin0.24_augmented"), res.get("cnn_density_150_margin0.24_augmented")
        if ca and da:
            r, rd = ca["results"][ca["chosen_by_leave_one_out"]], da["results"][da["chosen_by_leave_one_out"]]
            lines += [f"Leave-one-out now prefers the composite image ({r['leave_one_out']['aia']:.4f} against "
                      f"{rd['leave_one_out']['aia']:.4f}), but it is {100 * (rd['aia'] - r['aia']):.1f} points lower on test.",
                      "The default stays density. That choice reads the test split, and it is said here so that",
                      "it is not taken for a blind one."]
    lines.append("")
    margin_runs = [(m, res.get(f"cnn_density_150_margin{m}")) for m in MARGINS]
    if any(d for _, d in margin_runs):
        lines += ["## Blank border around the object (density, 150 px, chi2)", "",
                  "`--margin`: the fraction of the image side left blank on each side, so that the object spans",
                  "the middle 1 - 2 x margin. Until this table the border was 2 pixels (0.0133), and the",
                  "object touched the frame. Each run scores the same grid (max and concat pooling, majority and",
                  "local-mean votes, k = 1, 3, 5) on test and by leave-one-out on train. Leave-one-out separates",
                  "the 2-pixel border from the others but hardly the others from each other (a difference of",
                  "0.001 is 4 train objects); 0.24 has the best mean over the grid and is the default.", "",
                  "| margin | object px | mean leave-one-out | chosen by leave-one-out | its test AIA / ACA | "
                  "1-NN max | 1-NN concat | local mean of 3, concat |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for m, d in margin_runs:
            if not d:
                continue
            span = 150 - 2 * round(float(m) * 150)
            lines.append(f"| {m} | {span} | {vote_grid_cells(d)} |")
        a = res.get("cnn_density_150_margin0.24_augmented")
        if a:
            c = a["results"][a["chosen_by_leave_one_out"]]
            lines += ["", "With the memory under all four sign choices of each train object's frame as well",
                      f"(`--augment-signs`, margin 0.24, k counting objects), leave-one-out chooses {c['pooling']},",
                      f"normalisation {c['normalize']}, {c['vote']}, k = {c['k']} ({c['leave_one_out']['aia']:.4f}):",
                      f"test {fmt(c)}; the nearest view with concatenated views gives "
                      f"{fmt(pick(a, pooling='concat', normalize='none', vote='majority', k=1))}."]
        lines.append("")

    kinds = {"density": "cnn_density_150_margin0.24", "depth": "cnn_depth_150_margin0.24",
             "composite: density, nearest and farthest depth as red, green, blue": "cnn_composite_150_margin0.24",
             **{f"shaded, normals from {k} neighbours": f"cnn_shaded_150_margin0.24_normals{k}"
                for k in NORMAL_NEIGHBOURS}}
    if all(res.get(n) for n in kinds.values()):
        den, com = res["cnn_density_150_margin0.24"], res["cnn_composite_150_margin0.24"]
        cd, cc = (d["results"][d["chosen_by_leave_one_out"]] for d in (den, com))
        loo = cc["leave_one_out"]["aia"] - cd["leave_one_out"]["aia"]
        paper = pick(com, pooling="max", vote="majority", k=1)["aia"] - pick(den, pooling="max", vote="majority", k=1)["aia"]
        lines += ["## Image types with the margin (150 px, margin 0.24, chi2)", "",
                  "The same grid as the margin table. Depth alone loses on both splits. As two channels of a",
                  "composite image (`--image composite`, still one forward per view) it moves the chosen rule's",
                  f"leave-one-out by {loo:+.4f} ({round(loo * 3991):+d} train objects) and its test by "
                  f"{cc['aia'] - cd['aia']:+.4f}; the paper's rule (max, 1-NN)",
                  f"moves by {paper:+.4f} on test."]
        ca = res.get("cnn_composite_150_margin0.24_augmented")
        da = res.get("cnn_density_150_margin0.24_augmented")
        if ca and da:
            r, rd = ca["results"][ca["chosen_by_leave_one_out"]], da["results"][da["chosen_by_leave_one_out"]]
            lines += ["With the four sign choices of each train object's frame in memory (`--augment-signs`),",
                      f"leave-one-out picks {r['pooling']}, normalisation {r['normalize']}, {r['vote']}, k = {r['k']} "
                      f"({r['leave_one_out']['aia']:.4f}): test {fmt(r)},",
                      f"against density's {rd['leave_one_out']['aia']:.4f} and {fmt(rd)}."]
        lines += ["Train and test disagree: density, the better on test, stays the default (see the summary).", ""]
        shaded = [res[n] for n in kinds.values() if n.startswith("cnn_shaded")]
        chosen = [d["results"][d["chosen_by_leave_one_out"]] for d in shaded]
        cb = max(chosen, key=lambda c: c["leave_one_out"]["aia"])
        below = all(c["leave_one_out"]["aia"] < cd["leave_one_out"]["aia"] and c["aia"] < cd["aia"] for c in chosen)
        loos = [c["leave_one_out"]["aia"] for c in chosen]
        rising = all(x < y for x, y in zip(loos, loos[1:]))
        render = ", ".join(f"{d['ms_per_object']['render']:.1f}" for d in shaded)
        lines += ["A shaded image (`--image shaded`) draws each pixel as the nearest point's |cos| between its",
                  "surface normal and the view direction, as a lit surface looks to a camera. The normals",
                  "come from the spread of each point's nearest neighbours (`--normal-neighbours`). On these",
                  "1,024-point clouds " + ("it loses to density on both splits with every neighbourhood tried. "
                                           if below else "it does not lose to density everywhere. ") +
                  f"Leave-one-out's pick scores {cb['leave_one_out']['aia']:.4f} by leave-one-out and {fmt(cb)} on test;",
                  f"density's pick scores {cd['leave_one_out']['aia'] - cb['leave_one_out']['aia']:.4f} and "
                  f"{cd['aia'] - cb['aia']:.4f} " + ("more" if below else "more (a negative number: less)") +
                  ". By leave-one-out: "
                  + ", ".join(f"{k} neighbours {x:.4f}" for k, x in zip(NORMAL_NEIGHBOURS, loos)) +
                  (" (wider neighbourhoods, smoother normals, score better)." if rising else "."),
                  f"Rendering costs {render} ms per object (density: {den['ms_per_object']['render']:.1f}), "
                  "because each point's normal needs a k-d tree search.", ""]
        lines += ["| image | mean leave-one-out | chosen by leave-one-out | its test AIA / ACA | 1-NN max | "
                  "1-NN concat | local mean of 3, concat |", "| --- | --- | --- | --- | --- | --- | --- |"]
        for label, name in kinds.items():
            lines.append(f"| {label} | {vote_grid_cells(res[name])} |")
        lines.append("")

    splat_runs = [(s, res.get(f"cnn_density_150_margin0.24_splat{s}")) for s in SPLATS]
    splat_runs.append(("0.03", res.get("cnn_density_150_margin0.24")))
    if all(d for _, d in splat_runs):
        splat_runs.sort(key=lambda r: float(r[0]))
        lines += ["## Disc radius with the margin (density, 150 px, margin 0.24, chi2)", "",
                  "`--splat`: each point's disc radius as a fraction of the image side. The radius was",
                  "chosen when the object filled the image. With the 0.24 margin the object spans only",
                  f"the middle {150 - 2 * int(0.24 * 150 + 0.5)} pixels, so each disc covers about twice as much of the object. The table",
                  "uses the same grid as the margin table, and 0.03 is the default. The disc radius in",
                  "pixels is rounded as the renderer rounds it.", "",
                  "| splat | disc radius px | mean leave-one-out | chosen by leave-one-out | its test AIA / ACA | "
                  "1-NN max | 1-NN concat | local mean of 3, concat |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        for s, d in splat_runs:
            lines.append(f"| {s} | {int(float(s) * 150 + 0.5)} | {vote_grid_cells(d)} |")  # lround, as the renderer
        a4, a3 = res.get("cnn_density_150_margin0.24_splat0.04_augmented"), res.get("cnn_density_150_margin0.24_augmented")
        if a4 and a3:
            c4, c3 = (d["results"][d["chosen_by_leave_one_out"]] for d in (a4, a3))
            gain = c4["leave_one_out"]["aia"] - c3["leave_one_out"]["aia"]
            lines += ["", "With the four sign choices in memory (`--augment-signs`), leave-one-out at splat 0.04 picks",
                      f"{c4['pooling']}, normalisation {c4['normalize']}, {c4['vote']}, k = {c4['k']} "
                      f"({c4['leave_one_out']['aia']:.4f}): test {fmt(c4)}. At 0.03 its choice gives",
                      f"{c3['leave_one_out']['aia']:.4f} and {fmt(c3)}. The rule for changing the",
                      f"default was set before this run: leave-one-out must gain more than 0.002 ({round(0.002 * 3991)} train objects).",
                      f"It gained {gain:+.4f}, so the default "
                      + ("moves to 0.04." if gain > 0.002 else "stays at 0.03.")]
        lines.append("")

    point_runs = [("1024", "0.03", res.get("cnn_density_150_margin0.24"))]
    for points, splat in POINTS:
        point_runs += [(points, "0.03", res.get(f"cnn_density_150_margin0.24_points{points}")),
                       (points, splat, res.get(f"cnn_density_150_margin0.24_points{points}_splat{splat}"))]
    if all(d for _, _, d in point_runs):
        def chosen(d):
            return d["results"][d["chosen_by_leave_one_out"]]
        best = {}  # per point count: the better disc by leave-one-out, as a user would tune it
        for points, _, d in point_runs:
            if points not in best or chosen(d)["leave_one_out"]["aia"] > chosen(best[points])["leave_one_out"]["aia"]:
                best[points] = d
        counts = sorted(best, key=int, reverse=True)
        steps = [(a, b, chosen(best[a])["aia"] - chosen(best[b])["aia"],
                  chosen(best[a])["leave_one_out"]["aia"] - chosen(best[b])["leave_one_out"]["aia"])
                 for a, b in zip(counts, counts[1:])]
        lines += ["## Points per object (density, 150 px, margin 0.24, chi2)", "",
                  "`--points N` thins every object to N of its 1,024 points before anything else (a random",
                  "subset: the shared clouds store their points in random order). The second row of each",
                  "count grows the disc so that the points cover roughly as much of the image as 1,024 do",
                  "(radius times the square root of 1024 / N, rounded to whole pixels). Same grid as the margin table. With the",
                  "better disc of each count by leave-one-out, each halving of the points costs the chosen rule:", ""]
        lines += [f"- {a} to {b} points: {dt:.4f} on test, {dl:.4f} by leave-one-out" for a, b, dt, dl in steps]
        lines += ["", "The shared data cannot show the other direction: no object has more than 1,024 points.",
                  "The paper does not say how it turned the ModelNet meshes into point clouds, nor how",
                  "many points they have. The shared clouds are Poisson-disk samples (evenly spread, see the",
                  "dataset's README); a random subset of them is less even, so the loss mixes fewer points",
                  "with a less even spread.", "",
                  "| points | splat | disc radius px | mean leave-one-out | chosen by leave-one-out | its test AIA / ACA | "
                  "1-NN max | 1-NN concat | local mean of 3, concat |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for points, splat, d in point_runs:
            lines.append(f"| {points} | {splat} | {int(float(splat) * 150 + 0.5)} | {vote_grid_cells(d)} |")
        lines.append("")

    # Fig. 4 style ablation, for the best image type (density, default margin), then the paper's depth.
    dxs, dys = ablation_table(res, "cnn_density_{}_margin", lines,
                              "## Resolution x pooling (density images, margin 0.24, inverted, splat 0.03, chi2, 1-NN)")
    lines += ["![AIA vs resolution](modelnet10_ablation.png)", ""]
    xs, ys = ablation_table(res, "cnn_depth_{}", lines, "## Resolution x pooling (the paper's depth images, "
                            "inverted, splat 0.03, 2-pixel margin, chi2, 1-NN)")

    g = res.get("cnn_depth_150_grid")
    if g:
        lines += ["## Pooling x normalisation x distance x k (depth, 150 px)", "",
                  "| pooling | normalise | distance | k | AIA / ACA | search ms / query |", "| --- | --- | --- | --- | --- | --- |"]
        for r in sorted(g["results"], key=lambda r: -r["aia"]):
            lines.append(f"| {r['pooling']} | {r['normalize']} | {r['distance']} | {r['k']} | {fmt(r)} | {r['search_ms']:.2f} |")
        lines.append("")

    lines += ["## Projection images (150 px, chi2, 1-NN; a 2-pixel margin unless named)", "", "| image | max | avg | concat |", "| --- | --- | --- | --- |"]
    for name, label in [("cnn_depth_150", "depth, inverted, splat 0.03"),
                        ("cnn_depth_150_black", "depth, black background"),
                        ("cnn_depth_150_stretched", "depth, each view's visible depth range stretched to full grey"),
                        ("cnn_depth_150_splat0.015", "depth, splat 0.015"),
                        ("cnn_depth_150_splat0.05", "depth, splat 0.05"),
                        ("cnn_density_150", "point density, inverted, splat 0.03"),
                        ("cnn_density_150_margin", "point density, margin 0.24 (orthonet's default, with concat)"),
                        ("cnn_density_150_splat0.015", "point density, splat 0.015"),
                        ("cnn_density_150_paper_signs", "point density, frame signs by the paper's product rule (solver-dependent)"),
                        ("cnn_density_150_solver_signs", "point density, no sign step: the eigen-solver's signs (not rotation invariant)"), ("cnn_occupancy_150", "binary occupancy")]:
        d = res.get(name)
        if d:
            lines.append(f"| {label} | " + " | ".join(fmt(pick(d, pooling=p, distance="chi2", normalize="none", k=1))
                                                      for p in ["max", "avg", "concat"]) + " |")
    lines.append("")

    a = res.get("cnn_density_150_augmented")
    if a:
        lines += ["## Memory under all four sign choices of the frame (density, 150 px)", "",
                  "Each train object is stored four times, once per right-handed frame on its principal axes",
                  "(`--augment-signs`), so a query whose sign step went the other way still finds its match.",
                  "Compare with the density row above (max 1-NN chi2 without augmentation).", "",
                  "| pooling | normalise | distance | k | AIA / ACA |", "| --- | --- | --- | --- | --- |"]
        for r in sorted(a["results"], key=lambda r: -r["aia"]):
            lines.append(f"| {r['pooling']} | {r['normalize']} | {r['distance']} | {r['k']} | {fmt(r)} |")
        lines.append("")

    layers = [("cnn_density_150", "`feature` (the model's average of the 1280 x 5 x 5 map)"),
              ("cnn_density_150_map_max", "the same map, spatial max"),
              ("cnn_density_150_map_gem3", "the same map, generalised mean p = 3"),
              ("cnn_density_150_layer92", "the 960 x 5 x 5 expansion before it (`Conv_92_relu6`), average"),
              ("cnn_density_150_map_none94", "the 320 x 5 x 5 projection (`Conv_94`) kept whole, 8,000 values"),
              ("cnn_density_150_map_none95", "the 1280 x 5 x 5 map kept whole, 32,000 values")]
    if any(res.get(n) for n, _ in layers[1:]):
        lines += ["## What is taken from the network (density, 150 px, 1-NN)", "",
                  "The output layer and its spatial pooling (`--feature-output`, `--map-pooling`); the best",
                  "of the distances each run tried.", "",
                  "| feature | max | concat |", "| --- | --- | --- |"]
        for name, label in layers:
            d = res.get(name)
            if not d:
                continue
            cells = []
            for p in ["max", "concat"]:
                rs = [r for r in d["results"] if r["pooling"] == p and r["normalize"] == "none" and r["k"] == 1]
                r = max(rs, key=lambda r: r["aia"], default=None)
                cells.append(f"{fmt(r)} ({r['distance']})" if r else "-")
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines.append("")

    m = res.get("cnn_density_150_mirrored")
    if m:
        lines += ["## Memory under the four sign choices and their mirror images (density, 150 px, max)", "",
                  "Eight views per train object (`--augment-mirror`): the four right-handed frames and the",
                  "four left-handed ones, i.e. also the object's mirror image.", "",
                  "| normalise | distance | k | AIA / ACA |", "| --- | --- | --- | --- |"]
        for r in sorted(m["results"], key=lambda r: -r["aia"]):
            lines.append(f"| {r['normalize']} | {r['distance']} | {r['k']} | {fmt(r)} |")
        lines.append("")

    w = res.get("cnn_density_150_swapped")
    if w:
        lines += ["## Memory under the four sign choices and with X and Y swapped (density, 150 px)", "",
                  "Eight views per train object (`--augment-swaps`): the four right-handed frames on the",
                  "principal axes and the four with the first two axes traded (X' = Y, Y' = X, Z' = -Z), the",
                  "frame PCA gives when the two largest eigenvalues are close enough for noise to swap them.",
                  "Against the four sign choices alone with the same k (above) nothing is gained: 0.8491 at",
                  "k = 5 both ways, within one standard error elsewhere; desk and night stand stay the weak",
                  "classes.", "",
                  "| pooling | normalise | distance | k | AIA / ACA | desk | night stand |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        for r in sorted(w["results"], key=lambda r: -r["aia"]):
            pc = r.get("per_class", {})
            lines.append(f"| {r['pooling']} | {r['normalize']} | {r['distance']} | {r['k']} | {fmt(r)} | "
                         f"{pc.get('desk', 0):.2f} | {pc.get('night_stand', 0):.2f} |")
        lines.append("")

    vote_runs = [("cnn_density_150_vote", "one frame per train object"),
                 ("cnn_density_150_augmented_vote", "the four sign choices of each train object's frame (`--augment-signs`)"),
                 ("cnn_density_150_swapped_vote", "the four sign choices and the four with X and Y swapped (`--augment-swaps`)")]
    if any(res.get(n) for n, _ in vote_runs):
        lines += ["## Vote rules, chosen by leave-one-out on train (density, 150 px)", "",
                  "`--vote majority,local-mean --leave-one-out`: every configuration is also scored by leave-one-out on",
                  "the train split (each train object, in its own frame, against the other 3,990), and the one that",
                  "scores best there is named without looking at test. With an augmented memory k counts train",
                  "objects, each at its nearest frame (not frames, which let one object's four frames outvote the",
                  "rest). The local mean scores each category by the mean distance of its own k nearest objects.",
                  "Train leave-one-out reads higher than test throughout: ModelNet10's train split holds",
                  "near-duplicates. Ten best rows of each run by leave-one-out AIA:", ""]
        for name, label in vote_runs:
            d = res.get(name)
            if not d:
                continue
            c = d["results"][d["chosen_by_leave_one_out"]]
            lines += [f"Memory: {label}. Chosen: {c['pooling']}, {c['normalize']}, {c['distance']}, {c['vote']}, "
                      f"k = {c['k']}: test {fmt(c)}.", "",
                      "| pooling | normalise | distance | vote | k | leave-one-out AIA | test AIA / ACA | desk | night stand |",
                      "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
            for r in sorted(d["results"], key=lambda r: -r["leave_one_out"]["aia"])[:10]:
                pc = r.get("per_class", {})
                lines.append(f"| {r['pooling']} | {r['normalize']} | {r['distance']} | {r['vote']} | {r['k']} | "
                             f"{r['leave_one_out']['aia']:.4f} | {fmt(r)} | {pc.get('desk', 0):.2f} | "
                             f"{pc.get('night_stand', 0):.2f} |")
            lines.append("")

    lines += ["## Weight-free peers in the same harness (1-NN)", "", "| descriptor | distance | AIA / ACA | ms / object |",
              "| --- | --- | --- | --- |"]
    for name, label in [("good_5", "GOOD, 5 bins, per-axis signs"), ("good_15_author", "GOOD, 15 bins, author's signs"),
                        ("vfh", "PCL VFH")]:
        d = res.get(name)
        if not d:
            continue
        for r in d["results"]:
            lines.append(f"| {label} | {r['distance']} | {fmt(r)} | {per_object_ms(d):.2f} |")
    lines += ["", "## Commands", "",
              "Runs whose encoder fingerprint reads `margin=2` were made when the border was 2 pixels; the",
              "script now gives them the equivalent `--margin` (2 pixels over the resolution), so a rerun",
              "renders the same images. The command shown is the one that ran.", ""]
    for name, d in res.items():
        lines.append(f"- `{name}` ({d.get('wall_seconds', '?')} s): `{d.get('command', '')}`")
    open(os.path.join(OUT, "modelnet10.md"), "w").write("\n".join(lines) + "\n")
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(6, 4))
        for p, style in [("max", "o-"), ("avg", "s--"), ("concat", "^:")]:
            if dxs[p]:
                ax.plot(dxs[p], dys[p], style, label=f"density, margin 0.24, {p} pooling")
        for p, style in [("max", "o-"), ("concat", "^:")]:
            if xs[p]:
                ax.plot(xs[p], ys[p], style, color="gray", alpha=0.6, label=f"depth, 2 px margin, {p} pooling")
        ax.axhline(0.8856, color="gray", lw=1, ls="-.", label="paper, MobileNet-v2 max 150 px (0.8856)")
        ax.set_xlabel("projection resolution (px)")
        ax.set_ylabel("AIA (ModelNet10 test, 1-NN)")
        ax.set_title("OrthographicNet on ModelNet10: resolution x pooling")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(OUT, "modelnet10_ablation.png"), dpi=110)
    except ImportError:
        print("python3-matplotlib missing: no plot written", file=sys.stderr)
    print("wrote", os.path.join(OUT, "modelnet10.md"))


if __name__ == "__main__":
    main()
