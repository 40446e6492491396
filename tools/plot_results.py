#!/usr/bin/python3
"""Plots of ScrollGrid flights and campaigns (python3-matplotlib from Debian).

  tools/plot_results.py flight DIR   DIR from `scrollgrid fly --out DIR`: DIR/flight.png, top-down
                                     trees at flight altitude, the level windows, the flown path.
  tools/plot_results.py trials DIR [--out FIGDIR]
                                     DIR from `scrollgrid trials --out DIR`: the thesis's figures
                                     into FIGDIR (default DIR/figures), also of a campaign still
                                     running (from its runs.csv when summary.json is not written yet):
                                     success.png   success fraction vs max velocity per map (Fig. 5.3)
                                     jerk.png      box plots of squared jerk vs max velocity (Fig. 5.4)
                                     paths_<map>.png  top-down paths of up to 25 successful runs of
                                                   one forest per map (Fig. 5.5-5.6)
  tools/plot_results.py soak DIR [--warmup-s S]
                                     DIR from tools/soak.sh (DIR/health.csv from `scrollgrid health`):
                                     a table per process of resident size after the warm-up and at the
                                     end, backlogs and transport latencies early and late; DIR/soak.png.
"""

import argparse
import csv
import json
import math
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def tree_radius_at(tree, z):
    """Radius of the tree's horizontal cross-section at height z (trunk or crown, the wider)."""
    h = float(tree["height_m"])
    if z < 0 or z > h:
        return 0.0
    r = float(tree["trunk_radius_m"])
    zb = float(tree["crown_base_m"])
    if zb <= z <= h and h > zb:
        r = max(r, float(tree["crown_radius_m"]) * (h - z) / (h - zb))
    return r


def draw_trees(ax, trees, altitude_m, section=None):
    """Cone trees as their discs at altitude_m; mesh trees and OctoMap leaves as their cut there (section.csv)."""
    if section:
        segments = [((float(s["x0_m"]), float(s["y0_m"])), (float(s["x1_m"]), float(s["y1_m"]))) for s in section]
        ax.add_collection(LineCollection(segments, colors="#2e7d32", linewidths=0.8))
    for t in trees:
        if t.get("kind", "cone") != "cone":
            continue
        r = tree_radius_at(t, altitude_m)
        if r > 0:
            ax.add_patch(Circle((float(t["x_m"]), float(t["y_m"])), r, color="#2e7d32", alpha=0.6, lw=0))


def plot_flight(directory):
    trees = read_csv(os.path.join(directory, "trees.csv"))
    section_path = os.path.join(directory, "section.csv")
    section = read_csv(section_path) if os.path.exists(section_path) else None
    path = read_csv(os.path.join(directory, "path.csv"))
    with open(os.path.join(directory, "summary.json")) as f:
        summary = json.load(f)
    xs = [float(p["x_m"]) for p in path]
    ys = [float(p["y_m"]) for p in path]
    altitude = float(summary.get("altitude_m", 1.0))
    fig, ax = plt.subplots(figsize=(10, 8))
    draw_trees(ax, trees, altitude, section)
    ax.plot([], [], "o", color="#2e7d32", alpha=0.6, label="trees at %.1f m altitude" % altitude)
    ax.plot(xs, ys, color="#d32f2f", lw=1.5, label="flown path")
    if xs:
        ax.plot(xs[0], ys[0], "ko", label="start")
    if "goal_m" in summary:
        ax.plot(summary["goal_m"][0], summary["goal_m"][1], "*", color="#d32f2f", ms=14, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        "%s, %s planner, v_max %.1f m/s: %s after %.1f s"
        % (summary["map"], summary["planner"], summary["max_velocity_m_s"], summary["outcome"], summary["time_s"])
    )
    ax.legend(loc="upper right")
    ax.autoscale_view()
    out = os.path.join(directory, "flight.png")
    fig.savefig(out, dpi=110, bbox_inches="tight")
    print("wrote %s" % out)


def summary_of(runs):
    """summary.json's "maps" from runs.csv: for a campaign still running (no summary.json yet)."""
    def stats(rs):
        js = [float(r["squared_jerk_m2_s5"]) for r in rs if r["success"] == "1"]
        mean = sum(js) / len(js) if js else math.nan
        sd = math.sqrt(sum((j - mean) ** 2 for j in js) / (len(js) - 1)) if len(js) > 1 else math.nan
        return {"runs": len(rs), "successes": len(js), "success_rate": len(js) / len(rs) if rs else 0.0,
                "mean_jerk": mean, "stdev_jerk": sd}
    maps = {}
    for m in dict.fromkeys(r["map"] for r in sorted(runs, key=lambda r: int(r["run"]))):
        of_map = [r for r in runs if r["map"] == m]
        by_v = defaultdict(list)
        for r in of_map:
            by_v["%g" % float(r["velocity_m_s"])].append(r)
        maps[m] = dict(stats(of_map), by_velocity={v: stats(rs) for v, rs in by_v.items()})
    return {"maps": maps}


