#!/usr/bin/env bash
# This checkout's kernels against commit REF's, side by side in one run (issue 36): the
# machines change from week to week, so a rate means something only beside another one
# measured on the same machine at the same time.
#   bench/compare.sh REF [FILTER] [REPETITIONS] [BUILD_DIR]
# REF: any commit (a sha, a tag, HEAD~3); FILTER: a Google Benchmark regex of the kernels
# (default: all); REPETITIONS: how many times each binary runs, alternating (default 5);
# BUILD_DIR: this checkout's Release build (default build; built here if needed).
# REF's benchmark is built once in a worktree under ${REHABOPT_BENCH_CACHE:-~/.cache/rehabopt-bench}
# and kept there. Both binaries run alternately, REPETITIONS times each, so that a drift of
# the machine's clock falls on both. For each benchmark both have, it prints the rate ratio
# (this / REF: above 1 is faster now) of each alternation: its median and its range. A
# benchmark only one of them has is listed as such.
set -euo pipefail
if (($# < 1)); then
  sed -n 2,14p "$0" >&2
  exit 2
fi
ref=$1 filter=${2:-.} reps=${3:-5} build=${4:-build}
[[ $reps =~ ^[1-9][0-9]?$ ]] || { echo "compare.sh: REPETITIONS must be 1 to 99, got '$reps'" >&2; exit 2; }
root=$(git rev-parse --show-toplevel)
sha=$(git -C "$root" rev-parse --verify --quiet "$ref^{commit}") || { echo "compare.sh: no commit '$ref'" >&2; exit 2; }
cache=${REHABOPT_BENCH_CACHE:-$HOME/.cache/rehabopt-bench}
tree=$cache/$sha

configure_and_build() {  # SOURCE BUILD: a Release build of the benchmark alone
  if [[ ! -f $2/build.ninja ]]; then
    cmake -S "$1" -B "$2" -G Ninja -DCMAKE_BUILD_TYPE=Release -DREHABOPT_BUILD_TESTS=OFF -DREHABOPT_BUILD_BENCH=ON >/dev/null
  fi
  cmake --build "$2" --target rehabopt_bench -j "$(nproc)" >/dev/null
}

mkdir -p "$cache"
if [[ ! -d $tree ]]; then
  echo "building $ref ($sha) in $tree" >&2
  git -C "$root" worktree add --detach "$tree" "$sha" >/dev/null
fi
configure_and_build "$tree" "$tree/build"
configure_and_build "$root" "$root/$build"
now=$root/$build/bench/rehabopt_bench then=$tree/build/bench/rehabopt_bench

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for ((r = 1; r <= reps; r++)); do
  echo "alternation $r of $reps" >&2
  for side in then now; do
    "${!side}" --benchmark_filter="$filter" --benchmark_format=json --benchmark_out_format=json \
      --benchmark_out="$out/$side.$r.json" >/dev/null
  done
done

python3 - "$out" "$reps" "$ref" <<'EOF'
import json, statistics, sys
folder, reps, ref = sys.argv[1], int(sys.argv[2]), sys.argv[3]

def rates(path):  # name -> items per second, else 1 / real time
    out = {}
    for b in json.load(open(path))["benchmarks"]:
        if b.get("run_type") == "aggregate" or "error_occurred" in b:
            continue
        out[b["name"]] = b.get("items_per_second") or 1.0 / b["real_time"]
    return out

runs = {side: [rates(f"{folder}/{side}.{r}.json") for r in range(1, reps + 1)] for side in ("then", "now")}
names_now, names_then = set(runs["now"][0]), set(runs["then"][0])
width = max([len(n) for n in names_now | names_then] + [9])
print(f"{'benchmark':<{width}}  {'ratio (now / ' + ref + ')':>22}  {'range':>15}")
for name in [n for n in runs["now"][0] if n in names_then]:
    ratios = sorted(runs["now"][r][name] / runs["then"][r][name] for r in range(reps))
    print(f"{name:<{width}}  {statistics.median(ratios):>22.3f}  {ratios[0]:>7.3f}-{ratios[-1]:<7.3f}")
for name in sorted(names_now - names_then):
    print(f"{name:<{width}}  {'only now':>22}")
for name in sorted(names_then - names_now):
    print(f"{name:<{width}}  {'only in ' + ref:>22}")
EOF
