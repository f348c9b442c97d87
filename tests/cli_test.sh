#!/usr/bin/env bash
# End-to-end tests of the injective-param CLI: verdicts of `check` on hand-made layouts, and a
# batch of malformed inputs that must each give one clear `error:` line and exit code 1 (never a
# crash, a hang or another code). Usage: cli_test.sh PATH/TO/injective-param SOURCE_DIR
set -u
CLI=$(realpath "$1")
SRC=$(realpath "$2")
DATA=$SRC/tests/data
EX=$SRC/examples/data
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
cd "$TMP" || exit 1  # a command that writes where it should not writes here, not into the tree
source "$SRC/tests/expect.sh"

# bad NAME PATTERN FILE-CONTENT: `info` on a file with that content must be an input error.
bad_mesh() {
  local name=$1 pattern=$2
  printf '%b' "$3" >"$TMP/$name"
  expect 1 "^error: .*$pattern" -- "$CLI" tutte "$TMP/$name" -o "$TMP/out.obj"
}
bad_constraints() {
  local pattern=$1
  printf '%b' "$2" >"$TMP/c.txt"
  expect 1 "^error: .*$pattern" -- "$CLI" check "$DATA/grid.obj" "$TMP/c.txt" "$DATA/grid_valid.obj"
}

# --- verdicts of check on layouts written by hand ---
expect 0 "^injective" -- "$CLI" check "$DATA/grid.obj" "$EX/no_constraints.txt" "$DATA/grid_valid.obj"
expect 0 "^injective" -- "$CLI" check "$DATA/grid.obj" "$DATA/grid_exact.constraints" "$DATA/grid_valid.obj"
expect 2 "NOT injective.*flipped" -- "$CLI" check "$DATA/grid.obj" "$EX/no_constraints.txt" "$DATA/grid_flipped.obj"
expect 2 "NOT injective.*boundary intersection" -- "$CLI" check "$DATA/strip.obj" "$EX/no_constraints.txt" "$DATA/strip_overlap.obj"
expect 2 "constraint" -- "$CLI" check "$DATA/grid.obj" "$DATA/grid_off.constraints" "$DATA/grid_valid.obj"
expect 0 '"injective": ?true' -- "$CLI" check "$DATA/grid.obj" "$DATA/grid_exact.constraints" "$DATA/grid_valid.obj" --json
expect 2 '"flipped": ?[1-9]' -- "$CLI" check "$DATA/grid.obj" "$EX/no_constraints.txt" "$DATA/grid_flipped.obj" --json

# --- info, tutte, help ---
expect 0 "disk: yes" -- "$CLI" info "$EX/saddle.obj"
expect 0 "usable by solve: yes" -- "$CLI" info "$EX/saddle.obj"
mkdir "$TMP/folder"
expect 1 "^error: cannot open '.*folder': is a directory" -- "$CLI" info "$TMP/folder"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 4 2\n' >"$TMP/flat.obj"
expect 0 "usable by solve: no — .*zero 3D area" -- "$CLI" info "$TMP/flat.obj"
expect 0 "usage: injective-param" -- "$CLI" --help
for c in info tutte check; do expect 0 "usage: injective-param $c" -- "$CLI" $c --help; done
for c in solve info tutte check; do expect 0 "usage: injective-param $c" -- "$CLI" help $c; done
expect 1 "^error: help takes one command name" -- "$CLI" help frobnicate
expect 0 "wrote" -- "$CLI" tutte "$EX/wavy_disk.ply" -o "$TMP/wavy.obj"
expect 0 "^injective" -- "$CLI" check "$EX/wavy_disk.ply" "$EX/no_constraints.txt" "$TMP/wavy.obj"
cp "$DATA/grid.obj" "$TMP/input.obj"
expect 1 "^error: .*is the input file" -- "$CLI" tutte "$TMP/input.obj" -o "$TMP/input.obj"
cmp -s "$DATA/grid.obj" "$TMP/input.obj" && ok || ko "input overwritten"

# --- solve ---
expect 0 "^success: certified" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/s.obj" --report "$TMP/s.json" --svg "$TMP/s.svg"
expect 0 "^injective" -- "$CLI" check "$EX/saddle.obj" "$EX/saddle.constraints" "$TMP/s.obj"
expect 0 '"success": true' -- cat "$TMP/s.json"
expect 0 "<svg" -- head -c 200 "$TMP/s.svg"
expect 0 "^usage: injective-param solve" -- "$CLI" solve --help
# Same bits whatever the thread count: CHOLMOD's OpenMP loops capped to one thread, then not.
OMP_THREAD_LIMIT=1 OMP_NUM_THREADS=1 "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/t1.obj" --quiet >/dev/null 2>&1
OMP_NUM_THREADS=4 "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/t4.obj" --quiet >/dev/null 2>&1
cmp -s "$TMP/t1.obj" "$TMP/s.obj" && cmp -s "$TMP/t4.obj" "$TMP/s.obj" && ok ||
  ko "solve gives other bits with another thread count"
# The same on a mesh whose factorizations are supernodal (BLAS and CHOLMOD's OpenMP loops; the
# saddle's are simplicial): a 100×100 grid, 10k vertices, three constraints.
python3 - "$TMP" <<'PY'
import math, sys
n = 100
with open(sys.argv[1] + "/big.obj", "w") as f:
    for j in range(n):
        for i in range(n):
            x, y = i / (n - 1), j / (n - 1)
            f.write(f"v {x:.6f} {y:.6f} {0.2 * math.sin(3 * x) * math.cos(2 * y):.6f}\n")
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i + 1
            f.write(f"f {a} {a + 1} {a + n + 1}\nf {a} {a + n + 1} {a + n}\n")