def campaign_radius(directory):
    """The collision radius the campaign's flights ended at (campaign.txt), 0.35 m if not written."""
    try:
        with open(os.path.join(directory, "campaign.txt")) as f:
            for line in f:
                if line.startswith("robot_radius_m "):
                    return float(line.split()[1])
    except OSError:
        pass
    return 0.35


def print_wider_radii(directory, runs, maps, radii=(0.25, 0.35, 0.5)):
    """Outcomes at collision radii wider than the campaign's, which its runs decide exactly: a flight is
    the same up to its first approach closer than the wider radius, so a run succeeds at radius r when it
    succeeded and its least clearance (min_clearance_m) is at least r, and collides at r when its least
    clearance is below r. (A narrower radius needs flights of its own: `trials --robot-radius`.)"""
    radius = campaign_radius(directory)
    for r in (r for r in radii if r > radius):
        print("outcomes at a collision radius of %g m (the campaign's: %g m), from min_clearance_m:" % (r, radius))
        for m in maps:
            of_map = [x for x in runs if x["map"] == m]
            near = [x for x in of_map if float(x["min_clearance_m"]) < r]
            succ = [x for x in of_map if x["success"] == "1" and float(x["min_clearance_m"]) >= r]
            print("  %s: %d runs, success rate %.3f, %d collisions, %d timeouts" % (
                m, len(of_map), len(succ) / len(of_map) if of_map else 0.0, len(near),
                len(of_map) - len(near) - len(succ)))


