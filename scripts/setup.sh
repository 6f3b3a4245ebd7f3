#!/usr/bin/env bash
# Sets rehabopt up on a fresh Debian 12 machine and then does one job:
#   scripts/setup.sh run    install, build, run the default study (studies/exo_gh_optimal.toml)
#   scripts/setup.sh test   install, build, run the whole test suite (ctest); then build it again
#                           with Clang under AddressSanitizer + UndefinedBehaviorSanitizer, with
#                           the libFuzzer targets, and run it there too (short fuzzing runs included)
#   scripts/setup.sh        install and build only
# Installing is idempotent: packages already present are skipped.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(
  build-essential cmake ninja-build pkg-config
  libeigen3-dev libnlopt-cxx-dev coinor-libipopt-dev libceres-dev libpagmo-dev libtbb-dev libcli11-dev libtomlplusplus-dev nlohmann-json3-dev libboost-dev libsqlite3-dev libmuparser-dev libglpk-dev
  libopenmpi-dev openmpi-bin
  libgtest-dev libbenchmark-dev liborocos-kdl-dev
)
# The tests also open every report in a real browser (scripts/check_report.sh), render the
# man page (groff, col), and run under the sanitizers and the fuzzers of Clang 14.
[[ ${1:-} == test ]] && packages+=(chromium clang-14 libclang-rt-14-dev libfuzzer-14-dev groff-base bsdextrautils)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  sudo_cmd=()
  [[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
  "${sudo_cmd[@]}" apt-get update -qq
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

build_dir=${REHABOPT_BUILD_DIR:-build}
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build "$build_dir" -j "$(nproc)"

case "${1:-}" in
  run)  "$build_dir/cli/rehabopt" run studies/exo_gh_optimal.toml ;;
  test)
    ctest --test-dir "$build_dir" --output-on-failure -j "$(nproc)"
    # The second configuration: every test but the one that builds a third copy, the two
    # that run every shipped study end to end (their numbers and their pages in Chromium:
    # about a third of the sanitized time), and the killed pagmo run (a resume that rests on
    # pagmo's determinism; the back-end's memory is test_pagmo's, sanitized too), which the
    # Release pass above runs.
    sanitize_dir=${REHABOPT_SANITIZE_BUILD_DIR:-build-sanitize}
    CC=clang-14 CXX=clang++-14 cmake -S . -B "$sanitize_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DREHABOPT_SANITIZE=ON -DREHABOPT_FUZZ=ON -DREHABOPT_BUILD_BENCH=OFF
    cmake --build "$sanitize_dir" -j "$(nproc)"
    ctest --test-dir "$sanitize_dir" --output-on-failure -j "$(nproc)" -LE second-build \
      -E '^(DocClaims\.EveryQuotedNumberIsWhatTheShippedRunPrints|Reports\.RenderInHeadlessChromium|Record\.KilledPagmoRunResumesToTheUninterruptedRecord)$'
    ;;
  "")   ;;
  *)    echo "usage: scripts/setup.sh [run|test]" >&2; exit 2 ;;
esac
