# Sourced by the shell tests that drive a real mugl-server over HTTP
# (tests/integration/browser/playground_test.sh,
# tests/client/blender/blender_addon_test.sh): starts it on loopback with
# every port 0, reads its HTTP port from the server_started log line, waits
# for GET /readyz, and stops it (by its PID only) when the test exits.
#
# The caller defines say() and sets `tmp` (a fresh temp dir); then:
#   http_test_server_start BINARY CHECKPOINT [FLAG...]
#                                  sets server_pid and http_port; CHECKPOINT
#                                  "" starts it without --checkpoint (e.g.
#                                  with --model_repository among the FLAGs)
# die MESSAGE fails the test with the server's log; the EXIT trap stops the
# server and removes $tmp unless the test failed or MUGL_KEEP_TMP=1.

: "${tmp:?set tmp (a fresh temp dir) before sourcing http_test_server.bash}"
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

http_test_server_start() {
  local binary=$1 checkpoint=$2 line="" ready=0
  shift 2
  local flags=("$@")
  [ -n "$checkpoint" ] && flags+=("--checkpoint=$checkpoint")
  # Every port 0: the server picks free ones and logs them.
  "$binary" "${flags[@]}" \
    --address=127.0.0.1:0 --admin_address=127.0.0.1:0 \
    --metrics_host=127.0.0.1 --metrics_port=0 --http_address=127.0.0.1:0 \
    >"$tmp/server.out" 2>"$tmp/server.log" &
  server_pid=$!
  for _ in $(seq 600); do   # up to 60 s: read, verify and warm up the model
    line=$(grep -m1 "event=server_started" "$tmp/server.log" 2>/dev/null) && break
    kill -0 "$server_pid" 2>/dev/null || die "mugl-server exited at start"
    sleep 0.1
  done
  [ -n "$line" ] || die "mugl-server did not start within 60 s"
  http_port=$(sed -n 's/.* http_port=\([0-9]*\).*/\1/p' <<<"$line")
  [ -n "$http_port" ] || die "no http_port= in the server_started line: $line"
  say "mugl-server pid $server_pid, HTTP port $http_port"
  # server_started comes before the model is loaded: wait until /readyz
  # says it is (up to 60 s).
  for _ in $(seq 300); do
    if curl -fs -o /dev/null --max-time 2 "http://127.0.0.1:$http_port/readyz"; then
      ready=1
      break
    fi
    kill -0 "$server_pid" 2>/dev/null || die "mugl-server exited before it was ready"
    sleep 0.2
  done
  [ $ready = 1 ] || die "GET /readyz did not answer 200 within 60 s"
}