with open(sys.argv[1] + "/big.constraints", "w") as f:
    f.write(f"{20 * n + 20} 0.25 0.2\n{70 * n + 30} 0.2 0.75\n{50 * n + 80} 0.9 0.45\n")
PY
OMP_THREAD_LIMIT=1 OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 "$CLI" solve "$TMP/big.obj" "$TMP/big.constraints" -o "$TMP/b1.obj" --quiet >/dev/null 2>&1
expect 0 "^success: certified" -- env OMP_NUM_THREADS=4 OPENBLAS_NUM_THREADS=4 "$CLI" solve "$TMP/big.obj" "$TMP/big.constraints" -o "$TMP/b4.obj"
cmp -s "$TMP/b1.obj" "$TMP/b4.obj" && ok ||
  ko "solve gives other bits with another thread count (supernodal)"
# Attempts run one, two or three at a time end in the same layout: seven vertices of the bumpy
# square trade places (test_solve.cpp), which the jump leaves folded and a pull certifies.
cat >"$TMP/trade.txt" <<'TXT'
788 -0.17832215201515145 0.45640200524136393
840 -0.38592923114435934 -0.24715049924247653
1373 -0.84915718052268252 -0.31428653032936277
1694 -1.0814190991869512 -0.16227681461245691
1744 -1.2424927765845937 -0.11620016143882403
1837 -1.3967650188885852 -0.14637873515049149
1974 0.12666589917991472 0.22840011110437844
TXT
for t in 1 2 3; do
  expect 0 "^success: certified" -- "$CLI" solve "$EX/bumpy_square.obj" "$TMP/trade.txt" -o "$TMP/trade$t.obj" --report "$TMP/trade$t.json" --threads $t
done
grep -q '"stage": "pull"' "$TMP/trade1.json" && ok || ko "the trade was certified without a pull: it tests no concurrent attempts"
cmp -s "$TMP/trade1.obj" "$TMP/trade2.obj" && cmp -s "$TMP/trade1.obj" "$TMP/trade3.obj" && ok ||
  ko "solve gives other bits with attempts on other thread counts"
# Ctrl-C (or SIGTERM) stops a solve as the time limit does, and the files are still written: a
# 12×12 grid whose one free vertex has its six neighbours constrained mirrored (a clockwise
# link, so no layout exists and every attempt would be made), interrupted once the pulls run.
python3 - "$TMP" <<'PY'
import sys
n = 12
with open(sys.argv[1] + "/clockwise_link.obj", "w") as f:
    for j in range(n):
        for i in range(n):
            f.write(f"v {i} {j} {0.1 * ((i * j) % 3)}\n")
    for j in range(n - 1):
        for i in range(n - 1):
            a = j * n + i + 1
            f.write(f"f {a} {a + 1} {a + n + 1}\nf {a} {a + n + 1} {a + n}\n")
c = 5 * n + 5  # 0-based; its neighbours in this triangulation:
link = [c - 1, c + 1, c - n, c + n, c - n - 1, c + n + 1]
with open(sys.argv[1] + "/clockwise_link.constraints", "w") as f:
    for v in link:
        x, y = v % n, v // n
        f.write(f"{v} {2 * (c % n) - x} {y}\n")
PY
# Until the progress on stderr names an attempt: the pulls are running, the handlers installed.
wait_for_pulls() {
  for _ in $(seq 200); do grep -q "attempt [0-9]* of" "$TMP/stopped.err" 2>/dev/null && break; sleep 0.1; done
}
# Job control on (set -m): a script's background job would otherwise start with SIGINT ignored,
# which solve leaves ignored.
set -m
for signal in INT TERM; do
  rm -f "$TMP/stopped.obj" "$TMP/stopped.json" "$TMP/stopped.err"
  "$CLI" solve "$TMP/clockwise_link.obj" "$TMP/clockwise_link.constraints" -o "$TMP/stopped.obj" --report "$TMP/stopped.json" \
    >"$TMP/stopped.out" 2>"$TMP/stopped.err" &
  pid=$!
  wait_for_pulls
  kill -$signal $pid
  for _ in $(seq 100); do kill -0 $pid 2>/dev/null || break; sleep 0.1; done
  if kill -0 $pid 2>/dev/null; then
    kill -KILL $pid
    ko "SIG$signal did not stop the solve within 10 s"
  fi
  wait $pid
  rc=$?
  [ "$rc" -eq 2 ] && ok || ko "SIG$signal: exit $rc, expected 2 (stopped, not certified)"
  grep -q "stopping with the best layout so far" "$TMP/stopped.err" && ok || ko "SIG$signal: no notice on stderr"
  grep -q "^FAILED: stopped on request: " "$TMP/stopped.out" && ok || ko "SIG$signal: the summary does not say stopped on request"
  grep -q '"message": "stopped on request' "$TMP/stopped.json" && grep -q '"interruption": "stop_request"' "$TMP/stopped.json" &&
    ok || ko "SIG$signal: the report does not say stopped on request"
  expect 2 "^NOT injective" -- "$CLI" check "$TMP/clockwise_link.obj" "$TMP/clockwise_link.constraints" "$TMP/stopped.obj"
done
# --time-limit cuts the same solve short (it takes seconds in full), and the report says which of
# the two did.
expect 2 "^FAILED: time limit reached: " -- "$CLI" solve "$TMP/clockwise_link.obj" "$TMP/clockwise_link.constraints" \
  -o "$TMP/limited.obj" --report "$TMP/limited.json" --time-limit 0.05
