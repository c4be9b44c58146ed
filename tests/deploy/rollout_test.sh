#!/usr/bin/env bash
# A fleet rolling out a checkpoint by itself: three mugl-server replicas on
# loopback sharing one model repository, behind Debian's nginx (configured
# from deploy/nginx/mugl.conf.template), under steady load from
# mugl-loadgen mixing unpinned calls with calls pinned to version 1, to
# version 2 and to the "stable" label.
#
#   tests/deploy/rollout_test.sh BUILD_DIR     (ctest: deploy_rollout)
#
# The repository starts as mugl/1 with "stable 1". Then, each change made on
# disk only (atomic renames), every replica must converge (seen in its
# ListModels, GET /v1/models) within two poll intervals:
#   1. canary: version 2 dropped in, labels "stable 1, canary 2": both
#      available, unpinned calls stay on 1;
#   2. roll-out: "stable 2": unpinned calls move to 2, version 1 is unloaded;
#   3. roll-back: "stable 1": version 1 is loaded again and serves unpinned
#      calls;
#   4. version 2 removed from disk: unloaded everywhere.
# Then the load's report: zero failed calls but NOT_FOUND of calls pinned to
# a version that was not served at that moment; no call mixes versions;
# every call pinned to a number got exactly that version. And a request
# pinned to (model, version, seed) sent to each replica returns the same
# motions within 1e-5.
#
# Version 2 holds the same weights as version 1 (the published ones):
# versions are told apart by number (Motion.version), which is what the
# checks read.
#
# Environment (all optional): MUGL_SERVER, MUGL_CLIENT, MUGL_LOADGEN,
# MUGL_IMPORT, MUGL_CHECKPOINT (tests/common/test_checkpoint.bash), NGINX,
# MUGL_ROLLOUT_POLL_S (the poll interval, default 2), MUGL_KEEP_TMP=1.
#
# Exit: 0 passed; 77 skipped (a binary, nginx or the weights are missing);
# 1 failed. Binds only 127.0.0.1; every wait and load is bounded; it stops
# only the processes it started, by PID.
set -uo pipefail

SKIP=77
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
build="${1:-$repo/build}"

say() { echo "rollout_test: $*"; }
skip() { say "SKIPPED: $*"; exit "$SKIP"; }

poll=${MUGL_ROLLOUT_POLL_S:-2}

tmp_prefix=mugl-deploy-rollout
# shellcheck source=tests/deploy/fleet.bash
source "$here/fleet.bash"
fleet_require "$server_bin" "$client_bin" "$loadgen_bin"
fleet_checkpoint

# --- the repository, and changes to it as an operator makes them ------------
repository=$tmp/repository
add_version() {  # add_version N: copy in aside, then rename into place
  mkdir -p "$repository/mugl/.staging-$1"
  cp "$checkpoint" "$repository/mugl/.staging-$1/model.mugl"
  mv "$repository/mugl/.staging-$1" "$repository/mugl/$1"
}
set_labels() {  # set_labels "stable 1" "canary 2" ...: rewrite atomically
  printf '%s\n' "$@" >"$repository/mugl/.labels.new"
  mv "$repository/mugl/.labels.new" "$repository/mugl/labels"
}
mkdir -p "$repository/mugl"
add_version 1
set_labels "stable 1"

fleet_start_replicas 3 --model_repository="$repository" \
  --model_repository_poll_interval_s="$poll" \
  --model_threads=1 --drain_timeout_s=20 --max_batch_delay_us=2000
fleet_start_nginx 1 2 3

# converge NAME EXPECTED: waits (up to 30 s) until every replica's
# GET /v1/models shows model mugl as EXPECTED ("available=1,2 stable=1
# default=1": the available versions, the served labels, the default
# version), then checks it took at most two poll intervals.
converge() {
  local name=$1 expected=$2 since=$3
  python3 - "$expected" "$since" "$poll" "${rhttp[@]:1}" >"$tmp/converge-$name.txt" 2>&1 <<'PY'
import json, sys, time, urllib.request
expected, since, poll = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
ports = sys.argv[4:]
def seen(port):
    with urllib.request.urlopen(f"http://127.0.0.1:{port}/v1/models", timeout=5) as r:
        models = json.load(r)["models"]
    model = next(m for m in models if m["name"] == "mugl")
    available = sorted(int(v["version"]) for v in model.get("versions", [])
                       if v.get("state") == "MODEL_VERSION_STATE_AVAILABLE")
    labels = " ".join(f"{k}={v}" for k, v in sorted(model.get("labels", {}).items()))
    return (f"available={','.join(map(str, available))} {labels} "
            f"default={model.get('defaultVersion', '0')}")
done = {}
deadline = time.time() + 30
while time.time() < deadline and len(done) < len(ports):
    for port in ports:
        if port not in done and seen(port) == expected:
            done[port] = time.time() - since
    time.sleep(0.05)
for port in ports:
    print(f"replica on {port}: {seen(port)!r} after "
          f"{done[port]:.2f} s" if port in done else
          f"replica on {port}: {seen(port)!r}, not {expected!r}, after 30 s")
slowest = max(done.values()) if len(done) == len(ports) else None
print(f"slowest {slowest:.2f}" if slowest is not None else "slowest none")
sys.exit(0 if slowest is not None and slowest <= 2 * poll else 1)
PY
  local status=$?
  sed "s/^/  /" "$tmp/converge-$name.txt"
  [ $status = 0 ] || die "$name: the replicas did not all converge to \"$expected\" within two poll intervals ($((2 * poll)) s)"
  ok "$name: every replica shows \"$expected\" ($(tail -n 1 "$tmp/converge-$name.txt" | cut -d' ' -f2) s at most; two poll intervals: $((2 * poll)) s)"
}
now() { python3 -c 'import time; print(time.time())'; }