def plot_trials(directory, figdir):
    runs = read_csv(os.path.join(directory, "runs.csv"))
    summary_file = os.path.join(directory, "summary.json")
    partial = not os.path.exists(summary_file)
    if partial:  # the campaign has not finished: what its runs so far say
        summary = summary_of(runs)
        print("no %s: a summary of the %d runs in runs.csv" % (summary_file, len(runs)))
        for m, s in summary["maps"].items():
            print("  %s: %d runs, success rate %.3f, mean jerk %.1f" % (m, s["runs"], s["success_rate"],
                                                                     s["mean_jerk"]))
    else:
        with open(summary_file) as f:
            summary = json.load(f)
    os.makedirs(figdir, exist_ok=True)
    maps = list(summary["maps"].keys())
    velocities = sorted({float(r["velocity_m_s"]) for r in runs})
    print_wider_radii(directory, runs, maps)

    # Fig. 5.3: success fraction against max velocity.
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for m in maps:
        by_v = summary["maps"][m]["by_velocity"]
        vs = sorted(by_v, key=float)
        ax.plot([float(v) for v in vs], [by_v[v]["success_rate"] for v in vs], "o-", label=m)
    ax.set_xlabel("max velocity [m/s]")
    ax.set_ylabel("success fraction")
    ax.set_ylim(0, 1.05)
    ax.grid(alpha=0.3)
    ax.legend()
    per_point = {v["runs"] for m in maps for v in summary["maps"][m]["by_velocity"].values()}
    ax.set_title("Success fraction (%s runs per point%s)" % ("/".join(str(n) for n in sorted(per_point)),
                                                           ", campaign unfinished" if partial else ""))
    fig.savefig(os.path.join(figdir, "success.png"), dpi=110, bbox_inches="tight")
    plt.close(fig)

    # Fig. 5.4: box plots of squared jerk of successful runs against max velocity.
    fig, ax = plt.subplots(figsize=(8, 4.5))
    width = 0.8 / max(1, len(maps))
    for i, m in enumerate(maps):
        data, pos = [], []
        for j, v in enumerate(velocities):
            js = [float(r["squared_jerk_m2_s5"]) for r in runs
                  if r["map"] == m and float(r["velocity_m_s"]) == v and r["success"] == "1"]
            data.append(js if js else [math.nan])
            pos.append(j + (i - (len(maps) - 1) / 2) * width)
        bp = ax.boxplot(data, positions=pos, widths=width * 0.9, patch_artist=True, showfliers=False)
        colour = plt.rcParams["axes.prop_cycle"].by_key()["color"][i % 10]
        for box in bp["boxes"]:
            box.set_facecolor(colour)
            box.set_alpha(0.6)
        ax.plot([], [], color=colour, lw=8, alpha=0.6, label=m)
    ax.set_xticks(range(len(velocities)))
    ax.set_xticklabels(["%g" % v for v in velocities])
    ax.set_xlabel("max velocity [m/s]")
    ax.set_ylabel("integral of squared jerk [m^2/s^5]")
    if any(r["success"] == "1" for r in runs):
        ax.set_yscale("log")
    else:
        ax.text(0.5, 0.5, "no successful run", transform=ax.transAxes, ha="center")
    ax.grid(alpha=0.3, axis="y")
    ax.legend()
    ax.set_title("Smoothness of successful runs")
    fig.savefig(os.path.join(figdir, "jerk.png"), dpi=110, bbox_inches="tight")
    plt.close(fig)

    # Fig. 5.5-5.6: paths of up to 25 successful runs in the forest with the most successes, per map, among
    # the runs whose paths were recorded (a resumed campaign has the paths of part of its runs only).
    paths_file = os.path.join(directory, "paths.csv")
    if not os.path.exists(paths_file):
        print("no %s: the path figures are left out" % paths_file)
        print("wrote %s/{success,jerk}.png" % figdir)
        return
    successes = {int(r["run"]) for r in runs if r["success"] == "1"}
    paths = defaultdict(list)
    with open(paths_file, newline="") as f:  # streamed: a full campaign's file holds millions of rows
        reader = csv.reader(f)
        next(reader)
        for row in reader:
            if int(row[0]) in successes:
                paths[int(row[0])].append((float(row[1]), float(row[2]), float(row[3]), float(row[4])))
    chosen = {}  # map -> (forest, runs)
    for m in maps:
        ok = [r for r in runs if r["map"] == m and r["success"] == "1" and int(r["run"]) in paths]
        if ok:
            count = defaultdict(int)
            for r in ok:
                count[r["forest"]] += 1
            forest = max(count, key=lambda f: (count[f], -int(f)))
            chosen[m] = (forest, [r for r in ok if r["forest"] == forest][:25])
    for m in maps:
        fig, ax = plt.subplots(figsize=(8, 7))
        if m in chosen:
            forest, rs = chosen[m]
            trees = read_csv(os.path.join(directory, "forests", "forest_%s.csv" % forest))
            section_path = os.path.join(directory, "forests", "forest_%s_section.csv" % forest)
            draw_trees(ax, trees, 1.0, read_csv(section_path) if os.path.exists(section_path) else None)
            for r in rs:
                pts = sorted(paths[int(r["run"])])  # by time
                ax.plot([p[1] for p in pts], [p[2] for p in pts], lw=1.0, alpha=0.8)
            ax.set_title("%s: %d successful runs in forest %s" % (m, len(rs), forest))
        else:
            ax.set_title("%s: no successful run with a recorded path" % m)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        safe = m.replace("@", "_at_").replace("/", "_")
        fig.savefig(os.path.join(figdir, "paths_%s.png" % safe), dpi=110, bbox_inches="tight")
        plt.close(fig)
    print("wrote %s/{success,jerk,paths_*}.png" % figdir)


