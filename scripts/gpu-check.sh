#!/usr/bin/env bash
# Checks a Vulkan device with a prebuilt marcher: every bundled scene with both
# pipelines against lavapipe references made beforehand, under the validation
# layer where it is installed, then warm timings in interleaved rounds.
#
#   scripts/gpu-check.sh --prepare [--quick] [--refs DIR]   make the references (lavapipe)
#   scripts/gpu-check.sh [--quick] [--refs DIR] [--rounds N] OUT_DIR
#                                                           check the best device
#
# Needs bash, coreutils and the binary (target/release/marcher, or $MARCHER_BIN);
# no Rust toolchain, no network. A Vulkan loader unpacked by hand is found
# through --loader DIR (or $VULKAN_LOADER_DIR), and a libvulkan1 .deb is
# unpacked with --loader FILE.deb. docs/testing.md says what to copy where.
set -euo pipefail

usage() { sed -n '2,13s/^# \{0,1\}//p' "$0"; }
die() { echo "gpu-check.sh: $*" >&2; exit 2; }

root=$(cd "$(dirname "$0")/.." && pwd)
bin=${MARCHER_BIN:-$root/target/release/marcher}
prepare=0 quick=0 out='' refs='' rounds='' loader=${VULKAN_LOADER_DIR:-}
while [ $# -gt 0 ]; do
  case $1 in
    --prepare) prepare=1 ;;
    --quick) quick=1 ;;
    --refs) [ $# -ge 2 ] || die "--refs needs a folder"; refs=$2; shift ;;
    --refs=*) refs=${1#--refs=} ;;
    --rounds) [ $# -ge 2 ] || die "--rounds needs a number"; rounds=$2; shift ;;
    --rounds=*) rounds=${1#--rounds=} ;;
    --loader) [ $# -ge 2 ] || die "--loader needs a folder or a .deb"; loader=$2; shift ;;
    --loader=*) loader=${1#--loader=} ;;
    -h|--help) usage; exit 0 ;;
    -*) die "unknown option $1 (see --help)" ;;
    *) [ -z "$out" ] || die "one OUT_DIR only"; out=$1 ;;
  esac
  shift
done
[ -x "$bin" ] || die "no marcher binary at $bin: build it with 'cargo build --release' on a Debian x86-64 machine and copy target/release/marcher along, or set MARCHER_BIN"
if [ $prepare = 1 ]; then
  [ -z "$out" ] || die "--prepare writes only the references (--refs); drop OUT_DIR"
else
  [ -n "$out" ] || die "give an OUT_DIR for the summary (see --help)"
fi
if [ -z "$refs" ]; then
  refs=$root/target/gpu-check/refs
  [ $quick = 0 ] || refs=$root/target/gpu-check/refs-quick
fi
if [ $prepare = 0 ] && [ ! -f "$refs/manifest.json" ]; then
  die "no references in $refs (no manifest.json): make them on a lavapipe machine with 'scripts/gpu-check.sh --prepare$([ $quick = 0 ] || echo ' --quick')' and copy the folder along"
fi

# The Vulkan loader: the system's, else one unpacked by hand.
found_loader() {
  local d
  if command -v ldconfig >/dev/null && ldconfig -p 2>/dev/null | grep -q 'libvulkan\.so\.1 '; then return 0; fi
  IFS=: read -ra dirs <<< "${LD_LIBRARY_PATH:-}"
  for d in "${dirs[@]}" /usr/lib/x86_64-linux-gnu /usr/lib64 /usr/lib /lib/x86_64-linux-gnu; do
    [ -n "$d" ] && [ -e "$d/libvulkan.so.1" ] && return 0
  done
  return 1
}
work=$(mktemp -d "${TMPDIR:-/tmp}/marcher-gpu-check.XXXXXX")
trap 'rm -rf "$work"' EXIT
if [ -n "$loader" ]; then
  if [ -f "$loader" ]; then
    case $loader in *.deb) ;; *) die "--loader $loader is neither a folder nor a .deb" ;; esac
    unpacked=$work/loader
    mkdir "$unpacked"
    if command -v dpkg-deb >/dev/null; then
      dpkg-deb -x "$loader" "$unpacked"
    elif command -v ar >/dev/null; then
      (cd "$unpacked" && ar x "$(realpath "$loader")" && tar -xf data.tar.* )
    else
      die "cannot unpack $loader: neither dpkg-deb nor ar is installed; unpack it elsewhere and pass the folder"
    fi
    loader=$unpacked
  fi
  lib=$(find "$loader" -name 'libvulkan.so.1*' -print -quit 2>/dev/null || true)
  [ -n "$lib" ] || die "no libvulkan.so.1 under $loader"
  export LD_LIBRARY_PATH="$(dirname "$lib")${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  echo "loader: $lib"