converge start "available=1 stable=1 default=1" "$(now)"

# --- steady load through nginx ------------------------------------------------
# Unpinned, pinned to 1, pinned to 2, pinned to stable, round-robin; a pinned
# version not served at that moment answers NOT_FOUND (allowed).
"$loadgen_bin" --target "$lb" --concurrency 4 --duration 30 --count 2 \
  --deadline 20 --model mugl --model-versions=,1,2,stable --allow-not-found \
  --json >"$tmp/load.json" 2>"$tmp/load.err" &
echo $! >"$tmp/load.lgpid"
load_pid=$!
sleep 3

since=$(now); add_version 2; set_labels "stable 1" "canary 2"
converge canary "available=1,2 canary=2 stable=1 default=1" "$since"
sleep 2
since=$(now); set_labels "stable 2"
converge roll-out "available=2 stable=2 default=2" "$since"
sleep 2
since=$(now); set_labels "stable 1"
converge roll-back "available=1,2 stable=1 default=1" "$since"
sleep 2
since=$(now); rm -rf "$repository/mugl/2"
converge remove "available=1 stable=1 default=1" "$since"

# --- the load's report ----------------------------------------------------------
for _ in $(seq 900); do   # the run is bounded by --duration 30
  kill -0 "$load_pid" 2>/dev/null || break
  sleep 0.1
done
wait "$load_pid"
load_status=$?
[ -s "$tmp/load.json" ] || { cat "$tmp/load.err"; die "mugl-loadgen wrote no report (exit $load_status)"; }
python3 - "$tmp/load.json" >"$tmp/load-check.txt" 2>&1 <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
problems = []
q = r["requests"]
by = {s["selector"]: s for s in r["selectors"]}
for selector, s in sorted(by.items()):
    print(f"selector {selector or '(unpinned)'!r}: {s['calls']} calls, {s['ok']} ok, "
          f"{s['not_found']} NOT_FOUND, {s['other_failures']} other failures; "
          f"motions by version {s['motions_by_version']}")
    if s["other_failures"]:
        problems.append(f"{s['other_failures']} calls with selector {selector!r} failed")
    if s["ok"] == 0:
        problems.append(f"no call with selector {selector!r} succeeded")
for selector in ("", "stable"):
    if by[selector]["not_found"]:
        problems.append(f"{by[selector]['not_found']} calls with selector "
                        f"{selector!r} got NOT_FOUND")
for number in ("1", "2"):
    versions = set(by[number]["motions_by_version"])
    if versions - {number}:
        problems.append(f"calls pinned to {number} got versions {versions}")
if r["mixed_version_calls"]:
    problems.append(f"{r['mixed_version_calls']} calls mixed versions")
if r["pinned_mismatches"]:
    problems.append(f"{r['pinned_mismatches']} pinned calls got another version")
m = r["motions"]
if m["missing"] or m["duplicated"] or m["invalid"]:
    problems.append(f"motions: {m}")
if q["failed"]:
    problems.append(f"{q['failed']} calls failed ({r['errors_by_code']})")
if not r["clean"]:
    problems.append("the load generator's tally is not clean")
print(f"{q['started']} calls, {r['motions_per_second']:.1f} motions/s; "
      f"mixed {r['mixed_version_calls']}, pinned mismatches {r['pinned_mismatches']}")
for p in problems:
    print("PROBLEM:", p)
sys.exit(1 if problems else 0)
PY
check=$?
sed "s/^/  /" "$tmp/load-check.txt"
[ $check = 0 ] || { tail -n 20 "$tmp/load.err"; die "the load during the rollout was not clean"; }
ok "the load during the rollout: no failed call, no mixed versions, every pinned call got its version or NOT_FOUND"

# --- the same (model, version, seed) on every replica ------------------------
for i in 1 2 3; do
  curl -fsS --max-time 30 -X POST "http://127.0.0.1:${rhttp[$i]}/v1/motions:generate" \
    -H 'Content-Type: application/json' \
    -d '{"class_id": 3, "count": 3, "seed": "4242", "model": "mugl", "model_version": "1"}' \
    >"$tmp/same-$i.ndjson" || die "pinned request to replica $i failed"
done
python3 - "$tmp"/same-{1,2,3}.ndjson <<'PY' || die "replicas disagree on the same (model, version, seed)"
import json, sys
runs = [[json.loads(l) for l in open(f) if l.strip()] for f in sys.argv[1:]]
first = runs[0]
assert len(first) == 3, first
worst = 0.0
for run in runs[1:]:
    assert len(run) == len(first)
    for a, b in zip(first, run):
        a, b = a.get("motion", a), b.get("motion", b)
        assert a["version"] == b["version"] == "1", (a["version"], b["version"])
        for key in ("joints", "trajectory"):
            worst = max([worst] + [abs(x - y) for x, y in zip(a[key], b[key])])
print(f"rollout_test: largest difference between replicas {worst:.2e} m")
sys.exit(0 if worst <= 1e-5 else 1)
PY
ok "the same pinned request on each replica gives the same motions within 1e-5"
say "passed"
