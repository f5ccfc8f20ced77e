#!/usr/bin/env bash
# The installed package as a user sees it: installs this build tree into a temporary prefix,
# builds examples/wav_to_bvh against it with find_package, runs it, and builds a program with
# nothing but pkg-config while a shadow include dir makes Eigen and JSON headers #error (the
# public headers must stand alone). Any failed step fails the test, naming the step.
# Usage: test_install.sh BUILD_DIR SOURCE_DIR LIBDIR MAKE_MODEL WAV
set -euo pipefail
build=$1 src=$2 libdir=$3 make_model=$4 wav=$5
here=$(cd "$(dirname "$0")" && pwd)
cxx=${CXX:-c++}
tmp=$(mktemp -d "${TMPDIR:-/tmp}/tg_install.XXXXXX")
trap 'rm -rf "$tmp"' EXIT

fail() { echo "install test FAILED: $*" >&2; exit 1; }
# run STEP CMD...: CMD bounded in time, its output shown only when it fails.
run() { local step=$1; shift
  timeout 300 "$@" >"$tmp/log" 2>&1 || { cat "$tmp/log" >&2; fail "$step"; }; }

[ -f "$wav" ] || fail "no test WAV at $wav"
prefix=$tmp/prefix
run "cmake --install $build" cmake --install "$build" --prefix "$prefix"

# Exactly the public headers, and the inference chain's libraries only.
want_headers="audio.hpp bvh.hpp error.hpp mfcc.hpp transgesture.hpp version.hpp"
got_headers=$(cd "$prefix/include" && find . -type f | sed 's|^\./transgesture/||' | sort | xargs)
[ "$got_headers" = "$want_headers" ] || fail "installed headers: '$got_headers', want '$want_headers'"
for f in bin/transgesture $libdir/pkgconfig/transgesture.pc \
         $libdir/cmake/transgesture/transgesture{Config,ConfigVersion,Targets}.cmake \
         $libdir/libtransgesture_{util,audio,motion,model,infer}.a; do
  [ -f "$prefix/$f" ] || fail "not installed: $f"
done

# examples/wav_to_bvh, configured and built as an outside project.
ex=$tmp/example
run "configure examples/wav_to_bvh against $prefix" cmake -S "$src/examples/wav_to_bvh" -B "$ex" \
  -DCMAKE_BUILD_TYPE=Release -DCMAKE_PREFIX_PATH="$prefix"
grep -qx "transgesture_DIR:PATH=$prefix/$libdir/cmake/transgesture" "$ex/CMakeCache.txt" \
  || fail "find_package(transgesture) did not find the package in $prefix"
run "build examples/wav_to_bvh" cmake --build "$ex"

# A real speech WAV through an untrained model: a BVH with ~30 frames per second of audio.
run "write a model ($make_model)" "$make_model" "$tmp/model.safetensors"
run "wav_to_bvh on $wav" "$ex/wav_to_bvh" "$tmp/model.safetensors" "$wav" "$tmp/out.bvh"
check_bvh() {  # check_bvh FILE WHO
  grep -q '^MOTION' "$1" || fail "$2: no MOTION section in $1"
  local frames lines want
  frames=$(sed -n 's/^Frames:[[:space:]]*\([0-9]*\).*/\1/p' "$1")
  lines=$(sed -n '/^Frame Time:/,$p' "$1" | tail -n +2 | grep -c . || true)
  want=$(awk -v d="$(soxi -D "$wav")" 'BEGIN { printf "%d", d * 30 + 0.5 }')
  [ -n "$frames" ] && [ "$frames" -gt 0 ] || fail "$2: Frames: '$frames' in $1"
  [ "$lines" -eq "$frames" ] || fail "$2: $lines motion lines, header says Frames: $frames"
  [ $((frames - want)) -le 2 ] && [ $((want - frames)) -le 2 ] \
    || fail "$2: $frames frames, want about $want (30 fps x duration of $wav)"
}
check_bvh "$tmp/out.bvh" wav_to_bvh

# Errors: one line naming the file, status 1; bad usage, status 2.
set +e
"$ex/wav_to_bvh" "$tmp/model.safetensors" "$tmp/missing.wav" "$tmp/x.bvh" 2>"$tmp/err"; rc=$?
"$ex/wav_to_bvh" 2>/dev/null; rc_usage=$?
set -e
[ "$rc" -eq 1 ] || fail "wav_to_bvh on a missing WAV exited $rc, want 1"
[ "$(wc -l <"$tmp/err")" -eq 1 ] || fail "wav_to_bvh error is not one line: $(cat "$tmp/err")"
grep -qF "$tmp/missing.wav" "$tmp/err" || fail "wav_to_bvh error does not name the file: $(cat "$tmp/err")"
[ "$rc_usage" -eq 2 ] || fail "wav_to_bvh without arguments exited $rc_usage, want 2"

