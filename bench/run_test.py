#!/usr/bin/env python3
"""Unit tests of bench/run.py's summary arithmetic (ctest: bench_runner): the comparison with the
previous published run, the quantiles it reports, and issue 3's 100k-vertex interpolation; and of
the sweep subset's plan (make_corpus.plan) and its refusal to publish; and of the hardest pair of
constrained vertices and the path crossings that the summary classes cases by."""
import math
import random
import statistics
import sys
import tempfile
import unittest
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import make_corpus  # noqa: E402
import run  # noqa: E402


def row(case_id, success=1, energy=1.5, seconds=1.0, seed=7, iterations=None):
    r = {"case_id": case_id, "success": success, "energy": energy, "solver_seconds": seconds, "wall_seconds": seconds,
         "seed": seed, "vertices": 100, "faces": 180, "constraints": 5}
    for stage in run.STAGES:
        r[f"it_{stage}"] = (iterations or {}).get(stage, 3)
    return r


class Quantile(unittest.TestCase):
    def test_matches_the_inclusive_definition(self):
        rng = random.Random(3)
        for n in (2, 3, 10, 311):
            values = [rng.uniform(0.5, 2) for _ in range(n)]
            deciles = statistics.quantiles(values, n=10, method="inclusive")
            self.assertAlmostEqual(run.quantile(values, 0.1), deciles[0], places=12)
            self.assertAlmostEqual(run.quantile(values, 0.9), deciles[-1], places=12)
            self.assertAlmostEqual(run.quantile(values, 0.5), statistics.median(values), places=12)

    def test_none_and_empty(self):
        self.assertIsNone(run.quantile([], 0.5))
        self.assertIsNone(run.quantile([None], 0.5))
        self.assertEqual(run.quantile([None, 4.0], 0.9), 4.0)


class LogLogInterpolation(unittest.TestCase):
    def test_a_power_law_is_followed_exactly(self):
        law = [(n, 2e-5 * n ** 1.3) for n in (1159, 4565, 18121, 72209, 288289)]
        value, around = run.loglog_interpolate(list(reversed(law)), 100000)
        self.assertAlmostEqual(value, 2e-5 * 100000 ** 1.3, delta=1e-9 * value)
        self.assertEqual(around, (72209, 288289))

    def test_a_point_at_x_and_x_outside(self):
        self.assertEqual(run.loglog_interpolate([(1000, 1.0), (100000, 5.0)], 100000), (5.0, (100000, 100000)))
        self.assertIsNone(run.loglog_interpolate([(1000, 1.0), (10000, 10.0)], 100000))
        self.assertIsNone(run.loglog_interpolate([], 100000))


class AgainstPrevious(unittest.TestCase):
    def test_same_work_ratio_and_verdicts(self):
        old = [row("a", seconds=2.0), row("b", seconds=4.0), row("c", energy=1.6), row("d", iterations={"pull": 9}),
               row("e", success=0), row("f"), row("g", seed=8), row("h", seconds="")]
        new = [row("a", seconds=1.0), row("b", seconds=3.0), row("c"), row("d"), row("e"), row("f", success=0),
               row("g"), row("h"), row("z")]
        a = run.against_previous(new, (old, {"git_commit": "abc", "date": "2026-12-01T00:00:00+00:00"}))
        self.assertEqual(a["cases_in_both"], 7)                 # z is new; g is another case under the same id
        self.assertEqual(a["same_work"], 3)                     # a, b, h (c: energy, d: iterations differ)
        self.assertEqual(a["timed"], 2)                         # h has no time the first time
        self.assertAlmostEqual(a["time_ratio"]["median"], (0.5 + 0.75) / 2)
        self.assertEqual(a["newly_certified"], ["e"])
        self.assertEqual(a["no_longer_certified"], ["f"])
        line = run.comparison_line({"against_previous": a})[0]
        self.assertIn("of the 7 cases both ran, 3 did the same work", line)
        self.assertIn("(2 with both times)", line)
        self.assertIn("certified now, not then: e", line)

    def test_rows_read_back_from_csv_compare_like_fresh_ones(self):
        fresh = [row("a", seconds=1.25, energy=0.1 + 0.2)]
        as_text = [{k: str(v) for k, v in r.items()} for r in fresh]
        a = run.against_previous(fresh, (as_text, {}))
        self.assertEqual((a["same_work"], a["time_ratio"]["median"]), (1, 1.0))

    def test_no_common_case_means_no_line(self):
        a = run.against_previous([row("a")], ([row("b")], {}))
        self.assertEqual(run.comparison_line({"against_previous": a}), [])
        self.assertEqual(run.comparison_line({"against_previous": None}), [])


