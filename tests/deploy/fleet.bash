# Sourced by the fleet tests of deploy/ (tests/deploy/replicas_test.sh,
# tests/deploy/rollout_test.sh): mugl-server replicas on loopback port 0
# behind the test's own nginx, configured from deploy/nginx/mugl.conf.template,
# and the cleanup that stops exactly the processes the test started (by PID:
# replicas, nginx, load generators whose PIDs are in $tmp/*.lgpid).
#
# The caller defines say() and skip(), and sets repo and build; then sources
# this with `tmp_prefix` set (e.g. mugl-deploy-replicas). Sourcing sets the
# binaries (server_bin, client_bin, loadgen_bin, sample_bin, import_bin:
# MUGL_SERVER... or BUILD_DIR's), skips unless nginx (NGINX), curl and
# python3 are there, and makes $tmp. Then:
#   fleet_require BINARY...          skips unless each is built
#   fleet_checkpoint                 sets checkpoint (the published weights,
#                                    tests/common/test_checkpoint.bash) or skips
#   fleet_start_replicas N FLAG...   N replicas with FLAG... (plus every port
#                                    on 127.0.0.1:0): rpid rport radmin
#                                    rmetrics rhttp, indexed 1..N
#   fleet_start_nginx I...           nginx balancing over replicas I...: lb
#                                    (gRPC) and lb_http (HTTP)
#   render_conf I...                 rewrites $tmp/mugl.conf (reload nginx
#                                    with kill -HUP $nginx_pid)
#   scrape I, json_get FILE EXPR, free_port; die MESSAGE, ok MESSAGE
# shellcheck disable=SC2034,SC2154  # outputs for the caller; inputs from it
server_bin=${MUGL_SERVER:-$build/server/mugl-server}
client_bin=${MUGL_CLIENT:-$build/client/cli/mugl-client}
loadgen_bin=${MUGL_LOADGEN:-$build/client/loadgen/mugl-loadgen}
sample_bin=${MUGL_SAMPLE:-$build/tools/mugl-sample}
import_bin=${MUGL_IMPORT:-$build/tools/mugl-import}
fleet_require() {
  local b
  for b in "$@"; do
    [ -x "$b" ] || skip "$b is not built"
  done
}
nginx_bin=${NGINX:-$(command -v nginx || echo /usr/sbin/nginx)}
[ -x "$nginx_bin" ] || skip "nginx is not installed (Debian: nginx-light)"
command -v curl >/dev/null || skip "curl is not installed"
command -v python3 >/dev/null || skip "python3 is not installed"


tmp=$(mktemp -d "/tmp/${tmp_prefix:?set tmp_prefix}.XXXXXX")
pids=()          # every process this script started
nginx_pid=""
failed=0

cleanup() {
  local pid f
  # Load generators run by run_loadgen in the background.
  for f in "$tmp"/*.lgpid; do
    [ -f "$f" ] && pids+=("$(<"$f")")
  done
  for pid in "${pids[@]}" $nginx_pid; do
    kill -0 "$pid" 2>/dev/null && kill -TERM "$pid" 2>/dev/null
  done
  # Up to 5 s to exit, then SIGKILL (still only our own PIDs).
  for _ in $(seq 50); do
    local alive=0
    for pid in "${pids[@]}" $nginx_pid; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ $alive = 0 ] && break
    sleep 0.1
  done
  for pid in "${pids[@]}" $nginx_pid; do
    kill -0 "$pid" 2>/dev/null && kill -KILL "$pid" 2>/dev/null
  done
  wait 2>/dev/null
  if [ "$failed" != 0 ] || [ "${MUGL_KEEP_TMP:-0}" = 1 ]; then
    say "logs kept in $tmp"
  else
    rm -rf "$tmp"
  fi
}
trap cleanup EXIT
trap 'exit 1' INT TERM

show_logs() {
  local f
  for f in "$tmp"/replica*.log "$tmp"/nginx-error.log; do
    [ -f "$f" ] || continue
    echo "----- $(basename "$f") (last 25 lines)"
    tail -n 25 "$f"
  done
}
die() {
  failed=1
  say "FAILED: $*"
  show_logs
  exit 1
}
ok() { say "ok: $*"; }

# --- the published weights ---------------------------------------------------
# shellcheck source=tests/common/test_checkpoint.bash
source "$repo/tests/common/test_checkpoint.bash"
checkpoint=""
fleet_checkpoint() {
  test_checkpoint_or_skip "$import_bin" "$tmp"
  say "checkpoint $checkpoint"
}

# --- replicas ----------------------------------------------------------------
declare -a rpid rport radmin rmetrics rhttp
replicas=0
fleet_start_replicas() {
  local i line
  replicas=$1
  shift
  # Ports 0: each replica picks free ports and prints them.
  for i in $(seq 1 "$replicas"); do
    "$server_bin" "$@" \
      --address=127.0.0.1:0 --admin_address=127.0.0.1:0 --http_address=127.0.0.1:0 \
      --metrics_host=127.0.0.1 --metrics_port=0 \
      >"$tmp/replica$i.out" 2>"$tmp/replica$i.log" &
    rpid[$i]=$!
    pids+=("${rpid[$i]}")
  done
  for i in $(seq 1 "$replicas"); do
    for _ in $(seq 600); do   # up to 60 s: read, verify and warm up the model
      grep -q "listening port=" "$tmp/replica$i.out" 2>/dev/null && break
      kill -0 "${rpid[$i]}" 2>/dev/null || die "replica $i exited at start"
      sleep 0.1
    done
    line=$(grep "listening port=" "$tmp/replica$i.out") || die "replica $i did not start within 60 s"
    rport[$i]=$(sed -n 's/.* port=\([0-9]*\).*/\1/p' <<<"$line")
    radmin[$i]=$(sed -n 's/.* admin_port=\([0-9]*\).*/\1/p' <<<"$line")
    rmetrics[$i]=$(sed -n 's/.* metrics_port=\([0-9]*\).*/\1/p' <<<"$line")
    rhttp[$i]=$(sed -n 's/.* http_port=\([0-9]*\).*/\1/p' <<<"$line")
    [ "${rhttp[$i]:-0}" -gt 0 ] || die "replica $i printed no http_port: $line"
    "$client_bin" --target "127.0.0.1:${rport[$i]}" --deadline 10 health >/dev/null \
      || die "replica $i is not SERVING"
    say "replica $i: pid ${rpid[$i]} grpc ${rport[$i]} http ${rhttp[$i]} admin ${radmin[$i]} metrics ${rmetrics[$i]}"
  done
}

