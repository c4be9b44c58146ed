#!/usr/bin/env bash
# The playground page in a real browser against the real server: starts
# mugl-server with the published weights and an HTTP address on loopback
# port 0, reads the bound port from its server_started log line, and runs
# playground_test.mjs (puppeteer-core driving Debian's headless Chromium) on
# http://127.0.0.1:PORT/.
#
#   tests/integration/browser/playground_test.sh BUILD_DIR   (ctest: playground_browser)
#
# Environment (all optional): MUGL_SERVER (default BUILD_DIR/server/mugl-server),
# MUGL_CHECKPOINT (default weights/mugl-official-199.mugl), CHROMIUM (default
# /usr/bin/chromium), MUGL_KEEP_TMP=1 (keep the temp dir).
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
checkpoint=${MUGL_CHECKPOINT:-$repo/weights/mugl-official-199.mugl}
[ -x "$chromium" ] || skip "$chromium is not installed (Debian: chromium)"
command -v node >/dev/null || skip "node is not installed (Debian: nodejs)"
command -v curl >/dev/null || skip "curl is not installed"
[ -f "$here/node_modules/puppeteer-core/package.json" ] ||
  skip "puppeteer-core is not installed: npm ci in tests/integration/browser (scripts/setup does it)"
[ -x "$server_bin" ] || skip "$server_bin is not built"
[ -f "$checkpoint" ] ||
  skip "no checkpoint: $checkpoint is absent (scripts/fetch-weights makes it)"

tmp=$(mktemp -d /tmp/mugl-playground-test.XXXXXX)
server_pid=""
failed=0

cleanup() {
  if [ -n "$server_pid" ] && kill -0 "$server_pid" 2>/dev/null; then
    kill -TERM "$server_pid" 2>/dev/null
    for _ in $(seq 100); do   # up to 10 s to drain and exit, then SIGKILL
      kill -0 "$server_pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -0 "$server_pid" 2>/dev/null && kill -KILL "$server_pid" 2>/dev/null
  fi
  wait 2>/dev/null
  if [ "$failed" != 0 ] || [ "${MUGL_KEEP_TMP:-0}" = 1 ]; then
    say "files kept in $tmp"
  else
    rm -rf "$tmp"
  fi
}
trap cleanup EXIT
trap 'exit 1' INT TERM

die() {
  failed=1
  say "FAILED: $*"
  echo "----- server log (last 30 lines)"
  tail -n 30 "$tmp/server.log"
  exit 1
}

# Every port 0: the server picks free ones and logs them.
"$server_bin" --checkpoint="$checkpoint" \
  --address=127.0.0.1:0 --admin_address=127.0.0.1:0 \
  --metrics_host=127.0.0.1 --metrics_port=0 --http_address=127.0.0.1:0 \
  >"$tmp/server.out" 2>"$tmp/server.log" &
server_pid=$!

line=""
for _ in $(seq 600); do   # up to 60 s: read, verify and warm up the model
  line=$(grep -m1 "event=server_started" "$tmp/server.log" 2>/dev/null) && break
  kill -0 "$server_pid" 2>/dev/null || die "mugl-server exited at start"
  sleep 0.1
done
[ -n "$line" ] || die "mugl-server did not start within 60 s"
http_port=$(sed -n 's/.* http_port=\([0-9]*\).*/\1/p' <<<"$line")
[ -n "$http_port" ] || die "no http_port= in the server_started line: $line"
say "mugl-server pid $server_pid, HTTP port $http_port"

# server_started comes before the model is loaded: wait until /readyz says
# it is (up to 60 s), so that the page finds the actions.
ready=0
for _ in $(seq 300); do
  if curl -fs -o /dev/null --max-time 2 "http://127.0.0.1:$http_port/readyz"; then
    ready=1
    break
  fi
  kill -0 "$server_pid" 2>/dev/null || die "mugl-server exited before it was ready"
  sleep 0.2
done
[ $ready = 1 ] || die "GET /readyz did not answer 200 within 60 s"

# The whole browser run is bounded in the script (100 s); timeout(1) is a
# second bound in case node itself hangs.
timeout -k 5 150 node "$here/playground_test.mjs" \
  --url "http://127.0.0.1:$http_port/" --downloads "$tmp/downloads" \
  --chromium "$chromium"
status=$?
[ $status = 0 ] || die "the browser test failed (exit $status)"
say "passed"
