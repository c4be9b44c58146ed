#!/usr/bin/env bash
# Three mugl-server replicas on loopback behind Debian's nginx, configured from
# deploy/nginx/mugl.conf.template (the file the compose file and the
# Kubernetes gateway use), driven by mugl-loadgen (gRPC) and curl (HTTP/JSON)
# through nginx.
#
#   tests/deploy/replicas_test.sh BUILD_DIR     (ctest: deploy_replicas)
#
# Proves:
#   1. Balancing: a bounded closed-loop run through nginx is clean (no call
#      failed, no motion missing or duplicated), and every replica served
#      Generate calls (each replica's own /metrics), which add up to the
#      run's requests.
#   2. Same motions: a few requests made with mugl-client through nginx
#      write byte-identical files to mugl-sample's for the same requests.
#   3. The dashboard: every metric deploy/grafana's dashboard queries is in a
#      replica's /metrics.
#   3b. HTTP/JSON through nginx's HTTP/1.1 server block: 30 NDJSON
#      generate requests (count 3, different seeds, one at a time) all 200
#      with motions 0..2; one of them byte-identical to the same request sent
#      straight to each replica; GET /v1/actions and /v1/model equal a
#      replica's; every replica served some of them (protocol="http" in its
#      /metrics), adding up exactly; SSE framing; a bad request's 400 and a
#      too large body's 413 reach the client as the replica writes them.
#   4. Draining: under load through nginx, a replica leaves the balancer
#      (nginx reload, as readiness and preStop do in Kubernetes) and gets
#      SIGTERM: every call it had admitted completes, it exits 0, and the run
#      is clean.
#   5. A kill: under load from mugl-loadgen balancing over the two replicas
#      left (client-side round robin, as over a headless Service), one gets
#      SIGKILL: the calls it cut end UNAVAILABLE, the retry policy sends them
#      whole to the survivor, and the tally has no motion lost or duplicated.
#   6. No replica left: HTTP through nginx answers 503 with Retry-After and
#      the template's JSON error object.
#
# Environment (all optional): MUGL_SERVER, MUGL_CLIENT, MUGL_LOADGEN,
# MUGL_SAMPLE, MUGL_IMPORT (binaries, default BUILD_DIR/...), MUGL_CHECKPOINT
# (default weights/mugl-official-199.mugl, else imported from
# ../shared/mugl-official into the temp dir), NGINX (default: nginx on PATH
# or /usr/sbin/nginx), MUGL_KEEP_TMP=1 (keep the temp dir).
#
# Exit: 0 passed; 77 skipped (a binary, nginx or the weights are missing;
# the reason is printed); 1 failed (the reason and the logs are printed).
# Binds only 127.0.0.1; every load is bounded in requests and seconds; it
# stops only the processes it started, by PID.
set -uo pipefail

SKIP=77
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
build="${1:-$repo/build}"

say() { echo "replicas_test: $*"; }
skip() { say "SKIPPED: $*"; exit "$SKIP"; }

tmp_prefix=mugl-deploy-replicas
# shellcheck source=tests/deploy/fleet.bash
source "$here/fleet.bash"
fleet_require "$server_bin" "$client_bin" "$loadgen_bin" "$sample_bin"
fleet_checkpoint

# --- three replicas and nginx -------------------------------------------------
# One model thread each (three replicas share the machine's cores).
fleet_start_replicas 3 --checkpoint="$checkpoint" \
  --model_threads=1 --drain_timeout_s=20 --max_batch_delay_us=2000
fleet_start_nginx $(seq 1 $replicas)

# ModelAdmin is not reachable through the load balancer.
"$client_bin" --admin-target "$lb" --deadline 5 load-checkpoint "$checkpoint" >"$tmp/admin.out" 2>&1
code=$?
[ "$code" != 0 ] || die "load-checkpoint through nginx succeeded; ModelAdmin must not be routed"
grep -qi "unimplemented\|not served" "$tmp/admin.out" || { cat "$tmp/admin.out"; die "load-checkpoint through nginx: unexpected answer"; }
ok "ModelAdmin through nginx is refused (exit $code: $(head -c 160 "$tmp/admin.out" | tr '\n' ' '))"

