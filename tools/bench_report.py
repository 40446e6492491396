#!/usr/bin/env python3
"""Run build/bin/scrollgrid_bench and print a Markdown table of medians (real and CPU time) with ratios.

Usage: tools/bench_report.py [--bench PATH] [--filter REGEX] [--repetitions N] [--ratio NUM:DEN ...]
All numbers come from one run, so ratios compare like with like on a noisy machine.
"""
import argparse, json, os, subprocess, sys, platform

def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bench", default="build/bin/scrollgrid_bench")
    ap.add_argument("--filter", default="BM_(Scroll|OccupancyUpdate)/")
    ap.add_argument("--repetitions", type=int, default=5)
    ap.add_argument("--ratio", action="append", default=[], help="NUM:DEN benchmark names, e.g. "
                    "BM_OccupancyUpdate/multires64x32L3:BM_OccupancyUpdate/uniform64")
    a = ap.parse_args()
    if not os.access(a.bench, os.X_OK):
        sys.exit(f"{a.bench} not found: build first (tools/build.sh)")
    out = subprocess.run([a.bench, f"--benchmark_filter={a.filter}", f"--benchmark_repetitions={a.repetitions}",
                          "--benchmark_report_aggregates_only=true", "--benchmark_format=json"],
                         capture_output=True, text=True)
    if out.returncode or not out.stdout.strip():
        sys.exit("benchmark run failed: " + out.stderr[-2000:])
    data = json.loads(out.stdout)
    scale = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}
    real, cpu = {}, {}
    for b in data["benchmarks"]:
        if b.get("aggregate_name") != "median":
            continue
        name = b["run_name"].split("/real_time")[0]
        real[name] = b["real_time"] * scale[b["time_unit"]]
        cpu[name] = b["cpu_time"] * scale[b["time_unit"]]
    ctx = data.get("context", {})
    print(f"Machine: {ctx.get('num_cpus', '?')} CPUs at {ctx.get('mhz_per_cpu', '?')} MHz, "
          f"load average {ctx.get('load_avg', '?')}, {platform.platform()}")
    print(f"Medians of {a.repetitions} repetitions, one thread, Release.\n")
    print("| benchmark | real ms | CPU ms |")
    print("|---|---:|---:|")
    for n in real:
        print(f"| {n} | {real[n]:.3f} | {cpu[n]:.3f} |")
    if a.ratio:
        print("\n| ratio | real | CPU |")
        print("|---|---:|---:|")
        for r in a.ratio:
            num, den = r.split(":")
            if num in real and den in real:
                print(f"| {num} / {den} | {real[num] / real[den]:.2f}x | {cpu[num] / cpu[den]:.2f}x |")

if __name__ == "__main__":
    main()
