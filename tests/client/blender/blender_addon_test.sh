#!/usr/bin/env bash
# The Blender add-on (client/blender) in Debian's headless Blender against
# the real server: starts mugl-server with the published weights and an
# HTTP address on loopback port 0, reads the bound port from its
# server_started log line, waits for /readyz, then runs
#   blender -b --factory-startup --python blender_addon_test.py -- ...
# which installs the add-on from its zip and checks it.
#
#   tests/client/blender/blender_addon_test.sh BUILD_DIR generate
#       Generate (native and 30 fps) against the JSON export within 1e-4 m,
#       the class list and its search, the ERROR reports of an unknown class
#       and of a server that is down; renders one frame of the generated
#       pair to BUILD_DIR/client/blender/blender.png (docs/images/blender.png).
#   tests/client/blender/blender_addon_test.sh BUILD_DIR gltf
#       Import MUGL file on the server's glTF and GLB exports (one and two
#       people, native and upsampled) against the JSON export within 1e-4 m.
#   tests/client/blender/blender_addon_test.sh BUILD_DIR timeline
#       The Timeline section: the segment list's add / remove / move
#       operators, Generate timeline (native and 30 fps) against the
#       server's own answer and JSON export of POST /v1/timelines:generate
#       within 1e-4 m: one Empty, one action per person over every frame,
#       the scene's fps and frame range, a marker per segment; the ERROR
#       reports of an unknown segment class (naming the segment) and of a
#       server that is down.
#   tests/client/blender/blender_addon_test.sh BUILD_DIR smplx
#       Import SMPL-X on the files make_smplx_files.py writes with the build
#       tree's mugl_client (synthetic motions, z and y up, one and two
#       people; AMASS- and SMPL-H-style files without a rest pose) against
#       the motions' joints and the files' own forward kinematics within
#       1e-4 m. Needs no server; when the server binary and the weights are
#       there it also imports the server's HTTP SMPL-X export (passed over
#       while the server has none).
#
# Environment (optional): MUGL_SERVER, MUGL_CHECKPOINT (default
# weights/mugl-official-199.mugl, else imported from ../shared/mugl-official
# with MUGL_IMPORT; see tests/common/test_checkpoint.bash), BLENDER (default
# blender on PATH), MUGL_KEEP_TMP=1.
# Exit: 0 passed; 77 skipped (blender, the zip, the server binary or the
# weights missing (smplx: the Python package), or the server without glTF
# export; the reason is printed); 1 failed. Binds only 127.0.0.1; every wait is bounded; it stops
# only the server it started, by PID.
set -uo pipefail

SKIP=77
here="$(cd "$(dirname "$0")" && pwd)"
repo="$(cd "$here/../../.." && pwd)"
build="${1:-$repo/build}"
mode="${2:-generate}"

say() { echo "blender_addon_test: $*"; }
skip() { say "SKIPPED: $*"; exit "$SKIP"; }

server_bin=${MUGL_SERVER:-$build/server/mugl-server}
import_bin=${MUGL_IMPORT:-$build/tools/mugl-import}
blender=${BLENDER:-$(command -v blender || true)}
addon_zip=$build/client/blender/mugl_blender.zip
if [ -z "$blender" ] || [ ! -x "$blender" ]; then
  skip "blender is not installed (Debian: blender; scripts/setup installs it)"
fi
command -v curl >/dev/null || skip "curl is not installed"
[ -f "$addon_zip" ] || skip "$addon_zip is not built (target mugl_blender_zip)"

run_blender() {  # run_blender ARG...: the add-on's test in headless Blender
  # The add-on is installed into a scripts folder of this run only.
  export BLENDER_USER_SCRIPTS=$tmp/blender-scripts BLENDER_USER_CONFIG=$tmp/blender-config
  timeout -k 5 240 "$blender" -b --factory-startup --python-exit-code 1 \
    --python "$here/blender_addon_test.py" -- --addon-zip "$addon_zip" "$@" \
    >"$tmp/blender.log" 2>&1
  status=$?
  grep -E "blender_addon_test|Error|Traceback|^  File" "$tmp/blender.log"
  [ $status = 0 ] || die "the Blender test failed (exit $status; log $tmp/blender.log)"
  grep -q "blender_addon_test: passed" "$tmp/blender.log" || die "no pass line from Blender"
  say "passed"
}

