#!/usr/bin/env bash
# Instructions one frame takes, counted by cachegrind (deterministic: the same
# on a busy or a quiet machine): runs examples/frames with 1 and with 3 frames,
# each once before to fill the Mesa shader cache (valgrind changes its key),
# and prints half the difference.
#   scripts/frame-instructions.sh SCENE [OPTIONS]   e.g.  hand "shadows=none;view=depth"
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:?usage: $0 SCENE [OPTIONS]}
options=${2:-}
cargo build --release --quiet --example frames
export MESA_SHADER_CACHE_DIR=${MESA_SHADER_CACHE_DIR:-${TMPDIR:-/tmp}/marcher-instructions-mesa}
count() {
  valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null \
    target/release/examples/frames "$scene" "$1" "$options" 2>&1 |
    awk '/I *refs/ { gsub(",", ""); print $NF }'
}
count 1 > /dev/null
one=$(count 1)
three=$(count 3)
echo "$scene ${options:-default}: $(( (three - one) / 2 )) instructions a frame"
