#!/usr/bin/env bash
# Strong scaling under MPI: one grid study's points over 1, 2 and 4 ranks (`run`), one
# Monte-Carlo evaluation's samples over them, a batch handed out to ranks against the same
# batch run locally (`batch`), and the coordinator's cost per dispatched study. A CLI timing, not a unit test: run it on a quiet machine and
# compare the ratios of one run.
#   bench/mpi_scaling.sh [BUILD_DIR]      (default: build)
# Part 1: one study, a 101-node grid of a 400,000-sample workspace area (one thread per
#         rank), on 1 rank (no mpirun), 2 and 4 ranks.
# Part 2: one evaluation of 10^8 samples (an optimiser's first design, 1 thread per rank):
#         every rank computes its share of the samples.
# Part 2b: a multi-start of 8 COBYLA starts on a 10^6-sample workspace area, then the same
#         on 1,000 samples: the ranks take starts; the second shows what asking rank 0's
#         record before each evaluation costs.
# Part 3: a sweep of 8 grid studies (one thread each) on 1, 2 and 4 ranks.
#         On a 2-core machine 4 ranks are oversubscribed: expect no gain beyond 2.
# Part 4: 40 studies of a few milliseconds: (mpirun -n 2 wall - local --jobs 2 wall) / 40 is
#         what the coordinator adds per study beyond starting its process.
set -euo pipefail
build=${1:-build}
cli=$(realpath "$build/cli/rehabopt")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mpi=(mpirun --oversubscribe --bind-to none)
[[ $(id -u) -eq 0 ]] && mpi+=(--allow-run-as-root)

study() {  # study NAME POINTS SAMPLES STEP_MM [SOLVER]   (POINTS 0: no [sweep])
  local e="e_mm = 100.0" solver=${5:-'backend = "grid"'}
  if (($2 > 0)); then
    e="[sweep]
e_mm = [$(seq -s ', ' 90 1 $((90 + $2 - 1)))]"
  fi
  cat >"$work/$1.toml" <<TOML
[study]
name = "$1"
[problem]
kind = "cable_robot.planar_rectangle"
a_mm = 1000.0
f_mm = 250.0
t_min_N = 10.0
t_max_N = 500.0
$e
[[design]]
name = "b_mm"
lower = 500.0
upper = 1500.0
grid_step = $4
[objective]
evaluator = "workspace_area"
output = "closure_area_m2"
sense = "maximize"
samples = $3
[[solver]]
$solver
TOML
}
seconds() {  # seconds COMMAND...: wall time of the command, its output dropped
  local start end
  start=$(date +%s.%N)
  "$@" >/dev/null 2>"$work/err" || { cat "$work/err" >&2; exit 1; }
  end=$(date +%s.%N)
  echo "$end - $start" | bc
}

one_study_scaling() {  # one_study_scaling NAME: `run` of NAME.toml on 1 rank (no mpirun), 2 and 4
  local single t
  single=$(seconds "$cli" run "$work/$1.toml" --threads 1 --progress off --output-dir "$work/r")
  echo "  1 rank:         $single s"
  for n in 2 4; do
    t=$(seconds "${mpi[@]}" -n "$n" "$cli" run "$work/$1.toml" --threads 1 --progress off --output-dir "$work/r")
    echo "  mpirun -n $n:   $t s (speed-up $(echo "scale=2; $single / $t" | bc))"
  done
}

study one 0 400000 10.0
echo "one study, 101 grid points of 400,000 samples, 1 thread per rank:"
one_study_scaling one

study mc 0 100000000 10.0 'backend = "nlopt:LN_COBYLA"
max_evaluations = 1'
echo "one evaluation of 10^8 samples, 1 thread per rank:"
one_study_scaling mc

for samples in 1000000 1000; do
  study "starts$samples" 0 "$samples" 10.0 'backend = "multistart"
local = "nlopt:LN_COBYLA"
starts = "sobol"
designs = 8
max_evaluations = 80'
  echo "a multi-start of 8 starts, $samples samples per evaluation, 1 thread per rank:"
  one_study_scaling "starts$samples"
done

study grid 8 200000 25.0
echo "8 grid studies, 1 thread each:"
local1=$(seconds "$cli" batch "$work/grid.toml" --jobs 1 --threads 1 --output-dir "$work/r")
echo "  local --jobs 1: $local1 s"
echo "  local --jobs 2: $(seconds "$cli" batch "$work/grid.toml" --jobs 2 --threads 1 --output-dir "$work/r") s"
for n in 1 2 4; do
  t=$(seconds "${mpi[@]}" -n "$n" "$cli" batch "$work/grid.toml" --threads 1 --output-dir "$work/r")
  echo "  mpirun -n $n:   $t s (speed-up $(echo "scale=2; $local1 / $t" | bc) over local --jobs 1)"
done

study tiny 40 1000 500.0
local2=$(seconds "$cli" batch "$work/tiny.toml" --jobs 2 --threads 1 --output-dir "$work/r")
mpi2=$(seconds "${mpi[@]}" -n 2 "$cli" batch "$work/tiny.toml" --threads 1 --output-dir "$work/r")
echo "40 studies of a few ms: local --jobs 2 $local2 s, mpirun -n 2 $mpi2 s:"
echo "  $(echo "scale=1; ($mpi2 - $local2) * 1000 / 40" | bc) ms per study added by MPI (mpirun's start-up included)"
