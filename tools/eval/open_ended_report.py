#!/usr/bin/env python3
"""Regenerates docs/results/open-ended.md and its plots from the JSON of `orthonet-eval open-ended`.

usage:
  tools/eval/open_ended_report.py [--run] [--build DIR] [--out DIR]

With --run, the evaluations are run first (in process: GOOD, OrthographicNet-MobileNet-v2 and VFH
at tau 0.67, the tau sweep 0.7/0.8/0.9 for OrthographicNet, the local mean of 3, OrthographicNet
with the paper's one-frame memory (--stored-frames object); then the same protocol over gRPC
against a fresh orthonetd for GOOD and OrthographicNet) and their JSON is written to
docs/results/raw/open_ended_*.json. Without it, the committed JSON is read. Plots need
python3-matplotlib (Debian package).
"""
import argparse
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MANIFEST = "../shared/datasets/modelnet10/manifest.csv"
sys.path.insert(0, os.path.join(ROOT, "tools"))
from scratch_daemon import scratch_daemon  # noqa: E402
MODEL = "../shared/models/mobilenetv2-12-int8-dequant-f32.onnx"

# The paper's Table 4 (Washington RGB-D, 51 categories, 10 experiments) and Table 5 (tau sweep).
PAPER = [
    ("GOOD (paper, RGB-D)", 1659.20, 39.20, 17.28, 0.66, 0.74),
    ("OrthographicNet-MobileNet-v2 (paper, RGB-D)", 1342.60, 51.00, 8.97, 0.77, 0.80),
]
PAPER_TAU = {0.67: (1342.60, 51, 8.97, 0.77, 0.80), 0.7: (1384, 51, 9.90, 0.77, 0.80),
             0.8: (1943, 51, 10.41, 0.81, 0.84), 0.9: (1972, 34, 10.82, 0.87, 0.93)}


def run(cmd, out_path):
    print("+", " ".join(cmd), ">", out_path, file=sys.stderr)
    with open(out_path, "w") as out:
        subprocess.run(cmd, check=True, stdout=out, cwd=ROOT)


def run_over_grpc(build, encoder_args, out_path):
    with scratch_daemon(build, encoder_args) as target:
        run([os.path.join(build, "tools/eval/orthonet-eval"), "open-ended", "--manifest",
             MANIFEST, "--target", target, "--experiments", "10", "--json"], out_path)


def fmt(stat, digits=2):
    return f"{stat['mean']:.{digits}f} ± {stat['std']:.{digits}f}"


def reasons(r):
    return ", ".join(f"{n}× {k}" for k, n in sorted(r["stop_reasons"].items()))