grep -q '"interruption": "time_limit"' "$TMP/limited.json" && ok || ko "the report does not name the time limit"
# A second signal, of either kind, ends the program at once, whichever of solve()'s threads each
# lands on: both are sent while the process is stopped, so that the stop cannot finish between
# them (the default action ends it: 128 + 2 or 128 + 15, whichever was taken second).
"$CLI" solve "$TMP/clockwise_link.obj" "$TMP/clockwise_link.constraints" -o "$TMP/stopped.obj" >/dev/null 2>"$TMP/stopped.err" &
pid=$!
wait_for_pulls
kill -STOP $pid
kill -INT $pid
kill -TERM $pid
kill -CONT $pid
wait $pid
rc=$?
# With job control on, wait also returns when it sees the job stopped (128 + SIGSTOP) before
# the SIGCONT: then the job runs on, and the next wait has its end.
while [ "$rc" -eq 147 ]; do
  wait $pid
  rc=$?
done
[ "$rc" -eq 130 ] || [ "$rc" -eq 143 ] && ok || ko "SIGINT then SIGTERM: exit $rc, expected 130 or 143 (ended by the second signal)"
set +m
# Started with SIGINT ignored (a script's background job, job control off), solve leaves it
# ignored; SIGTERM still stops it with the files written. One thread, and a short wait for a
# SIGINT that was not ignored to end it: the whole solve takes about 3 s on two.
"$CLI" solve "$TMP/clockwise_link.obj" "$TMP/clockwise_link.constraints" -o "$TMP/stopped.obj" --threads 1 \
  >"$TMP/stopped.out" 2>"$TMP/stopped.err" &
pid=$!
wait_for_pulls
kill -INT $pid
sleep 0.3
kill -0 $pid 2>/dev/null && ok || ko "an ignored SIGINT ended the solve"
kill -TERM $pid
wait $pid
rc=$?
[ "$rc" -eq 2 ] && grep -q "^FAILED: stopped on request: " "$TMP/stopped.out" && ok ||
  ko "SIGTERM after an ignored SIGINT: exit $rc, expected 2 and the summary"
expect 1 "^error: .*--threads must be 0 \(one per core\) to 256" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/a.obj" --threads -1
expect 1 "^error: .*--threads expects an integer" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/a.obj" --threads 2.5
expect 1 "^error: .*face 0.*clockwise.*\(vertex 0 on line 1, vertex 1 on line 2, vertex 38 on line 4\)$" -- bash -c "printf '0 0 0\n1 0 1\n# a comment\n38 1 0\n' >'$TMP/cw.txt'; '$CLI' solve '$EX/saddle.obj' '$TMP/cw.txt' -o '$TMP/cw.obj'"
# A constrained vertex of no face: its line is named, by solve and by check alike.
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nf 1 2 3\n' >"$TMP/iso.obj"
printf '# lone\n0 0 0\n\n3 1 1\n' >"$TMP/iso.txt"
expect 1 "^error: .*iso.txt:4: vertex 3 is constrained but belongs to no face" -- "$CLI" solve "$TMP/iso.obj" "$TMP/iso.txt" -o "$TMP/iso_out.obj"
expect 1 "^error: .*iso.txt:4: vertex 3 is constrained but belongs to no face" -- "$CLI" check "$TMP/iso.obj" "$TMP/iso.txt" "$TMP/iso.obj"
# solve refuses targets too close for double precision, naming the file; check verifies them.
printf '0 1 1\n38 1.0000000000000002 1\n' >"$TMP/ulp.txt"
expect 1 "^error: .*ulp.txt: the 2 constraint targets span only 2.22e-16" -- "$CLI" solve "$EX/saddle.obj" "$TMP/ulp.txt" -o "$TMP/u.obj"
expect 2 "^injective; .*residual .* over tolerance" -- "$CLI" check "$EX/saddle.obj" "$TMP/ulp.txt" "$TMP/s.obj"
# A face constrained clockwise: solve refuses it, naming the file; check verifies a layout that
# meets those targets (the saddle's layout mirrored, every face clockwise) and finds it not injective.
awk '/^vt /{printf "vt %.17g %s\n", -$2, $3; next} {print}' "$TMP/s.obj" >"$TMP/mirror.obj"
awk 'BEGIN {k = 0} /^vt /{if (k == 0 || k == 1 || k == 38) print k, $2, $3; k++}' "$TMP/mirror.obj" >"$TMP/cw_met.txt"
expect 1 "^error: .*cw_met.txt: .*face 0.*clockwise" -- "$CLI" solve "$EX/saddle.obj" "$TMP/cw_met.txt" -o "$TMP/cw.obj"
expect 2 "^NOT injective: [1-9][0-9]* flipped.*max constraint residual 0 " -- "$CLI" check "$EX/saddle.obj" "$TMP/cw_met.txt" "$TMP/mirror.obj"
expect 1 "^error: .*is the input file" -- "$CLI" solve "$TMP/input.obj" "$EX/no_constraints.txt" -o "$TMP/input.obj"
expect 1 "^error: .*two outputs" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/a.obj" --report "$TMP/a.obj"
# -o writes OBJ: a name promising OFF or PLY is refused before any work, and no file appears.
# An output that cannot be written in full (a full disk; here a file-size limit of 40 blocks, which
# the 5 KB report fits in and the 200 KB OBJ does not) leaves the others' old files, and creates none.
echo "old" >"$TMP/kept.json"
rm -f "$TMP/kept.obj" "$TMP/kept.svg"
(ulimit -f 40; "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/kept.obj" \
  --report "$TMP/kept.json" --svg "$TMP/kept.svg" >"$TMP/kept.out" 2>&1)
rc=$?
[ "$rc" -eq 1 ] && grep -q "^error: cannot write '$TMP/kept.obj': File too large" "$TMP/kept.out" && ok ||
  ko "a file too large to write: exit $rc, $(cat "$TMP/kept.out")"
[ "$(cat "$TMP/kept.json")" = "old" ] && [ ! -e "$TMP/kept.obj" ] && [ ! -e "$TMP/kept.svg" ] && ok ||
  ko "an output that could not be written left another replaced or created"
