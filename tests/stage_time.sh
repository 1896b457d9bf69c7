# Sourced by tests/run_all.sh and tests/sanitize.sh: `stage NAME CMD...` runs CMD, prints its wall
# time as "$STAGE_PREFIX: NAME took m:ss", appends "NAME<TAB>seconds<TAB>status" to
# $HEALDEM_STAGE_TIMES (for .ci/run's summary) when set, and returns CMD's status.
stage() {
  local name=$1 t0=$SECONDS rc=0
  shift
  "$@" || rc=$?
  local took=$((SECONDS - t0))
  printf '%s: %s took %d:%02d%s\n' "$STAGE_PREFIX" "$name" $((took / 60)) $((took % 60)) "$( ((rc)) && echo " (exit $rc)")"
  [[ -z "${HEALDEM_STAGE_TIMES:-}" ]] || printf '%s\t%d\t%d\n' "$name" "$took" "$rc" >>"$HEALDEM_STAGE_TIMES"
  return "$rc"
}