elif found_loader; then
  echo "loader: the system's libvulkan.so.1"
else
  die "no Vulkan loader (libvulkan.so.1): install libvulkan1, or unpack Debian's libvulkan1 .deb and pass --loader FOLDER (or the .deb itself)"
fi

# The driver: what VK_DRIVER_FILES names, else the installed ICD files; on an
# NVIDIA machine without an ICD file, one written for the driver's library.
icd_dirs=(/usr/share/vulkan/icd.d /etc/vulkan/icd.d /usr/local/share/vulkan/icd.d)
if [ -n "${VK_DRIVER_FILES:-${VK_ICD_FILENAMES:-}}" ]; then
  echo "drivers: ${VK_DRIVER_FILES:-$VK_ICD_FILENAMES} (from the environment)"
else
  icds=$(ls "${icd_dirs[@]}" 2>/dev/null | grep '\.json$' | tr '\n' ' ' || true)
  nvidia=$(ls /usr/lib/x86_64-linux-gnu/libGLX_nvidia.so.0 /usr/lib64/libGLX_nvidia.so.0 2>/dev/null | head -n1 || true)
  if [ -n "$nvidia" ] && [[ $icds != *nvidia* ]]; then
    icd=$work/nvidia_icd.json
    printf '{"file_format_version":"1.0.0","ICD":{"library_path":"%s","api_version":"1.3.0"}}\n' "$nvidia" > "$icd"
    lavapipe=$(ls "${icd_dirs[@]/%//lvp_icd.x86_64.json}" 2>/dev/null | head -n1 || true)
    export VK_DRIVER_FILES="$icd${lavapipe:+:$lavapipe}"
    echo "drivers: $VK_DRIVER_FILES (an ICD file written for $nvidia)"
  else
    echo "drivers: ${icds:-none found in ${icd_dirs[*]}}"
  fi
fi

# VK_LAYER_PATH replaces the loader's own search folders; VK_ADD_LAYER_PATH adds to them.
layer_dirs=${VK_LAYER_PATH:-/usr/share/vulkan/explicit_layer.d:/etc/vulkan/explicit_layer.d:/usr/local/share/vulkan/explicit_layer.d}
layer=no
for d in ${layer_dirs//:/ } ${VK_ADD_LAYER_PATH:+${VK_ADD_LAYER_PATH//:/ }}; do
  if grep -qs VK_LAYER_KHRONOS_validation "$d"/*.json; then layer="yes ($d)"; break; fi
done
echo "validation layer: $layer (marcher uses it where the loader finds it)"
echo "binary: $bin"
echo "devices:"
"$bin" list devices | sed 's/^/  /' || die "no Vulkan device could be listed (see the lines above)"

args=(gpu-check --refs "$refs")
[ $quick = 0 ] || args+=(--quick)
[ -z "$rounds" ] || args+=(--rounds "$rounds")
set +e
if [ $prepare = 1 ]; then
  "$bin" "${args[@]}" --prepare
  rc=$?
else
  "$bin" "${args[@]}" "$out"
  rc=$?
  echo "files in $out: $(cd "$out" 2>/dev/null && ls | tr '\n' ' ')"
fi
exit $rc