[ -z "$(ls -A "$TMP" | grep '^\.injective-param-.*\.tmp$')" ] && ok || ko "a temporary file was left behind"
expect 1 "^error: -o writes an OBJ file .*'$TMP/a.OFF' is named as off; name it .obj" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/a.OFF"
expect 1 "^error: -o writes an OBJ file .*named as ply" -- "$CLI" tutte "$EX/saddle.obj" -o "$TMP/a.ply"
if [ ! -e "$TMP/a.OFF" ] && [ ! -e "$TMP/a.ply" ]; then ok; else ko "a refused -o name was written"; fi
expect 1 "^error: .*--time-limit" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/a.obj" --time-limit -3
expect 1 "^error: .*--time-limit expects a number, got '0x10'" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/a.obj" --time-limit 0x10
expect 0 "^success: certified" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/a.obj" --time-limit 1e300
expect 1 "^error: .*--sd-tolerance must not be negative" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/a.obj" --sd-tolerance -1e-5
expect 1 "^error: .*--sd-iterations expects an integer" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/a.obj" --sd-iterations 2.5
# Step 7's options reach step 7: no iteration with --sd-iterations 0, at most 2 with 2 (and a
# lower energy), more than by default without a tolerance; every result still certified.
for run in "z:--sd-iterations 0" "two:--sd-iterations 2" "long:--sd-tolerance 0 --sd-iterations 300"; do
  # shellcheck disable=SC2086
  expect 0 "^success: certified" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/${run%%:*}.obj" --report "$TMP/${run%%:*}.json" ${run#*:}
done
expect 0 "^ok$" -- python3 - "$TMP" <<'PY'
import json, sys
def step7(name):
    r = json.load(open(f"{sys.argv[1]}/{name}.json"))
    return r["stages"][-1]["stage"], r["stages"][-1]["iterations"], r["energy"]
(s0, i0, e0), (s2, i2, e2), (sd, idef, edef), (sl, il, el) = map(step7, ["z", "two", "s", "long"])
assert {s0, s2, sd, sl} == {"sd_optimizer"}, (s0, s2, sd, sl)
assert i0 == 0 and 0 < i2 <= 2 and e2 < e0, (i0, i2, e0, e2)
assert il > idef and el < e0, (il, idef, el, e0)
print("ok")
PY
# Progress at most twice a second, also while failing attempts change stage many times a second
# (the grid's fifth target far outside: 95 attempts, on one thread 1.6-2.7 s on the machines we
# run on; 163 lines in 1.7 s before). A machine fast enough to finish within a second would
# show no line either way.
printf '0 0 0\n2 1 0\n6 0 1\n8 1 1\n4 100 100\n' >"$TMP/far.txt"
"$CLI" solve "$DATA/grid.obj" "$TMP/far.txt" -o "$TMP/far.obj" --threads 1 >"$TMP/far.out" 2>"$TMP/far.err"
expect 0 "^ok$" -- python3 - "$TMP" <<'PY'
import re, sys
tmp = sys.argv[1]
seconds = float(re.search(r"^([0-9.]+) s;", open(tmp + "/far.out").read(), re.M).group(1))
lines = [l for l in open(tmp + "/far.err") if l.startswith("[")]
assert len(lines) <= 2 * seconds + 1, (len(lines), seconds)
assert seconds < 1.2 or lines, seconds  # a run that long reports
print("ok")
PY
# One file under two spellings is still one file; an output that cannot be written is refused
# before the solve, not after it; a repeated option is an error, not "the last one wins".
expect 1 "^error: .*same file, given for two outputs" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/a.obj" --report "$TMP/./a.obj"
expect 1 "^error: cannot write .*nodir/r.json.*does not exist" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/r.obj" --report "$TMP/nodir/r.json"
[ ! -e "$TMP/r.obj" ] && ok || ko "r.obj written before a refused output"
expect 1 "^error: cannot write .*is a directory" -- "$CLI" tutte "$EX/saddle.obj" -o "$TMP"
expect 1 "^error: option --output is given twice" -- "$CLI" tutte "$EX/saddle.obj" -o "$TMP/x1.obj" -o "$TMP/x2.obj"
# An output that is a link is written through it; one that is no regular file (a FIFO here,
# /dev/null for root) is written into, not replaced.
ln -s "$TMP/linked.obj" "$TMP/link.obj"
expect 0 "wrote" -- "$CLI" tutte "$EX/saddle.obj" -o "$TMP/link.obj"
[ -L "$TMP/link.obj" ] && [ -s "$TMP/linked.obj" ] && ok || ko "symbolic link replaced"
# The shell holds the FIFO open for reading (fd 3) before the write, so there is no race; the
# grid's OBJ fits in the pipe's buffer, then 2 s of reading collects it.
mkfifo "$TMP/fifo"
exec 3<>"$TMP/fifo"
expect 0 "wrote" -- "$CLI" tutte "$DATA/grid.obj" -o "$TMP/fifo"
timeout 2 cat <&3 >"$TMP/from_fifo"
exec 3>&-
[ -p "$TMP/fifo" ] && grep -q '^vt ' "$TMP/from_fifo" && ok || ko "FIFO replaced or not written"
expect 1 "^error: cannot write .*fifo.*no process reads" -- "$CLI" tutte "$DATA/grid.obj" -o "$TMP/fifo"
expect 0 '"success": true' -- bash -c "'$CLI' solve '$EX/saddle.obj' '$EX/saddle.constraints' -o '$TMP/p.obj' --report /dev/stdout --quiet | cat"
expect 0 "wrote" -- "$CLI" tutte "$EX/saddle.obj" -o /dev/null
[ -c /dev/null ] && ok || ko "/dev/null replaced"
# A file written over keeps its mode (the new one is renamed into place).
printf 'old\n' >"$TMP/private.obj"
chmod 600 "$TMP/private.obj"
expect 0 "wrote" -- "$CLI" tutte "$DATA/grid.obj" -o "$TMP/private.obj"
[ "$(stat -c %a "$TMP/private.obj")" = 600 ] && grep -q '^vt ' "$TMP/private.obj" && ok || ko "mode of a rewritten file changed"
# A link to a file not written yet is the file it names, for the two-outputs check too.
ln -s "$TMP/target.obj" "$TMP/dangling.json"
expect 1 "^error: .*same file, given for two outputs" -- "$CLI" solve "$EX/saddle.obj" "$EX/saddle.constraints" -o "$TMP/target.obj" --report "$TMP/dangling.json"
# A constraint on a vertex of no face is refused; unconstrained, such a vertex gets (0, 0).
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 9 9 9\nf 1 2 3\n' >"$TMP/iso.obj"
expect 1 "^error: .*vertex 3 is constrained but belongs to no face" -- bash -c "printf '3 7 7\n' >'$TMP/iso.txt'; '$CLI' solve '$TMP/iso.obj' '$TMP/iso.txt' -o '$TMP/iso_out.obj'"
expect 0 "^success" -- bash -c "printf '0 4 4\n1 6 4\n' >'$TMP/iso2.txt'; '$CLI' solve '$TMP/iso.obj' '$TMP/iso2.txt' -o '$TMP/iso_out.obj'"
expect 0 "^vt 0 0$" -- sed -n 8p "$TMP/iso_out.obj"
expect 1 "^error: .*vertex 3 is constrained but belongs to no face" -- "$CLI" check "$TMP/iso.obj" "$TMP/iso.txt" "$TMP/iso_out.obj"

