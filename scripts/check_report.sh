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
dom=$(timeout 120 "$browser" "${flags[@]}" --virtual-time-budget=10000 --dump-dom "file://$report" 2>/dev/null)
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
echo "check_report: $1: rendered, $plots plots"
if [[ $# -eq 2 ]]; then
  timeout 120 "$browser" "${flags[@]}" --hide-scrollbars --window-size=1280,${REPORT_SHOT_HEIGHT:-3000} --screenshot="$(realpath -m "$2")" \
    "file://$report" 2>/dev/null
  echo "check_report: screenshot $2"
fi