# --- nginx from the shared template -----------------------------------------
free_port() {
  python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'
}
nginx_port=$(free_port)
nginx_http_port=$(free_port)
[ "$nginx_http_port" != "$nginx_port" ] || nginx_http_port=$(free_port)
# render_conf I...: $tmp/mugl.conf from the template, balancing over replicas
# I... (the substitution envsubst, and the nginx image, would make, in bash).
render_conf() {
  local i conf upstreams="" http_upstreams=""
  for i in "$@"; do
    upstreams+="server 127.0.0.1:${rport[$i]} max_fails=1 fail_timeout=10s; "
    http_upstreams+="server 127.0.0.1:${rhttp[$i]} max_fails=1 fail_timeout=10s; "
  done
  conf=$(<"$repo/deploy/nginx/mugl.conf.template")
  conf=${conf//'${MUGL_LISTEN}'/127.0.0.1:$nginx_port}
  conf=${conf//'${MUGL_UPSTREAM_SERVERS}'/$upstreams}
  conf=${conf//'${MUGL_HTTP_LISTEN}'/127.0.0.1:$nginx_http_port}
  conf=${conf//'${MUGL_HTTP_UPSTREAM_SERVERS}'/$http_upstreams}
  conf=${conf//'${MUGL_RESOLVER}'/}
  grep -q '\${MUGL_' <<<"$conf" && die "the template has a variable this test does not set: $(grep -o '\${MUGL_[A-Z_]*}' <<<"$conf" | sort -u | tr '\n' ' ')"
  printf '%s\n' "$conf" >"$tmp/mugl.conf"
}
fleet_start_nginx() {
  render_conf "$@"
  mkdir -p "$tmp/nginx-temp"
  cat >"$tmp/nginx.conf" <<EOF
# The test's own nginx: everything in $tmp.
daemon off;
master_process on;
worker_processes 1;
pid $tmp/nginx.pid;
error_log $tmp/nginx-error.log info;
events { worker_connections 1024; }
http {
  client_body_temp_path $tmp/nginx-temp/body;
  proxy_temp_path $tmp/nginx-temp/proxy;
  fastcgi_temp_path $tmp/nginx-temp/fastcgi;
  uwsgi_temp_path $tmp/nginx-temp/uwsgi;
  scgi_temp_path $tmp/nginx-temp/scgi;
  include $tmp/mugl.conf;
}
EOF
  "$nginx_bin" -t -q -p "$tmp" -e "$tmp/nginx-error.log" -c "$tmp/nginx.conf" >"$tmp/nginx-t.log" 2>&1 \
    || { cat "$tmp/nginx-t.log"; die "nginx -t refused the rendered configuration"; }
  "$nginx_bin" -p "$tmp" -e "$tmp/nginx-error.log" -c "$tmp/nginx.conf" >"$tmp/nginx-access.log" 2>&1 &
  nginx_pid=$!
  lb=127.0.0.1:$nginx_port
  for _ in $(seq 100); do
    "$client_bin" --target "$lb" --deadline 2 health >/dev/null 2>&1 && break
    kill -0 $nginx_pid 2>/dev/null || die "nginx exited at start"
    sleep 0.1
  done
  "$client_bin" --target "$lb" --deadline 5 health >/dev/null || die "health through nginx is not SERVING"
  lb_http=127.0.0.1:$nginx_http_port
  for _ in $(seq 50); do
    curl -fsS --max-time 2 "http://$lb_http/readyz" >/dev/null 2>&1 && break
    sleep 0.1
  done
  curl -fsS --max-time 5 "http://$lb_http/readyz" >/dev/null || die "GET /readyz through nginx's HTTP port is not 200"
  ok "nginx (pid $nginx_pid) on $lb (gRPC) in front of ports ${rport[*]}, on $lb_http (HTTP) in front of ports ${rhttp[*]}"
}

# --- helpers -----------------------------------------------------------------
scrape() {  # scrape I -> the replica's /metrics on stdout
  curl -fsS --max-time 5 "http://127.0.0.1:${rmetrics[$1]}/metrics"
}
json_get() {  # json_get FILE EXPR -> python expression over the JSON object r
  python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$1" "$2"
}
