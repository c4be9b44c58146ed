# Sourced by the shell tests that need the published weights
# (tests/deploy/replicas_test.sh, tests/integration/browser/playground_test.sh,
# tests/client/blender/blender_addon_test.sh): finds them the way the C++
# and Python tests do, so that a clean clone with ../shared/mugl-official
# runs every test without scripts/fetch-weights having been run.
#
#   test_checkpoint_resolve IMPORT_BINARY OUT_DIR
#     sets `checkpoint` to MUGL_CHECKPOINT if given, else
#     REPO/weights/mugl-official-199.mugl if present, else imports the
#     published release (MUGL_OFFICIAL_DIR, else MUGL_SHARED_DIR, else
#     REPO/../shared/mugl-official) with IMPORT_BINARY into OUT_DIR.
#     Returns 1 with `checkpoint_missing` saying why when there is none, and
#     2 when the import itself failed (its log is printed).
#
#   test_checkpoint_or_skip IMPORT_BINARY OUT_DIR
#     the same, then the caller's skip() when there is no checkpoint and its
#     die() when the import failed.
# The caller sets `repo` (the source tree) and defines say() (and skip() and
# die() for test_checkpoint_or_skip).
# shellcheck disable=SC2034  # checkpoint and checkpoint_missing are outputs

test_checkpoint_resolve() {
  local import_bin=$1 out_dir=$2 shared
  checkpoint=${MUGL_CHECKPOINT:-$repo/weights/mugl-official-199.mugl}
  checkpoint_missing=""
  if [ -n "${MUGL_CHECKPOINT:-}" ]; then
    [ -f "$checkpoint" ] && return 0
    checkpoint_missing="MUGL_CHECKPOINT=$checkpoint is not a file"
    return 1
  fi
  [ -f "$checkpoint" ] && return 0
  shared=${MUGL_OFFICIAL_DIR:-${MUGL_SHARED_DIR:-$repo/../shared/mugl-official}}
  if [ ! -f "$shared/model_199.pt" ]; then
    checkpoint_missing="no checkpoint: $checkpoint is absent (scripts/fetch-weights makes it) and so is $shared/model_199.pt"
    return 1
  fi
  if [ ! -x "$import_bin" ]; then
    checkpoint_missing="$checkpoint is absent and $import_bin (to import $shared) is not built"
    return 1
  fi
  say "importing the published weights from $shared"
  if ! "$import_bin" --release "$shared" --out "$out_dir/mugl.mugl" \
      >"$out_dir/import.log" 2>&1; then
    cat "$out_dir/import.log"
    return 2
  fi
  checkpoint=$out_dir/mugl.mugl
}

test_checkpoint_or_skip() {
  test_checkpoint_resolve "$@"
  case $? in
    0) ;;
    1) skip "$checkpoint_missing" ;;
    *) die "mugl-import failed" ;;
  esac
}