def plot_soak(directory, warmup_s):
    """Memory and queues of a long run, from the health messages: is anything growing?"""
    series = defaultdict(list)  # (process, key) -> [(wall_s, value)]
    for r in read_csv(os.path.join(directory, "health.csv")):
        series[(r["process"], r["key"])].append((float(r["wall_s"]), float(r["value"])))
    processes = sorted({p for p, _ in series})
    # Flat: the mean of the last minute within 1 % of the mean of the first minute after the warm-up,
    # for all resident memory (rss_mb, the resident size) and, stricter, for private memory alone.
    rows, flat = [], {"rss_mb": True, "rss_anon_mb": True}
    for p in processes:
        uptime = series.get((p, "uptime_s"), [])
        if not uptime:
            continue
        start = uptime[0][0] - uptime[0][1]  # wall time the process started
        row = [p]
        for key in ("rss_anon_mb", "rss_mb", "heap_mb"):
            after = [(t, v) for t, v in series.get((p, key), []) if t - start >= warmup_s]
            if len(after) < 2 or after[-1][0] - after[0][0] < 120:
                row += ["-", "-", "-", "-"] + (["no data"] if key in flat else [])
                if key in flat:
                    flat[key] = False
                continue
            first = [v for t, v in after if t - after[0][0] < 60]
            last = [v for t, v in after if after[-1][0] - t < 60]
            begin, end = sum(first) / len(first), sum(last) / len(last)
            change = 100.0 * (end - begin) / begin
            spread = 100.0 * (max(v for _, v in after) - min(v for _, v in after)) / begin
            row += ["%.2f" % begin, "%.2f" % end, "%+.2f %%" % change, "%.2f %%" % spread]
            if key in flat:
                ok = abs(change) <= 1.0
                flat[key] = flat[key] and ok
                row.append("flat" if ok else "NOT flat")
        rows.append(tuple(row))
    print("resident memory after %.0f s of warm-up (MiB, from the health messages; means of the first and"
          " the last minute): private (rss_anon_mb: heap and stacks), then all (rss_mb: the resident size, with"
          " mapped libraries and shared memory), then the heap in use (heap_mb: live bytes)" % warmup_s)
    print("| process | private after warm-up | at the end | change | max - min | | all after warm-up |"
          " at the end | change | max - min | | heap in use after warm-up | at the end | change | max - min |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %s |" % " | ".join(r))

    def thirds(values):
        n = len(values)
        return values[: max(1, n // 3)], values[n - max(1, n // 3):]

    print("\nqueues: most samples one take returned (backlog) and transport p99, first and last third")
    print("| process | input | backlog max, first / last | transport p99 median, first / last (ms) |")
    print("|---|---|---|---|")
    for (p, key), vals in sorted(series.items()):
        if not key.startswith("backlog_"):
            continue
        topic = key[len("backlog_"):]
        first, last = thirds([v for _, v in vals])
        lat = [v for _, v in series.get((p, topic + "_p99_ms"), [])]
        lat_txt = "-"
        if lat:
            lf, ll = thirds(lat)
            lat_txt = "%.2f / %.2f" % (median(lf), median(ll))
        print("| %s | %s | %d / %d | %s |" % (p, topic, max(first), max(last), lat_txt))
    verdict = {k: "yes" if v and rows else "no" for k, v in flat.items()}
    print("\nresident size flat (all resident memory within 1 %% after warm-up): %s" % verdict["rss_mb"])
    print("private memory flat (within 1 %% after warm-up; stricter): %s" % verdict["rss_anon_mb"])

    fig, (a, b) = plt.subplots(2, 1, figsize=(10, 8), sharex=True)
    for i, p in enumerate(processes):
        colour = plt.rcParams["axes.prop_cycle"].by_key()["color"][i % 10]
        for key, style in (("rss_anon_mb", "-"), ("rss_mb", ":")):
            rss = series.get((p, key), [])
            if rss:
                a.plot([t / 60 for t, _ in rss], [v for _, v in rss], style, color=colour,
                       label=p if key == "rss_anon_mb" else None)
    a.axvline(warmup_s / 60, color="grey", ls="--", lw=1, label="end of warm-up")
    a.set_ylabel("resident memory [MiB]\n(solid: private, dotted: all)")
    a.set_yscale("log")
    a.grid(alpha=0.3)
    a.legend(loc="upper left", ncol=3)
    for (p, key), vals in sorted(series.items()):
        if key.endswith("_p99_ms") and not key.startswith(("step", "end_to_end")) and p != "sim":
            b.plot([t / 60 for t, _ in vals], [v for _, v in vals], lw=1, label="%s: %s" % (p, key[:-7]))
    b.set_ylabel("transport latency p99 [ms]\n(last 4096 samples)")
    b.set_xlabel("wall time [min]")
    b.grid(alpha=0.3)
    b.legend(loc="upper left", ncol=3, fontsize=8)
    a.set_title("Soak: resident size and transport latency per process")
    out = os.path.join(directory, "soak.png")
    fig.savefig(out, dpi=110, bbox_inches="tight")
    print("wrote %s" % out)
    return flat["rss_mb"]


def median(values):
    v = sorted(values)
    return v[len(v) // 2] if v else math.nan


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="what", required=True)
    f = sub.add_parser("flight", help="top-down plot of one flight")
    f.add_argument("dir")
    t = sub.add_parser("trials", help="figures of a campaign")
    t.add_argument("dir")
    t.add_argument("--out", default=None)
    k = sub.add_parser("soak", help="memory and queues of a soak run")
    k.add_argument("dir")
    k.add_argument("--warmup-s", type=float, default=300.0)
    args = parser.parse_args()
    try:
        if args.what == "flight":
            plot_flight(args.dir)
        elif args.what == "soak":
            plot_soak(args.dir, args.warmup_s)
        else:
            plot_trials(args.dir, args.out or os.path.join(args.dir, "figures"))
    except FileNotFoundError as e:
        sys.exit("plot_results: %s (is %s the output of scrollgrid %s?)" % (e, args.dir, args.what))


if __name__ == "__main__":
    main()
