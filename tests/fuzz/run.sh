#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + libFuzzer) in their own
# build directory, then runs each for a bounded time seeded with the shared
# meshes and the test data. Fails when a target crashes, leaks or hangs.
#   WAVEQUAD_FUZZ_SECONDS  seconds per target (default 45)
#   WAVEQUAD_FUZZ_BUILD    build directory (default <repo>/build-fuzz)
#   WAVEQUAD_FUZZ_CMAKE_ARGS  extra cmake arguments (e.g. -DCMAKE_MAKE_PROGRAM=...)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="${WAVEQUAD_FUZZ_BUILD:-$root/build-fuzz}"
secs="${WAVEQUAD_FUZZ_SECONDS:-45}"
shared="$root/../shared/meshes"
jobs="${JOBS:-$(nproc)}"

cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer" \
  -DWAVEQUAD_FUZZ=ON -DWAVEQUAD_TESTS=ON -DWAVEQUAD_BENCH=OFF ${WAVEQUAD_FUZZ_CMAKE_ARGS:-} >/dev/null
targets=(fuzz_read_off fuzz_read_obj fuzz_read_ply fuzz_read_stl fuzz_read_mesh fuzz_draco)
ninja -C "$build" -j "$jobs" "${targets[@]}" fuzz_make_seeds

# Seeds: the small meshes (large inputs only slow the fuzzer), sorted by format.
seeds="$build/fuzz-seeds"
rm -rf "$seeds"
mkdir -p "$seeds"/{off,obj,ply,stl,drc,all,gen}
small=()
for f in "$shared"/*.off "$shared"/*.obj "$shared"/*.ply "$root"/tests/data/*; do
  [[ -f "$f" ]] || continue
  (( $(stat -c %s "$f") <= 60000 )) || continue
  small+=("$f")
  ext="${f##*.}"
  [[ -d "$seeds/$ext" ]] && ln -sf "$f" "$seeds/$ext/"
  ln -sf "$f" "$seeds/all/"
done
ASAN_OPTIONS=detect_leaks=0 "$build/tests/fuzz/fuzz_make_seeds" "$seeds/gen" "${small[@]}" >/dev/null
mv "$seeds"/gen/*.drc "$seeds/drc/" 2>/dev/null || true
mv "$seeds"/gen/*.stl "$seeds/stl/" 2>/dev/null || true
cp -s "$seeds"/drc/* "$seeds"/stl/* "$seeds/all/" 2>/dev/null || true

declare -A kind=([fuzz_read_off]=off [fuzz_read_obj]=obj [fuzz_read_ply]=ply [fuzz_read_stl]=stl
                 [fuzz_read_mesh]=all [fuzz_draco]=drc)
failed=()
for t in "${targets[@]}"; do
  corpus="$build/fuzz-corpus/$t"
  artifacts="$build/fuzz-artifacts"
  mkdir -p "$corpus" "$artifacts"
  log="$build/fuzz-$t.log"
  echo "fuzz: $t for ${secs}s (seeds: ${kind[$t]})"
  if "$build/tests/fuzz/$t" -max_total_time="$secs" -max_len=65536 -timeout=20 -rss_limit_mb=2560 \
       -print_final_stats=1 -artifact_prefix="$artifacts/$t-" "$corpus" "$seeds/${kind[$t]}" >"$log" 2>&1; then
    grep -E "stat::number_of_executed_units|cov:" "$log" | tail -2 | sed 's/^/  /'
  else
    echo "fuzz: $t FAILED (log $log, artifacts in $artifacts)"
    grep -E "ERROR|SUMMARY|==[0-9]+==" "$log" | head -20 | sed 's/^/  /'
    failed+=("$t")
  fi
done
if (( ${#failed[@]} )); then
  echo "fuzz: crashes in ${failed[*]}"
  exit 1
fi
echo "fuzz: all ${#targets[@]} targets ran ${secs}s each without a crash"
