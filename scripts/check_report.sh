#!/usr/bin/env bash
# Opens a rehabopt report in headless Chromium (Debian's `chromium`) and fails on a blank
# page, a blank plot or a script error; with a second argument it also saves a screenshot.
#   scripts/check_report.sh results/exo_gh_paper/<run-id>/report.html [screenshot.png]
set -euo pipefail
[[ $# -ge 1 && $# -le 2 ]] || { echo "usage: scripts/check_report.sh REPORT.html [SCREENSHOT.png]" >&2; exit 2; }
[[ -f $1 ]] || { echo "check_report: no such file: $1" >&2; exit 2; }
report=$(realpath "$1")
browser=$(command -v chromium || command -v chromium-browser || true)
[[ -n $browser ]] || { echo "check_report: chromium is not installed (apt-get install chromium)" >&2; exit 2; }
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
flags=(--headless --no-sandbox --disable-gpu --disable-dev-shm-usage --no-first-run --user-data-dir="$profile")

# The page's own script marks <body> once the DOM is loaded: data-rendered="ok" when every
# plot has drawn something and the page has text; data-script-error on any script error.
dom=$(timeout 120 "$browser" "${flags[@]}" --window-size=1280,1000 --virtual-time-budget=10000 --dump-dom "file://$report" 2>/dev/null)
body=$(grep -o '<body[^>]*>' <<<"$dom" | head -1 || true)
if [[ -z $body ]]; then
  echo "check_report: $1: Chromium produced no page" >&2
  exit 1
fi
if [[ $body == *data-script-error* ]]; then
  echo "check_report: $1: script error: $(sed 's/.*data-script-error="\([^"]*\)".*/\1/' <<<"$body")" >&2
  exit 1
fi
if [[ $body != *'data-rendered="ok"'* ]]; then
  echo "check_report: $1: blank page or plot ($body)" >&2
  exit 1
fi
plots=$(sed -n 's/.*data-plots="\([0-9]*\)".*/\1/p' <<<"$body")
height=$(sed -n 's/.*data-height="\([0-9]*\)".*/\1/p' <<<"$body")
echo "check_report: $1: rendered, $plots plots, ${height:-?} px high"
if [[ $# -eq 2 ]]; then
  # The whole page: as high as the page says it is (at most 30,000 px, Chromium's limit
  # for one image is larger), 1280 px wide.
  shot_height=$(( ${height:-3000} > 30000 ? 30000 : ${height:-3000} ))
  timeout 120 "$browser" "${flags[@]}" --hide-scrollbars --window-size=1280,"$shot_height" \
    --screenshot="$(realpath -m "$2")" "file://$report" 2>/dev/null
  # A PNG's height is the big-endian 32-bit number at byte 20 (in its IHDR chunk).
  png_height=$(od -An -tu1 -j20 -N4 "$2" | awk '{print $1 * 16777216 + $2 * 65536 + $3 * 256 + $4}')
  if [[ $png_height -ne $shot_height ]]; then
    echo "check_report: $2: the screenshot is $png_height px high, the page $shot_height" >&2
    exit 1
  fi
  echo "check_report: screenshot $2 ($png_height px, the full page)"
fi