# --- usage errors ---
expect 1 "^error: unknown command" -- "$CLI" frobnicate
expect 1 "^error: unknown option" -- "$CLI" info "$EX/saddle.obj" --bogus
expect 1 "^error: .*needs a value" -- "$CLI" tutte "$EX/saddle.obj" -o
expect 1 "^error: tutte expects" -- "$CLI" tutte "$EX/saddle.obj"
expect 1 "^error: check expects" -- "$CLI" check "$DATA/grid.obj"
expect 1 "^error: .*--tolerance expects a number" -- "$CLI" check "$DATA/grid.obj" "$EX/no_constraints.txt" "$DATA/grid_valid.obj" --tolerance abc
expect 1 "^error: .*--weights" -- "$CLI" tutte "$EX/saddle.obj" -o "$TMP/x.obj" --weights cotan

# --- malformed meshes ---
expect 1 "^error: cannot open .*missing.obj" -- "$CLI" info "$TMP/missing.obj"
expect 1 "^error: .*" -- "$CLI" info "$TMP"
bad_mesh unknown.stl "format|extension" "solid x\n"
bad_mesh parse.obj ":2:" "v 0 0 0\nv 1 zero 0\nv 0 1 0\nf 1 2 3\n"
bad_mesh nan.obj "(:2:|vertex 1).*(NaN|nan|finite)" "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n"
bad_mesh inf.off "(:4:|vertex 1).*(inf|finite)" "OFF\n3 1 0\n0 0 0\ninf 0 0\n0 1 0\n3 0 1 2\n"
bad_mesh range.obj ":4:.*out of range" "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n"
bad_mesh empty.obj "no (faces|vertices)" "# nothing here\n"
bad_mesh novert.obj "no faces" "v 0 0 0\nv 1 0 0\n"
bad_mesh truncated.off "(expected|end)" "OFF\n4 2 0\n0 0 0\n1 0 0\n"
bad_mesh badheader.ply "(ply|header|format)" "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nend_heade\n"
bad_mesh garbage.ply "(ply|header|format)" "\x01\x02\x03\x04binary garbage\xff\xfe\n"
bad_mesh repeated.obj "repeat" "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 1 2\n"
bad_mesh nonmanifold.obj "non-manifold edge" "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n"
bad_mesh bowtie.obj "non-manifold vertex.*vertex 0" "v 0 0 0\nv 1 0 0\nv 0 1 0\nv -1 0 0\nv 0 -1 0\nf 1 2 3\nf 1 4 5\n"
bad_mesh closed.obj "no boundary.*Euler characteristic 2" "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 2 3 4\nf 1 4 3\n"
bad_mesh twoparts.obj "2 connected components" "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 0 0\nv 6 0 0\nv 5 1 0\nf 1 2 3\nf 4 5 6\n"
bad_mesh zeroarea.obj "zero 3D area, to rounding.*face 1" "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 2 0 0\nf 1 2 3\nf 1 4 2\n"
bad_mesh orient.obj "opposite orientation" "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nf 1 2 3\nf 1 2 4\n"
bad_mesh lowest.obj ":4: relative vertex index -9223372036854775808" "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9223372036854775808\nv 1 1 0\n"
bad_mesh huge.obj "vertex 1 has a coordinate beyond the supported range" "v 0 0 0\nv 1e160 0 0\nv 0 1e160 0\nf 1 2 3\n"

# --- malformed constraints ---
expect 1 "^error: cannot open" -- "$CLI" check "$DATA/grid.obj" "$TMP/none.txt" "$DATA/grid_valid.obj"
bad_constraints ":2:.*out of range" "0 0 0\n9 1 1\n"
bad_constraints ":1:" "zero 0 0\n"
bad_constraints ":1:" "3 0.5\n"
bad_constraints ":1:" "-1 0 0\n"
bad_constraints ":2:.*(finite|nan|inf)" "0 0 0\n4 nan 1\n"
bad_constraints "(lines? 1 and 3|:3:).*vertex 4|vertex 4.*(lines? 1 and 3|:3:)" "4 1 1\n0 0 0\n4 1 2\n"
bad_constraints "vertices 2 and 6" "2 0.5 0.5\n6 0.5 0.5\n"
expect 1 "^error: .*far.txt:2: target .* of vertex 8 is beyond the supported range" -- bash -c "printf '0 0 0\n8 1e155 1e155\n' >'$TMP/far.txt'; '$CLI' solve '$DATA/grid.obj' '$TMP/far.txt' -o '$TMP/far.obj'"

