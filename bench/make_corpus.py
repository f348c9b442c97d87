#!/usr/bin/env python3
"""Builds the benchmark corpus of injective_param from CGAL's data meshes (Debian's libcgal-demo).

    python3 bench/make_corpus.py [--subset smoke|full|scaling|all|heldout|feasible|sweep] [--corpus-dir DIR]
                                 [--ip-corpus PATH] [--jobs N]

The geometry is done by `ip-corpus` (bench/corpus_tool.cpp); this script picks the sources,
draws the deterministic parameters (patch sizes, seed faces, constraint seeds), runs the tool
and writes DIR/manifest.csv (one row per case) and DIR/corpus_info.json (provenance).

Subsets: `smoke` = the ~10 small cases ctest runs; `full` = every corpus case (35 disks x 5
regimes x 2 seeds, the smoke cases among them); `scaling` = nefertiti at Loop levels 1..5 under
one constraint file; `all` = full + scaling. A corpus built for a subset contains only that
subset's rows; the runner rebuilds when it needs more (see bench/README.md).
`heldout` is not part of the benchmark: 16 disks from 13 other CGAL meshes, one seed per regime
(80 cases), in its own directory (default bench/corpus-heldout), to see how the benchmark's
figures carry over to meshes the solver was not tuned on. Its figures never go into the READMEs.
`feasible` is not part of the benchmark either: the corpus's 35 disks under the `twist` and `drag`
regimes, 2 seeds each (140 cases), in bench/corpus-feasible. Its targets are read off an
injective layout that ip-corpus certifies and writes beside them (constraints/ID.witness.obj), so
every case has a solution: a failure there is the solver's, where one of the random regimes may
ask for the impossible.
`sweep` is not part of the benchmark either: the corpus's 35 disks under the regimes where the
benchmark certifies every case (perturb, boundary, similarity), 10 fresh seeds each (replicates
101-110: 1050 cases), in bench/corpus-sweep. Two seeds per disk and regime cannot tell 100% from
99%; this many can (run.py --max-vertices keeps a run short). Its figures never go into the READMEs.

The source meshes come from /usr/share/doc/libcgal-dev/data.tar.gz when libcgal-demo is
installed; otherwise `apt-get download libcgal-demo` fetches the .deb into DIR/cache/deb and
`dpkg-deb -x` unpacks it there (installing the package would pull in its large Qt dependencies).
Only the meshes the corpus uses are extracted, into DIR/cache/meshes.
"""

import argparse
import concurrent.futures
import csv
import datetime
import glob
import hashlib
import json
import math
import os
import random
import shutil
import subprocess
import sys
import tarfile
import time
import zlib
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
DEFAULT_CORPUS_DIR = REPO / "bench" / "corpus"
# $INJECTIVE_PARAM_CGAL_DATA overrides the installed tarball's path (a missing path forces the download).
SYSTEM_TARBALL = Path(os.environ.get("INJECTIVE_PARAM_CGAL_DATA", "/usr/share/doc/libcgal-dev/data.tar.gz"))
TARBALL_IN_DEB = Path("usr/share/doc/libcgal-dev/data.tar.gz")

# The only sources (issue 4): keep every other CGAL mesh out, so the suite is a test on meshes
# the solver was not tuned on.
AS_IS = ["nefertiti", "mushroom", "three_peaks", "lion-head", "blob", "mesh_with_border",
         "patch-01", "patch-13", "patch-20", "patch-21", "patch-23", "patch-30"]
