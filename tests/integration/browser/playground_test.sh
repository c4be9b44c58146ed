#!/usr/bin/env bash
# The playground page in a real browser against the real server: starts
# mugl-server with the published weights (a model repository of two models,
# one at two versions) and an HTTP address on loopback port 0, reads the
# bound port from its server_started log line, and runs playground_test.mjs
# (puppeteer-core driving Debian's headless Chromium) on
# http://127.0.0.1:PORT/.
#
#   tests/integration/browser/playground_test.sh BUILD_DIR   (ctest: playground_browser)
#
# Environment (all optional): MUGL_SERVER (default BUILD_DIR/server/mugl-server),
# MUGL_CHECKPOINT (default weights/mugl-official-199.mugl, else imported from
# ../shared/mugl-official with MUGL_IMPORT, default BUILD_DIR/tools/mugl-import;
# see tests/common/test_checkpoint.bash), CHROMIUM (default /usr/bin/chromium),
# MUGL_KEEP_TMP=1 (keep the temp dir), MUGL_PLAYGROUND_SCREENSHOT=FILE (save
# the timeline editor's screenshot there, e.g. docs/images/playground_timeline.png).
#
# Exit: 0 passed; 77 skipped (Chromium, node, the npm packages, the server
# binary or the weights are missing; the reason is printed); 1 failed (the
# reason and the server's log are printed). Binds only 127.0.0.1; every wait
# is bounded; it stops only the server it started, by PID.
set -uo pipefail

SKIP=77
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../../.." && pwd)"
build="${1:-$repo/build}"

say() { echo "playground_test: $*"; }
skip() { say "SKIPPED: $*"; exit "$SKIP"; }

server_bin=${MUGL_SERVER:-$build/server/mugl-server}
chromium=${CHROMIUM:-/usr/bin/chromium}
import_bin=${MUGL_IMPORT:-$build/tools/mugl-import}
[ -x "$chromium" ] || skip "$chromium is not installed (Debian: chromium)"
command -v node >/dev/null || skip "node is not installed (Debian: nodejs)"
command -v curl >/dev/null || skip "curl is not installed"
[ -f "$here/node_modules/puppeteer-core/package.json" ] ||
  skip "puppeteer-core is not installed: npm ci in tests/integration/browser (scripts/setup does it)"
[ -x "$server_bin" ] || skip "$server_bin is not built"

tmp=$(mktemp -d /tmp/mugl-playground-test.XXXXXX)
# shellcheck source=tests/common/http_test_server.bash
source "$repo/tests/common/http_test_server.bash"
# shellcheck source=tests/common/test_checkpoint.bash
source "$repo/tests/common/test_checkpoint.bash"
checkpoint=""  # set by test_checkpoint_or_skip
test_checkpoint_or_skip "$import_bin" "$tmp"
# A model repository, so that the page's model and version picker has
# something to pick: model "mugl" at versions 1 and 2 (labels stable -> 1,
# canary -> 2) and a second model "mugl-copy", all the same weights; "mugl"
# is the default model.
repo_dir="$tmp/repository"
for dir in mugl/1 mugl/2 mugl-copy/1; do
  mkdir -p "$repo_dir/$dir"
  cp "$checkpoint" "$repo_dir/$dir/model.mugl"
done
printf 'stable 1\ncanary 2\n' >"$repo_dir/mugl/labels"
http_test_server_start "$server_bin" "" --model_repository="$repo_dir" \
  --default_model=mugl
# /readyz answers once the default model is served; wait (up to 60 s) until
# all three versions are.
for _ in $(seq 300); do
  available=$(curl -fs --max-time 2 "http://127.0.0.1:$http_port/v1/models" |
    grep -o MODEL_VERSION_STATE_AVAILABLE | wc -l)
  [ "$available" = 3 ] && break
  sleep 0.2
done
[ "$available" = 3 ] || die "the repository's three versions were not all served within 60 s"

# The whole browser run is bounded in the script (120 s); timeout(1) is a
# second bound in case node itself hangs.
timeout -k 5 150 node "$here/playground_test.mjs" \
  --url "http://127.0.0.1:$http_port/" --downloads "$tmp/downloads" \
  --chromium "$chromium" \
  ${MUGL_PLAYGROUND_SCREENSHOT:+--screenshot "$MUGL_PLAYGROUND_SCREENSHOT"}
status=$?
[ $status = 0 ] || die "the browser test failed (exit $status)"
say "passed"
