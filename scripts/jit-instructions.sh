#!/usr/bin/env bash
# Instructions llvmpipe's compile of a scene's render shader takes, counted by
# cachegrind (deterministic, where wall-clock cold-minus-warm times drift
# with the machine's load): one `marcher render` with empty Mesa and marcher
# caches, one more with those caches filled, and the difference. The
# difference is the JIT in the first dispatch (and the caches' writes).
#   scripts/jit-instructions.sh SCENE [RENDER OPTIONS…]   e.g.  lecture --shadows none
set -euo pipefail
cd "$(dirname "$0")/.."
scene=${1:?usage: $0 SCENE [RENDER OPTIONS...]}
shift
cargo build --release --quiet --bin marcher
caches=$(mktemp -d)
trap 'rm -rf "$caches"' EXIT
count() {
  MESA_SHADER_CACHE_DIR="$caches/mesa" MARCHER_CACHE_DIR="$caches/marcher" \
    valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null \
    target/release/marcher render "$scene" --size 160x90 "$@" -o "$caches/out.png" 2>&1 |
    awk '/I *refs/ { gsub(",", ""); print $NF }'
}
cold=$(count "$@")
warm=$(count "$@")
echo "$scene $*: $(( (cold - warm) / 1000000 )) M instructions to compile (cold $(( cold / 1000000 )) M, warm $(( warm / 1000000 )) M)"
