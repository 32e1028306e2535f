#!/usr/bin/env python3
"""Two builds of `phong` timed as `compare.sh` times them: each render right after a POV-Ray one.

    bench/after_povray.py OLD_PHONG NEW_PHONG [--scene bunny|dragon] [--rounds N] [--warmup]

Each round renders the scene with POV-Ray, then with one build, then POV-Ray again, then the
other build (the builds take turns going first), so that each phong process starts as it does
in `compare.sh`: after a POV-Ray process has used and freed its memory. Timing the two builds
back to back instead can mislead: on this project's virtual machines free memory goes back to
the host in blocks of 8 MiB, and a process that touches memory freed a moment before runs
faster than one that touches memory the host took back (BENCHMARKS.md, session 22: an
allocator with huge pages was 2 % faster back to back, and 7 % slower after POV-Ray).

With `--warmup` each timed render comes right after an untimed render by the same build (after
the POV-Ray one), as in `compare.sh`, which times with hyperfine's `--warmup 1`.

Prints, for each build, the median wall time, user and system time and page faults, and the
median over the rounds of OLD / NEW (above 1: NEW is faster). Needs povray, and ../shared
beside the checkout, with the POV-Ray mesh files that `compare.sh` makes (run it once first).
"""

import argparse
import os
import statistics
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BENCH = ROOT.parent / "shared" / "bench"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--scene", default="bunny", choices=["bunny", "dragon", "spheres"])
    parser.add_argument("--rounds", type=int, default=11)
    parser.add_argument("--warmup", action="store_true",
                        help="an untimed render by the same build before each timed one")
    args = parser.parse_args()
    pov_cache = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "pov"
    if not (BENCH / f"{args.scene}.pov").is_file():
        raise SystemExit(f"error: no benchmark scenes at {BENCH}")
    if args.scene != "spheres" and not pov_cache.is_dir():
        raise SystemExit(f"error: no POV-Ray mesh files in {pov_cache}: run bench/compare.sh first")
    scratch = Path(os.environ.get("TMPDIR", "/tmp")) / f"after_povray_{os.getpid()}.png"
    povray = ["povray", f"+I{BENCH / args.scene}.pov", f"+O{scratch}", "+W1920", "+H1080",
              "-A", "+WT2", "-D", "-V", "-GA", "File_Gamma=1.0", f"+L{pov_cache}"]
    builds = [args.old, args.new]
    runs = {build: [] for build in builds}
    for round_number in range(args.rounds):
        order = builds if round_number % 2 == 0 else builds[::-1]
        for build in order:
            subprocess.run(povray, capture_output=True, check=True)
            if args.warmup:
                time_phong(build, BENCH / f"{args.scene}.toml", scratch)
            runs[build].append(time_phong(build, BENCH / f"{args.scene}.toml", scratch))
    scratch.unlink(missing_ok=True)
    for build in builds:
        wall, user, system, faults = (statistics.median(r[i] for r in runs[build]) for i in range(4))
        print(f"{build}: wall {1e3 * wall:.1f} ms, user {1e3 * user:.1f} ms, "
              f"system {1e3 * system:.1f} ms, {faults:.0f} page faults")
    ratios = [old[0] / new[0] for old, new in zip(runs[args.old], runs[args.new])]
    print(f"median over {args.rounds} rounds of old / new wall time: {statistics.median(ratios):.3f}")


def time_phong(build, scene, output):
    """Wall, user and system seconds and minor page faults of one `phong render`."""
    started = time.perf_counter()
    process = subprocess.Popen([build, "render", str(scene), "-o", str(output), "--threads", "2",
                                "--quiet"], stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(process.pid, 0)
    wall = time.perf_counter() - started
    if status != 0:
        raise SystemExit(f"error: {build} failed on {scene}")
    return wall, usage.ru_utime, usage.ru_stime, usage.ru_minflt


if __name__ == "__main__":
    main()