# No training code or BLAS in an inference-only program. The installed CLI (which has all of
# it) is the control that the symbol patterns do match.
training='transgesture::Model<|adam_step|CLI::'  # grep without -q: -q would SIGPIPE nm (pipefail)
nm -C "$prefix/bin/transgesture" | grep -E "$training" >/dev/null || fail "control: no '$training' symbols in the CLI"
if nm -C "$ex/wav_to_bvh" | grep -E "$training" >"$tmp/syms"; then
  head -5 "$tmp/syms" >&2; fail "wav_to_bvh contains training/CLI code"
fi
if readelf -d "$ex/wav_to_bvh" | grep -i 'NEEDED.*blas'; then fail "wav_to_bvh links BLAS"; fi

# Every public header with the installed include dir only (Eigen/JSON shadowed), linked
# from `pkg-config --cflags --libs transgesture` alone, then run.
cat >"$tmp/standalone.cpp" <<'CPP'
#include "transgesture/transgesture.hpp"
#include "transgesture/audio.hpp"
#include "transgesture/bvh.hpp"
#include "transgesture/error.hpp"
#include "transgesture/mfcc.hpp"
#include "transgesture/version.hpp"
int main(int, char** argv) {
  const auto gen = transgesture::Generator::Load(argv[1]);
  return transgesture::generate_file(gen, argv[2], argv[3]) > 0 ? 0 : 1;
}
CPP
export PKG_CONFIG_PATH=$prefix/$libdir/pkgconfig
pc_flags=$(pkg-config --cflags --libs transgesture) || fail "pkg-config --cflags --libs transgesture"
# shellcheck disable=SC2086  # the flags are meant to split
run "compile and link with -I$here/shadow and pkg-config ($pc_flags)" \
  "$cxx" -std=c++20 -Wall -Wextra -Werror -I"$here/shadow" "$tmp/standalone.cpp" -o "$tmp/standalone" $pc_flags
run "standalone (pkg-config) on $wav" "$tmp/standalone" "$tmp/model.safetensors" "$wav" "$tmp/out2.bvh"
check_bvh "$tmp/out2.bvh" "standalone (pkg-config)"
# The installed `serve` finds its viewer in share/transgesture/viewer and serves the page and
# the three.js module it imports (loopback, an ephemeral port, bounded in time).
for f in index.html main.js node_modules/three/build/three.module.js node_modules/three/build/three.core.js \
         node_modules/three/examples/jsm/controls/OrbitControls.js; do
  [ -f "$prefix/share/transgesture/viewer/$f" ] || fail "viewer not installed: share/transgesture/viewer/$f"
done
timeout 60 "$prefix/bin/transgesture" serve --model "$tmp/model.safetensors" --port 0 >"$tmp/serve.out" 2>&1 &
serve_pid=$!
for _ in $(seq 100); do grep -q "listening on" "$tmp/serve.out" && break; sleep 0.1; done
port=$(sed -n 's/.*listening on http:\/\/127\.0\.0\.1:\([0-9]*\).*/\1/p' "$tmp/serve.out")
[ -n "$port" ] || { kill "$serve_pid" 2>/dev/null; fail "installed serve did not start: $(cat "$tmp/serve.out")"; }
grep -qF "viewer $prefix/share/transgesture/viewer" "$tmp/serve.out" \
  || { kill "$serve_pid"; fail "installed serve does not use the installed viewer: $(cat "$tmp/serve.out")"; }
for p in / /node_modules/three/build/three.module.js /node_modules/three/examples/jsm/controls/OrbitControls.js; do
  curl -sf --max-time 10 -o "$tmp/got" "http://127.0.0.1:$port$p" || { kill "$serve_pid"; fail "installed serve: GET $p"; }
  [ -s "$tmp/got" ] || { kill "$serve_pid"; fail "installed serve: GET $p is empty"; }
done
kill "$serve_pid"; wait "$serve_pid" 2>/dev/null || true

echo "install test passed: $prefix (removed), $(sed -n 's/^Frames:[[:space:]]*//p' "$tmp/out.bvh") frames"
