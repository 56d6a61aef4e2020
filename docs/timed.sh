# Sourced by the docs' study scripts: `t NAME COMMAND...` runs COMMAND with its output in
# $O/NAME.out and appends `NAME rc=STATUS SECONDS s` to $O/times.log; it returns the status.
t() {
  local name=$1
  shift
  local start=$SECONDS rc=0
  "$@" > "$O/$name.out" 2>&1 || rc=$?
  echo "$name rc=$rc $((SECONDS - start)) s" >> "$O/times.log"
  return $rc
}
