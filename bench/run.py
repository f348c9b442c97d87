#!/usr/bin/env python3
"""Runs injective_param's benchmark: every case in its own process, every result re-certified.

    python3 bench/run.py [--subset smoke|full|scaling|all|heldout|feasible|sweep] [--time-limit S] [--jobs N]
                         [--cli PATH] [--ip-corpus PATH] [--corpus-dir DIR] [--out DIR]
                         [--build-corpus] [--filter REGEX] [--max-vertices N] [--solve-args ARGS]
                         [--update-readme]
    python3 bench/run.py --check-only RUN_DIR      re-certify the output files of an earlier run
    python3 bench/run.py --summarize RUN_DIR [--update-readme]
                                                   rewrite an earlier run's summary from its results

Per case: `injective-param solve MESH CONSTRAINTS -o out.obj --report report.json --svg out.svg
--time-limit S --quiet` (killed S + 30 s after its start if still running), peak memory from
os.wait4's ru_maxrss, then `injective-param check MESH CONSTRAINTS out.obj --json` in a separate
process. A case succeeds when both exit 0; when they disagree the case fails and the
disagreement is recorded and printed. A crash, a kill or a hang is a failure with its reason and
never stops the run. A certified scaling level under 60 s is solved --scaling-runs times (3) and
timed by its median run; every repeat must exit 0 and write the same out.obj, or the level's
row and the log say which did not (its runs are kept in <run>/repeats/CASE/K/).

Writes OUT/<run>/ (cases/<id>/{out.obj, report.json, check.json, solve.log, out.svg if failed},
results.csv, summary.json, summary.md, plots) and copies results.csv to OUT/latest.csv and the
summary and plots to OUT/. --update-readme also copies them to bench/latest/ (committed) and
rewrites the text between `<!-- bench:begin -->` and `<!-- bench:end -->` in bench/README.md
and README.md; with --subset feasible it rewrites only their `<!-- feasible:begin -->` ...
`<!-- feasible:end -->` sections (the held-out set's figures are never published).

Exit status: 0 when every case was certified, 3 when some case was not, 1 on a setup error.
"""

import argparse
import concurrent.futures
import csv
import datetime
import json
import math
import os
import platform
import re
import resource
import shlex
import shutil
import signal
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_plots  # noqa: E402
import make_corpus  # noqa: E402

REPO = make_corpus.REPO
STAGES = ["init", "similarity_fit", "scaffold", "move", "flip_removal", "remesh", "pull", "sd_optimizer"]
BUCKETS = [("<1k", 0, 1000), ("1k-10k", 1000, 10000), ("10k-100k", 10000, 100000), (">100k", 100000, math.inf)]
TARGET_SUCCESS = 0.998
TARGET_MEDIAN_S = 1.0
TARGET_SLOPE = 1.2
TARGET_LARGE_VERTICES, TARGET_LARGE_S = 100000, 10.0   # issue 3: under 10 s at 100k vertices
REPEAT_BELOW_S = 60.0   # scaling levels solved faster than this are timed --scaling-runs times
def marks(name):
    """The lines that enclose a generated section of a README."""
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
PUBLISH_DIR = REPO / "bench" / "latest"
FEASIBLE_PUBLISH_DIR = REPO / "bench" / "latest-feasible"  # the feasible set's: its sections are its own


def publish_dir(subset):
    """Where the published run that a run of `subset` is compared with keeps its files."""
    return FEASIBLE_PUBLISH_DIR if subset == "feasible" else PUBLISH_DIR

CASE_FIELDS = ["case_id", "set", "smoke", "source", "making", "disk_id", "level", "regime", "replicate", "seed", "detail",
               "vertices", "faces", "constraints"]
RESULT_FIELDS = (CASE_FIELDS +
                 ["success", "failure_kind", "failure_reason", "disagreement", "solve_exit", "solve_signal",
                  "check_exit", "solver_certified", "checker_certified", "killed", "stopped_by_time",
                  "time_limit", "timed_runs", "same_bits", "wall_seconds", "solver_seconds", "cpu_seconds", "check_seconds", "peak_rss_mb",
                  "flips_after_move", "remesh_rounds", "folded_constraints", "initial_energy", "reference_energy", "energy",
                  "energy_ratio", "witness_energy",
                  "checker_energy", "flipped", "degenerate", "boundary_intersections", "constraints_satisfied",
                  "max_relative_constraint_residual"]
                 + [f"t_{s}" for s in STAGES] + ["t_other"] + [f"it_{s}" for s in STAGES]
                 + ["out_obj", "disk_file", "constraints_file"])

_reference_energies = {}   # reference layout file -> its SD energy (None when check failed)
_reference_lock = threading.Lock()
_active = set()            # process groups of running children, killed on Ctrl-C
_active_lock = threading.Lock()


def log(message):
    print(message, flush=True)


# ---------------------------------------------------------------- processes

def run_process(command, log_path, timeout, rss_helper=None):
    """Runs command in its own session with stdout+stderr to log_path; SIGKILLs its process
    group after `timeout` seconds. Returns a dict: code (exit code, or -signal), wall, rss_mb,
    cpu (user + sys seconds, None if unknown), killed. With rss_helper (ip-peak-rss) the peak RSS
    is the command's own; without it, os.wait4's value is floored at this runner's size."""
    usage_file = Path(str(log_path) + ".rusage")
    if usage_file.exists():
        usage_file.unlink()
    full = ([str(rss_helper), str(usage_file)] if rss_helper else []) + [str(c) for c in command]
    with open(log_path, "wb") as out:
        started = time.monotonic()
        proc = subprocess.Popen(full, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)
        with _active_lock:
            _active.add(proc.pid)
        killed = threading.Event()

        def kill():
            killed.set()
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        timer = threading.Timer(timeout, kill)
        timer.daemon = True
        timer.start()
        try:
            while True:
                try:
                    _, status, usage = os.wait4(proc.pid, 0)
                    break
                except InterruptedError:
                    continue
        finally:
            timer.cancel()
            with _active_lock:
                _active.discard(proc.pid)
        wall = time.monotonic() - started
        proc.returncode = os.waitstatus_to_exitcode(status)   # already reaped; keep Popen from waiting again
    result = {"code": proc.returncode, "wall": wall, "rss_mb": usage.ru_maxrss / 1024.0,
              "cpu": usage.ru_utime + usage.ru_stime, "killed": killed.is_set()}
    if rss_helper:
        values = {}
        try:
            for token in usage_file.read_text().split():
                key, _, value = token.partition("=")
                values[key] = value
            usage_file.unlink()
        except OSError:
            pass
        if values:
            sig = int(values["signal"])
            result.update(code=-sig if sig else int(values["exit"]), rss_mb=int(values["maxrss_kb"]) / 1024.0,
                          cpu=float(values["user_s"]) + float(values["sys_s"]))
        else:   # the helper itself was killed (timeout): its numbers are lost
            result.update(rss_mb=None, cpu=None)
            if not killed.is_set() and proc.returncode == 127:
                result["code"] = 127
    return result


