# Sourced by the shell tests (cli_test.sh, bench/corpus_tool_test.sh): counters and checks.
passed=0
failed=0
skipped=0
ok() { passed=$((passed + 1)); }
ko() { failed=$((failed + 1)); echo "FAIL: $1"; }
# A check this machine cannot make (no /dev/full, not root): said, and counted, not passed.
skip() { skipped=$((skipped + 1)); echo "SKIPPED: $1"; }

# expect CODE PATTERN -- command...: exit code CODE and combined output matching PATTERN (an
# extended regular expression); a command that runs over a minute counts as a hang.
expect() {
  local code=$1 pattern=$2
  shift 3
  local out rc
  out=$(timeout 60 "$@" 2>&1)
  rc=$?
  if [ "$rc" -eq "$code" ] && grep -qE -- "$pattern" <<<"$out"; then
    ok
  else
    ko "$* -> exit $rc (want $code), output:"
    sed 's/^/    /' <<<"$out"
    echo "    (wanted pattern: $pattern)"
  fi
}

# The last line of a test script: the counts, and its exit status.
summary() {
  echo "$1: $passed passed, $failed failed$([ "$skipped" -gt 0 ] && echo ", $skipped skipped")"
  [ "$failed" -eq 0 ]
}