# --- malformed results ---
printf 'v 0 0 0\nvt 0 0\nvt 1 1\nf 1/1 1/2 1/1\n' >"$TMP/r.obj"
expect 1 "^error: " -- "$CLI" check "$DATA/grid.obj" "$EX/no_constraints.txt" "$TMP/r.obj"
sed 's#^f \([0-9]*\)/\([0-9]*\) #f \1/1 #' "$DATA/grid_valid.obj" >"$TMP/seam.obj"
expect 1 "^error: .*seam" -- "$CLI" check "$DATA/grid.obj" "$EX/no_constraints.txt" "$TMP/seam.obj"
grep -v '^vt' "$DATA/grid.obj" >"$TMP/nouv.obj"
expect 1 "^error: .*(texture|UV|vt)" -- "$CLI" check "$DATA/grid.obj" "$EX/no_constraints.txt" "$TMP/nouv.obj"
expect 1 "^error: .*vertices" -- "$CLI" check "$DATA/grid.obj" "$EX/no_constraints.txt" "$DATA/strip_overlap.obj"
head -n -1 "$DATA/grid_valid.obj" >"$TMP/fewer.obj"
expect 1 "^error: .*faces differ.*: 7 faces against the mesh's 8" -- "$CLI" check "$DATA/grid.obj" "$EX/no_constraints.txt" "$TMP/fewer.obj"
# The first face that differs is named: turned over, or joining other vertices. The same faces
# listed in another order and from other corners are the same mesh.
sed 's#^f 2/2 3/3 6/6$#f 2/2 6/6 3/3#' "$DATA/grid_valid.obj" >"$TMP/turned.obj"
expect 1 "^error: .*faces differ.*: face 2 \(vertices 1 5 2\) is reversed from the mesh's" -- "$CLI" check "$DATA/grid.obj" "$EX/no_constraints.txt" "$TMP/turned.obj"
sed 's#^f 2/2 3/3 6/6$#f 2/2 3/3 7/7#' "$DATA/grid_valid.obj" >"$TMP/rewired.obj"
expect 1 "^error: .*faces differ.*: face 2 \(vertices 1 2 6\) is none of the mesh's" -- "$CLI" check "$DATA/grid.obj" "$EX/no_constraints.txt" "$TMP/rewired.obj"
sed 's#^f 2/2 3/3 6/6$#f 1/1 2/2 5/5#' "$DATA/grid_valid.obj" >"$TMP/twice.obj"
expect 1 "^error: .*faces differ.*: face 2 \(vertices 0 1 4\) repeats face 0" -- "$CLI" check "$DATA/grid.obj" "$EX/no_constraints.txt" "$TMP/twice.obj"
{ grep -v '^f ' "$DATA/grid_valid.obj"; grep '^f ' "$DATA/grid_valid.obj" | tac | awk '{print $1, $3, $4, $2}'; } >"$TMP/reordered.obj"
expect 0 "^injective" -- "$CLI" check "$DATA/grid.obj" "$EX/no_constraints.txt" "$TMP/reordered.obj"

# --- outputs through descriptors, links and limits ---
S_OBJ=$EX/saddle.obj
S_C=$EX/saddle.constraints
# -o /dev/stdout into a file: the OBJ alone (the summary goes to stderr), and check certifies it.
"$CLI" solve "$S_OBJ" "$S_C" -o /dev/stdout >"$TMP/stdout.obj" 2>"$TMP/stdout.err"
"$CLI" check "$S_OBJ" "$S_C" "$TMP/stdout.obj" >/dev/null 2>&1 && grep -q '^success: certified' "$TMP/stdout.err" && ok ||
  ko "-o /dev/stdout > file is not a clean OBJ with the summary on stderr"
# A signal after the solve, while the files are written (strace holds each rename back 1.5 s),
# ends the program once they all are, as that signal: exit 143, every file whole, no temporary
# file left. Skipped where strace cannot trace. (SIGTERM: a background job here ignores SIGINT.)
renames='?rename,?renameat,?renameat2'  # whichever this architecture's glibc calls
if command -v strace >/dev/null 2>&1 && command -v pgrep >/dev/null 2>&1 &&
  strace -f -o /dev/null -e trace=$renames -e inject=$renames:delay_enter=1 true >/dev/null 2>&1; then
  rm -f "$TMP/w.obj" "$TMP/w.json" "$TMP"/.injective-param-*.tmp
  strace -f -o /dev/null -e trace=$renames -e inject=$renames:delay_enter=1500000 \
    "$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/w.obj" --report "$TMP/w.json" >/dev/null 2>"$TMP/w.err" &
  tracer=$!
  for _ in $(seq 200); do ls "$TMP"/.injective-param-*.tmp >/dev/null 2>&1 && break; sleep 0.05; done
  kill -TERM "$(pgrep -P $tracer)"
  wait $tracer
  rc=$?
  [ "$rc" -eq 143 ] && grep -q "quitting once the files are written" "$TMP/w.err" &&
    "$CLI" check "$S_OBJ" "$S_C" "$TMP/w.obj" >/dev/null 2>&1 && python3 -m json.tool "$TMP/w.json" >/dev/null &&
    ! ls "$TMP"/.injective-param-*.tmp >/dev/null 2>&1 && ok ||
    ko "SIGTERM while the files are written: exit $rc (want 143), files whole, no temporary left"
