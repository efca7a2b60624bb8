#!/usr/bin/env python3
"""Wall time and peak RSS of whole `marcher` processes, in interleaved rounds.

    scripts/whole-process.py [--cold] [--rounds N] MARCHER [OTHER_MARCHER] [-- ARGS...]

Runs `MARCHER -o OUT.png ARGS` (and OTHER_MARCHER the same way, alternating,
A then B in each round), after one unmeasured run of each unless --cold;
--cold gives every run empty MESA_SHADER_CACHE_DIR and MARCHER_CACHE_DIR
folders. Prints each binary's median wall time and quartiles, its peak RSS,
and with two binaries the median and quartiles of the per-round ratio B/A.
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time


def run(binary, args, out, cold):
    env = dict(os.environ)
    with tempfile.TemporaryDirectory() as caches:
        if cold:
            for var, sub in (("MESA_SHADER_CACHE_DIR", "mesa"), ("MARCHER_CACHE_DIR", "marcher")):
                env[var] = os.path.join(caches, sub)
                os.mkdir(env[var])
        start = time.perf_counter()
        child = subprocess.Popen([binary, "-o", out, *args], stdout=subprocess.DEVNULL, env=env)
        _, status, usage = os.wait4(child.pid, 0)
        wall = time.perf_counter() - start
    if status != 0:
        sys.exit(f"{binary} failed (status {status})")
    return wall, usage.ru_maxrss / 1024


def summary(values):
    q = statistics.quantiles(values, n=4)
    return f"{statistics.median(values):.3f} ({q[0]:.3f}-{q[2]:.3f})"


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        extra = argv[argv.index("--") + 1 :]
        argv = argv[: argv.index("--")]
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cold", action="store_true")
    p.add_argument("--rounds", type=int, default=9)
    p.add_argument("binaries", nargs="+")
    a = p.parse_args(argv)
    if len(a.binaries) > 2 or a.rounds < 2:
        p.error("one or two binaries, two rounds or more")
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "out.png")
        if not a.cold:
            for b in a.binaries:
                run(b, extra, out, False)
        walls = [[] for _ in a.binaries]
        rss = [0.0 for _ in a.binaries]
        for _ in range(a.rounds):
            for i, b in enumerate(a.binaries):
                wall, peak = run(b, extra, out, a.cold)
                walls[i].append(wall)
                rss[i] = max(rss[i], peak)
    kind = "cold" if a.cold else "warm"
    for b, w, m in zip(a.binaries, walls, rss):
        print(f"{b}: {kind}, {a.rounds} rounds, wall {summary(w)} s, peak RSS {m:.0f} MiB")
    if len(a.binaries) == 2:
        ratios = [y / x for x, y in zip(*walls)]
        print(f"per-round ratio {a.binaries[1]} / {a.binaries[0]}: {summary(ratios)}")


if __name__ == "__main__":
    main()
