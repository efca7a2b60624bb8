#!/usr/bin/env bash
# Where one frame's instructions go inside the render shader's JIT code:
# runs examples/frames once under callgrind with per-instruction counts, dumps
# llvmpipe's JIT code (MARCHER_DUMP_JIT), disassembles the hottest JIT
# function and prints its runs of instructions that execute equally often,
# as executions per 8-lane vector (640×360 / 8 = 28,800 vectors a frame).
# A run at 2.00 a vector is code that runs twice; a loop's body shows its
# passes. Writes OUT/shader.asm: index, address, executions, instruction.
#   scripts/jit-profile.sh SCENE [OPTIONS] [OUT]   e.g.  hand "shadows=none" /tmp/prof
# Needs valgrind, objdump (binutils) and python3.
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:?usage: $0 SCENE [OPTIONS] [OUT]}
options=${2:-}
out=${3:-${TMPDIR:-/tmp}/marcher-jit-profile}
cargo build --release --quiet --example frames
export MESA_SHADER_CACHE_DIR=${MESA_SHADER_CACHE_DIR:-${TMPDIR:-/tmp}/marcher-instructions-mesa}
rm -rf "$out" && mkdir -p "$out/jit"
# Once before, to fill the Mesa shader cache under valgrind's key.
valgrind --tool=none target/release/examples/frames "$scene" 1 "$options" > /dev/null 2>&1
MARCHER_DUMP_JIT="$out/jit" valgrind --tool=callgrind --dump-instr=yes \
  --callgrind-out-file="$out/callgrind.out" \
  target/release/examples/frames "$scene" 1 "$options" > /dev/null 2>&1
python3 - "$out" "$options" <<'PY'
import os, re, subprocess, sys
out, options = sys.argv[1], sys.argv[2]
size = re.search(r"size=(\d+)x(\d+)", options)
vectors = (int(size[1]) * int(size[2]) if size else 640 * 360) / 8
names, counts, cur, last, skip = {}, {}, None, 0, False
def position(tok, last):
    if tok == "*":
        return last
    if tok[0] in "+-":
        return last + int(tok, 0)
    return int(tok, 0)
for line in open(f"{out}/callgrind.out"):
    line = line.rstrip("\n")
    m = re.match(r"c?fn=\((\d+)\)(?: (.*))?", line)
    if m:
        if m[2]:
            names[m[1]] = m[2]
        if line.startswith("fn="):
            cur = names.get(m[1], m[1])
        continue
    if line.startswith("calls="):
        skip = True
        continue
    if not line or not (line[0].isdigit() or line[0] in "+-*"):
        continue
    fields = line.split()
    last = position(fields[0], last)
    if skip:
        skip = False
        continue
    if len(fields) >= 3:
        counts.setdefault(cur, {})
        counts[cur][last] = counts[cur].get(last, 0) + int(fields[2])
jit = [k for k in counts if k.startswith("0x")]
best = max(jit, key=lambda k: sum(counts[k].values()))
c = counts[best]
total = sum(c.values())
lo = min(c)
dumps = [(int(f[:-4], 16), f"{out}/jit/{f}") for f in os.listdir(f"{out}/jit")]
base, path = max((d for d in dumps if d[0] <= lo), key=lambda d: d[0])
asm = subprocess.run(["objdump", "-D", "-b", "binary", "-m", "i386:x86-64", f"--adjust-vma={base:#x}", path],
                     capture_output=True, text=True, check=True).stdout
ins = []
for l in asm.splitlines():
    m = re.match(r"\s*([0-9a-f]+):\s*((?:[0-9a-f]{2} )+)\s*(.*)", l)
    if m:
        ins.append((int(m[1], 16), m[3].strip()))
with open(f"{out}/shader.asm", "w") as f:
    for i, (a, t) in enumerate(ins):
        if a in c:
            f.write(f"{i} {a:#x} {c[a]} {t}\n")
runs = []
for i, (a, t) in enumerate(ins):
    if a not in c:
        continue
    if runs and runs[-1][2] == c[a]:
        runs[-1][1] = i
        runs[-1][3] += c[a]
    else:
        runs.append([i, i, c[a], c[a]])
print(f"JIT function {best}: {total / 1e6:.1f} M instructions")
for first, end, n, ir in runs:
    if ir > 0.01 * total:
        print(f"{first:5d}-{end:5d} {end - first + 1:5d} instrs  x{n / vectors:7.2f} a vector  {ir / 1e6:7.2f} M")
PY