if [ "$mode" = smplx ]; then
  package=$build/client/python/src
  [ -f "$package/mugl_client/smplx.py" ] ||
    skip "$package/mugl_client is not built (target mugl_python)"
  tmp=$(mktemp -d /tmp/mugl-blender-test.XXXXXX)
  # shellcheck source=tests/common/http_test_server.bash
  source "$repo/tests/common/http_test_server.bash"
  # shellcheck source=tests/common/test_checkpoint.bash
  source "$repo/tests/common/test_checkpoint.bash"
  address=()
  checkpoint=""
  if [ -x "$server_bin" ] && test_checkpoint_resolve "$import_bin" "$tmp"; then
    http_test_server_start "$server_bin" "$checkpoint"
    address=(--address "127.0.0.1:$http_port")
  else
    say "no server binary or weights: only the files mugl_client writes are imported"
  fi
  PYTHONPATH=$package MUGL_SHARED_DIR=${MUGL_SHARED_DIR:-} /usr/bin/python3 \
    "$here/make_smplx_files.py" --out "$tmp/smplx" "${address[@]}" ||
    die "make_smplx_files.py failed"
  run_blender --mode smplx --smplx-dir "$tmp/smplx"
  exit 0
fi

[ -x "$server_bin" ] || skip "$server_bin is not built"

tmp=$(mktemp -d /tmp/mugl-blender-test.XXXXXX)
# shellcheck source=tests/common/http_test_server.bash
source "$repo/tests/common/http_test_server.bash"
# shellcheck source=tests/common/test_checkpoint.bash
source "$repo/tests/common/test_checkpoint.bash"
checkpoint=""  # set by test_checkpoint_or_skip
test_checkpoint_or_skip "$import_bin" "$tmp"
http_test_server_start "$server_bin" "$checkpoint"

# A loopback port nobody listens on: bound, then closed ("server down").
down_port=$(/usr/bin/python3 -c 'import socket
s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1]); s.close()')

extra=()
case "$mode" in
  generate)
    mkdir -p "$build/client/blender"
    extra=(--screenshot "$build/client/blender/blender.png")
    ;;
  gltf)
    # The same requests as glTF, GLB and JSON (index 0 of each).
    gltf_dir=$tmp/gltf
    mkdir -p "$gltf_dir"
    export_file() {  # export_file BODY FORMAT OUT: 0, or the HTTP status
      curl -s --max-time 60 -o "$3" -w '%{http_code}' \
        "http://127.0.0.1:$http_port/v1/motions:export?format=$2&index=0" \
        -H 'Content-Type: application/json' -d "$1"
    }
    requests=(
      'hugging_native|{"className":"hugging","count":1,"seed":"7","frame":"COORDINATE_FRAME_Y_UP_CENTERED","includeRotations":true}'
      'hugging_30fps|{"className":"hugging","count":1,"seed":"7","upsample":true,"frame":"COORDINATE_FRAME_Y_UP_CENTERED","includeRotations":true}'
      'drink_native|{"className":"drink water","count":1,"seed":"11","frame":"COORDINATE_FRAME_Y_UP_CENTERED","includeRotations":true}'
    )
    for entry in "${requests[@]}"; do
      stem=${entry%%|*}; body=${entry#*|}
      status=$(export_file "$body" gltf "$gltf_dir/$stem.gltf")
      if [ "$status" = 400 ] && grep -q format "$gltf_dir/$stem.gltf"; then
        skip "the server has no glTF export yet: $(cat "$gltf_dir/$stem.gltf")"
      fi
      [ "$status" = 200 ] || die "export gltf $stem: HTTP $status $(head -c 300 "$gltf_dir/$stem.gltf")"
      mkdir -p "$gltf_dir/glb"
      status=$(export_file "$body" glb "$gltf_dir/glb/$stem.glb")
      [ "$status" = 200 ] || die "export glb $stem: HTTP $status"
      status=$(export_file "$body" json "$gltf_dir/$stem.json")
      [ "$status" = 200 ] || die "export json $stem: HTTP $status"
      cp "$gltf_dir/$stem.json" "$gltf_dir/glb/$stem.json"
    done
    extra=(--gltf-dir "$gltf_dir" --gltf-dir "$gltf_dir/glb")
    ;;
  timeline)
    status=$(curl -s --max-time 30 -o "$tmp/timeline.json" -w '%{http_code}' \
      "http://127.0.0.1:$http_port/v1/timelines:generate" \
      -H 'Content-Type: application/json' -d '{"segments":[{"className":"clapping"}]}')
    [ "$status" = 404 ] && skip "the server has no POST /v1/timelines:generate yet"
    [ "$status" = 200 ] || die "POST /v1/timelines:generate: HTTP $status $(head -c 300 "$tmp/timeline.json")"
    ;;
  *) die "unknown mode $mode (generate, gltf, timeline or smplx)" ;;
esac

run_blender --mode "$mode" --address "127.0.0.1:$http_port" \
  --down-address "127.0.0.1:$down_port" "${extra[@]}"