def plot_fig7(run_, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    exp = run_["experiments"][0]
    cols = exp["trace_columns"]
    rows = [dict(zip(cols, r)) for r in exp["trace"]]
    it = list(range(1, len(rows) + 1))
    fig, ax = plt.subplots(4, 1, figsize=(10, 13))
    ax[0].plot(it, [r["protocol_accuracy"] for r in rows], color="tab:blue", lw=1.2)
    ax[0].axhline(run_["threshold"], color="green", ls="--", label=f"threshold {run_['threshold']}")
    for intro in exp["introductions"]:
        x = intro["after_iteration"] + 0.5
        ax[0].axvline(x, color="red", ls="--", lw=0.8)
        ax[0].text(x, 1.07, intro["category"], rotation=90, fontsize=8, va="bottom", color="red")
    ax[0].set_ylim(0, 1.05)
    ax[0].set_xlim(0, len(rows) + 1)
    ax[0].set_ylabel("protocol accuracy")
    ax[0].set_xlabel("question / correction iteration")
    ax[0].legend(loc="lower right")
    # GCA at the last iteration with n learned categories.
    gca_by_n = {}
    for r in rows:
        gca_by_n[r["learned"]] = r["global_accuracy"]
    ns = sorted(gca_by_n)
    ax[1].plot(ns, [gca_by_n[n] for n in ns], marker="o")
    ax[1].set_xlabel("learned categories")
    ax[1].set_ylabel("global classification accuracy")
    ax[1].set_ylim(0, 1.05)
    ax[2].step([0] + [r + 1 for r in range(len(rows))],
               [1] + [r["learned"] for r in rows], where="post")
    ax[2].set_xlabel("question / correction iteration")
    ax[2].set_ylabel("learned categories")
    names = [i["category"] for i in exp["introductions"]]
    ax[3].bar(names, [exp["instances"][n] for n in names], color="tab:orange")
    ax[3].set_ylabel("stored instances")
    ax[3].set_xlabel("category (in order of introduction)")
    ax[3].tick_params(axis="x", rotation=30)
    fig.suptitle(f"{run_['method']}, experiment 1 (seed {exp['seed']}), ModelNet10, "
                 f"tau {run_['threshold']}")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--run", action="store_true", help="run the evaluations first")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--out", default=os.path.join(ROOT, "docs/results"))
    a = ap.parse_args()
    raw = os.path.join(a.out, "raw")
    os.makedirs(raw, exist_ok=True)
    paths = {k: os.path.join(raw, f"open_ended_{k}.json")
             for k in ("methods", "tau", "grpc_good", "grpc_cnn", "vote", "frames", "frames_vote")}
    if a.run:
        ev = os.path.join(a.build, "tools/eval/orthonet-eval")
        # The paper's nearest view, named: the tool's default follows the encoder (as orthonetd's
        # neighbours = auto), which is the local mean of 3 for the CNN (the "vote" run).
        run([ev, "open-ended", "--manifest", MANIFEST, "--encoder", "good,cnn,vfh",
             "--neighbours", "1", "--experiments", "10", "--json"], paths["methods"])
        run([ev, "open-ended", "--manifest", MANIFEST, "--encoder", "cnn", "--threshold",
             "0.7,0.8,0.9", "--neighbours", "1", "--experiments", "10", "--json"], paths["tau"])
        run([ev, "open-ended", "--manifest", MANIFEST, "--encoder", "good,cnn", "--neighbours", "3",
             "--vote", "local-mean", "--experiments", "10", "--json"], paths["vote"])
        # The paper's memory (each view in its own frame only) against the CNN's default, which
        # stores every view under all four sign choices (stored_frames = auto).
        run([ev, "open-ended", "--manifest", MANIFEST, "--encoder", "cnn", "--stored-frames",
             "object", "--neighbours", "1", "--experiments", "10", "--json"], paths["frames"])
        run([ev, "open-ended", "--manifest", MANIFEST, "--encoder", "cnn", "--stored-frames",
             "object", "--neighbours", "3", "--vote", "local-mean", "--experiments", "10",
             "--json"], paths["frames_vote"])
        run_over_grpc(a.build, ["--neighbours", "1"], paths["grpc_good"])
        run_over_grpc(a.build, ["--encoder", "cnn", "--cnn-model", MODEL, "--neighbours", "1"],
                      paths["grpc_cnn"])
    data = {k: json.load(open(p)) for k, p in paths.items() if os.path.exists(p)}
    methods = data["methods"]["runs"]
    proto = data["methods"]["protocol"]
    pool = data["methods"]["pool"]

    md = []
    md.append("# Open-ended evaluation on ModelNet10 (simulated teacher)\n")
    md.append("Generated by `tools/eval/open_ended_report.py` from `docs/results/raw/open_ended_*.json` "
              "(rerun everything with `tools/eval/open_ended_report.py --run`). Do not edit by hand.\n")
    md.append(f"Pool: all {pool['objects']} objects of `{pool['manifest']}` ({pool['categories']} "
              f"categories, train and test splits together, {pool['skipped']} skipped). Protocol "
              f"(paper V-C): {proto['experiments']} experiments with seeds {proto['seed']}.."
              f"{proto['seed'] + proto['experiments'] - 1}, {proto['initial_instances']} instances "
              f"per introduced category, window {proto['window_factor']}n, give up after "
              f"{proto['give_up']} iterations. The same seed gives every method the same category "
              f"and instance order.\n")
    md.append("## Methods at tau = 0.67 (mean ± std over the experiments)\n")
    md.append("| method | QCI | ALC | AIC | GCA | APA | stop reasons | s / experiment |")
    md.append("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in methods:
        s = r["summary"]
        md.append(f"| {r['method']} (in process) | {fmt(s['qci'], 1)} | {fmt(s['alc'], 1)} | "
                  f"{fmt(s['aic'])} | {fmt(s['gca'], 3)} | {fmt(s['apa'], 3)} | {reasons(r)} | "
                  f"{fmt(s['seconds'], 1)} |")
    for key in ("grpc_good", "grpc_cnn"):
        if key in data:
            for r in data[key]["runs"]:
                s = r["summary"]
                md.append(f"| {r['method']} (over gRPC) | {fmt(s['qci'], 1)} | {fmt(s['alc'], 1)} | "
                          f"{fmt(s['aic'])} | {fmt(s['gca'], 3)} | {fmt(s['apa'], 3)} | "
                          f"{reasons(r)} | {fmt(s['seconds'], 1)} |")
    for name, qci, alc, aic, gca, apa in PAPER:
        md.append(f"| {name} | {qci:.1f} | {alc:.1f} | {aic:.2f} | {gca:.2f} | {apa:.2f} | "
                  f"lack of data (OrthographicNet) | |")
    md.append("")
    md.append("The paper's rows are its Table 4 on the Washington RGB-D dataset (51 categories, "
              "~250,000 views): they are the reference the issue asks to compare to, not the same "
              "experiment. ModelNet10 has 10 categories, so QCI and ALC are not comparable in "
              "scale; GCA, APA and AIC are.\n")
    md.append("Descriptors: GOOD 5 bins per-axis sign rule (orthonetd's default encoder); "
              "OrthographicNet = MobileNet-v2 on the three density projections at 150 px with "
              "concatenated view features, every taught and corrected view stored under all four "
              "sign choices of its frame (orthonetd's `cnn` defaults, see modelnet10.md); VFH "
              "from PCL. All with chi-squared 1-NN (the paper's nearest view; orthonetd's default "
              "for the CNN is the local mean of 3, below) and the encoder's calibrated unknown "
              "distance (an \"unknown\" answer counts as wrong and is corrected), as orthonetd "
              "answers.\n")

    if "grpc_good" in data or "grpc_cnn" in data:
        md.append("## In process vs over gRPC\n")
        md.append("The same teacher drives a live `orthonetd` (fresh SQLite file, loopback TCP) "
                  "through the C++ client library: Teach with the PCD files, Recognize, Correct "
                  "by the returned `view_id`. The metrics must equal the in-process ones "
                  "(tests/integration/open_ended_test.cpp checks every answer on a small run).\n")
        md.append("| method | identical metrics in all experiments | s / experiment in process | s / experiment over gRPC |")
        md.append("| --- | --- | --- | --- |")
        by_enc = {r["encoder"]: r for r in methods}
        for key in ("grpc_good", "grpc_cnn"):
            if key not in data:
                continue
            g = data[key]["runs"][0]
            local = by_enc.get(g["encoder"])
            if not local:
                continue
            same = all(all(a[m] == b[m] for m in ("qci", "alc", "aic", "gca", "apa", "stop_reason"))
                       for a, b in zip(local["experiments"], g["experiments"]))
            md.append(f"| {local['method']} | {'yes' if same else 'NO'} | "
                      f"{fmt(local['summary']['seconds'], 2)} | {fmt(g['summary']['seconds'], 2)} |")
        md.append("")
        md.append("In process, an object is encoded the first time it is asked and reused by later "
                  "experiments (experiment 1 carries the encoding cost); over gRPC the daemon "
                  "encodes every request. Same machine (2 cores), sequential runs.\n")

    if "vote" in data:
        md.append("## Local-mean vote of 3 (orthonetd's default for `cnn`: `neighbours`, `vote_rule` = `auto`)\n")
        md.append("The same experiments with each category scored by the mean distance of its own 3 "
                  "nearest stored views (all of them while it has fewer) instead of the nearest view "
                  "(docs/results/modelnet10.md: the rule that leave-one-out on ModelNet10's train "
                  "split picks for the CNN).\n")
        md.append("| method | vote | QCI | ALC | AIC | GCA | APA | stop reasons |")
        md.append("| --- | --- | --- | --- | --- | --- | --- | --- |")
        by_enc = {r["encoder"]: r for r in methods}
        for r in data["vote"]["runs"]:
            for x, vote in ((by_enc.get(r["encoder"]), "nearest view"), (r, "local mean of 3")):
                if not x:
                    continue
                s = x["summary"]
                md.append(f"| {x['method']} | {vote} | {fmt(s['qci'], 1)} | {fmt(s['alc'], 1)} | "
                          f"{fmt(s['aic'])} | {fmt(s['gca'], 3)} | {fmt(s['apa'], 3)} | {reasons(x)} |")
        md.append("")

    if "frames" in data:
        md.append("## Stored frames (orthonetd's default for `cnn`: `stored_frames` = `auto`, all four signs)\n")
        md.append("The same experiments with the paper's memory, each taught or corrected view in its "
                  "own frame only (`--stored-frames object`), against the default, where it is stored "
                  "under all four sign choices of its axes and a query matches it by the nearest of "
                  "its four descriptors (core/stored_frames.h).\n")
        md.append("| rule | stored frames | QCI | ALC | AIC | GCA | APA | stop reasons | s / experiment |")
        md.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        cnn_runs = [("nearest view", [r for r in methods if r["encoder"] == "cnn"],
                     data["frames"]["runs"]),
                    ("local mean of 3", [r for r in data.get("vote", {}).get("runs", [])
                                         if r["encoder"] == "cnn"],
                     data.get("frames_vote", {}).get("runs", []))]
        for rule, signs, own in cnn_runs:
            for runs_ in (own, signs):
                for x in runs_:
                    s = x["summary"]
                    md.append(f"| {rule} | {x.get('stored_frames', 'object')} | {fmt(s['qci'], 1)} | "
                              f"{fmt(s['alc'], 1)} | {fmt(s['aic'])} | {fmt(s['gca'], 3)} | "
                              f"{fmt(s['apa'], 3)} | {reasons(x)} | {fmt(s['seconds'], 1)} |")
        md.append("")

    if "tau" in data:
        md.append("## Protocol threshold sweep (paper Table 5), OrthographicNet-MobileNet-v2\n")
        md.append("| tau | QCI | ALC | AIC | GCA | APA | stop reasons | paper (RGB-D): QCI, ALC, AIC, GCA, APA |")
        md.append("| --- | --- | --- | --- | --- | --- | --- | --- |")
        sweep = [r for r in methods if r["encoder"] == "cnn"] + data["tau"]["runs"]
        for r in sorted(sweep, key=lambda r: r["threshold"]):
            s = r["summary"]
            p = PAPER_TAU.get(round(r["threshold"], 2))
            ps = ", ".join(str(x) for x in p) if p else ""
            md.append(f"| {r['threshold']} | {fmt(s['qci'], 1)} | {fmt(s['alc'], 1)} | "
                      f"{fmt(s['aic'])} | {fmt(s['gca'], 3)} | {fmt(s['apa'], 3)} | {reasons(r)} "
                      f"| {ps} |")
        md.append("")

    md.append("## Per experiment\n")
    for r in methods:
        md.append(f"**{r['method']}**, tau {r['threshold']}\n")
        md.append("| exp | seed | QCI | ALC | AIC | GCA | APA | stop | s |")
        md.append("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
        for i, e in enumerate(r["experiments"]):
            md.append(f"| {i + 1} | {e['seed']} | {e['qci']} | {e['alc']} | {e['aic']:.2f} | "
                      f"{e['gca']:.3f} | {e['apa']:.3f} | {e['stop_reason']} | {e['seconds']:.1f} |")
        md.append("")

    md.append("## Experiment 1, as in the paper's Fig. 7\n")
    md.append("Top to bottom: protocol accuracy per iteration with the threshold (green) and each "
              "category introduction (red, named); global classification accuracy against the "
              "number of learned categories; learned categories against iterations; stored "
              "instances per category (3 taught + the corrected ones).\n")
    plots = True
    for r in methods:
        name = "open_ended_" + r["encoder"] + ".png"
        if plots:
            try:
                plot_fig7(r, os.path.join(a.out, name))
            except ImportError:
                print("matplotlib missing (apt-get install python3-matplotlib): plots not redrawn",
                      file=sys.stderr)
                plots = False
        if os.path.exists(os.path.join(a.out, name)):
            md.append(f"![{r['method']}]({name})\n")

    md.append("## Definitions\n")
    md.append("```\n" + proto["definitions"] + "\n```\n")
    md.append("## Reproduce\n")
    md.append("```sh\n"
              f"build/tools/eval/orthonet-eval open-ended --manifest {MANIFEST} --encoder good,cnn,vfh --neighbours 1\n"
              f"build/tools/eval/orthonet-eval open-ended --manifest {MANIFEST} --encoder cnn --threshold 0.7,0.8,0.9 --neighbours 1\n"
              f"build/tools/eval/orthonet-eval open-ended --manifest {MANIFEST} --encoder good,cnn --neighbours 3 --vote local-mean\n"
              f"build/tools/eval/orthonet-eval open-ended --manifest {MANIFEST} --encoder cnn --stored-frames object --neighbours 1\n"
              f"build/tools/eval/orthonet-eval open-ended --manifest {MANIFEST} --encoder cnn --stored-frames object --neighbours 3 --vote local-mean\n"
              "build/server/orthonetd --listen 127.0.0.1:50061 --database /tmp/eval.db --encoder cnn --neighbours 1 &\n"
              f"build/tools/eval/orthonet-eval open-ended --manifest {MANIFEST} --target 127.0.0.1:50061\n"
              "tools/eval/open_ended_report.py            # this page, from the JSON\n"
              "```\n")
    with open(os.path.join(a.out, "open-ended.md"), "w") as f:
        f.write("\n".join(md))
    print("wrote", os.path.join(a.out, "open-ended.md"), file=sys.stderr)


if __name__ == "__main__":
    main()