else
  skip "SIGTERM while the files are written (no strace here that can trace and delay renames, or no pgrep)"
fi
# "-" is standard output too, and --name=value is --name value; no file named "-" appears.
(cd "$TMP" && "$CLI" solve "$S_OBJ" "$S_C" --output=- --time-limit=1e300 >"$TMP/dash.obj" 2>"$TMP/dash.err")
"$CLI" check "$S_OBJ" "$S_C" "$TMP/dash.obj" >/dev/null 2>&1 && grep -q '^success: certified' "$TMP/dash.err" &&
  [ ! -e "$TMP/-" ] && ok || ko "-o - (as --output=-) is not standard output"
expect 1 "^error: option --quiet takes no value, got 'yes'" -- "$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/a.obj" --quiet=yes
expect 1 "^error: option --time-limit needs a value, got an empty one" -- "$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/a.obj" --time-limit=
expect 1 "^error: unknown option '--bogus'" -- "$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/a.obj" --bogus=3
# --report /dev/stdout >> log: appended, nothing the log held is lost.
printf 'KEEP THIS LINE\n' >"$TMP/log.txt"
"$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/r1.obj" --report /dev/stdout --quiet >>"$TMP/log.txt" 2>/dev/null
head -1 "$TMP/log.txt" | grep -q '^KEEP THIS LINE$' && grep -q '"success": true' "$TMP/log.txt" && ok ||
  ko "--report /dev/stdout >> log truncated the log"
# Through a symbolic link: the link stays a link, to the new content.
printf 'old\n' >"$TMP/target.obj"
ln -s target.obj "$TMP/to-target.obj"
"$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/to-target.obj" --quiet >/dev/null 2>&1
[ -L "$TMP/to-target.obj" ] && "$CLI" check "$S_OBJ" "$S_C" "$TMP/target.obj" >/dev/null 2>&1 && ok || ko "writing through a link"
# A write that fails (file-size limit) leaves the old file, through a link too, and no temporary.
printf 'old\n' >"$TMP/target.obj"
expect 1 "^error: cannot write '.*to-target.obj': File too large" -- bash -c "ulimit -f 1; exec '$CLI' solve '$S_OBJ' '$S_C' -o '$TMP/to-target.obj' --quiet"
# Under a small address-space limit (ulimit -v) the program ends, whatever it manages to do:
# OpenBLAS's threads, failing to allocate, once held up its exit forever (100-150 MB here).
for kb in 100000 150000 200000; do
  (ulimit -v $kb; timeout -k 2 20 "$CLI" info "$S_OBJ" >/dev/null 2>&1)
  rc=$?
  [ "$rc" -ne 124 ] && [ "$rc" -ne 137 ] && ok || ko "info under ulimit -v $kb did not end within 20 s"
done
[ "$(cat "$TMP/target.obj")" = old ] && [ -L "$TMP/to-target.obj" ] && ! ls -a "$TMP" | grep -q '\.tmp$' && ok ||
  ko "a failed write through a link damaged its target or left a temporary file"
# Names near NAME_MAX: 250 bytes are written; 256 are refused before the solve.
long=$(printf 'a%.0s' $(seq 246)).obj
expect 0 "^success" -- "$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/$long"
expect 1 "^error: cannot write .*File name too long" -- "$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/a$long$long"
# An option's value must be one: not another option, not empty.
expect 1 "^error: option --time-limit expects a number within double's range, got '1e309'" -- "$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/e.obj" --time-limit 1e309
expect 1 "^error: option -o needs a value, got the option '--quiet'" -- "$CLI" solve "$S_OBJ" "$S_C" -o --quiet
expect 1 "^error: option -o needs a value, got the option '--time-limit=60'" -- "$CLI" solve "$S_OBJ" "$S_C" -o --time-limit=60
expect 1 "^error: option --report needs a value, got an empty one" -- "$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/e.obj" --report ''

# A file that stdout is also redirected to is replaced, not appended to (only a descriptor's
# name, /dev/stdout or /dev/fd/N, writes through the descriptor).
"$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/both.obj" >>"$TMP/both.obj" 2>/dev/null
"$CLI" check "$S_OBJ" "$S_C" "$TMP/both.obj" >/dev/null 2>&1 && ok || ko "-o F >> F appended to F"
printf 'KEEP\n' >"$TMP/fd3.log"
"$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/fd3.obj" --report /dev/fd/3 --quiet 3>>"$TMP/fd3.log" >/dev/null 2>&1
head -1 "$TMP/fd3.log" | grep -q '^KEEP$' && grep -q '"success": true' "$TMP/fd3.log" && ok || ko "--report /dev/fd/3 3>>log"
# Silenced stdout stays silent: -o /dev/null >/dev/null puts nothing on stderr.
[ -z "$("$CLI" solve "$S_OBJ" "$S_C" -o /dev/null 2>&1 >/dev/null)" ] && ok || ko "summary moved to stderr for -o /dev/null"
expect 1 "^error: cannot write '/dev/stdout': standard output is closed" -- bash -c "exec '$CLI' solve '$S_OBJ' '$S_C' -o /dev/stdout >&-"
# Whatever a command prints on stdout is checked once flushed: lost output is an error, not exit 0.
expect 1 "^error: cannot write standard output: Bad file descriptor" -- bash -c "exec '$CLI' info '$S_OBJ' >&-"
if [ -w /dev/full ]; then
  expect 1 "^error: cannot write standard output: No space left on device" -- \
    bash -c "'$CLI' check '$S_OBJ' '$S_C' '$TMP/s.obj' --json 2>&1 >/dev/full"
  expect 1 "^error: cannot write standard output: No space left on device" -- \
    bash -c "'$CLI' --version 2>&1 >/dev/full"
else
  skip "a full disk as standard output: /dev/full is not writable here"
