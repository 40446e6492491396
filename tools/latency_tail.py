#!/usr/bin/env python3
"""The end-to-end tail of one pipeline flight, image by image, from the processes' debug logs.

    SCROLLGRID_LOG_LEVEL=debug tools/latency.sh --no-build
    tools/latency_tail.py [RUN_DIR]          (default results/latency)

At debug level the simulator logs every image whose end-to-end latency exceeds 15 ms, and the mapper,
the EDT and the planner every step over 5 ms, each with the stamp of the image it served (the EDT's runs
on a scroll sent ahead carry none: they are listed apart). Prints, slowest first, each slow image with the
slow steps behind it, and how many slow images had no step over 5 ms.
"""
import re
import sys
from collections import defaultdict
from pathlib import Path

run_dir = Path(sys.argv[1] if len(sys.argv) > 1 else "results/latency")
STEP = re.compile(r"slow ([a-z ]+): ([\d.]+) ms, (?:image|field of image) ([\d.]+) s")
E2E = re.compile(r"slow end to end: ([\d.]+) ms, image ([\d.]+) s")
HELD = re.compile(r"slow update: ([\d.]+) ms, held")


def log_lines(process):
    path = run_dir / f"{process}.log"
    return path.read_text().splitlines() if path.exists() else []


slow = {}
for line in log_lines("sim"):
    if m := E2E.search(line):
        slow[m.group(2)] = float(m.group(1))
if not slow and not any("debug" in line for line in log_lines("sim")):
    sys.exit(f"no debug lines in {run_dir}/sim.log: run with SCROLLGRID_LOG_LEVEL=debug")

steps = defaultdict(list)
held = []
for process in ("mapper", "edt", "planner"):
    for line in log_lines(process):
        if m := STEP.search(line):
            steps[m.group(3)].append(f"{process} {float(m.group(2)):.1f} ms")
        elif m := HELD.search(line):
            held.append(float(m.group(1)))

print(f"{len(slow)} images over 15 ms end to end ({run_dir})")
for stamp, ms in sorted(slow.items(), key=lambda item: -item[1]):
    print(f"  {ms:5.1f} ms  image {stamp:>7} s  {', '.join(steps.get(stamp, [])) or '-'}")
alone = sum(1 for stamp in slow if stamp not in steps)
print(f"{alone} of {len(slow)} had no step over 5 ms; "
      f"{len(held)} EDT runs on scrolls sent ahead took over 5 ms"
      + (f" (median {sorted(held)[len(held) // 2]:.1f} ms)" if held else ""))