CLOSED = ["cow", "bull", "camel", "homer", "fandisk", "bunny00", "armadillo"]
PATCH_SOURCES = CLOSED + ["lion-head"]   # two grown patches from each
PATCHES_PER_SOURCE = 2
# The held-out set: other CGAL meshes that are disks or closed genus-0 surfaces, one patch from
# each of the three largest closed ones. Nothing may be tuned on them (a held-out set that has
# been tuned on no longer tells anything): look at their failures, do not fit to them.
HELDOUT_AS_IS = ["cylinder", "cylinder_locally_refined", "mannequin-devil", "plane", "poly2"]
HELDOUT_CLOSED = ["hand", "dino", "triceratops", "retinal", "blobby", "cactus", "bear_bis", "handle"]
HELDOUT_PATCH_SOURCES = ["dino", "triceratops", "bear_bis"]
HELDOUT_PATCHES_PER_SOURCE = 1
HELDOUT_REPLICATES = [1]
HELDOUT_DIR = REPO / "bench" / "corpus-heldout"
# Feasible by construction, on the corpus's disks: ip-corpus's `twist` (stretched and twisted
# reference layouts, with close constrained pairs twisted around each other) and `drag` (the
# reference pulled far by a few of its vertices, through injective layouts only).
FEASIBLE_REGIMES = ["twist", "drag"]
FEASIBLE_DIR = REPO / "bench" / "corpus-feasible"
# Many seeds of the regimes the benchmark certifies in full, on the corpus's disks: their rare failures.
SWEEP_REGIMES = ["perturb", "boundary", "similarity"]
SWEEP_REPLICATES = list(range(101, 111))   # seeds of their own (case_seed), none of the corpus's
SWEEP_DIR = REPO / "bench" / "corpus-sweep"
# Subsets with a directory of their own, apart from the benchmark's corpus and never part of its figures.
SEPARATE_DIRS = {"heldout": HELDOUT_DIR, "feasible": FEASIBLE_DIR, "sweep": SWEEP_DIR}
FILE_NAMES = {"poly2": "poly2x^2+y^2-0.062500"}   # data/meshes/ names that would make poor case ids
PATCH_MIN_FACES = 2000
PATCH_MAX_FACES = 30000
PATCH_MAX_FRACTION = 0.8
REGIMES = ["perturb", "fold", "boundary", "similarity", "dense"]
REPLICATES = [1, 2]   # cases per disk and regime; each gets its own seed, case_seed()

# Small cases (< 1000 vertices), every regime twice: (disk, regime, replicate). The dense ones are on the two small disks
# that fit 40 or more constraints at pairwise graph distance >= 3.
SMOKE = [
    ("nefertiti", "perturb", 1),
    ("patch-20", "perturb", 2),
    ("blob", "fold", 1),
    ("patch-30", "fold", 2),
    ("patch-13", "boundary", 1),
    ("mesh_with_border", "boundary", 2),
    ("patch-21", "similarity", 1),
    ("patch-23", "similarity", 2),
    ("mesh_with_border", "dense", 1),
    ("patch-30", "dense", 2),
]

SCALING_SOURCE = "nefertiti"
SCALING_LEVELS = [1, 2, 3, 4, 5]
SCALING_REGIME = "perturb"
SCALING_SEED = 1

MANIFEST_FIELDS = ["case_id", "set", "smoke", "source", "making", "disk_id", "level", "disk_file",
                   "reference_file", "constraints_file", "regime", "replicate", "seed", "detail", "constraints",
                   "vertices", "faces", "disk_params"]

SUBSETS = ["smoke", "full", "scaling", "all", "heldout", "feasible", "sweep"]


def covers(built, wanted):
    """Whether a corpus built for subset `built` contains every case of subset `wanted`."""
    contents = {"smoke": {"smoke"}, "full": {"smoke", "full"}, "scaling": {"scaling"},
                "all": {"smoke", "full", "scaling", "all"}, "heldout": {"heldout"}, "feasible": {"feasible"},
                "sweep": {"sweep"}}
    return wanted in contents.get(built, set())


def default_corpus_dir(subset):
    return SEPARATE_DIRS.get(subset, DEFAULT_CORPUS_DIR)


def log(message):
    print(f"[make_corpus] {message}", file=sys.stderr, flush=True)


