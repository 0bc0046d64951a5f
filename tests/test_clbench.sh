#!/bin/sh
# test_clbench.sh - clbench's command line: bad input gets a message naming the file, line and
# field and a non-zero exit, never a crash, and never a partial --out file; good input gives
# the documented outputs. Usage: tests/test_clbench.sh build/clbench
CLBENCH=${1:?usage: $0 path/to/clbench}
DATA=${BRT_TESTDATA:-tests/data}
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
pass=0 fail=0

ok() { pass=$((pass + 1)); echo "ok - $1"; }
bad() { fail=$((fail + 1)); echo "not ok - $1"; }

GOOD="0 0 -5 0 0 1 0 1e30 -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1"

# expect_fail NAME EXIT MESSAGE-SUBSTRING FILE-CONTENT
expect_fail() {
    name=$1 want=$2 msg=$3
    printf '%s\n' "$4" > "$TMP/in.txt"
    echo "previous contents" > "$TMP/out.txt"
    "$CLBENCH" pairs --method budan --in "$TMP/in.txt" --out "$TMP/out.txt" > "$TMP/stdout" 2> "$TMP/stderr"
    rc=$?
    if [ $rc -ne "$want" ]; then bad "$name: exit $rc, expected $want"; cat "$TMP/stderr"; return; fi
    if ! grep -qF -- "$msg" "$TMP/stderr"; then bad "$name: message lacks '$msg'"; cat "$TMP/stderr"; return; fi
    if [ "$(cat "$TMP/out.txt")" != "previous contents" ]; then bad "$name: --out file was touched"; return; fi
    if ls "$TMP" | grep -q '\.tmp\.'; then bad "$name: a temporary file was left"; return; fi
    ok "$name"
}

expect_fail "too few numbers" 1 "in.txt:2: 3 numbers, 24 expected" "$GOOD
1 2 3"
expect_fail "too many numbers" 1 "in.txt:1: more than 24 numbers" "$GOOD 5"
expect_fail "a word" 1 "in.txt:1: field 2 (oy): 'abc' is not a number" "0 abc -5 0 0 1 0 1e30 -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1"
expect_fail "NaN" 1 "field 1 (ox): 'NaN' is NaN" "NaN 0 -5 0 0 1 0 1e30 -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1"
expect_fail "Inf" 1 "field 3 (oz): '-inf' is infinite" "0 0 -inf 0 0 1 0 1e30 -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1"
expect_fail "outside float32" 1 "field 9 (p0x): '3e38x' is not a number" "0 0 -5 0 0 1 0 1e30 3e38x 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1"
expect_fail "outside float32 range" 1 "field 13 (p1x): '-4e38' is outside float32" "0 0 -5 0 0 1 0 1e30 -1 0 0 0.1 -4e38 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1"
expect_fail "zero direction" 1 "in.txt:1: fields 4-6 (dx dy dz): the ray direction is zero" "0 0 -5 0 0 0 0 1e30 -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 0.1"
expect_fail "negative radius" 1 "field 24 (r3): the radius -0.1 is negative" "0 0 -5 0 0 1 0 1e30 -1 0 0 0.1 -0.3 0 0 0.1 0.3 0 0 0.1 1 0 0 -0.1"

# A missing file, an unknown method, bad options.
"$CLBENCH" pairs --method budan --in "$TMP/missing.txt" 2> "$TMP/stderr"; rc=$?
if [ $rc -ne 0 ] && grep -qF "$TMP/missing.txt: cannot open" "$TMP/stderr"; then ok "missing file"; else bad "missing file (exit $rc)"; fi
printf '%s\n' "$GOOD" > "$TMP/in.txt"
"$CLBENCH" pairs --method nosuch --in "$TMP/in.txt" 2> "$TMP/stderr"; rc=$?
if [ $rc -eq 2 ] && grep -qF "unknown method 'nosuch'" "$TMP/stderr"; then ok "unknown method"; else bad "unknown method (exit $rc)"; fi
"$CLBENCH" pairs --method budan --in "$TMP/in.txt" --repeat 0 2> "$TMP/stderr"; rc=$?
if [ $rc -eq 2 ] && grep -qF -- "--repeat '0'" "$TMP/stderr"; then ok "bad --repeat"; else bad "bad --repeat (exit $rc)"; fi
"$CLBENCH" pairs --method budan --in "$TMP/in.txt" --bogus 2> "$TMP/stderr"; rc=$?
if [ $rc -eq 2 ] && grep -qF "unknown option '--bogus'" "$TMP/stderr"; then ok "unknown option"; else bad "unknown option (exit $rc)"; fi
"$CLBENCH" frobnicate 2> "$TMP/stderr"; rc=$?
if [ $rc -eq 2 ] && grep -qF "unknown command 'frobnicate'" "$TMP/stderr"; then ok "unknown command"; else bad "unknown command (exit $rc)"; fi
"$CLBENCH" pairs --method all --in "$TMP/in.txt" --out "$TMP/o" 2> "$TMP/stderr"; rc=$?
if [ $rc -eq 2 ] && grep -qF -- "--out needs a single method" "$TMP/stderr"; then ok "--out with all"; else bad "--out with all (exit $rc)"; fi
"$CLBENCH" pairs --method budan --in "$TMP/in.txt" --out "$TMP/no/such/dir/o" 2> "$TMP/stderr"; rc=$?
if [ $rc -ne 0 ] && grep -qF "cannot write" "$TMP/stderr"; then ok "unwritable --out"; else bad "unwritable --out (exit $rc)"; fi

