#!/usr/bin/env bash
# The corpus builder's error messages: each bad call of ip-corpus gives one `error:` line that
# names the argument or file at fault and exits 1, and writes no output file. And the twist and
# drag regimes' claim, checked by the CLI: the witness layout is injective and meets every target,
# and the solver certifies the case.
# Usage: corpus_tool_test.sh PATH/TO/ip-corpus SOURCE_DIR PATH/TO/injective-param
set -u
TOOL=$1
SRC=$2
CLI=$3
DISK=$SRC/tests/data/grid.obj
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
source "$SRC/tests/expect.sh"

# Each call must also leave no output file.
expect_no_output() {
  expect "$@"
  if [ -e "$TMP/out" ]; then ko "output file left by: ${*:4}"; fi
  rm -f "$TMP/out"
}

expect_no_output 1 '^usage: ip-corpus patch' -- "$TOOL"
expect_no_output 1 '^usage: ip-corpus patch' -- "$TOOL" patch "$DISK" 0 10
expect_no_output 1 '^usage: ip-corpus patch' -- "$TOOL" frobnicate "$DISK" "$TMP/out"
expect_no_output 1 "^error: cannot open '$SRC/tests/data/missing.obj'" -- "$TOOL" cut "$SRC/tests/data/missing.obj" "$TMP/out"
expect_no_output 1 "^error: SEED must be a whole number in \[0, [0-9]+\], got 'abc'" -- "$TOOL" patch "$DISK" abc 10 "$TMP/out"
expect_no_output 1 "^error: SEED must be a whole number in \[0, [0-9]+\], got '-1'" -- "$TOOL" patch "$DISK" -1 10 "$TMP/out"
expect_no_output 1 "^error: FACES must be a whole number in \[1, [0-9]+\], got '12abc'" -- "$TOOL" patch "$DISK" 0 12abc "$TMP/out"
expect_no_output 1 "^error: FACES must be in \[1, [0-9]+\]" -- "$TOOL" patch "$DISK" 0 100000 "$TMP/out"
expect_no_output 1 "^error: SEED is the seed face's index" -- "$TOOL" patch "$DISK" 100000 5 "$TMP/out"
expect_no_output 1 "^error: LEVELS must be a whole number in \[0, 8\], got '-1'" -- "$TOOL" subdivide "$DISK" -1 "$TMP/out"
expect_no_output 1 "^error: LEVELS must be a whole number in \[0, 8\], got '2.5'" -- "$TOOL" subdivide "$DISK" 2.5 "$TMP/out"
expect_no_output 1 "is not a closed genus-0 surface" -- "$TOOL" cut "$DISK" "$TMP/out"
"$TOOL" reference "$DISK" "$TMP/ref.obj" >/dev/null || ko "reference of $DISK"
expect_no_output 1 "^error: unknown regime 'wobble'" -- "$TOOL" constraints "$DISK" "$TMP/ref.obj" wobble 1 "$TMP/out"
expect_no_output 1 "^error: SEED must be a whole number in \[0, [0-9]+\], got '-3'" -- "$TOOL" constraints "$DISK" "$TMP/ref.obj" perturb -3 "$TMP/out"
"$TOOL" reference "$SRC/examples/data/saddle.obj" "$TMP/other.obj" >/dev/null || ko "reference of saddle.obj"
expect_no_output 1 "^error: $TMP/other.obj is not a layout of $DISK" -- "$TOOL" constraints "$DISK" "$TMP/other.obj" perturb 1 "$TMP/out"

# sphere_cap, seed 3: six twisted pairs, the most turned by 133 degrees, 49 constraints (the
# pattern asks only for some pair turned by 100 degrees or more).
CAP=$SRC/examples/data/sphere_cap.off
"$TOOL" reference "$CAP" "$TMP/cap.ref.obj" >/dev/null || ko "reference of $CAP"
expect 0 '^constraints=[0-9]+ detail=pairs=[1-9][0-9]*,turn=1[0-9][0-9]$' -- \
  "$TOOL" constraints "$CAP" "$TMP/cap.ref.obj" twist 3 "$TMP/cap.twist.constraints"
