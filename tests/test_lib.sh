# Shared by the shell tests: counters and the expect helper.
#   . test_lib.sh   (then: expect RC REGEX -- command..., fail MESSAGE)
fails=0; n=0
fail() { echo "FAIL: $*"; fails=$((fails+1)); }
# expect RC REGEX -- command...   (REGEX is matched against stdout+stderr)
expect() {
  local rc=$1 re=$2; shift 3
  n=$((n+1))
  local out; out=$("$@" 2>&1); local got=$?
  if [ "$got" != "$rc" ] || ! grep -Eq -- "$re" <<<"$out"; then
    echo "FAIL: $* -> rc $got (want $rc), output:"; echo "$out" | head -5; echo "  wanted /$re/"
    fails=$((fails+1))
  fi
}