fi
# A non-blocking pipe as stdout: waited on, not cut at 64 KiB.
python3 - "$CLI" "$S_OBJ" "$S_C" "$TMP" <<'PY' && ok || ko "-o /dev/stdout into a non-blocking pipe"
import fcntl, os, subprocess, sys, time
cli, mesh, cons, tmp = sys.argv[1:]
r, w = os.pipe()
fcntl.fcntl(w, fcntl.F_SETFL, fcntl.fcntl(w, fcntl.F_GETFL) | os.O_NONBLOCK)
p = subprocess.Popen([cli, "solve", mesh, cons, "-o", "/dev/stdout", "--quiet"], stdout=w, stderr=subprocess.DEVNULL)
os.close(w)
time.sleep(1)
data = b"".join(iter(lambda: os.read(r, 1 << 16), b""))
open(tmp + "/nonblocking.obj", "wb").write(data)
sys.exit(p.wait() != 0 or subprocess.call([cli, "check", mesh, cons, tmp + "/nonblocking.obj"], stdout=subprocess.DEVNULL) != 0)
PY
# A link through a missing directory and "..": the kernel cannot follow it, nor do we.
mkdir "$TMP/q"
ln -s nodir/../qt.obj "$TMP/q/l.obj"
expect 1 "^error: cannot write '.*q/l.obj': No such file or directory" -- "$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/q/l.obj"
# As root: a rewritten file keeps its owner, and loses set-id bits rather than gaining root's.
if [ "$(id -u)" = 0 ] && id nobody >/dev/null 2>&1; then
  printf 'old\n' >"$TMP/owned.obj"
  chown nobody "$TMP/owned.obj" && chmod 4754 "$TMP/owned.obj"
  "$CLI" solve "$S_OBJ" "$S_C" -o "$TMP/owned.obj" --quiet >/dev/null 2>&1
  [ "$(stat -c '%U %a' "$TMP/owned.obj")" = "nobody 754" ] && ok || ko "owner or mode of a rewritten file: $(stat -c '%U %a' "$TMP/owned.obj")"
else
  skip "the owner and set-id bits of a rewritten file: needs root and a user 'nobody'"
fi

# --- inputs that are not text, or not what they say ---
ln -s /dev/zero "$TMP/zero.obj"
expect 1 "^error: .*zero.obj:1: byte 0 is a NUL byte: this is not a text file" -- "$CLI" info "$TMP/zero.obj"
expect 1 "^error: /dev/zero:1: byte 0 is a NUL byte" -- "$CLI" solve "$S_OBJ" /dev/zero -o "$TMP/z.obj"
ln -s /dev/urandom "$TMP/random.ply"
expect 1 "^error: .*random.ply:1: not a PLY file" -- "$CLI" info "$TMP/random.ply"
bad_mesh upper.obj "mesh has no vertices; ignored lines with unknown keywords: 'F' \(1x\), 'V' \(3x\)" "V 0 0 0\nV 1 0 0\nV 0 1 0\nF 1 2 3\n"
bad_mesh control.obj ":2: .*'1\\\\x01' is not a number" "v 0 0 0\nv 1\x01 0 0\nv 0 1 0\nf 1 2 3\n"
bad_mesh twice.obj "face 2 \(repeats face 0\)" "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\nf 1 2 3\n"
printf 'ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n3 0 1 2\n3 1 3 2\n' >"$TMP/under.ply"
expect 0 "^warning: .*under.ply:15: content after the header's last element ignored" -- "$CLI" info "$TMP/under.ply"
bad_mesh format2.ply ":3: a second 'format' line" "ply\nformat ascii 1.0\nformat binary_little_endian 1.0\nend_header\n"
# After fan triangulation a face number counts triangles: the message says which file face it is.
bad_mesh quads.obj "first face 5 \(vertices 1, 7, 4\) \[the polygons were fan-triangulated: face 5 is cut from the file's face 3 \(line 12\)\]" "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\nv 3 0 0\nv 1.5 0 0\nf 1 2 3 4\nf 2 5 6 3\nf 5 7 6\nf 2 8 5\n"
printf 'ply\nformat ascii 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 2 0\n4 0 1 2 3\n3 1 4 2\n' >"$TMP/quad.ply"
printf '0 0 0\n1 0 1\n2 1 1\n' >"$TMP/quad_cw.txt"
expect 1 "^error: .*quad_cw.txt: .*face 0.*clockwise.*\[the polygons were fan-triangulated: face 0 is cut from the file's face 0 \(line 15\)\]" -- "$CLI" solve "$TMP/quad.ply" "$TMP/quad_cw.txt" -o "$TMP/quad_out.obj"
# The report keeps the reader's warnings: its faces are the triangles cut from the polygons.
"$CLI" solve "$TMP/quad.ply" "$EX/no_constraints.txt" -o "$TMP/quad_free.obj" --report "$TMP/quad_free.json" --quiet 2>/dev/null
grep -q '"warnings": \[[^]]*fan-triangulated' "$TMP/quad_free.json" && ok || ko "the report of a polygon mesh's solve has no fan-triangulation warning"
# check names the file's face too, verifying a layout that meets those targets (every face clockwise).
printf 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 2 0\nvt 0 0\nvt 0 1\nvt 1 1\nvt 1 0\nvt 2 2\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\nf 2/2 5/5 3/3\n' >"$TMP/quad_cw.obj"
expect 2 "^NOT injective: 3 flipped.*first: face 0.*\[the polygons were fan-triangulated: face 0 is cut from the file's face 0 \(line 15\)\]" -- "$CLI" check "$TMP/quad.ply" "$TMP/quad_cw.txt" "$TMP/quad_cw.obj"
bad_mesh prop2.ply ":5: property 'x' of element 'vertex' is declared twice" "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float x\nend_header\n"

summary cli_test