def kill_active():
    with _active_lock:
        for pid in list(_active):
            try:
                os.killpg(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass


def signal_name(code):
    try:
        return signal.Signals(-code).name
    except ValueError:
        return f"signal {-code}"


def last_lines(path, count=3, limit=400):
    try:
        lines = [line.strip() for line in Path(path).read_text(errors="replace").splitlines() if line.strip()]
    except OSError:
        return ""
    text = " | ".join(lines[-count:])
    return text[-limit:]


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def one_line(text, limit=300):
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def certificate_problem(cert):
    """What the checker objects to, in a few words."""
    if not cert:
        return "no certificate"
    parts = []
    for key in ("flipped", "degenerate", "boundary_intersections", "non_finite_vertices", "nested_loops"):
        if cert.get(key):
            parts.append(f"{key}={cert[key]}")
    if cert.get("simple_boundary") is False and "boundary_intersections" not in " ".join(parts):
        parts.append("boundary not simple")
    if cert.get("constraints_satisfied") is False:
        parts.append(f"constraints missed (worst relative residual {cert.get('max_relative_constraint_residual')})")
    return ", ".join(parts) or "not certified"


# ---------------------------------------------------------------- one case

def reference_energy(case, corpus_dir, run_dir, cli):
    """SD energy of the disk's reference layout (the unconstrained optimum ip-corpus computed with
    SCAF run to convergence), measured by `check` once per disk. It is the denominator of
    energy_ratio, so that the price of the constraints does not depend on how far the solver's own
    init runs (InitOptions::scaf_iterations)."""
    key = case.get("reference_file", "")
    if not key:
        return None
    with _reference_lock:
        if key in _reference_energies:
            return _reference_energies[key]
    empty = run_dir / "no.constraints"
    with _reference_lock:
        if not empty.exists():
            empty.write_text("# no constraints: the reference layout's own energy\n")
    energy = None
    try:
        proc = subprocess.run([str(cli), "check", str(corpus_dir / case["disk_file"]), str(empty),
                               str(corpus_dir / key), "--json"], capture_output=True, text=True, timeout=600)
        value = json.loads(proc.stdout).get("sd_energy") if proc.stdout.strip() else None
        energy = value if isinstance(value, (int, float)) and value > 0 else None
    except (subprocess.TimeoutExpired, ValueError, OSError):
        energy = None
    with _reference_lock:
        _reference_energies[key] = energy
    return energy


def witness_energy(case, corpus_dir, cli):
    """SD energy of the case's witness (the `twist` or `drag` regime's certified solution, beside its
    constraints), re-certified by `check` against the case's own constraints: the solver's result
    is compared with a layout known to meet them. None without a witness; a witness that fails
    the check is a corpus bug, reported as such (RuntimeError)."""
    constraints = corpus_dir / case["constraints_file"]
    witness = constraints.with_name(constraints.name.removesuffix(".constraints") + ".witness.obj")
    if not witness.exists():
        return None
    proc = subprocess.run([str(cli), "check", str(corpus_dir / case["disk_file"]), str(constraints), str(witness),
                           "--json"], capture_output=True, text=True, timeout=600)
    cert = json.loads(proc.stdout) if proc.stdout.strip() else {}
    if proc.returncode != 0 or not cert.get("success"):
        raise RuntimeError(f"the witness {witness} does not certify (check exit {proc.returncode})")
    return cert.get("sd_energy")


def stage_columns(stages):
    """The report's per-stage seconds and iterations, summed over a stage's runs (t_*, it_*), and
    the seconds of stages outside STAGES (t_other)."""
    totals, iterations, other = {}, {}, 0.0
    for st in stages:
        name, seconds = st.get("stage"), st.get("seconds") or 0.0
        if name in STAGES:
            totals[name] = totals.get(name, 0.0) + seconds
            iterations[name] = iterations.get(name, 0) + (st.get("iterations") or 0)
        else:
            other += seconds
    columns = {"t_other": round(other, 6) if other else ""}
    for s in STAGES:
        columns[f"t_{s}"] = round(totals[s], 6) if s in totals else ""
        columns[f"it_{s}"] = iterations.get(s, "")
    return columns


def process_columns(proc):
    """A solve process's measured columns, as run_process measured them."""
    return {"wall_seconds": round(proc["wall"], 4),
            "peak_rss_mb": "" if proc["rss_mb"] is None else round(proc["rss_mb"], 1),
            "cpu_seconds": "" if proc["cpu"] is None else round(proc["cpu"], 4)}


def solve_command(cli, mesh, constraints, case_dir, time_limit, solve_args):
    return [str(cli), "solve", str(mesh), str(constraints), "-o", str(case_dir / "out.obj"),
            "--report", str(case_dir / "report.json"), "--svg", str(case_dir / "out.svg"),
            "--time-limit", f"{time_limit:g}", "--quiet", *solve_args]


def run_case(case, corpus_dir, run_dir, cli, time_limit, grace, rss_helper, solve_args=()):
    case_dir = run_dir / "cases" / case["case_id"]
    if case_dir.exists():
        shutil.rmtree(case_dir)
    case_dir.mkdir(parents=True)
    mesh = corpus_dir / case["disk_file"]
    constraints = corpus_dir / case["constraints_file"]
    out_obj, report_path, svg = case_dir / "out.obj", case_dir / "report.json", case_dir / "out.svg"
    command = solve_command(cli, mesh, constraints, case_dir, time_limit, solve_args)
    (case_dir / "command.txt").write_text(shlex.join(command) + "\n")
    proc = run_process(command, case_dir / "solve.log", time_limit + grace, rss_helper)
    code, killed = proc["code"], proc["killed"]

    r = {k: case.get(k, "") for k in CASE_FIELDS}
    r.update(disk_file=case["disk_file"], constraints_file=case["constraints_file"], time_limit=time_limit,
             solve_exit=code if code >= 0 else "", solve_signal=signal_name(code) if code < 0 else "",
             killed=int(killed), **process_columns(proc),
             out_obj=str(out_obj.relative_to(run_dir)) if out_obj.exists() else "")
    report = load_json(report_path) if code in (0, 2) else None
    if report:
        stages = report.get("stages") or []
        r.update(stage_columns(stages))
        r["stopped_by_time"] = int(report.get("interruption") == "time_limit")
        r["solver_seconds"] = report.get("seconds", "")
        r["solver_certified"] = int(bool(report.get("success")))
        for key in ("flips_after_move", "remesh_rounds", "initial_energy", "energy"):
            r[key] = report.get(key, "")
        r["folded_constraints"] = " ".join(str(v) for v in report.get("folded_constraints", []))
        e, e0 = report.get("energy"), reference_energy(case, corpus_dir, run_dir, cli)
        r["reference_energy"] = "" if e0 is None else e0
        if isinstance(e, (int, float)) and e0:
            r["energy_ratio"] = e / e0
        w = witness_energy(case, corpus_dir, cli)
        r["witness_energy"] = "" if w is None else w

    cert = None
    if out_obj.exists():
        check_json = case_dir / "check.json"
        check_cmd = [str(cli), "check", str(mesh), str(constraints), str(out_obj), "--json"]
        started = time.monotonic()
        with open(check_json, "wb") as out:
            try:
                proc = subprocess.run(check_cmd, stdout=out, stderr=subprocess.PIPE,
                                      timeout=max(120.0, time_limit + grace), start_new_session=True)
                check_code, check_err = proc.returncode, proc.stderr.decode(errors="replace")
            except subprocess.TimeoutExpired:
                check_code, check_err = "timeout", "the checker did not finish"
        r["check_seconds"] = round(time.monotonic() - started, 4)
        r["check_exit"] = check_code
        cert = load_json(check_json)
        if cert:
            r["checker_certified"] = int(bool(cert.get("success")))
            r["checker_energy"] = cert.get("sd_energy", "")
            for key in ("flipped", "degenerate", "boundary_intersections", "max_relative_constraint_residual"):
                r[key] = cert.get(key, "")
            r["constraints_satisfied"] = int(bool(cert.get("constraints_satisfied")))
        elif check_code not in (0, 2):
            r["check_error"] = one_line(check_err)
    check_code = r.get("check_exit", "")

    # ---- verdict
    kind, reason, disagreement = "", "", []
    if killed:
        tail = last_lines(case_dir / "solve.log", 1)
        kind, reason = "timeout", (f"killed after {time_limit + grace:g} s: the solver ignored its "
                                   f"{time_limit:g} s time limit" + (f"; log: {tail}" if tail else ""))
    elif code < 0:
        tail = last_lines(case_dir / "solve.log")
        kind, reason = "crash", f"crashed: {signal_name(code)}" + (f"; log: {tail}" if tail else "")
    elif code == 1:
        kind, reason = "bad_input", f"solver exit 1 (bad input): {last_lines(case_dir / 'solve.log')}"
    elif code not in (0, 2):
        kind, reason = "crash", f"solver exit {code}: {last_lines(case_dir / 'solve.log')}"
    elif report is None:
        tail = last_lines(case_dir / "solve.log")
        kind, reason = "no_report", f"solver exit {code} but no readable report" + (f"; log: {tail}" if tail else "")
    elif not out_obj.exists():
        kind, reason = "no_output", f"solver exit {code} but no out.obj written"
    elif code == 2:
        message = one_line(report.get("message", "no message"))
        kind = "time_limit" if r.get("stopped_by_time") else "not_certified"
        reason = (f"time limit {time_limit:g} s reached: " if kind == "time_limit" else "") + message
        if check_code == 0:
            kind = "disagreement"
            disagreement.append("the solver exited 2 but the checker certifies its out.obj")
    if not kind:   # solver exit 0
        if check_code == 0:
            pass
        elif check_code == 2:
            kind = "disagreement"
            reason = f"the solver exited 0 but the checker rejects out.obj: {certificate_problem(cert)}"
            disagreement.append("solver certified, checker rejects")
        else:
            kind = "check_error"
            reason = f"the checker failed (exit {check_code}): {r.get('check_error', '')}"
    if report is not None and code in (0, 2) and bool(report.get("success")) != (code == 0):
        disagreement.append(f"the report says success={report.get('success')} but the solver exited {code}")
    if cert is not None and check_code in (0, 2) and bool(cert.get("success")) != (check_code == 0):
        disagreement.append(f"check --json says success={cert.get('success')} but check exited {check_code}")
    r["success"] = int(kind == "" and not disagreement)
    if disagreement and not kind:
        kind = "disagreement"
    if disagreement:
        reason = (reason + " " if reason else "") + "[DISAGREEMENT: " + "; ".join(disagreement) + "]"
    r["failure_kind"], r["failure_reason"], r["disagreement"] = kind, reason, int(bool(disagreement))
    r.pop("check_error", None)
    if r["success"] and svg.exists():
        svg.unlink()   # pictures are kept for failed cases only
    return {k: r.get(k, "") for k in RESULT_FIELDS}


MEDIAN_RUN_FIELDS = (["wall_seconds", "solver_seconds", "cpu_seconds", "peak_rss_mb"] + [f"t_{s}" for s in STAGES]
                     + ["t_other"] + [f"it_{s}" for s in STAGES])


def repeat_timing(r, case, corpus_dir, run_dir, cli, time_limit, grace, rss_helper, solve_args, runs):
    """Times the certified case r `runs` times in all: r's own run and runs - 1 more of the same
    solve, each into run_dir/repeats/CASE/K. Returns (r with the MEDIAN_RUN_FIELDS of the run of
    median solve time (the lower middle one of an even count), timed_runs and same_bits, problems).
    same_bits is 1 when every repeat exited 0 and wrote r's out.obj bit for bit (the layout r's
    check certified: the determinism the library promises), else 0, and `problems` says which
    repeat did not and how; the repeats' directories are then kept. A level that takes a fraction
    of a second varies by a quarter from one run to the next (scaling L1: 0.19 s in one benchmark
    run, 0.24 s in the next, with identical layouts), enough to move the fitted slope across its
    target."""
    first = (run_dir / r["out_obj"]).read_bytes()
    timed, problems = [{k: r[k] for k in MEDIAN_RUN_FIELDS}], []
    for k in range(2, runs + 1):
        case_dir = run_dir / "repeats" / case["case_id"] / str(k)
        case_dir.mkdir(parents=True, exist_ok=True)
        command = solve_command(cli, corpus_dir / case["disk_file"], corpus_dir / case["constraints_file"],
                                case_dir, time_limit, solve_args)
        proc = run_process(command, case_dir / "solve.log", time_limit + grace, rss_helper)
        report = load_json(case_dir / "report.json") if proc["code"] == 0 else None
        out = case_dir / "out.obj"
        if proc["code"] != 0:
            problems.append(f"repeat {k} exited {signal_name(proc['code']) if proc['code'] < 0 else proc['code']}"
                            + (" (killed)" if proc["killed"] else ""))
        elif not report or not out.exists():
            problems.append(f"repeat {k} left no report or no out.obj")
        elif out.read_bytes() != first:
            problems.append(f"repeat {k} wrote another out.obj")
        else:
            t = dict(process_columns(proc), solver_seconds=report.get("seconds", ""))
            t.update({k: v for k, v in stage_columns(report.get("stages") or []).items() if k in MEDIAN_RUN_FIELDS})
            timed.append(t)
    if not problems:
        shutil.rmtree(run_dir / "repeats" / case["case_id"])
    timed.sort(key=lambda t: num(t["solver_seconds"]) if num(t["solver_seconds"]) is not None else math.inf)
    return dict(r, **timed[(len(timed) - 1) // 2], timed_runs=len(timed), same_bits=int(not problems)), problems


# ---------------------------------------------------------------- statistics

def num(value):
    if value in ("", None):
        return None
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def case_time(r):
    """The time a case took: the solver's own total (report "seconds"), or, when the solver left no
    report (killed, crashed), the wall time until it ended."""
    t = num(r["solver_seconds"])
    return t if t is not None else num(r["wall_seconds"])


def median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def quantile(values, q):
    """The q-quantile of the values that are not None (linear between closest ranks), or None."""
    values = sorted(v for v in values if v is not None)
    if not values:
        return None
    position = q * (len(values) - 1)
    low = math.floor(position)
    high = min(low + 1, len(values) - 1)
    return values[low] + (position - low) * (values[high] - values[low])


def fold_arrangement_line(s):
    """The fold regime by arrangement (bench/README.md, regimes): one line, or none without fold cases."""
    parts = [f"{d} {b['certified']} of {b['cases']} certified"
             for d, b in (s.get("fold_by_arrangement") or {}).items()]
    return [f"Fold by arrangement: {', '.join(parts)}.", ""] if parts else []


def rate_block(rows):
    n, ok = len(rows), sum(1 for r in rows if r["success"])
    return {"cases": n, "certified": ok, "failed": n - ok, "success_rate": (ok / n) if n else None}


def loglog_interpolate(points, x):
    """(y, (x0, x1)) at x on the log–log polyline through points [(x, y)], x0 and x1 the points' x
    around it (both x when a point lies at x); None when no points bracket it."""
    points = sorted(points)
    for x0, y0 in points:
        if x0 == x:
            return y0, (x0, x0)
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        if x0 <= x <= x1 and x0 < x1:
            f = (math.log10(x) - math.log10(x0)) / (math.log10(x1) - math.log10(x0))
            return 10 ** (math.log10(y0) + f * (math.log10(y1) - math.log10(y0))), (x0, x1)
    return None


def fit_loglog(points):
    """Least squares of log10 t on log10 n: (slope, intercept), or None with < 2 points."""
    pts = [(math.log10(n), math.log10(t)) for n, t in points if n and t and n > 0 and t > 0]
    if len(pts) < 2 or len({x for x, _ in pts}) < 2:
        return None
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    slope = sum((x - mx) * (y - my) for x, y in pts) / sxx
    return slope, my - slope * mx


def machine_description():
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    mem = None
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                mem = round(int(line.split()[1]) / 1024 / 1024, 1)
    except OSError:
        pass
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"nproc": os.cpu_count(), "usable_cpus": usable, "cpu_model": cpu, "memory_gb": mem,
            "kernel": platform.release(), "python": platform.python_version(), "hostname": platform.node()}


def sha256(path):
    return make_corpus.sha256(path)


# Upper ends of the summary's classes of hardest-pair stretch (hardest_pair); the last is open.
STRETCH_CLASSES = (2, 4, 8, 16, 32)
# ... and of path crossings (path_crossings), for the corpus outside the similarity regime.
CROSSING_CLASSES = (1, 8, 16, 32)


def read_obj_uv(path):
    """The vt rows of an OBJ written with vt index = vertex index (a reference layout)."""
    uv = []
    with open(path) as f:
        for line in f:
            fields = line.split()
            if fields and fields[0] == "vt":
                uv.append((float(fields[1]), float(fields[2])))
    return uv


def read_targets(path):
    """{vertex: (u, v)} of a constraints file."""
    targets = {}
    with open(path) as f:
        for line in f:
            fields = line.split("#")[0].split()
            if len(fields) == 3:
                targets[int(fields[0])] = (float(fields[1]), float(fields[2]))
    return targets


def hardest_pair(reference, targets):
    """(a, b, stretch) for the pair of constrained vertices whose offset the targets change the
    most relative to their distance: after the least-squares similarity t ≈ c·r + d from the
    reference layout r onto the targets t (c complex), |(t_a - t_b) - c·(r_a - r_b)| /
    (s·|r_a - r_b|), in the units of the fitted layout: s = max(|c|, σ/2), σ = the targets' RMS
    spread about their centroid over the reference's, the floor the solver's own fit puts on its
    scale (SimilarityFitOptions::min_relative_scale), so that targets that do not follow the
    reference at all (c = 0) still measure. Unchanged by a similarity of either layout. (a, b, 0)
    up to rounding for two constraints, which a similarity meets exactly; None for fewer, and
    for what it cannot measure (a non-finite or shared reference point, targets all at one
    point). When the other targets keep their reference layout, a pair that trades places scores
    about 2; a close pair asked to end many times its distance apart scores far more."""
    ids = sorted(targets)
    if len(ids) < 2:
        return None
    r = [complex(*reference[v]) for v in ids]
    t = [complex(*targets[v]) for v in ids]
    if not all(math.isfinite(z.real) and math.isfinite(z.imag) for z in r + t):
        return None
    rc, tc = sum(r) / len(r), sum(t) / len(t)
    r_spread = sum(abs(x - rc) ** 2 for x in r)
    t_spread = sum(abs(y - tc) ** 2 for y in t)
    if not (r_spread > 0 and t_spread > 0):
        return None
    c = sum((y - tc) * (x - rc).conjugate() for x, y in zip(r, t)) / r_spread
    scale = max(abs(c), 0.5 * math.sqrt(t_spread / r_spread))
    best = None
    for j in range(len(ids)):
        for i in range(j):
            d = abs(r[i] - r[j])
            if d == 0:
                return None  # two constrained vertices at one reference point
            stretch = abs((t[i] - t[j]) - c * (r[i] - r[j])) / (scale * d)
            if best is None or stretch > best[2]:
                best = (ids[i], ids[j], stretch)
    return best if math.isfinite(best[2]) else None


def path_crossings(reference, targets):
    """How many pairs of constrained vertices the targets ask to pass each other: pairs whose
    straight paths from the reference layout to their targets cross at one point inside both
    (paths that touch, run along each other or share an end do not count). In the reference's
    frame, not a similarity's: a turned copy of the reference (the similarity regime) crosses
    paths by the dozen without asking any vertex to pass another, while the fitted frame of a
    reflected or permuted arrangement (fold) crosses the paths of targets that ask for no
    passing at all; the summary counts it outside the similarity regime only. None for what it
    cannot measure (a non-finite point)."""
    paths = [(reference[v], targets[v]) for v in sorted(targets)]
    if not all(math.isfinite(x) for path in paths for point in path for x in point):
        return None

    def orient(a, b, c):   # the sign of the turn a -> b -> c; 0 when c is a or b, exactly
        d = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        return (d > 0) - (d < 0)
    return sum(1 for j in range(len(paths)) for i in range(j)
               if orient(*paths[i], paths[j][0]) * orient(*paths[i], paths[j][1]) < 0
               and orient(*paths[j], paths[i][0]) * orient(*paths[j], paths[i][1]) < 0)


def target_measures(corpus, corpus_dir):
    """{case_id: {"pair": hardest pair in words or None, "stretch": its stretch, "crossings":
    path_crossings}} for every corpus case whose reference layout and constraints can be read
    (no pair and stretch 0 with one constraint; a measure it cannot take is None); one read of
    each disk's reference layout."""
    layouts, out = {}, {}
    for r in corpus:
        if not r.get("disk_file") or not r.get("constraints_file"):
            continue
        reference = corpus_dir / (str(Path(r["disk_file"]).with_suffix("")) + ".ref.obj")
        try:
            if reference not in layouts:
                layouts[reference] = read_obj_uv(reference)
            targets = read_targets(corpus_dir / r["constraints_file"])
            if any(v < 0 or v >= len(layouts[reference]) for v in targets):
                continue
            pair = hardest_pair(layouts[reference], targets)
            crossings = path_crossings(layouts[reference], targets)
        except (OSError, ValueError, IndexError, ArithmeticError):
            continue
        measured = {"pair": None, "stretch": None, "crossings": crossings}
        if pair is None and len(targets) < 2:
            measured["stretch"] = 0.0
        elif pair is not None:
            a, b, stretch = pair
            measured.update(pair=f"{a} and {b}: {stretch:.1f}× their distance", stretch=stretch)
        out[r["case_id"]] = measured
    return out


def certified(r):
    return num(r.get("success")) == 1


def same_work(r, old):
    """Whether two runs of a case did the same work: certified both times with the same energy and
    the same iterations at every stage (so that their times differ only by the machine)."""
    return (certified(r) and certified(old) and num(r.get("energy")) == num(old.get("energy"))
            and all(num(r.get(f"it_{s}")) == num(old.get(f"it_{s}")) for s in STAGES))


def against_previous(rows, previous):
    """The run compared with the previous published one (`previous`: its rows and provenance), on the
    cases both ran: which changed verdict, and the time ratio of those that did the same work."""
    old_rows, old_info = previous
    old = {r["case_id"]: r for r in old_rows}
    # The same case: a rebuilt corpus may give an id to another case.
    both = [r for r in rows if r["case_id"] in old and all(
        str(r.get(k, "")) == str(old[r["case_id"]].get(k, "")) for k in ("seed", "vertices", "faces", "constraints"))]
    same = [r for r in both if same_work(r, old[r["case_id"]])]
    ratios = [case_time(r) / case_time(old[r["case_id"]]) for r in same
              if case_time(r) and case_time(old[r["case_id"]])]
    return {"git_commit": old_info.get("git_commit"), "date": old_info.get("date"),
            "cases_in_both": len(both), "same_work": len(same), "timed": len(ratios),
            "time_ratio": {"median": median(ratios), "p10": quantile(ratios, 0.1), "p90": quantile(ratios, 0.9)},
            "newly_certified": [r["case_id"] for r in both if certified(r) and not certified(old[r["case_id"]])],
            "no_longer_certified": [r["case_id"] for r in both if not certified(r) and certified(old[r["case_id"]])],
            "method": "same work: certified both times, same energy, same iterations at every stage; "
                      "time ratio: this run's solve time over the previous run's, over those cases"}


def summarize(rows, info, previous=None):
    for r in rows:
        r["success"] = int(r["success"])
    corpus = [r for r in rows if r["set"] == "corpus"]
    scaling_rows = [r for r in rows if r["set"] == "scaling"]
    summary = dict(info)
    summary["overall"] = rate_block(rows)
    summary["corpus"] = rate_block(corpus)
    summary["scaling_set"] = rate_block(scaling_rows)
    summary["by_regime"] = {g: rate_block([r for r in corpus if r["regime"] == g])
                            for g in make_corpus.REGIMES + make_corpus.FEASIBLE_REGIMES
                            if any(r["regime"] == g for r in corpus)}
    # fold's two arrangements ask very different things (a reflection against a trade of places).
    summary["fold_by_arrangement"] = {d: rate_block([r for r in corpus if r["regime"] == "fold" and r["detail"] == d])
                                      for d in ("mirror", "swap")
                                      if any(r["regime"] == "fold" and r["detail"] == d for r in corpus)}
    summary["by_making"] = {g: rate_block([r for r in corpus if r["making"] == g]) for g in ("as_is", "patch", "cut")
                            if any(r["making"] == g for r in corpus)}
    summary["failure_kinds"] = {}
    for r in rows:
        if not r["success"]:
            summary["failure_kinds"][r["failure_kind"]] = summary["failure_kinds"].get(r["failure_kind"], 0) + 1
    buckets = {}
    for name, lo, hi in BUCKETS:
        sel = [r for r in corpus if lo <= int(r["vertices"]) < hi]
        buckets[name] = {"cases": len(sel),
                         "median_solver_seconds": median(case_time(r) for r in sel),
                         "median_wall_seconds": median(num(r["wall_seconds"]) for r in sel),
                         "median_solver_seconds_certified": median(num(r["solver_seconds"]) for r in sel if r["success"]),
                         "max_solver_seconds": max((case_time(r) or 0 for r in sel), default=None),
                         "median_peak_rss_mb": median(num(r["peak_rss_mb"]) for r in sel)}
    summary["time_by_size"] = buckets
    summary["energy_ratio_median_by_regime"] = {
        g: median(num(r["energy_ratio"]) for r in corpus if r["regime"] == g and r["success"])
        for g in summary["by_regime"]}
    # The feasible set: each certified result against its case's known solution.
    against = [(num(r["energy"]), num(r.get("witness_energy"))) for r in corpus if r["success"]]
    against = [(e, w) for e, w in against if e is not None and w]
    summary["witness"] = {"cases": len(against), "at_most_witness": sum(e <= w for e, w in against),
                          "median_energy_ratio": median(e / w for e, w in against)}
    # scaling: every level whose solve finished (certified or not) has a meaningful time
    finished = [r for r in scaling_rows if num(r["solver_seconds"]) is not None and r["failure_kind"] not in
                ("timeout", "crash", "time_limit")]
    fit = fit_loglog([(int(r["vertices"]), num(r["solver_seconds"])) for r in finished])
    wall_fit = fit_loglog([(int(r["vertices"]), num(r["wall_seconds"])) for r in finished])
    summary["scaling"] = {
        "levels": [{"case_id": r["case_id"], "level": r["level"], "vertices": int(r["vertices"]),
                    "certified": bool(r["success"]), "solver_seconds": num(r["solver_seconds"]),
                    "wall_seconds": num(r["wall_seconds"]), "peak_rss_mb": num(r["peak_rss_mb"]),
                    "stage_seconds": {s: num(r[f"t_{s}"]) for s in STAGES},
                    "stage_iterations": {s: num(r.get(f"it_{s}")) for s in STAGES},
                    "timed_runs": int(num(r.get("timed_runs")) or 1),
                    "same_bits": None if r.get("same_bits") in ("", None) else bool(int(r["same_bits"]))}
                   for r in scaling_rows],
        "fit_points": len(finished),
        "slope": fit[0] if fit else None, "intercept": fit[1] if fit else None,
        "wall_slope": wall_fit[0] if wall_fit else None,
        "method": ("least squares of log10(solver seconds) on log10(vertices) over the levels whose solve "
                   f"finished; a certified level under {REPEAT_BELOW_S:g} s is solved --scaling-runs times and "
                   "its median run counts")}
    summary["not_reproduced"] = [lv["case_id"] for lv in summary["scaling"]["levels"] if lv["same_bits"] is False]
    # Issue 3's large-mesh target, between the two certified levels around it.
    large = loglog_interpolate([(int(r["vertices"]), num(r["solver_seconds"])) for r in finished
                                if int(r["success"]) and num(r["solver_seconds"])], TARGET_LARGE_VERTICES)
    upto10k = [case_time(r) for r in corpus if int(r["vertices"]) <= 10000]
    med10k = median(upto10k)
    succ = summary["corpus"]["success_rate"]
    summary["targets"] = {
        "success_rate": {"target": f">= {100 * TARGET_SUCCESS:.1f}% of the full corpus", "value": succ,
                         "met": None if succ is None or not summary.get("full_corpus") else succ >= TARGET_SUCCESS},
        "median_seconds_up_to_10k_vertices": {"target": f"< {TARGET_MEDIAN_S:g} s", "value": med10k,
                                               "cases": len([v for v in upto10k if v is not None]),
                                               "met": None if med10k is None else med10k < TARGET_MEDIAN_S},
        "scaling_slope": {"target": f"< {TARGET_SLOPE:g}", "value": summary["scaling"]["slope"],
                          "met": None if fit is None else fit[0] < TARGET_SLOPE},
        "seconds_at_100k_vertices": {"target": f"< {TARGET_LARGE_S:g} s (issue 3)",
                                     "value": large[0] if large else None,
                                     "between_levels": list(large[1]) if large else None,
                                     "method": "log–log interpolation between the certified scaling levels "
                                               f"around {TARGET_LARGE_VERTICES} vertices",
                                     "met": None if large is None else large[0] < TARGET_LARGE_S}}
    corpus_dir = Path(info.get("corpus_dir", "."))
    measures = target_measures(corpus, corpus_dir)

    def crossings_apply(r):   # path crossings mean nothing for a similarity (path_crossings)
        return r["regime"] != "similarity"

    def hardest(r):
        m = measures.get(r["case_id"], {})
        stretch = m.get("stretch")
        return {"hardest_pair": m.get("pair"), "stretch": None if stretch is None else round(stretch, 2),
                "path_crossings": m.get("crossings") if crossings_apply(r) else None}
    summary["failures"] = [{"case_id": r["case_id"], "set": r["set"], "regime": r["regime"], "making": r["making"],
                            "vertices": int(r["vertices"]), "constraints": int(r["constraints"]),
                            "kind": r["failure_kind"], "reason": r["failure_reason"],
                            "folded_constraints": [int(v) for v in str(r.get("folded_constraints") or "").split()],
                            **hardest(r)}
                           for r in rows if not r["success"]]
    def by_classes(rows_measured, key, upper_ends):
        value = {r["case_id"]: measures.get(r["case_id"], {}).get(key) for r in rows_measured}
        classes = []
        for lo, hi in zip((0,) + upper_ends, upper_ends + (None,)):
            sel = [r for r in rows_measured if value[r["case_id"]] is not None and lo <= value[r["case_id"]]
                   and (hi is None or value[r["case_id"]] < hi)]
            classes.append({"from": lo, "below": hi, **rate_block(sel)})
        return {"classes": classes, "unmeasured": sum(1 for v in value.values() if v is None)}
    summary["by_stretch"] = by_classes(corpus, "stretch", STRETCH_CLASSES)
    summary["by_crossings"] = by_classes([r for r in corpus if crossings_apply(r)], "crossings", CROSSING_CLASSES)
    summary["disagreements"] = [{"case_id": r["case_id"], "reason": r["failure_reason"]}
                                for r in rows if int(r["disagreement"] or 0)]
    summary["against_previous"] = against_previous(rows, previous) if previous else None
    return summary


# ---------------------------------------------------------------- reports

def pct(v):
    return "—" if v is None else f"{100 * v:.1f}%"


def secs(v):
    return "—" if v is None else (f"{v:.3g} s" if v < 100 else f"{v:.0f} s")


def met(flag):
    return {True: "met", False: "**missed**", None: "not measured"}[flag]


# The subsets that are not the benchmark: their figures stay in their run directory (whose, and
# the bench/README.md section that says so), and their summaries give no targets.
KEPT_IN_RUN_DIRECTORY = {"heldout": ("the held-out set's", "Held-out set"), "sweep": ("the sweep's", "Sweep")}
# Nor is the feasible set, though --update-readme gives it sections of its own.
NOT_THE_BENCHMARK = set(KEPT_IN_RUN_DIRECTORY) | {"feasible"}


def headline(s):
    t = s["targets"]
    # The targets are the benchmark's: a held-out, sweep or feasible run reports its figures only,
    # and has no scaling set to fit a slope on.
    benchmark = s.get("subset") not in NOT_THE_BENCHMARK

    def target(text, flag):
        return f" (target {text}: {met(flag)})" if benchmark else ""

    lines = [f"- success: {pct(s['corpus']['success_rate'])} of {s['corpus']['cases']} corpus cases certified"
             + target(f"≥ {100 * TARGET_SUCCESS:g}%", t["success_rate"]["met"]) if s["corpus"]["cases"] else
             "- success: no corpus cases in this run",
             f"- median solve time up to 10k vertices: {secs(t['median_seconds_up_to_10k_vertices']['value'])}"
             + target(f"< {TARGET_MEDIAN_S:g} s", t["median_seconds_up_to_10k_vertices"]["met"])]
    if benchmark:
        lines.append(f"- scaling: log–log slope of solve time against vertex count "
                     f"{'—' if t['scaling_slope']['value'] is None else format(t['scaling_slope']['value'], '.3f')}"
                     + target(f"< {TARGET_SLOPE:g}", t["scaling_slope"]["met"]))
    large = t.get("seconds_at_100k_vertices")
    if large and large["value"] is not None:
        lo, hi = large["between_levels"]
        where = (f"the scaling level of {lo} vertices" if lo == hi else
                 f"interpolated log–log between the scaling levels of {lo} and {hi} vertices")
        lines.append(f"- 100k vertices: {secs(large['value'])}, {where} "
                     f"(issue 3's target < {TARGET_LARGE_S:g} s: {met(large['met'])})")
    elif large and s["scaling_set"]["cases"]:
        lines.append(f"- 100k vertices: — (no certified scaling levels on both sides of {TARGET_LARGE_VERTICES}; "
                     f"issue 3's target < {TARGET_LARGE_S:g} s: {met(None)})")
    if s["scaling_set"]["cases"]:
        repeated = [lv for lv in s["scaling"]["levels"] if lv.get("timed_runs", 1) > 1]
        differ = s.get("not_reproduced", [])
        tail = ""
        if repeated:
            tail += f"; {len(repeated)} timed as the median of repeated solves" + (
                "" if differ else ", which wrote the same bits")
        if differ:
            tail += f"; **repeated solves that did not reproduce the first: {', '.join(differ)}**"
        lines.append(f"- scaling set: {s['scaling_set']['certified']}/{s['scaling_set']['cases']} levels certified"
                     + tail)
    lines.append(f"- failures: {s['overall']['failed']}"
                 + (" (" + ", ".join(f"{k}: {v}" for k, v in sorted(s["failure_kinds"].items())) + ")"
                    if s["failure_kinds"] else "")
                 + (f"; **{len(s['disagreements'])} solver/checker disagreement(s)**" if s["disagreements"] else
                    "; solver and checker agree on every case"))
    return lines


def provenance(s):
    m = s["machine"]
    return (f"Produced by `{s['command']}` on {s['date']} — {m['cpu_model']}, {m['nproc']} CPU(s), "
            f"{m['memory_gb']} GB, Linux {m['kernel']}; commit `{s['git_commit']}`; "
            f"{'one case at a time (the solver itself runs its attempts on every CPU)' if s['jobs'] == 1 else str(s['jobs']) + ' cases in parallel (timings less reliable)'}, "
            f"time limit {s['time_limit']:g} s per case (scaling {s['scaling_time_limit']:g} s).")


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return out


def scaling_stage_table(s):
    """Where the scaling levels' time goes, under its caption: seconds (iterations) of each stage
    that took at least 1% of some level's solve time."""
    levels = s["scaling"]["levels"]
    stages = [st for st in STAGES if any((lv["stage_seconds"].get(st) or 0) >= 0.01 * (lv["solver_seconds"] or math.inf)
                                         for lv in levels)]

    def cell(lv, st):
        t, it = lv["stage_seconds"].get(st), lv.get("stage_iterations", {}).get(st)
        if t is None:
            return "—"
        return secs(t) + ("" if it is None else f" ({it:.0f})")
    caption = ("Seconds (iterations) per stage at each level of the scaling set (stages under 1% of every "
               "level's time left out); attempts that run at once overlap, so a row's stages can add up to "
               "more than its solve time:")
    return [caption, ""] + table(["level", "vertices", "solve time"] + stages,
                 [[lv["level"], lv["vertices"], secs(lv["solver_seconds"])] + [cell(lv, st) for st in stages]
                  for lv in levels])


def timed_runs_cell(level):
    runs = level.get("timed_runs", 1)
    if runs <= 1 and level.get("same_bits") is not False:
        return "1"
    bits = "same bits" if level.get("same_bits") else "**a repeat did not reproduce it** (see the run log)"
    return f"median of {runs}, {bits}"


def comparison_line(s):
    """The run against the previous published one, in a sentence (empty when there is none)."""
    a = s.get("against_previous")
    if not a or not a["cases_in_both"]:
        return []
    t = a["time_ratio"]
    text = (f"Against the previous published run (commit `{(a['git_commit'] or '?')[:7]}`, {a['date']}): of the "
            f"{a['cases_in_both']} cases both ran, {a['same_work']} did the same work (certified both times with "
            "the same energy and the same iterations at every stage)")
    if t["median"] is not None:
        timed = "" if a["timed"] == a["same_work"] else f" ({a['timed']} with both times)"
        text += (f"; their solve time this run / then{timed}: median {t['median']:.2f}, "
                 f"10th–90th percentile {t['p10']:.2f}–{t['p90']:.2f}")
    changed = []
    if a["newly_certified"]:
        changed.append("certified now, not then: " + ", ".join(a["newly_certified"]))
    if a["no_longer_certified"]:
        changed.append("certified then, not now: " + ", ".join(a["no_longer_certified"]))
    return [text + ("; " + "; ".join(changed) if changed else "; no case changed verdict") + "."]


def measure_table(block, intro, column, unmeasured, counts=False):
    """Success by classes of a measure of the targets (by_stretch, by_crossings), after `intro`;
    a count's classes are named by their first and last values."""
    if not block:
        return []

    def name(c):
        if c["below"] is None:
            return f"≥ {c['from']:g}"
        if counts:
            return f"{c['from']}" if c["below"] == c["from"] + 1 else f"{c['from']}–{c['below'] - 1}"
        return f"{c['from']:g}–{c['below']:g}"
    lines = []
    if any(c["cases"] for c in block["classes"]):
        lines += [intro, ""]
        lines += table([column, "cases", "certified", "success"],
                       [[name(c), c["cases"], c["certified"], pct(c["success_rate"])]
                        for c in block["classes"] if c["cases"]])
        lines.append("")
    if block["unmeasured"]:
        lines += [f"{block['unmeasured']} corpus case(s) have no measured {unmeasured} (no readable reference "
                  "layout or constraints, or targets it cannot measure).", ""]
    return lines


def stretch_table(s):
    """Success by the stretch of each case's hardest pair (hardest_pair), with what it means."""
    return measure_table(
        s.get("by_stretch"),
        "How hard the targets are, by the stretch of each case's *hardest pair*: of all pairs of constrained "
        "vertices, the one whose offset the targets change the most relative to the pair's distance in the "
        "disk's reference layout, after the similarity that best maps that layout onto the targets and in "
        "the units of that fitted layout. When the other targets keep their reference layout, a pair that "
        "trades places scores about 2; a close pair asked to end many times its distance apart scores far "
        "more. It measures how much the targets ask, not whether a layout meets them.",
        "hardest-pair stretch", "stretch")


def crossings_table(s):
    """Success by path crossings (path_crossings), outside the similarity regime, with what it means."""
    return measure_table(
        s.get("by_crossings"),
        "How often the targets ask constrained vertices to pass each other, by *path crossings*: the pairs "
        "of constrained vertices whose straight paths from the disk's reference layout to their targets "
        "cross. Every regime but `similarity`, whose targets are a turned copy of the reference: there the "
        "paths cross by the dozen without asking any vertex to pass another. A mirror's paths run side by "
        "side and cross none; a swap's from none to dozens. Like the stretch, it measures how much the "
        "targets ask, not whether a layout meets them.",
        "path crossings", "path crossings", counts=True)


def summary_markdown(s, plot_prefix="", failures_limit=None):
    lines = [f"Subset `{s['subset']}`: {s['overall']['cases']} cases. " + provenance(s), ""]
    lines += headline(s) + [""]
    comparison = comparison_line(s)
    lines += comparison + [""] * len(comparison)
    if s.get("witness", {}).get("cases"):
        w = s["witness"]
        lines += [f"Against each case's witness (a layout known to meet its targets): the certified result's SD "
                  f"energy is at most the witness's in {w['at_most_witness']} of {w['cases']} cases; median "
                  f"ratio result / witness {w['median_energy_ratio']:.3g}.", ""]
    if s["by_regime"]:
        lines += table(["regime", "cases", "certified", "success", "median energy ratio (result / reference)"],
                       [[g, b["cases"], b["certified"], pct(b["success_rate"]),
                         "—" if s["energy_ratio_median_by_regime"].get(g) is None
                         else f"{s['energy_ratio_median_by_regime'][g]:.3g}"]
                        for g, b in s["by_regime"].items()]) + [""]
        lines += fold_arrangement_line(s)
        lines += table(["disk making", "cases", "certified", "success"],
                       [[g, b["cases"], b["certified"], pct(b["success_rate"])] for g, b in s["by_making"].items()]) + [""]
        lines += stretch_table(s)
        lines += crossings_table(s)
        lines += table(["vertices", "cases", "median solve time", "median wall time", "max solve time", "median peak RSS"],
                       [[name, b["cases"], secs(b["median_solver_seconds"]), secs(b["median_wall_seconds"]),
                         secs(b["max_solver_seconds"]),
                         "—" if b["median_peak_rss_mb"] is None else f"{b['median_peak_rss_mb']:.0f} MB"]
                        for name, b in s["time_by_size"].items() if b["cases"]]) + [""]
    if s["scaling"]["levels"]:
        lines += table(["level", "vertices", "certified", "solve time", "wall time", "peak RSS", "timed runs"],
                       [[lv["level"], lv["vertices"], "yes" if lv["certified"] else "no", secs(lv["solver_seconds"]),
                         secs(lv["wall_seconds"]),
                         "—" if lv["peak_rss_mb"] is None else f"{lv['peak_rss_mb']:.0f} MB",
                         timed_runs_cell(lv)]
                        for lv in s["scaling"]["levels"]]) + [""]
        lines += scaling_stage_table(s) + [""]
    if plot_prefix is not None:
        lines += [f"![time against vertex count per stage]({plot_prefix}time_vs_vertices.svg)", "",
                  f"![success rate by regime and disk making]({plot_prefix}success_by_regime.svg)", ""]
        if s["scaling"]["levels"]:
            lines += [f"![scaling curve]({plot_prefix}scaling.svg)", ""]
    fails = s["failures"]
    if fails:
        shown = fails if failures_limit is None else fails[:failures_limit]
        lines += [f"Failures ({len(fails)}):", ""]
        folded = [f for f in fails if f.get("folded_constraints")]
        lines += [f"In {len(folded)} of the {len(fails)} failures the solver names the constrained vertices whose "
                  "fans hold flipped triangles of the mesh (column *folded constraints*; the reason says whether "
                  "they hold all of them): there the constrained vertices reached their targets only by folding "
                  "their neighbourhood.", ""]

        def listed(ids, k=6):
            return ", ".join(map(str, ids[:k])) + (f" (+{len(ids) - k})" if len(ids) > k else "")
        lines += table(["case", "vertices", "constraints", "kind", "hardest pair", "path crossings",
                        "folded constraints", "reason"],
                       [[f["case_id"], f["vertices"], f["constraints"], f["kind"], f.get("hardest_pair") or "",
                         "" if f.get("path_crossings") is None else f["path_crossings"],
                         listed(f.get("folded_constraints") or []), f["reason"].replace("|", "/")]
                        for f in shown])
        if len(shown) < len(fails):
            lines += ["", f"… and {len(fails) - len(shown)} more, all listed in `bench/latest/summary.md`."]
        lines.append("")
    else:
        lines += ["No failures.", ""]
    return "\n".join(lines)


def write_plots(rows, summary, directory):
    plot_rows = []
    for r in rows:
        pr = {"case_id": r["case_id"], "vertices": int(r["vertices"]), "success": bool(r["success"]),
              "solver_seconds": num(r["solver_seconds"])}
        for s in STAGES:
            pr[f"t_{s}"] = num(r[f"t_{s}"])
        plot_rows.append(pr)
    corpus_rows = [p for p, r in zip(plot_rows, rows) if r["set"] == "corpus"] or plot_rows
    title_tail = f"({summary['subset']}, {summary['date'][:10]}, {summary['git_commit'][:12]})"
    (directory / "time_vs_vertices.svg").write_text(
        bench_plots.time_vs_vertices(corpus_rows, STAGES, f"Time per stage against vertex count {title_tail}"))
    groups = [("regime", [(g, b["certified"], b["cases"]) for g, b in summary["by_regime"].items()]),
              ("disk making", [(g, b["certified"], b["cases"]) for g, b in summary["by_making"].items()])]
    if summary["scaling_set"]["cases"]:
        groups.append(("scaling", [("levels", summary["scaling_set"]["certified"], summary["scaling_set"]["cases"])]))
    groups = [g for g in groups if g[1]]
    (directory / "success_by_regime.svg").write_text(
        bench_plots.success_by_group(groups, f"Certified cases {title_tail}"))
    sc = summary["scaling"]
    if sc["levels"]:
        points = [(lv["vertices"], lv["solver_seconds"], lv["certified"]) for lv in sc["levels"]
                  if lv["solver_seconds"]]
        stage_points = {s: [(lv["vertices"], lv["stage_seconds"][s]) for lv in sc["levels"] if lv["stage_seconds"][s]]
                        for s in STAGES}
        stage_points = {k: v for k, v in stage_points.items() if v}
        fit = (sc["slope"], sc["intercept"]) if sc["slope"] is not None else None
        (directory / "scaling.svg").write_text(
            bench_plots.scaling(points, fit, stage_points, f"Scaling: nefertiti, Loop levels {title_tail}",
                                (TARGET_LARGE_VERTICES, TARGET_LARGE_S)))
    elif (directory / "scaling.svg").exists():
        (directory / "scaling.svg").unlink()


def write_csv(path, rows):
    tmp = path.with_suffix(".part")
    with open(tmp, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=RESULT_FIELDS, extrasaction="ignore")
        writer.writeheader()
        for r in rows:
            writer.writerow(r)
    tmp.replace(path)


def replace_between_markers(path, text, name="bench"):
    content = path.read_text()
    begin, end = marks(name)
    if begin not in content or end not in content:
        raise RuntimeError(f"{path} has no {begin} ... {end} section")
    head, rest = content.split(begin, 1)
    _, tail = rest.split(end, 1)
    path.write_text(head + begin + "\n" + text.rstrip() + "\n" + end + tail)


def refusal_to_publish(info):
    """Why the run described by `info` (run_info.json's fields) may not go into the READMEs, or None."""
    if info.get("subset") in KEPT_IN_RUN_DIRECTORY:
        whose, section = KEPT_IN_RUN_DIRECTORY[info["subset"]]
        return f"{whose} figures stay in its run directory (bench/README.md, {section})"
    if info.get("filter") or info.get("max_vertices") is not None:
        return "a run restricted by --filter or --max-vertices is not its whole subset"
    return None


def publish_files(run_dir, subset, names):
    """Copies the run's results.csv (as latest.csv) and the files `names` into publish_dir(subset),
    where the next run of the subset finds the one it follows; a name this run lacks is removed
    there. Returns that directory."""
    target = publish_dir(subset)
    target.mkdir(exist_ok=True)
    shutil.copyfile(run_dir / "results.csv", target / "latest.csv")
    for name in names:
        if (run_dir / name).exists():
            shutil.copyfile(run_dir / name, target / name)
        elif (target / name).exists():
            (target / name).unlink()
    return target


def update_readmes(summary, run_dir):
    if summary["subset"] == "feasible":   # its own sections; bench/latest/ stays the benchmark's
        note = "*Generated by `bench/run.py --subset feasible --update-readme` — do not edit by hand.*"
        replace_between_markers(REPO / "bench" / "README.md", "\n".join(
            [note, "", summary_markdown(summary, plot_prefix=None, failures_limit=40)]), "feasible")
        lines = headline(summary)
        success, failures = lines[0], lines[-1]
        comparison = comparison_line(summary)
        replace_between_markers(REPO / "README.md", "\n".join(
            [note, "", f"Subset `feasible`, {summary['overall']['cases']} cases. " + provenance(summary), "",
             success, failures] + [""] * len(comparison) + comparison), "feasible")
        published = publish_files(run_dir, "feasible", ("summary.json",))
        log(f"updated the feasible sections of bench/README.md and README.md, and {published.relative_to(REPO)}/")
        return
    published = publish_files(run_dir, summary["subset"],
                              ("summary.md", "summary.json", "time_vs_vertices.svg", "success_by_regime.svg",
                               "scaling.svg"))
    note = ("*Generated by `bench/run.py --update-readme` — do not edit by hand; "
            "the files are in `bench/latest/`.*")
    bench_text = "\n".join([note, "", summary_markdown(summary, plot_prefix="latest/", failures_limit=40)])
    replace_between_markers(REPO / "bench" / "README.md", bench_text)
    stage_table = [""] + scaling_stage_table(summary) if summary["scaling"]["levels"] else []
    comparison = comparison_line(summary)
    main_text = "\n".join([note, "", f"Subset `{summary['subset']}`, {summary['overall']['cases']} cases. "
                           + provenance(summary), ""] + headline(summary)
        + [""] * len(comparison) + comparison + stage_table + [
        "", "Per-regime, per-size and scaling tables, the plots and every failure with its reason: "
        "[bench/README.md](bench/README.md#latest-results), "
        "[bench/latest/summary.md](bench/latest/summary.md).", "",
        "![time against vertex count per stage](bench/latest/time_vs_vertices.svg)"])
    replace_between_markers(REPO / "README.md", main_text)
    log(f"updated bench/README.md, README.md and {published.relative_to(REPO)}/")


def previous_run(run_dir, info, rows):
    """The published run before this one (publish_dir: bench/latest/, bench/latest-feasible/ for the
    feasible set), as (rows, provenance), or None: none when it started no earlier than this run
    (it is this run, or a later one) or shares no case with it.
    Kept in the run directory (previous.csv, previous.json) the first time, so that summarizing the
    run again, after it was published itself, still compares it with the run it followed."""
    kept_csv, kept_info = run_dir / "previous.csv", run_dir / "previous.json"
    if kept_csv.exists():
        with open(kept_csv) as f:
            return list(csv.DictReader(f)), load_json(kept_info) or {}
    published_dir = publish_dir(info.get("subset"))
    published = load_json(published_dir / "summary.json")
    if not published or not (published_dir / "latest.csv").exists():
        return None
    if not str(published.get("date") or "") < str(info.get("date") or ""):  # ISO 8601, one time zone
        return None
    with open(published_dir / "latest.csv") as f:
        published_rows = list(csv.DictReader(f))
    if not {r["case_id"] for r in published_rows} & {r["case_id"] for r in rows}:
        return None
    shutil.copyfile(published_dir / "latest.csv", kept_csv)
    kept = {k: published.get(k) for k in ("subset", "command", "date", "git_commit")}
    kept_info.write_text(json.dumps(kept, indent=2) + "\n")
    return published_rows, kept


def finish(rows, info, run_dir, out_dir, update_readme):
    summary = summarize(rows, info, previous_run(run_dir, info, rows))
    write_csv(run_dir / "results.csv", rows)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    write_plots(rows, summary, run_dir)
    (run_dir / "summary.md").write_text("# Benchmark summary\n\n" + summary_markdown(summary) + "\n")
    shutil.copyfile(run_dir / "results.csv", out_dir / "latest.csv")
    for name in ("summary.json", "summary.md", "time_vs_vertices.svg", "success_by_regime.svg", "scaling.svg"):
        if (run_dir / name).exists():
            shutil.copyfile(run_dir / name, out_dir / name)
        elif (out_dir / name).exists():
            (out_dir / name).unlink()
    latest = out_dir / "latest"
    if latest.is_symlink() or latest.exists():
        latest.unlink()
    try:
        latest.symlink_to(run_dir.name if run_dir.parent == out_dir else run_dir, target_is_directory=True)
    except OSError:
        pass
    if update_readme:
        update_readmes(summary, run_dir)
    return summary


# ---------------------------------------------------------------- check-only

def check_only(run_dir, cli_arg):
    run_dir = Path(run_dir).resolve()
    info = load_json(run_dir / "run_info.json")
    if not info:
        print(f"run.py: error: {run_dir} has no run_info.json", file=sys.stderr)
        return 1
    cli = Path(cli_arg).resolve() if cli_arg else Path(info["cli"])
    corpus_dir = Path(info["corpus_dir"])
    with open(run_dir / "results.csv") as f:
        rows = list(csv.DictReader(f))
    agree, problems = 0, []
    for r in rows:
        out = run_dir / r["out_obj"] if r["out_obj"] else None
        recorded = int(r["success"])
        if out is None or not out.exists():
            if recorded:
                problems.append(f"{r['case_id']}: recorded certified but has no out.obj")
            else:
                agree += 1
            continue
        proc = subprocess.run([str(cli), "check", str(corpus_dir / r["disk_file"]),
                               str(corpus_dir / r["constraints_file"]), str(out)],
                              capture_output=True, text=True)
        certified = proc.returncode == 0
        # a failed case may still hold a certified layout when the solver and checker disagreed
        expected = recorded or (r["check_exit"] == "0")
        if certified == bool(expected):
            agree += 1
        else:
            problems.append(f"{r['case_id']}: recorded success={recorded} check_exit={r['check_exit']}, "
                            f"re-check exit {proc.returncode}")
    log(f"re-checked {len(rows)} cases of {run_dir}: {agree} agree with the recorded verdicts")
    for p in problems:
        log("  MISMATCH " + p)
    return 0 if not problems else 3


def summarize_again(run_dir, out_dir, update_readme):
    info = load_json(run_dir / "run_info.json")
    if not info or not (run_dir / "results.csv").exists():
        print(f"run.py: error: {run_dir} has no run_info.json and results.csv", file=sys.stderr)
        return 1
    why = refusal_to_publish(info) if update_readme else None
    if why:
        print(f"run.py: error: --update-readme: {why}", file=sys.stderr)
        return 1
    with open(run_dir / "results.csv") as f:
        rows = list(csv.DictReader(f))
    # How long the run took is known only to the run itself: keep its figure.
    earlier = load_json(run_dir / "summary.json") or {}
    if "runner_seconds" in earlier:
        info["runner_seconds"] = earlier["runner_seconds"]
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = finish(rows, info, run_dir, out_dir, update_readme)
    for line in headline(summary):
        log(line)
    return 0


# ---------------------------------------------------------------- main

def find_rss_helper(args):
    if args.rss_helper:
        return make_corpus.find_tool(args.rss_helper, "ip-peak-rss")
    if args.ip_corpus and (Path(args.ip_corpus).parent / "ip-peak-rss").is_file():
        return (Path(args.ip_corpus).parent / "ip-peak-rss").resolve()
    try:
        return make_corpus.find_tool(None, "ip-peak-rss", "bench", args.cli_dir)
    except make_corpus.CorpusError:
        log("warning: ip-peak-rss not found (build it: cmake --build BUILD --target ip-peak-rss); peak RSS "
            "falls back to os.wait4, which cannot report less than this runner's own size")
        return None


def select(rows, subset):
    if subset == "smoke":
        return [r for r in rows if r["smoke"] == "1"]
    if subset == "full":
        return [r for r in rows if r["set"] == "corpus"]
    if subset == "scaling":
        return [r for r in rows if r["set"] == "scaling"]
    return rows


def ensure_corpus(args):
    corpus_dir = Path(args.corpus_dir).resolve()
    info = load_json(corpus_dir / "corpus_info.json")
    built = info.get("subset") if info else None
    manifest = corpus_dir / "manifest.csv"
    # The reference layouts are the library's own SCAF, so their last bits, and the targets drawn
    # from them, follow the ip-corpus build: a corpus another build made is made again.
    stale = False
    if built and not args.build_corpus:
        try:
            tool = make_corpus.find_tool(args.ip_corpus, "ip-corpus", "bench", args.cli_dir)
            stale = info.get("ip_corpus_sha256") != make_corpus.sha256(tool)
        except make_corpus.CorpusError:
            pass   # make_corpus.build says so, if it comes to building
    if stale:
        log(f"the corpus in {corpus_dir} was built by another ip-corpus (at {info.get('git_commit', '?')}): "
            "building it again with this one")
    if stale or args.build_corpus or not manifest.exists() or not built or not make_corpus.covers(built, args.subset):
        # The held-out, feasible and benchmark corpora are different sets of cases: building one
        # where another is would delete it.
        def kind(subset):
            return subset if subset in make_corpus.SEPARATE_DIRS else "benchmark"
        if built and kind(built) != kind(args.subset):
            raise make_corpus.CorpusError(
                f"{corpus_dir} holds the {kind(built)} corpus, not the {kind(args.subset)} one that --subset "
                f"{args.subset} needs: pass another --corpus-dir")
        need = args.subset
        if built and not args.build_corpus and built != "smoke" and not make_corpus.covers(args.subset, built):
            need = "all"   # keep what was there and add what is missing
        log(f"building the corpus ({need}) in {corpus_dir}")
        make_corpus.build(need, corpus_dir, args.ip_corpus, args.corpus_jobs, near=args.cli_dir)
        info = load_json(corpus_dir / "corpus_info.json")
    with open(manifest) as f:
        rows = list(csv.DictReader(f))
    return corpus_dir, info, rows


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--subset", choices=make_corpus.SUBSETS, default="smoke")
    p.add_argument("--time-limit", type=float, default=120.0, help="seconds per corpus case (default 120)")
    p.add_argument("--scaling-time-limit", type=float, default=900.0, help="seconds per scaling case (default 900)")
    p.add_argument("--scaling-runs", type=int, default=3,
                   help=f"solves of each certified scaling level under {REPEAT_BELOW_S:g} s, the median timed "
                        "(default 3); the repeats must write the same bits")
    p.add_argument("--kill-grace", type=float, default=30.0, help="hard kill this long after the time limit")
    p.add_argument("--jobs", type=int, default=1, help="cases run at once (default 1: honest timings)")
    p.add_argument("--cli", help="injective-param executable (default: build/injective-param)")
    p.add_argument("--ip-corpus", help="ip-corpus executable, for building the corpus")
    p.add_argument("--rss-helper", help="ip-peak-rss executable (default: next to ip-corpus)")
    p.add_argument("--corpus-dir", help="default: bench/corpus (bench/corpus-heldout, bench/corpus-feasible, "
                                        "bench/corpus-sweep for --subset heldout, feasible, sweep)")
    p.add_argument("--corpus-jobs", type=int, default=os.cpu_count() or 1)
    p.add_argument("--build-corpus", action="store_true", help="rebuild the corpus for the subset first")
    p.add_argument("--out", default=str(REPO / "bench" / "results"), help="results directory")
    p.add_argument("--run-name", help="name of the run directory (default: date-time-subset)")
    p.add_argument("--filter", help="only cases whose id matches this regular expression")
    p.add_argument("--max-vertices", type=int, help="only cases with at most this many vertices")
    p.add_argument("--solve-args", default="", metavar="ARGS",
                   help="extra options for every `solve`, e.g. '--init-iterations 0' (recorded in the summary)")
    p.add_argument("--update-readme", action="store_true",
                   help="publish to bench/latest/ and rewrite the marked sections of bench/README.md, README.md "
                        "(--subset feasible: only its own sections; refused for heldout, sweep and partial runs)")
    p.add_argument("--check-only", metavar="RUN_DIR", help="re-certify the outputs of an earlier run")
    p.add_argument("--summarize", metavar="RUN_DIR",
                   help="rewrite the summary, plots, results.csv (in the current columns) and (with "
                        "--update-readme) READMEs of an earlier run from its results.csv, in that run's "
                        "directory, without running anything")
    p.add_argument("--known-failures", metavar="FILE",
                   help="case ids (one per line, # comments) expected to fail: exit 0 when exactly these fail")
    args = p.parse_args(argv)
    if args.corpus_dir is None:
        args.corpus_dir = str(make_corpus.default_corpus_dir(args.subset))
    why = refusal_to_publish(vars(args)) if args.update_readme and not args.summarize else None
    if why:
        print(f"run.py: error: --update-readme: {why}", file=sys.stderr)
        return 1

    try:
        cli = make_corpus.find_tool(args.cli, "injective-param")
        args.cli_dir = cli.parent   # ip-corpus and ip-peak-rss are looked for in the same build first
        if args.check_only:
            return check_only(args.check_only, str(cli))
        if args.summarize:
            return summarize_again(Path(args.summarize).resolve(), Path(args.out).resolve(), args.update_readme)
        corpus_dir, corpus_info, manifest_rows = ensure_corpus(args)
        rss_helper = find_rss_helper(args)
    except (make_corpus.CorpusError, subprocess.CalledProcessError, OSError) as error:
        print(f"run.py: error: {error}", file=sys.stderr)
        return 1
    cases = select(manifest_rows, args.subset)
    if args.filter:
        cases = [c for c in cases if re.search(args.filter, c["case_id"])]
    if args.max_vertices is not None:
        cases = [c for c in cases if int(c["vertices"]) <= args.max_vertices]
    if not cases:
        print("run.py: error: no case selected", file=sys.stderr)
        return 1

    out_dir = Path(args.out).resolve()
    stamp = datetime.datetime.now()
    run_dir = out_dir / (args.run_name or f"{stamp:%Y%m%d-%H%M%S}-{args.subset}")
    if run_dir.exists():
        shutil.rmtree(run_dir)
    (run_dir / "cases").mkdir(parents=True)
    full_corpus = (args.subset in ("full", "all", "heldout", "feasible", "sweep") and not args.filter and args.max_vertices is None)
    command = "python3 bench/run.py " + " ".join(shlex.quote(a) for a in (argv if argv is not None else sys.argv[1:]))
    info = {"subset": args.subset, "full_corpus": full_corpus, "command": command,
            "date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            "git_commit": make_corpus.git_describe(), "cli": str(cli), "cli_sha256": sha256(cli),
            "corpus_dir": str(corpus_dir), "corpus_build": corpus_info, "time_limit": args.time_limit,
            "scaling_time_limit": args.scaling_time_limit, "kill_grace": args.kill_grace, "jobs": args.jobs,
            "machine": machine_description(), "filter": args.filter, "max_vertices": args.max_vertices,
            "peak_rss_method": (f"ip-peak-rss ({rss_helper})" if rss_helper else
                                "os.wait4 of the solver process (floored at the runner's own resident size: "
                                f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB)")}
    (run_dir / "run_info.json").write_text(json.dumps(info, indent=2) + "\n")
    log(f"{len(cases)} case(s) -> {run_dir} (cli {cli}, {'serial' if args.jobs == 1 else f'{args.jobs} jobs'})")

    results = {}
    progress = open(run_dir / "results.jsonl", "w")
    lock = threading.Lock()
    started = time.monotonic()
    solve_args = shlex.split(args.solve_args)

    def one(index_case):
        index, case = index_case
        limit = args.scaling_time_limit if case["set"] == "scaling" else args.time_limit
        try:
            r = run_case(case, corpus_dir, run_dir, cli, limit, args.kill_grace, rss_helper, solve_args)
        except Exception as error:   # the runner's own failure on one case must not stop the run
            r = {k: case.get(k, "") for k in CASE_FIELDS}
            r.update(success=0, failure_kind="runner_error", failure_reason=f"runner error: {error!r}",
                     disagreement=0, disk_file=case["disk_file"], constraints_file=case["constraints_file"])
            r = {k: r.get(k, "") for k in RESULT_FIELDS}
        t = num(r["solver_seconds"])
        if case["set"] == "scaling" and r["success"] and args.scaling_runs > 1 and t is not None and t < REPEAT_BELOW_S:
            try:
                r, problems = repeat_timing(r, case, corpus_dir, run_dir, cli, limit, args.kill_grace, rss_helper,
                                            solve_args, args.scaling_runs)
            except Exception as error:   # the certified first run stands; its time is a single run's
                problems = [f"runner error while repeating: {error!r}"]
                r = dict(r, timed_runs=1, same_bits=0)
            if problems:
                log(f"!!!!!! {case['case_id']}: the repeated solves did not all reproduce the first: "
                    + "; ".join(problems) + f" (see {run_dir / 'repeats' / case['case_id']})")
        with lock:
            results[index] = r
            progress.write(json.dumps(r) + "\n")
            progress.flush()
            status = "ok  " if r["success"] else "FAIL"
            t = num(r.get("solver_seconds"))
            log(f"[{len(results):>3}/{len(cases)}] {status} {case['case_id']:<34} {int(case['vertices']):>7} v "
                f"{int(case['constraints']):>3} c  {('%.3f s' % t) if t is not None else '-':>9}  "
                f"wall {float(r.get('wall_seconds') or 0):.2f} s  {r.get('peak_rss_mb', '-')} MB"
                + (f"  {r['failure_kind']}: {one_line(r['failure_reason'], 140)}" if not r["success"] else ""))
            if int(r.get("disagreement") or 0):
                log(f"!!!!!! SOLVER/CHECKER DISAGREEMENT on {case['case_id']}: {r['failure_reason']}")
        return r

    try:
        if args.jobs <= 1:
            for item in enumerate(cases):
                one(item)
        else:
            with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
                list(pool.map(one, enumerate(cases)))
    except KeyboardInterrupt:
        kill_active()
        print("run.py: interrupted; partial results are in " + str(run_dir / "results.jsonl"), file=sys.stderr)
        return 130
    finally:
        progress.close()
    rows = [results[i] for i in sorted(results)]
    if (run_dir / "repeats").is_dir() and not any((run_dir / "repeats").iterdir()):
        (run_dir / "repeats").rmdir()
    info["runner_seconds"] = round(time.monotonic() - started, 1)
    summary = finish(rows, info, run_dir, out_dir, args.update_readme)
    log("")
    for line in headline(summary):
        log(line)
    log(f"results: {out_dir / 'latest.csv'}, {out_dir / 'summary.json'}, {out_dir / 'summary.md'}; "
        f"run directory {run_dir} ({info['runner_seconds']} s)")
    if summary["disagreements"]:
        log(f"!!!!!! {len(summary['disagreements'])} SOLVER/CHECKER DISAGREEMENT(S): see summary.json 'disagreements'")
    failed = {r["case_id"] for r in rows if not r["success"]}
    if args.known_failures:
        # Known failures keep CI meaningful while they are being fixed: the run still fails on any
        # new failure, any disagreement, and on a known failure that now passes (take it off).
        known = {line.split("#")[0].strip() for line in Path(args.known_failures).read_text().splitlines()}
        known.discard("")
        selected = {c["case_id"] for c in cases}
        for case_id in sorted(failed & known):
            log(f"known failure (listed in {args.known_failures}): {case_id}")
        new, fixed = failed - known, (known & selected) - failed
        for case_id in sorted(new):
            log(f"NEW FAILURE (not in {args.known_failures}): {case_id}")
        for case_id in sorted(fixed):
            log(f"NOW CERTIFIED, remove it from {args.known_failures}: {case_id}")
        return 0 if not new and not fixed and not summary["disagreements"] else 3
    return 0 if not failed else 3


if __name__ == "__main__":
    sys.exit(main())