class Headline(unittest.TestCase):
    def summary(self, large):
        return {"targets": {"success_rate": {"met": None}, "median_seconds_up_to_10k_vertices": {"value": 0.3, "met": True},
                            "scaling_slope": {"value": 1.1, "met": True}, "seconds_at_100k_vertices": large},
                "corpus": {"success_rate": None, "cases": 0}, "scaling_set": {"cases": 5, "certified": 5},
                "scaling": {"levels": []}, "overall": {"failed": 0}, "failure_kinds": {}, "disagreements": []}

    def test_the_100k_target_is_reported_or_said_not_measured(self):
        met = "\n".join(run.headline(self.summary({"value": 28.5, "between_levels": [72209, 288289], "met": False})))
        self.assertIn("100k vertices: 28.5 s, interpolated log–log between the scaling levels of 72209 and 288289", met)
        self.assertIn("**missed**", met)
        missing = "\n".join(run.headline(self.summary({"value": None, "between_levels": None, "met": None})))
        self.assertIn("100k vertices: — (no certified scaling levels on both sides of 100000", missing)
        self.assertIn("not measured", missing)

    def test_heldout_sweep_and_feasible_runs_report_figures_without_the_benchmarks_targets(self):
        for subset in ("heldout", "sweep", "feasible"):
            s = self.summary({"value": None, "between_levels": None, "met": None})
            s.update(subset=subset, corpus={"success_rate": 0.9, "cases": 20}, scaling_set={"cases": 0})
            text = "\n".join(run.headline(s))
            self.assertIn("- success: 90.0% of 20 corpus cases certified\n", text)
            self.assertIn("- median solve time up to 10k vertices: 0.3 s\n", text)
            self.assertNotIn("target", text)
            self.assertNotIn("scaling", text)
        s = self.summary({"value": None, "between_levels": None, "met": None})
        s.update(subset="all", corpus={"success_rate": 0.9, "cases": 20})
        self.assertIn("certified (target ≥ 99.8%: not measured)", "\n".join(run.headline(s)))


class FoldArrangements(unittest.TestCase):
    def case(self, case_id, regime, detail, success):
        r = {k: "" for k in run.RESULT_FIELDS}
        r.update(case_id=case_id, set="corpus", regime=regime, detail=detail, making="patch", success=str(success),
                 vertices="100", faces="180", constraints="5", solver_seconds="1.0", wall_seconds="1.0",
                 failure_kind="" if success else "not_certified")
        return r

    def test_mirrors_and_swaps_are_counted_apart(self):
        rows = [self.case("a", "fold", "mirror", 1), self.case("b", "fold", "swap", 0), self.case("c", "fold", "swap", 1),
                self.case("d", "fold", "mirror", 1), self.case("e", "fold", "mirror", 0),
                self.case("f", "dense", "swap", 0)]  # another regime's detail does not count
        s = run.summarize(rows, {})
        self.assertEqual({d: (b["certified"], b["cases"]) for d, b in s["fold_by_arrangement"].items()},
                         {"mirror": (2, 3), "swap": (1, 2)})
        self.assertEqual(run.fold_arrangement_line(s)[0],
                         "Fold by arrangement: mirror 2 of 3 certified, swap 1 of 2 certified.")

    def test_no_fold_case_means_no_line(self):
        s = run.summarize([self.case("a", "dense", "-", 1)], {})
        self.assertEqual(run.fold_arrangement_line(s), [])


class SweepSubset(unittest.TestCase):
    # plan() reads the sources only for the patches' face counts: any OFF with enough faces will do.
    def plan(self, subset, tmp):
        off = Path(tmp) / "m.off"
        off.write_text("OFF\n3 10000 0\n" + "0 0 0\n" * 3 + "3 0 1 2\n" * 10000)
        sources = {name: off for name in make_corpus.AS_IS + make_corpus.CLOSED}
        return make_corpus.plan(subset, sources)

    def test_many_fresh_seeds_of_the_regimes_the_benchmark_certifies(self):
        with tempfile.TemporaryDirectory() as tmp:
            disks, cases = self.plan("sweep", tmp)
            _, corpus = self.plan("full", tmp)
        self.assertEqual(len(disks), 35)
        self.assertEqual(len(cases), 35 * 3 * 10)
        self.assertEqual({c["regime"] for c in cases}, {"perturb", "boundary", "similarity"})
        self.assertEqual(len({c["case_id"] for c in cases}), len(cases))
        seeds = [c["seed"] for c in cases]
        self.assertEqual(len(set(seeds)), len(seeds))
        self.assertFalse(set(seeds) & {c["seed"] for c in corpus})   # none of the benchmark's cases again
        self.assertFalse({c["case_id"] for c in cases} & {c["case_id"] for c in corpus})

    def test_its_figures_are_not_published(self):
        self.assertIn("sweep", run.refusal_to_publish({"subset": "sweep"}))
        self.assertIsNone(run.refusal_to_publish({"subset": "full"}))
        self.assertEqual(make_corpus.default_corpus_dir("sweep"), make_corpus.SWEEP_DIR)
        self.assertTrue(make_corpus.covers("sweep", "sweep"))
        self.assertFalse(make_corpus.covers("all", "sweep"))


