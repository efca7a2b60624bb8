#!/usr/bin/env bash
# Where one frame's *time* goes inside the render shader's JIT code: samples
# examples/frames (40 frames, warm) with `perf record -e cpu-clock` (no
# hardware counters needed), dumps llvmpipe's JIT code (MARCHER_DUMP_JIT),
# disassembles the function with the most samples and prints its share of
# the samples per region: the code between one loop's start or end and the
# next, with its divisions and square roots. Instruction counts
# (scripts/jit-profile.sh) miss what is slow per instruction: a division, a
# dependent chain, a store read back at once.
#   scripts/jit-time.sh SCENE [OPTIONS] [OUT]   e.g.  hand "" /tmp/time
# Needs perf, objdump (binutils) and python3.
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:?usage: $0 SCENE [OPTIONS] [OUT]}
options=${2:-}
out=${3:-${TMPDIR:-/tmp}/marcher-jit-time}
cargo build --release --quiet --example frames
export MESA_SHADER_CACHE_DIR=${MESA_SHADER_CACHE_DIR:-${TMPDIR:-/tmp}/marcher-instructions-mesa}
rm -rf "$out" && mkdir -p "$out/jit"
target/release/examples/frames "$scene" 2 "$options" > /dev/null 2>&1
MARCHER_DUMP_JIT="$out/jit" perf record -q -e cpu-clock -F 20000 -o "$out/perf.data" \
  target/release/examples/frames "$scene" 40 "$options" > /dev/null 2>&1
perf script -i "$out/perf.data" -F ip 2> /dev/null > "$out/ips.txt"
python3 - "$out" <<'PY'
import collections, os, re, subprocess, sys
out = sys.argv[1]
ips = collections.Counter(int(l, 16) for l in open(f"{out}/ips.txt") if l.strip())
code = []
for f in os.listdir(f"{out}/jit"):
    base = int(f[:-4], 16)
    asm = subprocess.run(["objdump", "-D", "-b", "binary", "-m", "i386:x86-64", f"--adjust-vma={base:#x}",
                          f"{out}/jit/{f}"], capture_output=True, text=True, check=True).stdout
    for l in asm.splitlines():
        m = re.match(r"\s*([0-9a-f]+):\s*(?:[0-9a-f]{2} )+\s*(.*)", l)
        if m:
            code.append((int(m[1], 16), m[2].strip()))
code.sort()
starts = [k for k, (_, t) in enumerate(code) if t.startswith("push   %rbp")] + [len(code)]
def samples(lo, hi):
    return sum(ips.get(code[k][0], 0) for k in range(lo, hi))
f = max(range(len(starts) - 1), key=lambda q: samples(starts[q], starts[q + 1]))
lo, hi = starts[f], starts[f + 1]
total = samples(lo, hi)
print(f"hottest JIT function: {hi - lo} instructions, {total} of {sum(ips.values())} samples")
at = {a: k for k, (a, _) in enumerate(code)}
marks = {lo, hi}
for k in range(lo, hi):
    m = re.match(r"j\w+\s+0x([0-9a-f]+)", code[k][1])
    if m and int(m[1], 16) < code[k][0] and at.get(int(m[1], 16), -1) >= lo:
        marks |= {at[int(m[1], 16)], k + 1}
marks = sorted(marks)
def count(op, a, b):
    return sum(1 for k in range(a, b) if code[k][1].startswith(op))
print("  region        instrs  time   div  sqrt")
for a, b in zip(marks, marks[1:]):
    s = samples(a, b)
    if s > 0.005 * total:
        print(f"{a - lo:5d}-{b - 1 - lo:5d}  {b - a:6d}  {100 * s / total:4.1f}%  {count('vdivps', a, b):4d}  {count('vsqrtps', a, b):4d}")
PY