# Good input: --out has one line per pair, --json has the documented keys.
"$CLBENCH" pairs --method budan --in "$DATA/pairs.txt" --out "$TMP/out.txt" --json "$TMP/b.json" --repeat 1 --min-batch 4096 > /dev/null 2> "$TMP/stderr"; rc=$?
lines=$(wc -l < "$TMP/out.txt")
pairs=$(grep -vc '^#' "$DATA/pairs.txt")
if [ $rc -eq 0 ] && [ "$lines" -eq "$pairs" ] && awk 'NF != 4 || ($1 != 0 && $1 != 1) {exit 1}' "$TMP/out.txt"; then
    ok "--out: $lines lines of 'hit t s dist'"
else bad "--out (exit $rc, $lines lines)"; cat "$TMP/stderr"; fi
missing=""
for key in '"method": "budan"' '"pairs": 1700' '"hits": ' '"ns_per_test": ' '"device": '; do
    grep -qF "$key" "$TMP/b.json" || missing="$missing $key"
done
if [ -z "$missing" ] && python3 -c "import json,sys; json.load(open(sys.argv[1]))" "$TMP/b.json" 2>/dev/null; then
    ok "--json: valid, with method, pairs, hits, ns_per_test, device"
else bad "--json: missing$missing"; fi
"$CLBENCH" pairs --method reference --in "$DATA/pairs.txt" --out "$TMP/ref.txt" > /dev/null; rc=$?
refhits=$(awk '$1 == 1' "$TMP/ref.txt" | wc -l)
exphits=$(awk '$1 == 1' "$DATA/pairs.expected" | wc -l)
if [ $rc -eq 0 ] && [ "$refhits" -eq "$exphits" ]; then ok "reference: $refhits hits, as pairs.expected"; else bad "reference hits $refhits vs $exphits"; fi

# --sweep: every setting in the CSV, an SVG with axes, legend and Pareto front.
"$CLBENCH" pairs --sweep --in "$DATA/pairs.txt" 2> "$TMP/stderr"; rc=$?
if [ $rc -eq 2 ] && grep -qF -- "--sweep: needs --in and --chart" "$TMP/stderr"; then ok "--sweep without --chart"; else bad "--sweep without --chart (exit $rc)"; fi
"$CLBENCH" pairs --sweep --in "$DATA/pairs.txt" --chart "$TMP/s.svg" --csv "$TMP/s.csv" --repeat 1 --min-batch 2048 > "$TMP/sweep.txt" 2> "$TMP/stderr"; rc=$?
rows=$(tail -n +2 "$TMP/s.csv" 2>/dev/null | wc -l)
if [ $rc -eq 0 ] && [ "$rows" -eq 16 ] && head -1 "$TMP/s.csv" | grep -q '^method,setting,build_option,ns_per_test,dist_err_mean,dist_err_max' \
   && grep -q '^budan,K=8,' "$TMP/s.csv" && grep -q '^linear,eps x1,' "$TMP/s.csv" && grep -q '^uniform,N=16,' "$TMP/s.csv"; then
    ok "--sweep --csv: 16 settings"
else bad "--sweep --csv (exit $rc, $rows rows)"; cat "$TMP/stderr"; fi
if python3 -c "import sys, xml.dom.minidom as m; m.parse(sys.argv[1])" "$TMP/s.svg" 2>/dev/null \
   && grep -q "Pareto front" "$TMP/s.svg" && grep -q "kernel time per test (ns)" "$TMP/s.svg" \
   && grep -q ">budan<" "$TMP/s.svg" && grep -q ">uniform<" "$TMP/s.svg"; then
    ok "--sweep --chart: well-formed SVG with axis labels, legend, Pareto front"
else bad "--sweep --chart"; fi

echo "$pass passed, $fail failed"
[ $fail -eq 0 ]