# --- helpers -----------------------------------------------------------------
generate_ok() {  # generate_ok [PROTOCOL] <METRICS_TEXT -> Generate calls that ended OK
  awk -v proto="${1:-}" '/^mugl_requests_total\{/ && /method="Generate"/ && /code="OK"/ &&
    (proto == "" || index($0, "protocol=\"" proto "\"")) {s += $NF} END {printf "%d\n", s}'
}
summary() {  # summary FILE -> one line of a mugl-loadgen --json report
  python3 - "$1" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
q, m, l = r["requests"], r["motions"], r["latency_ms"]
print(f"requests {q['started']} started, {q['ok']} ok, {q['failed']} failed, "
      f"{q['retried']} retried ({q['retry_attempts']} extra attempts); "
      f"motions {m['expected']} expected, {m['received']} received, {m['missing']} missing, "
      f"{m['duplicated']} duplicated, {m['redelivered']} redelivered, {m['invalid']} invalid; "
      f"{r['motions_per_second']:.1f} motions/s, latency p50 {l['p50']:.1f} p99 {l['p99']:.1f} ms; "
      f"attempt errors {r['attempt_errors_by_code'] or 'none'}; errors {r['errors_by_code'] or 'none'}; "
      f"first attempts by target {r['requests_by_target']}")
PY
}

declare -a before
for i in $(seq 1 $replicas); do
  before[$i]=$(scrape "$i" | generate_ok) || die "cannot scrape replica $i's /metrics"
done