class CorpusError(RuntimeError):
    pass


# ---------------------------------------------------------------- tools and sources

def find_tool(explicit, name, subdir="", near=None):
    """An explicit path; else $IP_CORPUS / $INJECTIVE_PARAM_CLI; else NEAR/SUBDIR/NAME (NEAR: the
    build directory of a tool already found); else build/SUBDIR/NAME in the repository (where
    scripts/build.sh builds); else the newest build*/SUBDIR/NAME in the repository."""
    if explicit:
        path = Path(explicit)
        if not path.is_file():
            raise CorpusError(f"{name} not found at {path}")
        return path.resolve()
    env = os.environ.get({"ip-corpus": "IP_CORPUS", "injective-param": "INJECTIVE_PARAM_CLI"}.get(name, ""))
    if env and Path(env).is_file():
        return Path(env).resolve()
    ordered = ([Path(near) / subdir / name] if near else []) + [REPO / "build" / subdir / name]
    for path in ordered:
        if path.is_file() and os.access(path, os.X_OK):
            return path.resolve()
    candidates = [Path(p) for p in glob.glob(str(REPO / "build*" / subdir / name))]
    candidates = [p for p in candidates if p.is_file() and os.access(p, os.X_OK)]
    if not candidates:
        raise CorpusError(f"cannot find the {name} executable: build it (cmake --build BUILD --target {name}) "
                          f"and pass its path")
    return max(candidates, key=lambda p: p.stat().st_mtime).resolve()


def sha256(path):
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def locate_tarball(cache):
    """CGAL's data.tar.gz: the installed one, else unpacked from a downloaded libcgal-demo .deb."""
    if SYSTEM_TARBALL.is_file():
        return SYSTEM_TARBALL
    deb_dir = cache / "deb"
    unpacked = deb_dir / "root" / TARBALL_IN_DEB
    if unpacked.is_file():
        return unpacked
    deb_dir.mkdir(parents=True, exist_ok=True)
    debs = sorted(deb_dir.glob("libcgal-demo_*.deb"))
    if not debs:
        if not shutil.which("apt-get"):
            raise CorpusError(f"CGAL's data meshes are missing: no {SYSTEM_TARBALL} "
                              "and no apt-get to download libcgal-demo")
        log("libcgal-demo is not installed: `apt-get download libcgal-demo` into " + str(deb_dir))
        proc = subprocess.run(["apt-get", "download", "libcgal-demo"], cwd=deb_dir,
                              capture_output=True, text=True)
        debs = sorted(deb_dir.glob("libcgal-demo_*.deb"))
        if proc.returncode != 0 or not debs:
            raise CorpusError(f"CGAL's data meshes are missing: {SYSTEM_TARBALL} does "
                              "not exist and `apt-get download libcgal-demo` failed "
                              f"(exit {proc.returncode}): {proc.stderr.strip()[-500:]}\n"
                              "Run `sudo apt-get update` first (the package lists may be empty), or "
                              "install libcgal-demo, or put libcgal-demo_*.deb into " + str(deb_dir))
    if not shutil.which("dpkg-deb"):
        raise CorpusError("dpkg-deb is needed to unpack " + str(debs[-1]))
    subprocess.run(["dpkg-deb", "-x", str(debs[-1]), str(deb_dir / "root")], check=True)
    if not unpacked.is_file():
        raise CorpusError(f"{debs[-1]} does not contain {TARBALL_IN_DEB}")
    return unpacked


