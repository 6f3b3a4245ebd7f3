#!/usr/bin/env bash
# A build without the optional back-ends (Ipopt, Ceres, pagmo) and without MPI keeps the CLI's
# shape: it lists them as unavailable with how to enable them, a study asking for one exits
# with 3 (2 when the file has other errors too) before writing anything, and a batch started
# by mpirun (or given --jobs-per-rank) says how to build with MPI.
# Usage: minimal_build.sh SOURCE_DIR WORK_DIR
set -euo pipefail
src=$1
work=$2
rm -rf "$work"
mkdir -p "$work"
cmake -S "$src" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DREHABOPT_BUILD_TESTS=OFF -DREHABOPT_BUILD_BENCH=OFF \
  -DREHABOPT_WITH_IPOPT=OFF -DREHABOPT_WITH_CERES=OFF -DREHABOPT_WITH_PAGMO=OFF -DREHABOPT_WITH_MPI=OFF >"$work/configure.log"
cmake --build "$work/build" --target rehabopt -j 2 >"$work/build.log"
cli=$work/build/cli/rehabopt
failures=0
expect() {  # expect NAME CODE TEXT -- COMMAND...
  local name=$1 code=$2 text=$3
  shift 4
  local got=0
  "$@" >"$work/out" 2>"$work/err" || got=$?
  if [[ $got -ne $code ]] || ! grep -qF -- "$text" "$work/out" "$work/err"; then
    echo "FAILED $name: exit $got (expected $code), looked for: $text"
    cat "$work/out" "$work/err"
    failures=$((failures + 1))
  else
    echo "ok $name"
  fi
}
sed 's/backend = "grid"/backend = "ipopt"/; /on_evaluation_failure/d' "$src/studies/exo_gh_paper.toml" >"$work/ipopt.toml"
sed 's/initial = 30.0/initial = 300.0/' "$work/ipopt.toml" >"$work/ipopt_and_bad.toml"


expect list 0 "[unavailable: rebuild with -DREHABOPT_WITH_IPOPT=ON" -- "$cli" list
expect list_ceres 0 "[unavailable: rebuild with -DREHABOPT_WITH_CERES=ON" -- "$cli" list
expect run_ipopt 3 "back-end 'ipopt' is not available in this build" -- "$cli" run "$work/ipopt.toml" --output-dir "$work/results"
expect check_ipopt 3 "coinor-libipopt-dev" -- "$cli" check "$work/ipopt.toml"
expect other_errors_win 2 "initial = 300" -- "$cli" check "$work/ipopt_and_bad.toml"
expect list_pagmo 0 "[unavailable: rebuild with -DREHABOPT_WITH_PAGMO=ON" -- "$cli" list
expect check_pagmo 3 "back-end 'pagmo:nsga2' is not available in this build" -- "$cli" check "$src/studies/exo_gh_pareto.toml"
expect run_ceres 3 "back-end 'ceres' is not available in this build" -- "$cli" run "$src/studies/exo_gh_target.toml" --output-dir "$work/results"
expect jobs_per_rank 2 "-DREHABOPT_WITH_MPI=ON" -- "$cli" batch "$src/studies/exo_gh_paper.toml" --jobs-per-rank 2 --output-dir "$work/results"
# What mpirun sets (no mpirun needed to test that the build recognises it).
expect under_mpirun 3 "built without MPI" -- env OMPI_COMM_WORLD_SIZE=2 OMPI_COMM_WORLD_RANK=0 "$cli" batch "$src/studies/exo_gh_paper.toml" --output-dir "$work/results"
if [[ -e $work/results ]]; then
  echo "FAILED nothing_written: $work/results exists"
  failures=$((failures + 1))
fi
expect grid_still_runs 0 "all_points_evaluated" -- "$cli" run "$src/studies/exo_gh_paper.toml" --output-dir "$work/results_ok"
echo "$((12 - failures)) passed, $failures failed"
[[ $failures -eq 0 ]]