# run_loadgen NAME ARGS...: mugl-loadgen ARGS with --json and --record into
# $tmp/NAME.{json,record,err}; its exit code in $tmp/NAME.code (and as the
# function's status).
# Work-around: mugl-loadgen (ddf88d3) sometimes aborts as it exits, after
# the run, with gRPC's "ref_counted.h: assertion failed: prior > 0" (a
# channel or call torn down twice; seen when a server closes its connection
# as the run ends). The report it had printed is then lost with stdout's
# buffer, but the --record file, written before, has every request. In that
# case the report is rebuilt from the record (same fields, same tally rules)
# and a WARNING says so; any other crash or exit code stands.
run_loadgen() {
  local name=$1 code
  shift
  "$loadgen_bin" "$@" --quiet --json --record "$tmp/$name.record" \
    >"$tmp/$name.json" 2>"$tmp/$name.err" &
  echo $! >"$tmp/$name.lgpid"
  wait $!
  code=$?
  rm -f "$tmp/$name.lgpid"
  if [ "$code" = 134 ] && grep -q "ref_counted.h.*assertion failed" "$tmp/$name.err" &&
     [ -s "$tmp/$name.record" ] && ! [ -s "$tmp/$name.json" ]; then
    say "WARNING: $name: mugl-loadgen aborted after the run ($(grep -m1 -o 'ref_counted.h.*' "$tmp/$name.err")); report rebuilt from its --record file"
    python3 - "$tmp/$name.record" "$tmp/$name.json" <<'PY'
import json, sys
recs = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
ok = [r for r in recs if r["code"] == "OK"]
lat = sorted(r["latency_ms"] for r in ok)
pct = lambda p: lat[max(1, -(-len(lat) * p // 100)) - 1] if lat else 0
attempt_errors, errors = {}, {}
for r in recs:
    for c in r["attempts"]:
        if c != "OK":
            attempt_errors[c] = attempt_errors.get(c, 0) + 1
    if r["code"] != "OK":
        errors[r["code"]] = errors.get(r["code"], 0) + 1
m = {"expected": sum(r["count"] for r in recs), "received": sum(r["received"] for r in recs),
     "missing": sum(len(r["missing_indices"]) for r in recs),
     "duplicated": sum(r["duplicated"] for r in recs),
     "redelivered": sum(r["redelivered"] for r in recs), "invalid": sum(r["invalid"] for r in recs)}
report = {
    "requests": {"started": len(recs), "ok": len(ok), "failed": len(recs) - len(ok),
                 "retried": sum(len(r["attempts"]) > 1 for r in recs),
                 "retry_attempts": sum(len(r["attempts"]) - 1 for r in recs), "skipped": 0},
    "motions": m, "motions_per_second": 0.0,
    "latency_ms": {"samples": len(lat), "p50": pct(50), "p99": pct(99), "max": lat[-1] if lat else 0},
    "attempt_errors_by_code": attempt_errors, "errors_by_code": errors,
    "requests_by_target": "from --record", "rebuilt_from_record": True,
}
json.dump(report, open(sys.argv[2], "w"))
clean = not errors and m["missing"] == 0 and m["duplicated"] == 0 and m["invalid"] == 0
sys.exit(0 if clean else 1)
PY
    code=$?
  fi
  echo "$code" >"$tmp/$name.code"
  return "$code"
}

# --- 1. balanced, clean run through nginx -----------------------------------
requests=240
run_loadgen run1 --target "$lb" --concurrency 6 --requests $requests --duration 60 \
  --count 4 --seed 11 --deadline 30
code=$?
[ -s "$tmp/run1.json" ] || { cat "$tmp/run1.err"; die "mugl-loadgen printed no report (exit $code)"; }
say "run 1: $(summary "$tmp/run1.json")"
[ "$code" = 0 ] || die "run 1 through nginx is not clean (mugl-loadgen exit $code): $(cat "$tmp/run1.json")"
[ "$(json_get "$tmp/run1.json" 'r["requests"]["ok"]')" = $requests ] || die "run 1: not every request OK"
[ "$(json_get "$tmp/run1.json" 'r["motions"]["received"] == r["motions"]["expected"] == 4 * '$requests)" = True ] \
  || die "run 1: motions received != expected"
ok "run 1: $requests requests through nginx, all OK, $((requests * 4)) motions, none missing or duplicated"

total=0
for i in $(seq 1 $replicas); do
  now=$(scrape "$i" | generate_ok) || die "cannot scrape replica $i"
  served=$((now - before[$i]))
  say "replica $i served $served Generate calls"
  [ "$served" -gt 0 ] || die "replica $i served no Generate call through nginx"
  total=$((total + served))
done
retried=$(json_get "$tmp/run1.json" 'r["requests"]["retry_attempts"]')
[ "$total" = $((requests + retried)) ] || die "the replicas served $total Generate calls; the run made $requests (+$retried retries)"
ok "every replica served traffic; together exactly the run's $requests calls"
# gRPC lines only (they carry grpc_status=; the HTTP server block logs too).
upstreams_seen=$(grep 'grpc_status=' "$tmp/nginx-access.log" | grep -o 'upstream=127.0.0.1:[0-9]*' | sort -u | wc -l)
[ "$upstreams_seen" = $replicas ] || die "nginx's access log names $upstreams_seen gRPC upstreams, not $replicas"
ok "nginx's access log shows all $replicas gRPC upstreams"

# --- 2. same motions as mugl-sample -----------------------------------------
# (class id, count, seed, viewpoint, format): one- and two-person classes,
# each a single batch on an idle server. mugl-sample with the replicas'
# thread count (--model_threads=1): BLAS sums in another order with another
# thread count, and the printed digits may then differ in the last place.
cases=("22 3 7 0 json" "55 2 123456789 1 json" "8 2 42 2 bvh")
for c in "${cases[@]}"; do
  read -r cls count seed view fmt <<<"$c"
  d="$tmp/same/c${cls}_s${seed}"
  mkdir -p "$d/client" "$d/sample"
  "$client_bin" --target "$lb" --deadline 60 generate --class "$cls" --count "$count" --seed "$seed" \
    --viewpoint "$view" --format "$fmt" --out "$d/client" >"$d/client.out" 2>"$d/client.err" \
    || { cat "$d/client.err"; die "mugl-client generate through nginx failed ($c)"; }
  "$sample_bin" --checkpoint "$checkpoint" --class "$cls" --count "$count" --seed "$seed" \
    --viewpoint "$view" --format "$fmt" --threads 1 --out "$d/sample" >"$d/sample.out" 2>"$d/sample.err" \
    || { cat "$d/sample.err"; die "mugl-sample failed ($c)"; }
  n=$(find "$d/client" -type f | wc -l)
  [ "$n" -ge "$count" ] || die "mugl-client wrote $n files for $count motions ($c)"
  diff -r -q "$d/client" "$d/sample" >"$d/diff.txt" || { cat "$d/diff.txt"; die "mugl-client (through nginx) and mugl-sample files differ ($c)"; }
  ok "class $cls count $count seed $seed viewpoint $view $fmt: $n files byte-identical to mugl-sample's"
done

# --- 3. the dashboard's metrics exist ----------------------------------------
scrape 1 >"$tmp/metrics1.txt" || die "cannot scrape replica 1"
python3 - "$repo/deploy/grafana/dashboards/mugl.json" >"$tmp/dashboard-metrics.txt" <<'PY' || die "cannot read the dashboard"
import json, re, sys
names = set()
for panel in json.load(open(sys.argv[1]))["panels"]:
    for target in panel.get("targets", []):
        names.update(re.findall(r"\bmugl_[a-z_]+\b", target["expr"]))
print("\n".join(sorted(names)))
PY
missing=""
while read -r m; do
  grep -q "^${m}[{ ]" "$tmp/metrics1.txt" || missing+=" $m"
done <"$tmp/dashboard-metrics.txt"
[ -z "$missing" ] || die "metrics the dashboard queries that replica 1 does not export:$missing"
ok "every metric the Grafana dashboard queries is exported by a replica ($(wc -l <"$tmp/dashboard-metrics.txt") series names)"

# --- 3b. HTTP/JSON through nginx ---------------------------------------------
# One request at a time: batch composition can change the last bits of a
# motion, so a request alone on an idle replica is what is compared.
post() {  # post URL BODY OUT [CURL_ARGS...] -> "HTTP_STATUS CONTENT_TYPE" on stdout
  local url=$1 body=$2 out=$3
  shift 3
  curl -sS --max-time 30 -o "$out" -w '%{http_code} %{content_type}' \
    -H 'Content-Type: application/json' --data-binary "$body" "$@" "$url"
}
# check_ndjson COUNT CLASS_ID FILE...: each FILE holds motions 0..COUNT-1 of
# class CLASS_ID, one JSON object a line (one python for all: it starts slowly).
check_ndjson() {
  python3 - "$@" <<'PY'
import json, sys
count, class_id, paths = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3:]
failed = 0
for path in paths:
    lines = open(path, "rb").read().split(b"\n")
    if lines[-1] == b"":
        lines.pop()
    motions = [json.loads(l) for l in lines]
    problems = []
    if len(motions) != count:
        problems.append(f"{len(motions)} lines, not {count}")
    for want, m in enumerate(motions):
        if "error" in m:
            problems.append(f"line {want}: {m['error']}")
            continue
        if int(m["index"]) != want:
            problems.append(f"line {want}: index {m['index']}")
        if m["classId"] != class_id:
            problems.append(f"line {want}: classId {m['classId']}")
        if not m["joints"] or len(m["joints"]) != m["numPeople"] * m["numFrames"] * m["numJoints"] * 3:
            problems.append(f"line {want}: {len(m['joints'])} joint values for shape "
                            f"{m['numPeople']}x{m['numFrames']}x{m['numJoints']}x3")
    if problems:
        failed += 1
        print(f"{path}: " + "; ".join(problems))
sys.exit(1 if failed else 0)
PY
}
declare -a http_before
for i in $(seq 1 $replicas); do
  http_before[$i]=$(scrape "$i" | generate_ok http) || die "cannot scrape replica $i's /metrics"
done
mkdir -p "$tmp/http"
http_requests=30
http_started=$(date +%s%N)
for n in $(seq 1 $http_requests); do
  seed=$((1000 + 7 * n))
  body="{\"classId\": 22, \"count\": 3, \"seed\": \"$seed\"}"
  got=$(post "http://$lb_http/v1/motions:generate" "$body" "$tmp/http/lb-$n.ndjson") \
    || die "HTTP generate $n through nginx: curl failed ($got)"
  [ "$got" = "200 application/x-ndjson" ] || { head -c 300 "$tmp/http/lb-$n.ndjson"; die "HTTP generate $n through nginx: $got, not 200 application/x-ndjson"; }
done
http_ms=$(( ($(date +%s%N) - http_started) / 1000000 ))
check_ndjson 3 22 "$tmp"/http/lb-*.ndjson || die "HTTP generate through nginx: wrong motions"
ok "HTTP: $http_requests POST /v1/motions:generate through nginx (count 3, seeds 1007..$((1000 + 7 * http_requests)), one at a time, $http_ms ms): all 200 NDJSON, 3 motions each, index 0..2"

# The same request straight to every replica: the same bytes.
same_body='{"classId": 22, "count": 3, "seed": "1007"}'
for i in $(seq 1 $replicas); do
  got=$(post "http://127.0.0.1:${rhttp[$i]}/v1/motions:generate" "$same_body" "$tmp/http/direct-$i.ndjson") \
    || die "HTTP generate straight to replica $i: curl failed"
  [ "$got" = "200 application/x-ndjson" ] || die "HTTP generate straight to replica $i: $got"
  cmp -s "$tmp/http/lb-1.ndjson" "$tmp/http/direct-$i.ndjson" \
    || die "HTTP generate seed 1007: through nginx and straight to replica $i differ ($(cmp "$tmp/http/lb-1.ndjson" "$tmp/http/direct-$i.ndjson" 2>&1 | head -n 1))"
done
ok "HTTP: seed 1007 through nginx is byte for byte what each replica answers directly ($(wc -c <"$tmp/http/lb-1.ndjson") bytes)"

for path in /v1/actions /v1/model; do
  f=${path//\//_}
  curl -fsS --max-time 10 -o "$tmp/http/lb$f.json" "http://$lb_http$path" || die "GET $path through nginx failed"
  curl -fsS --max-time 10 -o "$tmp/http/direct$f.json" "http://127.0.0.1:${rhttp[1]}$path" || die "GET $path from replica 1 failed"
  cmp -s "$tmp/http/lb$f.json" "$tmp/http/direct$f.json" || die "GET $path through nginx differs from replica 1's"
done
actions=$(python3 -c 'import json,sys; r=json.load(open(sys.argv[1])); print(len(r.get("actions", [])))' "$tmp/http/lb_v1_actions.json") \
  || die "GET /v1/actions through nginx is not JSON"
[ "$actions" -gt 0 ] || die "GET /v1/actions through nginx lists no action"
ok "HTTP: GET /v1/actions ($actions actions) and GET /v1/model through nginx equal replica 1's"

# Server-Sent Events pass through too.
got=$(post "http://$lb_http/v1/motions:generate" '{"classId": 8, "count": 2, "seed": "5"}' "$tmp/http/lb.sse" \
  -H 'Accept: text/event-stream') || die "SSE generate through nginx: curl failed"
[[ "$got" == "200 text/event-stream"* ]] || die "SSE generate through nginx: $got"
events=$(grep -c '^data: ' "$tmp/http/lb.sse")
[ "$events" -ge 2 ] || { head -c 300 "$tmp/http/lb.sse"; die "SSE generate through nginx: $events data lines, not 2 or more"; }
ok "HTTP: SSE through nginx ($got, $events data lines)"

total=0
for i in $(seq 1 $replicas); do
  served=$(( $(scrape "$i" | generate_ok http) - http_before[$i] ))
  say "replica $i served $served HTTP Generate calls"
  [ "$served" -gt 0 ] || die "replica $i served no HTTP Generate call through nginx"
  total=$((total + served))
done
# The 30 through nginx, one straight to each replica, and the SSE one.
[ "$total" = $((http_requests + replicas + 1)) ] \
  || die "the replicas counted $total HTTP Generate calls OK (protocol=\"http\"); the test made $((http_requests + replicas + 1))"
ok "HTTP: every replica served some; together exactly the $((http_requests + replicas + 1)) calls made"

# Errors: the replica's status, headers that matter and JSON body unchanged.
bad='{"classId": 22, "count": 0, "seed": "1"}'
got_lb=$(post "http://$lb_http/v1/motions:generate" "$bad" "$tmp/http/bad-lb.json") || die "bad request through nginx: curl failed"
got_direct=$(post "http://127.0.0.1:${rhttp[1]}/v1/motions:generate" "$bad" "$tmp/http/bad-direct.json") || die "bad request to replica 1: curl failed"
[ "$got_lb" = "400 application/json" ] || die "bad request through nginx: $got_lb, not 400 application/json"
[ "$got_direct" = "$got_lb" ] || die "bad request: $got_lb through nginx, $got_direct from replica 1"
cmp -s "$tmp/http/bad-lb.json" "$tmp/http/bad-direct.json" \
  || die "bad request: nginx's body $(cat "$tmp/http/bad-lb.json") differs from replica 1's $(cat "$tmp/http/bad-direct.json")"
[ "$(json_get "$tmp/http/bad-lb.json" 'r["code"]')" = INVALID_ARGUMENT ] || die "bad request: $(cat "$tmp/http/bad-lb.json")"
ok "HTTP: a bad request through nginx: $got_lb $(cat "$tmp/http/bad-lb.json"), as replica 1 answers it"
big="{\"classId\": 22, \"count\": 1, \"seed\": \"1\", \"pad\": \"$(head -c 70000 /dev/zero | tr '\0' a)\"}"
got_lb=$(post "http://$lb_http/v1/motions:generate" "$big" "$tmp/http/big-lb.json") || die "large body through nginx: curl failed"
got_direct=$(post "http://127.0.0.1:${rhttp[1]}/v1/motions:generate" "$big" "$tmp/http/big-direct.json") || die "large body to replica 1: curl failed"
[ "$got_lb" = "413 application/json" ] && [ "$got_direct" = "$got_lb" ] \
  || die "a 70 kB body: $got_lb through nginx, $got_direct from replica 1 (want 413 application/json from both)"
cmp -s "$tmp/http/big-lb.json" "$tmp/http/big-direct.json" \
  || die "a 70 kB body: nginx answers $(cat "$tmp/http/big-lb.json"), replica 1 $(cat "$tmp/http/big-direct.json")"
ok "HTTP: a 70 kB body through nginx: $got_lb $(cat "$tmp/http/big-lb.json"), as replica 1 answers it"

# --- 4. SIGTERM to a replica under load, through nginx -----------------------
# As in Kubernetes (readiness NOT_SERVING, preStop, then SIGTERM), the replica
# leaves the balancer as it starts draining: nginx reloads without it while
# it refuses new calls with UNAVAILABLE (the load generator retries those)
# and finishes the ones it admitted, among them three long ones. The drain
# outlasts the reload, so no call reaches the replica when its gRPC server
# finally stops (one that did would be CANCELLED by gRPC: deploy/README.md,
# "Draining").
check_run() {  # check_run NAME REPORT EXIT_CODE REQUESTS COUNT
  local name=$1 report=$2 code=$3 n=$4 count=$5 others
  [ -s "$report" ] || die "$name: mugl-loadgen printed no report (exit $code)"
  say "$name: $(summary "$report")"
  [ "$code" = 0 ] || die "$name is not clean (mugl-loadgen exit $code)"
  [ "$(json_get "$report" "r['requests']['started'] == r['requests']['ok'] == $n")" = True ] \
    || die "$name: not every one of the $n requests ended OK"
  [ "$(json_get "$report" "r['motions']['missing'] + r['motions']['duplicated'] + r['motions']['invalid']")" = 0 ] \
    || die "$name: motions missing, duplicated or invalid"
  [ "$(json_get "$report" "r['motions']['received'] == r['motions']['expected'] == $count * $n")" = True ] \
    || die "$name: motions received != expected"
  others=$(json_get "$report" "sum(v for k, v in r['attempt_errors_by_code'].items() if k != 'UNAVAILABLE')")
  [ "$others" = 0 ] || die "$name: attempts failed with codes other than UNAVAILABLE: $(json_get "$report" "r['attempt_errors_by_code']")"
}
wait_traffic() {  # wait_traffic I PID: until replica I served 20 more calls (30 s at most)
  local base now
  base=$(scrape "$1" | generate_ok)
  for _ in $(seq 300); do
    kill -0 "$2" 2>/dev/null || die "mugl-loadgen finished before the replica was stopped; make the run longer"
    now=$(scrape "$1" | generate_ok)
    [ "$now" -ge $((base + 20)) ] && return 0
    sleep 0.1
  done
  die "the load did not reach replica $1 within 30 s"
}
wait_exit() {  # wait_exit PID SECONDS: its exit code in $exit_code, or dies
  local pid=$1 limit=$(( $2 * 10 ))
  for _ in $(seq "$limit"); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  kill -0 "$pid" 2>/dev/null && die "pid $pid still runs after $2 s"
  wait "$pid"
  exit_code=$?
}

requests=400
run_loadgen run2 --target "$lb" --concurrency 8 --requests $requests --duration 40 \
  --count 32 --seed 23 --deadline 30 --retries 6 --retry-backoff-ms 50 --retry-backoff-max-ms 500 &
load_pid=$!
pids+=("$load_pid")
wait_traffic 1 $load_pid
render_conf 2 3
# Long calls on replica 1 itself (256 upsampled motions each, 8 at a time),
# so that its drain has work to finish: every one it admitted must complete.
# 64 of them, so that a fast machine cannot finish them all between two
# scrapes (8 once did, in CI); those that reach it after SIGTERM are refused.
run_loadgen long --target "127.0.0.1:${rport[1]}" --concurrency 8 --requests 64 --duration 60 \
  --count 256 --upsample --rotations --seed 31 --deadline 60 --retries 0 &
long_pid=$!
pids+=("$long_pid")
kill -HUP $nginx_pid
active=0
# Until the long calls are all in (8 at a time, for 64 calls: they stay in
# flight for seconds). Not "until the count drops": run 2's calls on replica 1
# finish after nginx's reload and can take the count to 0 before the long
# ones arrive (seen under a loaded ctest -j2).
for _ in $(seq 1500); do   # 30 s at most
  active=$(scrape 1 | awk '/^mugl_active_generate_calls /{print $2}')
  active=${active:-0}
  [ "$active" -ge 8 ] && break
  kill -0 "$long_pid" 2>/dev/null || break
  sleep 0.02
done
if [ "${active:-0}" -lt 1 ]; then
  kill -0 "$long_pid" 2>/dev/null && state="still running" || state="already finished: $(cat "$tmp/long.json" 2>/dev/null)"
  die "the long calls were never seen in progress on replica 1 (mugl-loadgen $state)"
fi
kill -TERM "${rpid[1]}"
say "nginx reloading without replica 1; SIGTERM to replica 1 (pid ${rpid[1]}, ${active:-?} Generate calls in progress there)"
wait_exit "$long_pid" 60
# Every call replica 1 had admitted when SIGTERM came completed; calls that
# reached it later were refused (UNAVAILABLE, nothing sent). The count it logs
# at SIGTERM may include run 2's calls that nginx's old worker still had on
# replica 1 (at most run 2's concurrency, 8): those are checked by run 2's
# tally below (every one OK), the long ones here.
admitted=$(sed -n 's/.*event=shutdown_started.* active_generate_calls=\([0-9]*\).*/\1/p' "$tmp/replica1.log" | head -n 1)
[ "${admitted:-0}" -ge 1 ] || die "replica 1 had no call in progress at SIGTERM: the drain proves nothing"
say "long calls: $(summary "$tmp/long.json")"
python3 - "$tmp/long.record" "$admitted" <<'PY' || die "the long calls on replica 1: a call it had admitted did not complete"
import json, sys
recs = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
ok = sum(r["code"] == "OK" and not r["missing_indices"] for r in recs)
refused = [r for r in recs if r["code"] != "OK"]
bad = [r for r in refused if r["code"] != "UNAVAILABLE" or r["received"] != 0]
print(f"replicas_test: long calls: {ok} complete, {len(refused)} refused while draining, admitted at SIGTERM {sys.argv[2]}")
# Of the calls admitted at SIGTERM, at most 8 (run 2's concurrency) were not
# long ones; every long call either completed or was refused with nothing sent.
sys.exit(0 if ok >= min(len(recs), int(sys.argv[2]) - 8) and ok >= 1 and not bad else 1)
PY
ok "replica 1 had $admitted calls in progress at SIGTERM (long ones of 256 upsampled motions, and run 2's): every long one completed or was refused with nothing sent"
wait_exit "${rpid[1]}" 30
[ "$exit_code" = 0 ] || die "replica 1 exited $exit_code after SIGTERM, not 0"
started=$(grep -o 'event=shutdown_started.*' "$tmp/replica1.log" | head -n 1)
finished=$(grep -o 'event=shutdown_finished.*' "$tmp/replica1.log" | head -n 1)
grep -q 'drained=true' <<<"$finished" || die "replica 1 did not drain: $finished"
grep -q 'active_generate_calls=0' <<<"$finished" || die "replica 1 left calls unfinished: $finished"
ok "replica 1 drained on SIGTERM and exited 0 ($started; $finished)"
wait_exit $load_pid 90
check_run "run 2 (SIGTERM through nginx)" "$tmp/run2.json" "$exit_code" $requests 32
ok "run 2: $requests requests through nginx while replica 1 drained: all OK, $(json_get "$tmp/run2.json" "r['motions']['received']") motions, none missing or duplicated"

# --- 5. SIGKILL to a replica under load, client-side round robin -------------
# The load generator balances over the two replicas left itself (as a client
# of a headless Service does). A call cut by the kill ends UNAVAILABLE (the
# connection is lost), the retry policy sends it whole to the other replica,
# and the tally counts each motion once. (Through nginx a call cut mid-stream
# ends INTERNAL instead, which the policy does not retry: deploy/README.md.)
requests=400
run_loadgen run3 --target "127.0.0.1:${rport[2]}" --target "127.0.0.1:${rport[3]}" \
  --concurrency 8 --requests $requests --duration 40 \
  --count 16 --seed 29 --deadline 30 --retries 6 --retry-backoff-ms 50 --retry-backoff-max-ms 500 &
load_pid=$!
pids+=("$load_pid")
wait_traffic 2 $load_pid
active=$(scrape 2 | awk '/^mugl_active_generate_calls /{print $2}')
kill -KILL "${rpid[2]}"
wait "${rpid[2]}" 2>/dev/null
say "SIGKILL to replica 2 (pid ${rpid[2]}) with ${active:-?} Generate calls in progress there"
wait_exit $load_pid 90
check_run "run 3 (SIGKILL, client-side round robin)" "$tmp/run3.json" "$exit_code" $requests 16
retried=$(json_get "$tmp/run3.json" "r['requests']['retried']")
[ "$retried" -gt 0 ] || die "run 3: no call was retried, so the kill cut nothing; the test proves nothing"
ok "run 3: $retried requests failed UNAVAILABLE on the killed replica (cut, or refused before the client saw it go) and were served whole by replica 3; $(json_get "$tmp/run3.json" "r['motions']['received']") motions, 0 missing, 0 duplicated, $(json_get "$tmp/run3.json" "r['motions']['redelivered']") redelivered and counted once"

survivor=$(scrape 3 | generate_ok)
"$client_bin" --target "$lb" --deadline 10 health >/dev/null || die "health through nginx is not SERVING with one replica left"
ok "replica 3 carries on ($survivor Generate calls in all); health through nginx SERVING"

# --- 6. no replica left: HTTP's JSON 503 -----------------------------------
kill -TERM "${rpid[3]}"
wait_exit "${rpid[3]}" 30
[ "$exit_code" = 0 ] || die "replica 3 exited $exit_code after SIGTERM, not 0"
curl -sS --max-time 30 -D "$tmp/http/none.headers" -o "$tmp/http/none.json" -w '%{http_code}' \
  "http://$lb_http/v1/actions" >"$tmp/http/none.code" || die "GET /v1/actions with no replica: curl failed"
[ "$(<"$tmp/http/none.code")" = 503 ] || die "GET /v1/actions with no replica: HTTP $(<"$tmp/http/none.code"), not 503"
grep -qi '^retry-after: ' "$tmp/http/none.headers" || die "the 503 with no replica has no Retry-After"
grep -qi '^content-type: application/json' "$tmp/http/none.headers" || die "the 503 with no replica is not application/json"
[ "$(json_get "$tmp/http/none.json" 'r["code"] + " " + r["message"]')" = "UNAVAILABLE no mugl-server replica answered" ] \
  || die "the 503 with no replica: $(cat "$tmp/http/none.json")"
ok "HTTP with no replica left: 503, Retry-After, $(cat "$tmp/http/none.json")"

say "PASSED"