expect 0 '^injective' -- "$CLI" check "$CAP" "$TMP/cap.twist.constraints" "$TMP/cap.twist.witness.obj"
expect 0 'certified' -- "$CLI" solve "$CAP" "$TMP/cap.twist.constraints" -o "$TMP/cap.out.obj"
expect 0 '^injective' -- "$CLI" check "$CAP" "$TMP/cap.twist.constraints" "$TMP/cap.out.obj"
# sphere_cap, seed 3: 9 vertices pulled for 54 iterations (a pull that moved nothing would leave
# the reference as the witness), 58 constraints; the same seed draws the same case.
expect 0 '^constraints=58 detail=pulled=9,iterations=54$' -- \
  "$TOOL" constraints "$CAP" "$TMP/cap.ref.obj" drag 3 "$TMP/cap.drag.constraints"
expect 0 '^injective' -- "$CLI" check "$CAP" "$TMP/cap.drag.constraints" "$TMP/cap.drag.witness.obj"
expect 0 'certified' -- "$CLI" solve "$CAP" "$TMP/cap.drag.constraints" -o "$TMP/cap.drag.out.obj"
expect 0 '^injective' -- "$CLI" check "$CAP" "$TMP/cap.drag.constraints" "$TMP/cap.drag.out.obj"
"$TOOL" constraints "$CAP" "$TMP/cap.ref.obj" drag 3 "$TMP/cap.drag2.constraints" >/dev/null || ko "drag constraints again"
cmp -s "$TMP/cap.drag.constraints" "$TMP/cap.drag2.constraints" && cmp -s "$TMP/cap.drag.witness.obj" "$TMP/cap.drag2.witness.obj" ||
  ko "drag, seed 3, drew another case the second time"

# A corpus built in another directory has the same constraint files: the comment line names the
# reference by its file name, not its path.
mkdir -p "$TMP/elsewhere" && cp "$TMP/cap.ref.obj" "$TMP/elsewhere/cap.ref.obj"
"$TOOL" constraints "$CAP" "$TMP/cap.ref.obj" perturb 5 "$TMP/here.constraints" >/dev/null || ko "perturb constraints"
"$TOOL" constraints "$CAP" "$TMP/elsewhere/cap.ref.obj" perturb 5 "$TMP/there.constraints" >/dev/null || ko "perturb constraints elsewhere"
if cmp -s "$TMP/here.constraints" "$TMP/there.constraints"; then ok "constraint files independent of the reference's directory"
else ko "constraint files differ with the reference in another directory: $(head -1 "$TMP/there.constraints")"; fi

# The reference does not depend on the BLAS's thread count the environment asks for: the saddle
# twice subdivided (21k vertices) is factored supernodally, through the BLAS, where a threaded
# OpenBLAS on 1 and on 2 threads gives two different layouts.
"$TOOL" subdivide "$SRC/examples/data/saddle.obj" 2 "$TMP/saddle2.off" >/dev/null || ko "subdivide saddle.obj"
OPENBLAS_NUM_THREADS=1 "$TOOL" reference "$TMP/saddle2.off" "$TMP/saddle2.ref1.obj" >/dev/null || ko "reference, 1 BLAS thread"
OPENBLAS_NUM_THREADS=3 "$TOOL" reference "$TMP/saddle2.off" "$TMP/saddle2.ref3.obj" >/dev/null || ko "reference, 3 BLAS threads"
if cmp -s "$TMP/saddle2.ref1.obj" "$TMP/saddle2.ref3.obj"; then ok "reference independent of OPENBLAS_NUM_THREADS"
else ko "the reference of the subdivided saddle differs with OPENBLAS_NUM_THREADS=1 and 3"; fi

summary corpus_tool_test