class HardestPair(unittest.TestCase):
    def setUp(self):
        rng = random.Random(11)
        self.reference = {v: (rng.uniform(-1, 1), rng.uniform(-1, 1)) for v in range(12)}

    def similar(self, scale, angle, shift, points):
        c, s = scale * math.cos(angle), scale * math.sin(angle)
        return {v: (c * x - s * y + shift[0], s * x + c * y + shift[1]) for v, (x, y) in points.items()}

    def test_a_similarity_of_the_reference_stretches_nothing(self):
        targets = self.similar(3.7, 2.1, (5, -8), self.reference)
        self.assertLess(run.hardest_pair(self.reference, targets)[2], 1e-9)

    def test_it_does_not_see_a_similarity_applied_to_the_targets(self):
        targets = dict(self.reference)
        targets[4] = (targets[4][0] + 0.8, targets[4][1] - 0.3)
        a, b, stretch = run.hardest_pair(self.reference, targets)
        a2, b2, stretch2 = run.hardest_pair(self.reference, self.similar(0.2, -1.3, (40, 2), targets))
        self.assertEqual((a, b), (a2, b2))
        self.assertAlmostEqual(stretch, stretch2, places=9)
        self.assertGreater(stretch, 0.1)

    def test_the_target_moved_far_is_in_the_hardest_pair(self):
        targets = dict(self.reference)
        targets[7] = (targets[7][0] + 30, targets[7][1])
        self.assertIn(7, run.hardest_pair(self.reference, targets)[:2])

    def test_a_swapped_pair_among_held_targets(self):
        # centroids at 0, c = (-1 - 1 + 100 + 100) / 202 = 198/202, spread ratio 1: the swapped pair
        # changes its offset by 2 - c·(-2) over c·2, 1 + 1/c; every pair with 2 or 3 moves less
        reference = {0: (-1, 0), 1: (1, 0), 2: (0, 10), 3: (0, -10)}
        targets = {0: (1, 0), 1: (-1, 0), 2: (0, 10), 3: (0, -10)}
        a, b, stretch = run.hardest_pair(reference, targets)
        self.assertEqual((a, b), (0, 1))
        self.assertAlmostEqual(stretch, 1 + 202 / 198, places=12)

    def test_targets_that_do_not_follow_the_reference_still_measure(self):
        # the ±1 pair swapped in {±1, ±i}: the best similarity is c = 0, the fitted scale falls back
        # to half the spread ratio (1), and every pair's offset changes by twice its distance
        reference = {0: (1, 0), 1: (-1, 0), 2: (0, 1), 3: (0, -1)}
        targets = {0: (-1, 0), 1: (1, 0), 2: (0, 1), 3: (0, -1)}
        self.assertAlmostEqual(run.hardest_pair(reference, targets)[2], 2.0, places=12)

    def test_what_it_cannot_measure_is_none(self):
        self.assertIsNone(run.hardest_pair(self.reference, {0: (1, 1), 1: (1, 1), 2: (1, 1)}))
        self.assertIsNone(run.hardest_pair(self.reference, {0: (1, 1), 1: (float("nan"), 1), 2: (3, 1)}))
        self.assertIsNone(run.hardest_pair({0: (0, 0), 1: (0, 0), 2: (1, 0)}, {0: (0, 0), 1: (1, 1), 2: (1, 0)}))

    def test_two_constraints_ask_no_stretch(self):   # a similarity meets any two distinct targets
        self.assertLess(run.hardest_pair(self.reference, {0: (9, 9), 1: (-3, 2)})[2], 1e-9)
        self.assertIsNone(run.hardest_pair(self.reference, {0: (9, 9)}))

    def test_the_summary_counts_cases_by_stretch(self):
        with tempfile.TemporaryDirectory() as tmp:
            d = Path(tmp)
            (d / "disk.ref.obj").write_text("".join(f"vt {x!r} {y!r}\n" for x, y in self.reference.values()))
            easy = self.similar(2, 0.5, (1, 1), self.reference)
            hard = dict(self.reference)
            hard[3] = (hard[3][0] + 50, hard[3][1])
            for name, targets in (("easy", easy), ("hard", hard)):
                (d / f"{name}.constraints").write_text("# test\n" + "".join(f"{v} {x!r} {y!r}\n" for v, (x, y) in targets.items()))
            rows = [dict(row(name, success=ok), set="corpus", regime="perturb", making="as_is", detail="-",
                         disk_file="disk.off", constraints_file=f"{name}.constraints", failure_kind="" if ok else "not_certified",
                         failure_reason="" if ok else "flips remain", disagreement=0, energy_ratio=1, peak_rss_mb=1)
                    for name, ok in (("easy", 1), ("hard", 0))]
            s = run.summarize(rows, {"corpus_dir": str(d), "subset": "full"})
        counted = {c["from"]: (c["cases"], c["certified"]) for c in s["by_stretch"]["classes"] if c["cases"]}
        self.assertEqual(len(counted), 2)
        self.assertEqual(counted[0], (1, 1))
        self.assertEqual([v for k, v in counted.items() if k >= 4], [(1, 0)])   # 50 away from its neighbours
        self.assertEqual(s["by_stretch"]["unmeasured"], 0)
        self.assertRegex(s["failures"][0]["hardest_pair"], r"^(3 and \d+|\d+ and 3): \d+\.\d× their distance$")