def obtain_sources(cache, names):
    """Extracts data/meshes/NAME.off for each name into cache/meshes; returns name -> path."""
    mesh_dir = cache / "meshes"
    mesh_dir.mkdir(parents=True, exist_ok=True)
    paths = {name: mesh_dir / f"{name}.off" for name in names}
    missing = {f"data/meshes/{FILE_NAMES.get(name, name)}.off": name for name, p in paths.items() if not p.is_file()}
    tarball = None
    if missing:
        tarball = locate_tarball(cache)
        log(f"extracting {len(missing)} mesh(es) from {tarball}")
        with tarfile.open(tarball, "r:gz") as tar:
            for member in tar:
                name = member.name[2:] if member.name.startswith("./") else member.name
                if name in missing and member.isfile():
                    tmp = paths[missing[name]].with_suffix(".off.part")
                    with tar.extractfile(member) as src, open(tmp, "wb") as dst:
                        shutil.copyfileobj(src, dst)
                    tmp.replace(paths[missing[name]])
                    del missing[name]
        if missing:
            raise CorpusError(f"{tarball} lacks {', '.join(sorted(missing))}")
    return paths, tarball


# ---------------------------------------------------------------- OFF reading (for checks)

def off_counts(path):
    """(vertices, faces) from an OFF header."""
    with open(path) as f:
        tokens = []
        for line in f:
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            tokens += line.split()
            if tokens[0].upper().endswith("OFF"):
                if len(tokens) >= 4:
                    return int(tokens[1]), int(tokens[2])
            elif len(tokens) >= 3:
                return int(tokens[0]), int(tokens[1])
    raise CorpusError(f"{path}: no OFF header")


def off_faces(path):
    """(vertex count, flat list of triangle corners) of an OFF written by ip-corpus."""
    with open(path) as f:
        header = f.readline().strip()
        if header != "OFF":
            raise CorpusError(f"{path}: expected an ip-corpus OFF file")
        n, m, _ = (int(t) for t in f.readline().split())
        for _ in range(n):
            f.readline()
        corners = []
        for _ in range(m):
            parts = f.readline().split()
            if parts[0] != "3":
                raise CorpusError(f"{path}: non-triangle face")
            corners += (int(parts[1]), int(parts[2]), int(parts[3]))
    return n, corners


def edge_structure(n, corners):
    """Per vertex: valence and boundary flag; plus the set of edges (as keys a*n+b, a<b)."""
    count = {}
    for i in range(0, len(corners), 3):
        a, b, c = corners[i], corners[i + 1], corners[i + 2]
        for p, q in ((a, b), (b, c), (c, a)):
            key = p * n + q if p < q else q * n + p
            count[key] = count.get(key, 0) + 1
    valence = [0] * n
    boundary = [False] * n
    for key, uses in count.items():
        p, q = divmod(key, n)
        valence[p] += 1
        valence[q] += 1
        if uses == 1:
            boundary[p] = boundary[q] = True
    return valence, boundary, count


def verify_loop_levels(level_files):
    """Loop subdivision appends new vertices: level k's first n_{k-1} vertices are level k-1's,
    in order. Checked per level: n_k = n_{k-1} + e_{k-1} (one new vertex per old edge), each old
    vertex keeps its valence and boundary status, and no two old vertices are adjacent any more
    (every old edge was split). By induction the vertex ids of level 1, which the scaling
    constraints use, mean the same vertices at every level."""
    previous = None
    for level, path in level_files:
        n, corners = off_faces(path)
        valence, boundary, edges = edge_structure(n, corners)
        if previous is not None:
            n0, valence0, boundary0, e0 = previous
            if n != n0 + e0:
                raise CorpusError(f"level {level}: {n} vertices, expected {n0} + {e0} (old vertices + old edges)")
            for v in range(n0):
                if valence[v] != valence0[v] or boundary[v] != boundary0[v]:
                    raise CorpusError(f"level {level}: vertex {v} is not the level-{level - 1} vertex {v} "
                                      "(valence or boundary status changed)")
            for key in edges:
                p, q = divmod(key, n)
                if p < n0 and q < n0:
                    raise CorpusError(f"level {level}: old vertices {p} and {q} are still adjacent")
        previous = (n, valence, boundary, len(edges))
        del corners, edges


