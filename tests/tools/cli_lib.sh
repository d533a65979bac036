# Shared by the CLI test scripts (source it after cd-ing into the scratch folder): counters and
#   ok; bad MESSAGE                     count a pass / report a failure
#   expect_error NAME PATTERN CMD...    CMD exits non-zero (within $EXPECT_TIMEOUT s, default 120), its
#                                       stderr matches PATTERN (ERE), and no file or folder appears or
#                                       disappears (no partial output)
#   finish NAME                         print the tally; exit status 0 only when nothing failed
#   synth32 BIN OUT                     the resolution-32 synthetic galaxy (2000-photon table) most scripts start
#                                       from: a copy of the one ctest's Fixture.Synth32 made once
#                                       ($GALAXYVDB_TEST_G32), else made here with BIN
pass=0; fail=0
ok()   { pass=$((pass+1)); }
bad()  { fail=$((fail+1)); echo "FAIL: $*"; }
expect_error() {
  local name=$1 pattern=$2; shift 2
  local before after
  before=$(find . ! -name out.txt ! -name err.txt | sort)
  if timeout -k 5 "${EXPECT_TIMEOUT:-120}" "$@" >out.txt 2>err.txt; then bad "$name: exit 0"; return; fi
  after=$(find . ! -name out.txt ! -name err.txt | sort)
  grep -qE -- "$pattern" err.txt || { bad "$name: stderr '$(cat err.txt)' lacks /$pattern/"; return; }
  [ "$before" = "$after" ] || { bad "$name: left files: $(comm -13 <(echo "$before") <(echo "$after"))"; return; }
  ok
}
finish() { echo "$1: $pass passed, $fail failed"; [ "$fail" -eq 0 ]; }
synth32() {
  if [ -n "${GALAXYVDB_TEST_G32:-}" ] && [ -s "$GALAXYVDB_TEST_G32" ]; then cp "$GALAXYVDB_TEST_G32" "$2"
  else "$1" synth -o "$2" --resolution 32 --table-photons 2000 >/dev/null 2>&1; fi
}
