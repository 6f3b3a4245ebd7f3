#!/usr/bin/env bash
# Every shipped study run, reported and opened in headless Chromium (scripts/check_report.sh):
# no blank page, no blank plot, no script error, and a screenshot of the full page (its
# height checked against the page's); no file outside the output directory changed. Also a
# report that compares several studies, and the check itself failing on a blank page and on
# a script error.
# Every results folder's summary.json (and a batch's batch.json) must also read back as
# written (ROUND_TRIP: tests/summary_round_trip.cpp).
# Usage: reports_in_browser.sh SOURCE_DIR CLI WORK_DIR ROUND_TRIP
set -euo pipefail
src=$1
cli=$2
work=$3
round_trip=$4
rm -rf "$work"
mkdir -p "$work"
check=$src/scripts/check_report.sh
failures=0
fail() {
  echo "FAIL: $*" >&2
  failures=$((failures + 1))
}

# Nothing outside the output directory may change during the runs: not the source tree
# (build folders aside) and not the working folder.
mkdir -p "$work/cwd" "$work/shots"
cd "$work/cwd"
marker=$work/started
touch "$marker"
sleep 1  # file times have a resolution: what changes after this is newer than the marker

for study in "$src"/studies/*.toml; do
  name=$(basename "$study" .toml)
  if grep -q '^\[sweep\]' "$study"; then
    "$cli" batch "$study" --output-dir "$work/results" >"$work/$name.out" 2>"$work/$name.err" || fail "$name: batch failed"
    dirs=$(find "$work/results/batch" -mindepth 3 -maxdepth 3 -type d -path "*/runs/$name.*")
    [[ -n $dirs ]] || fail "$name: the batch wrote no study folders"
    # The batch's own report (batch/<id>/report.html) puts the sweep's studies side by side.
    batch_report=$(dirname "$(dirname "$(echo "$dirs" | head -1)")")/report.html
    [[ -f $batch_report ]] || batch_report=
    [[ -n $batch_report ]] || fail "$name: the batch wrote no report.html"
    "$check" "$batch_report" "$work/shots/$name-batch.png" || fail "$name: the batch report did not render"
    grep -q 'Optimal geometries compared with the published ones' "$batch_report" || fail "$name: no comparison in the batch report"
    "$round_trip" "$(dirname "$batch_report")" || fail "$name: batch.json does not read back as written"
  else
    "$cli" run "$study" --output-dir "$work/results" --progress off >"$work/$name.out" 2>"$work/$name.err" ||
      fail "$name: run failed ($(tail -1 "$work/$name.err"))"
    dirs=$(find "$work/results/$name" -mindepth 1 -maxdepth 1 -type d)
  fi
  for dir in $dirs; do
    [[ -f $dir/report.html ]] || fail "$name: the run wrote no report.html in $dir"
    "$check" "$dir/report.html" "$work/shots/$(basename "$(dirname "$dir")")-$(basename "$dir").png" || fail "$name: report did not render"
    "$round_trip" "$dir" || fail "$name: summary.json does not read back as written"
    if grep -q '^kind = "cable_robot.layout"' "$study"; then
      grep -q '<h3>Robot layout</h3>' "$dir/report.html" || fail "$name: no Robot layout section in $dir"
    fi
    if grep -q '^kind = "cable_robot.spatial_layout"' "$study"; then  # three projections and an oblique view
      for view in top front side oblique; do
        grep -q "Pose 1 ($view view)" "$dir/report.html" || fail "$name: no $view view in Robot layout in $dir"
      done
    fi
  done
done
# The crossed cables of cable_planar_6_interference's reference (one layer) are drawn red.
grep -q 'interfering cables' "$work"/results/batch/*/runs/cable_planar_6_interference.cable_layers-0/report.html ||
  fail "cable_planar_6_interference: the reference's crossed cables are not drawn as interfering"

changed=$(find "$src" \( -path "$src/build*" -o -path "$src/.git" \) -prune -o -newer "$marker" -print)
[[ -z $changed ]] || fail "the runs changed files outside the output directory: $changed"
[[ -z $(ls -A "$work/cwd") ]] || fail "the runs wrote into the working folder: $(ls -A "$work/cwd")"

# One report comparing the exoskeleton studies' optima with the paper's choice.
"$cli" report "$work"/results/exo_gh_paper/* "$work"/results/exo_gh_optimal/* "$work"/results/exo_gh_target/* \
  --output "$work/compare.html" 2>"$work/compare.err" || fail "compare: report failed"
"$check" "$work/compare.html" "$work/compare.png" || fail "compare: report did not render"
grep -q 'Optimal geometries compared with the published ones' "$work/compare.html" || fail "compare: no comparison table"
grep -q 'exo_gh_optimal: paper (30, 45) deg' "$work/compare.html" || fail "compare: the paper's geometry is missing"
[[ -s $work/compare.md && -s $work/compare.png ]] || fail "compare: no Markdown or screenshot beside the report"

# The check must fail on what it is there to catch.
printf '<!DOCTYPE html><html><body></body></html>\n' >"$work/blank.html"
if "$check" "$work/blank.html" 2>/dev/null; then fail "check passed a blank page"; fi
sed 's|</body>|<script>undefinedFunction();</script></body>|' "$work/compare.html" >"$work/error.html"
if "$check" "$work/error.html" 2>"$work/error.err"; then fail "check passed a page with a script error"; fi
grep -q 'script error' "$work/error.err" || fail "the script error was not named: $(cat "$work/error.err")"
# A results folder without a summary (a run that did not finish) is an error that says so.
mkdir -p "$work/unfinished"
if "$cli" report "$work/unfinished" 2>"$work/unfinished.err"; then fail "report of an empty folder succeeded"; fi
grep -q 'no summary.json' "$work/unfinished.err" || fail "unfinished: $(cat "$work/unfinished.err")"

if ((failures)); then
  echo "$failures failure(s)" >&2
  exit 1
fi
echo "every report rendered"
