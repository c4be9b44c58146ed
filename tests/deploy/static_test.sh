#!/usr/bin/env bash
# Static checks of deploy/ (ctest: deploy_static):
#   1. tests/deploy/validate.mjs: the Kubernetes base and overlays rendered
#      (and compared with `kubectl kustomize` when it runs here) and validated
#      with kubernetes-models, unknown fields refused; the compose file against
#      the compose-spec schema (ajv) and dclint; the Dockerfile linted with
#      dockerfile-utils; the gateway ConfigMap = the nginx template; the
#      dashboard's metrics defined by server/ops/metrics.cc; the project's rules.
#   2. The validator itself: copies of deploy/ with one mistake each must be
#      refused (a checker that passes everything proves nothing).
#   3. yamllint over deploy/ and shellcheck over the scripts, when installed.
#   4. nginx -t on deploy/nginx/mugl.conf.template rendered as the test and
#      as the compose file render it.
#   5. The runtime image's package list: deploy/docker/runtime-packages on
#      the built mugl-server and mugl-client names installed packages whose
#      dependency closure owns every library ldd shows.
#
#   tests/deploy/static_test.sh [BUILD_DIR]
#
# Exit: 0 passed, 77 skipped (node, or the npm packages and a way to install
# them, missing; the reason is printed), 1 failed.
set -uo pipefail

SKIP=77
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../.." && pwd)"
build="${1:-$repo/build}"
say() { echo "static_test: $*"; }
skip() { say "SKIPPED: $*"; exit "$SKIP"; }
failures=0
fail() { say "FAILED: $*"; failures=$((failures + 1)); }
ok() { say "ok: $*"; }

command -v node >/dev/null || skip "node is not installed (Debian: nodejs)"
if [ ! -f "$here/node_modules/kubernetes-models/package.json" ] ||
   [ ! -f "$here/node_modules/dclint/package.json" ] ||
   [ ! -f "$here/node_modules/dockerfile-utils/package.json" ]; then
  command -v npm >/dev/null || skip "the npm packages of tests/deploy are not installed, and npm is not there to install them"
  say "installing tests/deploy's npm packages (npm ci)"
  (cd "$here" && npm ci --no-audit --no-fund --loglevel=error) >"${TMPDIR:-/tmp}/mugl-deploy-npm.log" 2>&1 \
    || { cat "${TMPDIR:-/tmp}/mugl-deploy-npm.log"; skip "npm ci in tests/deploy failed (no registry?)"; }
fi