# ---------------------------------------------------------------- planning

def stable_rng(*parts):
    """A Random seeded from the text of `parts` (crc32), identical on every Python 3."""
    return random.Random(zlib.crc32("/".join(str(p) for p in parts).encode()))


def case_seed(disk_id, regime, replicate):
    """The ip-corpus seed of a case. It differs from disk to disk: ip-corpus draws the number of
    constraints first, so one seed shared by every disk would give every disk the same count."""
    return zlib.crc32(f"{disk_id}/{regime}/{replicate}".encode())


def plan_disks(sources, as_is=AS_IS, closed=CLOSED, patch_sources=PATCH_SOURCES, patches_per_source=PATCHES_PER_SOURCE):
    """The corpus disks: dicts with id, source, making, params (sources: name -> OFF path)."""
    disks = [dict(id=name, source=name, making="as_is", params="") for name in as_is]
    disks += [dict(id=f"{name}-cut", source=name, making="cut", params="") for name in closed]
    for name in patch_sources:
        _, faces = off_counts(sources[name])
        hi = min(PATCH_MAX_FACES, int(PATCH_MAX_FRACTION * faces))
        for k in range(1, patches_per_source + 1):
            rng = stable_rng("patch", name, k)
            target = int(round(math.exp(math.log(PATCH_MIN_FACES) +
                                        rng.random() * (math.log(hi) - math.log(PATCH_MIN_FACES)))))
            seed_face = int(rng.random() * faces)
            disks.append(dict(id=f"{name}-patch{k}", source=name, making="patch",
                              params=f"seed_face={seed_face} target_faces={target}",
                              seed_face=seed_face, target_faces=target))
    return disks


def plan(subset, sources):
    """(disks, cases) for a subset; cases are dicts (manifest rows without the measured fields)."""
    smoke = set(SMOKE)
    if subset == "smoke":
        names = sorted({d for d, _, _ in SMOKE})
        disks = [dict(id=name, source=name, making="as_is", params="") for name in names]
        disks.sort(key=lambda d: AS_IS.index(d["id"]))
    elif subset in ("full", "all", "feasible", "sweep"):
        disks = plan_disks(sources)
    elif subset == "heldout":
        disks = plan_disks(sources, HELDOUT_AS_IS, HELDOUT_CLOSED, HELDOUT_PATCH_SOURCES, HELDOUT_PATCHES_PER_SOURCE)
    else:
        disks = []
    regimes = {"feasible": FEASIBLE_REGIMES, "sweep": SWEEP_REGIMES}.get(subset, REGIMES)
    replicates = {"heldout": HELDOUT_REPLICATES, "sweep": SWEEP_REPLICATES}.get(subset, REPLICATES)
    cases = []
    for disk in disks:
        for regime in regimes:
            for k in replicates:
                if subset == "smoke" and (disk["id"], regime, k) not in smoke:
                    continue
                case_id = f"{disk['id']}.{regime}.{k}"
                cases.append(dict(case_id=case_id, set="corpus", smoke=int((disk["id"], regime, k) in smoke),
                                  source=disk["source"], making=disk["making"], disk_id=disk["id"], level="",
                                  disk_file=f"disks/{disk['id']}.off", reference_file=f"disks/{disk['id']}.ref.obj",
                                  constraints_file=f"constraints/{case_id}.constraints", regime=regime,
                                  replicate=k, seed=case_seed(disk["id"], regime, k), disk_params=disk["params"]))
    if subset in ("scaling", "all"):
        for level in SCALING_LEVELS:
            disk_id = f"{SCALING_SOURCE}-L{level}"
            cases.append(dict(case_id=f"{disk_id}.{SCALING_REGIME}.{SCALING_SEED}", set="scaling", smoke=0,
                              source=SCALING_SOURCE, making="subdivide", disk_id=disk_id, level=level,
                              disk_file=f"scaling/{disk_id}.off",
                              reference_file=f"scaling/{SCALING_SOURCE}-L1.ref.obj",
                              constraints_file=f"scaling/{SCALING_SOURCE}-L1.{SCALING_REGIME}.{SCALING_SEED}.constraints",
                              regime=SCALING_REGIME, replicate=1, seed=SCALING_SEED,
                              disk_params=f"loop_levels={level} constraints_from=L1"))
    return disks, cases