class PathCrossings(unittest.TestCase):
    def test_paths_that_cross_count_once_per_pair(self):
        reference = {0: (0, 0), 1: (2, 0), 2: (5, 5)}
        self.assertEqual(run.path_crossings(reference, {0: (2, 2), 1: (0, 2), 2: (5, 6)}), 1)
        reference[2] = (0.2, -1)   # a third path across both, away from where they cross
        self.assertEqual(run.path_crossings(reference, {0: (2, 2), 1: (0, 2), 2: (1.2, 3)}), 3)

    def test_a_mirror_crosses_nothing_but_a_swap_does(self):
        rng = random.Random(5)
        reference = {v: (rng.uniform(-1, 1), rng.uniform(-1, 1)) for v in range(15)}
        mirrored = {v: (-x, y) for v, (x, y) in reference.items()}   # paths run side by side
        self.assertEqual(run.path_crossings(reference, mirrored), 0)
        order = sorted(reference)
        shifted = {v: reference[order[(i + 5) % len(order)]] for i, v in enumerate(order)}
        self.assertGreater(run.path_crossings(reference, shifted), 5)

    def test_touching_overlapping_and_shared_ends_are_no_crossing(self):
        triangle = {0: (0, 0), 1: (1, 0), 2: (0, 1)}
        turned = {0: (1, 0), 1: (0, 1), 2: (0, 0)}   # each goes where the next one starts
        self.assertEqual(run.path_crossings(triangle, turned), 0)
        line = {0: (0, 0), 1: (1, 0)}
        self.assertEqual(run.path_crossings(line, {0: (1, 0), 1: (0, 0)}), 0)   # along each other
        self.assertEqual(run.path_crossings({0: (0, 0), 1: (1, -1)}, {0: (2, 0), 1: (1, 0)}), 0)   # touching

    def test_what_it_cannot_measure_is_none(self):
        self.assertIsNone(run.path_crossings({0: (0, 0), 1: (1, 0)}, {0: (float("nan"), 0), 1: (0, 0)}))

    def test_the_summary_counts_cases_by_crossings_outside_the_similarity_regime(self):
        reference = {0: (0, 0), 1: (2, 0), 2: (5, 5)}
        crossing = {0: (2, 2), 1: (0, 2), 2: (5, 6)}
        with tempfile.TemporaryDirectory() as tmp:
            d = Path(tmp)
            (d / "disk.ref.obj").write_text("".join(f"vt {x!r} {y!r}\n" for x, y in reference.values()))
            (d / "x.constraints").write_text("".join(f"{v} {x!r} {y!r}\n" for v, (x, y) in crossing.items()))
            rows = [dict(row(name, success=ok), set="corpus", regime=regime, making="as_is", detail="-",
                         disk_file="disk.off", constraints_file="x.constraints", failure_kind="" if ok else "not_certified",
                         failure_reason="" if ok else "flips remain", disagreement=0, energy_ratio=1, peak_rss_mb=1)
                    for name, ok, regime in (("a", 0, "fold"), ("b", 1, "similarity"), ("c", 0, "similarity"))]
            s = run.summarize(rows, {"corpus_dir": str(d), "subset": "full"})
        counted = {c["from"]: (c["cases"], c["certified"]) for c in s["by_crossings"]["classes"] if c["cases"]}
        self.assertEqual(counted, {1: (1, 0)})   # the similarity cases are left out
        crossings = {f["case_id"]: f["path_crossings"] for f in s["failures"]}
        self.assertEqual(crossings, {"a": 1, "c": None})
        self.assertIn("| 1–7 | 1 | 0 | 0.0% |", run.crossings_table(s))


if __name__ == "__main__":
    unittest.main()
