#!/usr/bin/env bash
# `cmake --install` of this build, then a program outside the source tree built against the
# installed package (find_package(rehabopt), tests/consumer/) runs a shipped study from the
# installed examples: same optima as the installed executable, the closed form of
# docs/gh-joint.md, and one version everywhere (library, package, `rehabopt --version`).
# Usage: install_and_consume.sh SOURCE_DIR BUILD_DIR WORK_DIR
set -euo pipefail
src=$1
build=$2
work=$3
rm -rf "$work"
mkdir -p "$work"
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" >"$work/install.log"
for f in bin/rehabopt lib/cmake/rehabopt/rehabopt-config.cmake include/rehabopt/engine/run.hpp \
         include/rehabopt/engine/version.hpp share/man/man1/rehabopt.1 share/bash-completion/completions/rehabopt \
         share/doc/rehabopt/README.md share/doc/rehabopt/study-format.md share/rehabopt/studies/exo_gh_target.toml; do
  [[ -e $prefix/$f ]] || { echo "FAILED: $f was not installed"; exit 1; }
done
cmake -S "$src/tests/consumer" -B "$work/consumer" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$prefix" >"$work/configure.log"
cmake --build "$work/consumer" -j 2 >"$work/build.log" || { cat "$work/build.log"; exit 1; }
consumer=$work/consumer/consumer

read -r library package executable < <("$consumer" --version)
installed=$("$prefix/bin/rehabopt" --version)
echo "library $library, package $package, executable $installed ($executable)"
[[ $library == "$package" && $installed == "rehabopt $package" && $executable -ef $prefix/bin/rehabopt ]] ||
  { echo "FAILED: the versions or the executable disagree"; exit 1; }

study=$prefix/share/rehabopt/studies/exo_gh_target.toml
"$consumer" "$study" "$work/results-library" >"$work/library.txt"
"$prefix/bin/rehabopt" run "$study" --threads 1 --progress off --results-dir "$work/results-executable" >/dev/null
"$consumer" --summary "$work/results-executable/summary.json" >"$work/executable.txt"
cat "$work/library.txt"
diff "$work/library.txt" "$work/executable.txt" || { echo "FAILED: the library and the executable disagree"; exit 1; }
# The closed form of docs/gh-joint.md: (33.3196 deg, 55.3584 deg), for every back-end.
runs=$(wc -l <"$work/library.txt")
closed=$(grep -c "alpha_deg=33.319[56] beta_deg=55.358[34]" "$work/library.txt" || true)
[[ $runs -ge 3 && $closed -eq $runs ]] || { echo "FAILED: $closed of $runs runs at the closed form"; exit 1; }
echo "ok: $runs runs at the closed form"