# ---------------------------------------------------------------- building

def run_tool(tool, *args):
    """Runs ip-corpus; returns its `key=value` stdout line as a dict."""
    command = [str(tool)] + [str(a) for a in args]
    proc = subprocess.run(command, capture_output=True, text=True)
    if proc.returncode != 0:
        raise CorpusError(f"`{' '.join(command)}` failed (exit {proc.returncode}): {proc.stderr.strip()}")
    values = {}
    for token in proc.stdout.split():
        if "=" in token:
            key, value = token.split("=", 1)
            values[key] = value
    return values


def parallel(jobs, function, items):
    if jobs <= 1:
        return [function(item) for item in items]
    with concurrent.futures.ThreadPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(function, items))


def build(subset="all", corpus_dir=DEFAULT_CORPUS_DIR, ip_corpus=None, jobs=1, cache_dir=None, near=None):
    """Builds the subset into corpus_dir; returns the manifest path. Raises CorpusError.
    near: a build directory to look for ip-corpus in first."""
    started = time.monotonic()
    corpus_dir = Path(corpus_dir).resolve()
    cache = Path(cache_dir).resolve() if cache_dir else corpus_dir / "cache"
    tool = find_tool(ip_corpus, "ip-corpus", "bench", near)
    if subset == "smoke":
        names = sorted({d for d, _, _ in SMOKE})
    elif subset == "scaling":
        names = [SCALING_SOURCE]
    elif subset == "heldout":
        names = HELDOUT_AS_IS + HELDOUT_CLOSED
    else:
        names = AS_IS + CLOSED
    sources, tarball = obtain_sources(cache, names)
    disks, cases = plan(subset, sources)
    log(f"subset {subset}: {len(disks)} disk(s), {len(cases)} case(s), tool {tool}")

    for sub in ("disks", "constraints", "scaling"):
        target = corpus_dir / sub
        if target.exists():
            shutil.rmtree(target)   # never mix files of an older build into this one
        target.mkdir(parents=True)
    manifest = corpus_dir / "manifest.csv"
    if manifest.exists():
        manifest.unlink()

    # 1. disks
    def make_disk(disk):
        out = corpus_dir / "disks" / f"{disk['id']}.off"
        src = sources[disk["source"]]
        if disk["making"] == "as_is":
            shutil.copyfile(src, out)
        elif disk["making"] == "cut":
            values = run_tool(tool, "cut", src, out)
            disk["params"] = f"seam_edges={values.get('seam_edges', '?')}"
        else:
            run_tool(tool, "patch", src, disk["seed_face"], disk["target_faces"], out)
        disk["vertices"], disk["faces"] = off_counts(out)
        return disk
    parallel(jobs, make_disk, disks)

    # 2. one reference layout per disk (it also validates the disk), 3. constraints per case
    def make_reference(disk):
        run_tool(tool, "reference", corpus_dir / "disks" / f"{disk['id']}.off",
                 corpus_dir / "disks" / f"{disk['id']}.ref.obj")
    parallel(jobs, make_reference, sorted(disks, key=lambda d: -d["faces"]))   # longest first

    by_id = {d["id"]: d for d in disks}

    def make_constraints(case):
        values = run_tool(tool, "constraints", corpus_dir / case["disk_file"], corpus_dir / case["reference_file"],
                          case["regime"], case["seed"], corpus_dir / case["constraints_file"])
        case["constraints"] = int(values["constraints"])
        case["detail"] = values.get("detail", "-")
        return case
    corpus_cases = [c for c in cases if c["set"] == "corpus"]
    parallel(jobs, make_constraints, corpus_cases)
    for case in corpus_cases:
        disk = by_id[case["disk_id"]]
        case["vertices"], case["faces"], case["disk_params"] = disk["vertices"], disk["faces"], disk["params"]

    # 4. the scaling set: Loop levels of one mesh, one constraint file made on level 1
    scaling_cases = [c for c in cases if c["set"] == "scaling"]
    if scaling_cases:
        src = sources[SCALING_SOURCE]
        level_files = [(0, corpus_dir / "scaling" / f"{SCALING_SOURCE}-L0.off")]
        shutil.copyfile(src, level_files[0][1])

        def subdivide(level):
            out = corpus_dir / "scaling" / f"{SCALING_SOURCE}-L{level}.off"
            run_tool(tool, "subdivide", src, level, out)
            return level, out
        level_files += parallel(jobs, subdivide, SCALING_LEVELS)
        verify_loop_levels(level_files)
        level_files[0][1].unlink()
        first = scaling_cases[0]
        run_tool(tool, "reference", corpus_dir / "scaling" / f"{SCALING_SOURCE}-L1.off", corpus_dir / first["reference_file"])
        values = run_tool(tool, "constraints", corpus_dir / "scaling" / f"{SCALING_SOURCE}-L1.off",
                          corpus_dir / first["reference_file"], SCALING_REGIME, SCALING_SEED,
                          corpus_dir / first["constraints_file"])
        n1, _ = off_counts(corpus_dir / "scaling" / f"{SCALING_SOURCE}-L1.off")
        with open(corpus_dir / first["constraints_file"]) as f:
            ids = [int(line.split()[0]) for line in f if line.strip() and not line.startswith("#")]
        if not ids or max(ids) >= n1:
            raise CorpusError("scaling constraints do not refer to level-1 vertices")
        for case in scaling_cases:
            case["constraints"] = int(values["constraints"])
            case["detail"] = values.get("detail", "-")
            case["vertices"], case["faces"] = off_counts(corpus_dir / case["disk_file"])

    with open(manifest.with_suffix(".csv.part"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=MANIFEST_FIELDS, extrasaction="ignore")
        writer.writeheader()
        for case in cases:
            writer.writerow(case)
    manifest.with_suffix(".csv.part").replace(manifest)
    info = dict(subset=subset, cases=len(cases), disks=len(disks),
                built=datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
                seconds=round(time.monotonic() - started, 1), ip_corpus=str(tool), ip_corpus_sha256=sha256(tool),
                git_commit=git_describe(), data_tarball=str(tarball) if tarball else "(already extracted)",
                sources={name: sha256(path) for name, path in sorted(sources.items())})
    (corpus_dir / "corpus_info.json").write_text(json.dumps(info, indent=2) + "\n")
    log(f"wrote {manifest} ({len(cases)} cases) in {info['seconds']} s")
    return manifest


def git_describe():
    try:
        commit = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True,
                                check=True).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True).stdout.strip()
        return commit + ("+dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--subset", choices=SUBSETS, default="all")
    parser.add_argument("--corpus-dir", help="default: bench/corpus (bench/corpus-heldout, bench/corpus-feasible, "
                                             "bench/corpus-sweep for heldout, feasible, sweep)")
    parser.add_argument("--cache-dir", help="where the CGAL meshes are extracted (default: CORPUS_DIR/cache)")
    parser.add_argument("--ip-corpus", help="path of the ip-corpus executable (default: build/bench/ip-corpus)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="parallel ip-corpus processes")
    args = parser.parse_args(argv)
    try:
        build(args.subset, args.corpus_dir or default_corpus_dir(args.subset), args.ip_corpus, args.jobs, args.cache_dir)
    except CorpusError as error:
        print(f"make_corpus: error: {error}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