tmp=$(mktemp -d /tmp/mugl-deploy-static.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

# --- 1. validate.mjs ---------------------------------------------------------
kustomize_args=()
if command -v kubectl >/dev/null && timeout 60 kubectl kustomize "$repo/deploy/k8s/base" >/dev/null 2>&1; then
  kustomize_args=(--kustomize-cmd "kubectl kustomize")
  say "kubectl kustomize runs here: its output must equal the renderer's"
else
  say "no working kubectl kustomize: the renderer in validate.mjs alone"
fi
if node "$here/validate.mjs" "${kustomize_args[@]}" >"$tmp/validate.txt" 2>&1; then
  ok "validate.mjs: $(tail -n 1 "$tmp/validate.txt")"
  grep -E "kubectl kustomize|rendered" "$tmp/validate.txt" | sed 's/^/  /'
else
  cat "$tmp/validate.txt"
  fail "validate.mjs"
fi

# --- 2. the validator refuses broken copies ---------------------------------
mutate() {  # mutate NAME SECTION FILE SED_EXPR EXPECTED_FAILURE_REGEX
  local name=$1 section=$2 file=$3 expr=$4 want=$5 copy="$tmp/mut-$1"
  mkdir -p "$copy/server"
  cp -r "$repo/deploy" "$copy/" && cp "$repo/.dockerignore" "$copy/" && mkdir -p "$copy/server/ops" && cp "$repo/server/ops/metrics.cc" "$copy/server/ops/"
  sed -i "$expr" "$copy/$file"
  cmp -s "$repo/$file" "$copy/$file" && { fail "mutation $name did not change $file"; return; }
  if node "$here/validate.mjs" --repo "$copy" --only "$section" >"$copy.txt" 2>&1; then
    fail "mutation $name ($file) was not refused"
  elif grep -E "^FAIL" "$copy.txt" | grep -qE "$want"; then
    ok "refuses $name: $(grep -E '^FAIL' "$copy.txt" | grep -E "$want" | head -n 1 | cut -c1-150)"
  else
    cat "$copy.txt"
    fail "mutation $name was refused for another reason than /$want/"
  fi
}
mutate k8s-unknown-field k8s deploy/k8s/base/server-deployment.yaml 's/^\(\s*\)imagePullPolicy:/\1imagePullPolicyy:/' "unknown fields.*imagePullPolicyy"
mutate k8s-bad-type k8s deploy/k8s/base/server-hpa.yaml 's/maxReplicas: 10/maxReplicas: ten/' "schema: .*maxReplicas"
mutate k8s-grace-too-short k8s deploy/k8s/base/server-deployment.yaml 's/terminationGracePeriodSeconds: 45/terminationGracePeriodSeconds: 20/' "terminationGracePeriodSeconds"
mutate k8s-admin-exposed k8s deploy/k8s/base/server-deployment.yaml 's/--admin_address=127.0.0.1:50052/--admin_address=0.0.0.0:50052/' "loopback"
mutate k8s-patch-stale k8s deploy/k8s/base/server-deployment.yaml 's/- --model_threads=2/- --model_threads=3/' "render: .*test"
mutate compose-schema compose deploy/compose/compose.yaml 's/^    stop_grace_period: 40s/    stop_grace_periodd: 40s/' "compose-spec schema"
mutate compose-grace compose deploy/compose/compose.yaml 's/stop_grace_period: 40s/stop_grace_period: 10s/' "stop_grace_period"
mutate dockerfile-root docker deploy/docker/Dockerfile 's/^USER 10001:10001/USER root/' "runs as root"
mutate dockerfile-lint docker deploy/docker/Dockerfile 's/^STOPSIGNAL SIGTERM/STOPSIGNAL SIGNOPE/' "dockerfile-utils|STOPSIGNAL"
mutate k8s-http-port-blocked k8s deploy/k8s/base/server-networkpolicy.yaml 's/- port: 8080/- port: 8082/' "HTTP .8080. ports"
mutate gateway-variable-missing k8s deploy/k8s/base/gateway-deployment.yaml 's/name: MUGL_HTTP_LISTEN/name: MUGL_HTTP_LISTENER/' "exactly the template variables"
mutate compose-variable-missing compose deploy/compose/compose.yaml '/MUGL_HTTP_UPSTREAM_SERVERS:/d' "exactly the template variables"
mutate compose-no-http compose deploy/compose/compose.yaml '/--http_address=/d' "serve HTTP/JSON"
mutate configmap-drift k8s deploy/nginx/mugl.conf.template 's/keepalive 64;/keepalive 65;/' "byte for byte"
mutate k8s-repository-writable k8s deploy/k8s/base/server-deployment.yaml 's/^\(\s*\)readOnly: true$/\1readOnly: false/' "model repository .* read-only volume"
mutate k8s-no-poll-interval k8s deploy/k8s/base/server-deployment.yaml '/--model_repository_poll_interval_s=/d' "poll_interval_s set"
mutate compose-repository-writable compose deploy/compose/compose.yaml 's/^        read_only: true$/        read_only: false/' "model repository .* read-only mount"
mutate k8s-training-parallelism k8s deploy/k8s/training/train-job.yaml "s/^  parallelism: 2/  parallelism: 3/" "parallelism 3 = completions"
mutate dashboard-metric grafana deploy/grafana/dashboards/mugl.json 's/mugl_queued_motions/mugl_queue_depth/' "mugl_queue_depth"

# --- 3. yamllint, shellcheck -------------------------------------------------
if command -v yamllint >/dev/null; then
  if yamllint -c "$here/yamllint.yaml" -f parsable "$repo/deploy" >"$tmp/yamllint.txt" 2>&1; then
    ok "yamllint: $(find "$repo/deploy" -name '*.yaml' -o -name '*.yml' | wc -l) YAML files clean"
  else
    cat "$tmp/yamllint.txt"; fail "yamllint"
  fi
else
  say "yamllint is not installed (Debian: yamllint): YAML style not checked"
fi
if command -v shellcheck >/dev/null; then
  # -x from the repository root: the tests' "# shellcheck source=" lines
  # name the files they source (tests/deploy/fleet.bash, tests/common/).
  if (cd "$repo" && shellcheck -x -S warning deploy/docker/runtime-packages tests/deploy/*.sh) >"$tmp/shellcheck.txt" 2>&1; then
    ok "shellcheck: deploy/docker/runtime-packages and tests/deploy/*.sh (and what they source) clean"
  else
    cat "$tmp/shellcheck.txt"; fail "shellcheck"
  fi
else
  say "shellcheck is not installed (Debian: shellcheck): scripts not checked"
fi

# --- 4. nginx -t on the template --------------------------------------------
nginx_bin=$(command -v nginx || echo /usr/sbin/nginx)
if [ -x "$nginx_bin" ]; then
  version=$("$nginx_bin" -v 2>&1 | sed -n 's#.*nginx/\([0-9.]*\).*#\1#p')
  # "server ... resolve" needs nginx 1.27.3 or later (the compose and
  # Kubernetes gateways run 1.28); older nginx checks the rest of it.
  resolve=resolve
  [ "$(printf '%s\n' "$version" 1.27.3 | sort -V | head -n 1)" = 1.27.3 ] || resolve=""
  render() {  # render NAME LISTEN UPSTREAMS HTTP_LISTEN HTTP_UPSTREAMS RESOLVER
    local conf
    conf=$(<"$repo/deploy/nginx/mugl.conf.template")
    conf=${conf//'${MUGL_LISTEN}'/$2}
    conf=${conf//'${MUGL_UPSTREAM_SERVERS}'/$3}
    conf=${conf//'${MUGL_HTTP_LISTEN}'/$4}
    conf=${conf//'${MUGL_HTTP_UPSTREAM_SERVERS}'/$5}
    conf=${conf//'${MUGL_RESOLVER}'/$6}
    if grep -q '\${MUGL_' <<<"$conf"; then
      fail "the template has variables render() does not set: $(grep -o '\${MUGL_[A-Z_]*}' <<<"$conf" | sort -u | tr '\n' ' ')"
    fi
    mkdir -p "$tmp/nginx-$1/t"
    printf '%s\n' "$conf" >"$tmp/nginx-$1/mugl.conf"
    cat >"$tmp/nginx-$1/nginx.conf" <<EOF
pid $tmp/nginx-$1/nginx.pid;
error_log $tmp/nginx-$1/error.log;
events {}
http {
  client_body_temp_path $tmp/nginx-$1/t/b; proxy_temp_path $tmp/nginx-$1/t/p;
  fastcgi_temp_path $tmp/nginx-$1/t/f; uwsgi_temp_path $tmp/nginx-$1/t/u; scgi_temp_path $tmp/nginx-$1/t/s;
  include $tmp/nginx-$1/mugl.conf;
}
EOF
    if "$nginx_bin" -t -q -p "$tmp/nginx-$1" -e "$tmp/nginx-$1/error.log" -c "$tmp/nginx-$1/nginx.conf" >"$tmp/nginx-$1.txt" 2>&1; then
      ok "nginx $version -t accepts the template rendered for $1"
    else
      cat "$tmp/nginx-$1.txt"; fail "nginx -t refuses the template rendered for $1"
    fi
  }
  render test "127.0.0.1:18080" "server 127.0.0.1:40001; server 127.0.0.1:40002; server 127.0.0.1:40003;" \
    "127.0.0.1:18082" "server 127.0.0.1:40011; server 127.0.0.1:40012; server 127.0.0.1:40013;" ""
  render compose "18081" "server localhost:50051 $resolve max_fails=1 fail_timeout=5s;" \
    "18083" "server localhost:8080 $resolve max_fails=1 fail_timeout=5s;" "resolver 127.0.0.1 valid=5s ipv6=off;"
else
  say "nginx is not installed (Debian: nginx-light): the template is not checked by nginx here"
fi

# --- 5. the runtime image's packages ----------------------------------------
server_bin="$build/server/mugl-server"
client_bin="$build/client/cli/mugl-client"
if [ -x "$server_bin" ] && [ -x "$client_bin" ] && command -v dpkg-query >/dev/null && command -v apt-cache >/dev/null; then
  if bash "$repo/deploy/docker/runtime-packages" "$server_bin" "$client_bin" >"$tmp/packages.txt" 2>"$tmp/packages.err"; then
    ok "runtime-packages: $(tr '\n' ' ' <"$tmp/packages.txt")"
    for want in libtorch1.13 libgrpc++1.51 libopenblas0-pthread; do
      grep -qx "$want" "$tmp/packages.txt" || fail "runtime-packages misses $want"
    done
    # Every library the binaries load must come with the listed packages.
    xargs apt-cache depends --recurse --no-recommends --no-suggests --no-conflicts \
      --no-breaks --no-replaces --no-enhances <"$tmp/packages.txt" 2>/dev/null |
      sed -n 's/^\([a-z0-9][^ <>]*\)$/\1/p' | sed 's/:.*//' | sort -u >"$tmp/closure.txt"
    cat "$tmp/packages.txt" >>"$tmp/closure.txt"
    if bash "$repo/deploy/docker/runtime-packages" --all "$server_bin" "$client_bin" >"$tmp/loaded.txt" 2>"$tmp/loaded.err"; then
      missing=$(grep -vxF -f "$tmp/closure.txt" "$tmp/loaded.txt" | tr '\n' ' ')
      if [ -z "$missing" ]; then
        ok "the $(wc -l <"$tmp/loaded.txt") packages owning every library ldd lists come with those packages' dependencies"
      else
        fail "packages of loaded libraries not pulled in by the runtime list: $missing"
      fi
    else
      cat "$tmp/loaded.err"; fail "runtime-packages --all"
    fi
  else
    cat "$tmp/packages.err"; fail "runtime-packages"
  fi
else
  say "mugl-server or mugl-client not built in $build: runtime package list not checked"
fi

if [ "$failures" -gt 0 ]; then
  say "$failures check(s) FAILED"
  exit 1
fi
say "PASSED"
