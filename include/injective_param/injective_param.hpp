// injective_param/injective_param.hpp — umbrella header: solve(), Options, Result.
//
//   result = solve(mesh, constraints, options)
//       mesh         disk-topology OpenMesh triangle mesh (mesh.hpp); on return its vertex
//                    texcoords hold result.uv.
//       constraints  vertex index -> target (u, v); met exactly (bit for bit) on success.
//   result = solve(V, F, b, bc, options)      libigl-style: V n×3, F m×3, b k constrained vertex
//                    ids, bc k×2 targets (row j for vertex b(j)); a vertex may repeat with the
//                    same target. bc is an Eigen::MatrixX2d: a MatrixXd of another width
//                    converted to it in the caller is Eigen's assertion (or, with NDEBUG,
//                    undefined behaviour) before solve() can check it.
//
// The pipeline (the table in README.md): 1 init (Tutte + SCAF), 2 similarity_fit, 3 scaffold, 4 move the
// constrained vertices onto their targets, 5 flip_removal on P ∪ S, 6 remesh the scaffold and
// go back to 5 while flips remain, 7 sd_optimizer. If flips still remain after 6 (a constrained
// vertex dragged many rings away), 5' restarts from the fitted P0 and pulls the constrained
// vertices to their targets through injective layouts (pull_to_targets), then runs 5–6 again
// from there: harder each time, then farthest first, then along turning paths (pull_path.hpp),
// each of these with the step rules of Options::pull_methods in turn; if all of that fails, it
// starts over from P0s made by other inits (Options::restart_inits). The jump and the pulls from
// one P0 run Options::threads at a time, and the first in their order to certify wins, unless its
// layout is still far more distorted than P0 after step 7: then the first pull of each later route
// and step rule runs too and the least distorted certified layout is kept
// (Options::compare_routes_above).
// Result::success is true only when verify() certifies the final layout: globally injective
// (exact predicates) and every constraint met.
// A failure is a result (success = false, message says what is left), not an exception; bad
// input throws InputError before any work: the mesh, the constraints, and every option, named
// as written ("Options::sd.scaffold_weight must be finite and >= 0, got nan"), also those of
// stages the input would not reach. Including this header never pulls in CGAL.
// Same bits whatever the thread count (Options::threads included), provided a threaded OpenBLAS
// runs on one thread (openblas_set_num_threads(1)): that, and the malloc settings that spare
// large meshes their page faults, are process-wide, so the program makes them:
// apply_process_settings() (process_settings.hpp) does, as the CLI and the examples call it.
#pragma once

#include <injective_param/errors.hpp>
#include <injective_param/flip_removal.hpp>
#include <injective_param/init.hpp>
#include <injective_param/io.hpp>
#include <injective_param/mesh.hpp>
#include <injective_param/process_settings.hpp>
#include <injective_param/remesh.hpp>
#include <injective_param/scaffold.hpp>
#include <injective_param/sd_optimizer.hpp>
#include <injective_param/similarity_fit.hpp>
#include <injective_param/stage.hpp>
#include <injective_param/verify.hpp>

#include <functional>
#include <string>
#include <vector>

namespace injective_param {

struct Progress {
  std::string stage;  // name of the running stage, as in StageStats::stage
  double fraction;    // rough completion of that stage in [0, 1]
  int attempt = 1;    // which try at reaching the targets runs: 1 = the first P0 and the jump
                      // (steps 1–6), then one per pull (step 5') and per restart (Options::
                      // restart_inits, compare_routes_above), in the order solve() makes
                      // them; during step 7 (stage "sd_optimizer") the last one made
  int attempts = 1;   // the most tries this solve can make: it stops at the first certified one
                      // (and the few that compare_routes_above adds after it)
};

struct Options {
  InitOptions init;
  SimilarityFitOptions similarity;
  ScaffoldOptions scaffold;
  FlipRemovalOptions flips;
  RemeshOptions remesh;
  SdOptions sd;  // init, pulls and step 7; the init and the pulls ignore sd.pcg_iterations (exact
                 // Newton steps: which folds a case keeps is chaotic in their path, see solve.cpp);
                 // the init takes its tolerance from init, the pulls their step rule from pull_methods
  int max_remesh_rounds = 10;  // remesh + flip-removal rounds before giving up (paper: 10); >= 0
  int remesh_stall_rounds = 1;  // ... or after this many rounds in a row without fewer flips (0 =
                                // never): of 317 certified benchmark cases one reached its success
                                // in rounds after such a round (camel-patch2.boundary.1, which the
                                // pulls then certify instead, energy +4%); those rounds took 7% of
                                // the run's time
  int max_pull_iterations = 1000;  // (>= 1) when the jump to the targets fails: SCAF iterations pulling
                                   // the constrained vertices there through injective layouts
                                   // (a pull also stops when it stalls)
  std::vector<double> pull_strengths = {1, 10, 100};  // the pull's share of the objective,
                                  // relative to E_mesh, tried in turn from the fitted P0 while
                                  // flips remain: a harder pull gets closer before the distortion
                                  // stalls it. Of 56 benchmark failures of {1} with 200 iterations,
                                  // {1, 10, 100} rescued 7, with 1000 iterations 9. Raising a
                                  // stalled pull's strength ×10 (up to 10⁴) instead of stopping it
                                  // rescued none of 10 failures of the published run (feb9c62: 5 fold, 5 dense)
  int pull_groups = 3;  // then the same pulls farthest first: the constrained vertices join in
                        // this many groups (at most one per vertex), farthest from their targets
                        // first, the others free until their turn; <= 1 = none, <= 1000. Of the 30
                        // benchmark failures (<= 3.2k vertices) of the straight pulls, 3 groups
                        // certified 7, 5 groups 6
  int pull_path_steps = 5;  // then the same pulls again along as-rigid-as-possible paths in this
                            // many legs (pull_path.hpp), turning close swapped pairs around each
                            // other; <= 1 = none, <= 1000. Of those 30 failures, alone 4, after farthest
                            // first 3 more (10 together); of the 35 up to 5.1k vertices, alone 5
  std::vector<SdMethod> pull_methods = {SdMethod::ProjectedNewton, SdMethod::Hybrid};  // all the
                            // pulls above with each step rule in turn; empty = no pulls. A pull
                            // re-weights its objective every iteration, so Hybrid's SLIM steps
                            // keep lowering it by more than hybrid_switch and Newton's turn comes
                            // late: Newton alone takes a third of the iterations (scaling L2 34
                            // against 85, L3 34 against 91). Which folds a case keeps is chaotic
                            // in the path: of the 260 benchmark cases up to 5k vertices, Newton
                            // alone lost 6 that Hybrid certifies and gained 1; both, 1 gained
  double compare_routes_above = 10;  // when an attempt certifies a layout whose SD energy after
                            // step 7 is above this many times the fitted P0's, the first pull of
                            // each route and step rule still to come (not the certifying pair's
                            // later strengths) runs too and the certified layout
                            // of lowest energy after step 7 is kept; 0 = never (solve.cpp,
                            // optimize_and_compare, says why)
  std::vector<int> restart_inits = {0, -1, 3, 20};  // when every attempt above fails: all of
                            // steps 2–5' again from a P0 made with each of these
                            // InitOptions::scaf_iterations in turn (0 = Tutte only, -1 = SCAF to
                            // convergence); empty = none. Which folds a case keeps is chaotic in
                            // where it starts: of the 19 benchmark cases (791bf3a) that finished
                            // every attempt uncertified, Tutte's P0 certified 2 and the converged
                            // one 1. A failure then takes up to five times as long as one pass.
                            // 3 and 20 are more tickets in that lottery, for the rare failures of
                            // the easy regimes: of 790 perturb cases (fresh seeds on the corpus's
                            // disks up to 12k vertices), every attempt from the first three P0s
                            // left 6 uncertified, and P0s of 1, 2, 3, 10, 20 and 50 SCAF
                            // iterations certified 1, 2, 2, 0, 2 and 0 of them (3 and 20 together
                            // 3); with these defaults, 460 further fresh cases left 2 to the new
                            // P0s, and 3 certified 1. Of the 12 corpus cases (dense, fold) that
                            // finish every attempt uncertified, 3 and 20 certified none (nor did
                            // 1, 3 and 10 the 15 of the run feb9c62). Appended last, they change no
                            // case that the first three P0s certify
  double time_limit_s = 0;     // wall-clock budget for the whole solve, final exact check included; 0 or
                               // a budget beyond the clock's range (centuries) = none; < 0 is an InputError.
                               // The Tutte embedding is always computed (288k vertices: 7 s)
  int threads = 0;  // the jump and the pulls from one P0 run this many at a time, in their order,
                    // each on its own thread; the outcome is the one of running them one by one, so
                    // the bits do not depend on it (only a time limit can tell). 0 = one per core,
                    // at most 4; 1 = on the calling thread alone; up to 256. Each running attempt
                    // holds its own copy of the layout and its linear systems (memory grows with
                    // it). With OpenBLAS's serial build, which is not safe to call from two threads
                    // at once, always 1. Two threads against one, in the benchmark runs of
                    // 2026-12-18 and -19 (machines of the same kind): the 108 cases certified in
                    // both that needed pulls took a median 1.36× less time (up to 2.6×), the 220
                    // the jump certifies 7% more (the first pull competes with the jump for memory
                    // bandwidth until it is cancelled), peak RSS a median 13% more (at most 2.4×)
  std::function<void(const Progress&)> progress;  // called one call at a time, from the calling
                    // thread or, when attempts run on several threads (threads != 1 on a machine
                    // with several cores), from one of solve()'s own; an exception it
                    // throws stops the solve and leaves solve() as it was thrown (a way to cancel)
};

struct Result {
  bool success = false;        // certified: injective and every constraint met
  std::string message;         // what happened, or what is left when success is false
  std::vector<std::string> warnings;  // about the input, e.g. vertices of no face (set to (0, 0))
  Eigen::MatrixX2d uv;         // the best layout found, n×2 (also on failure)
  Certificate certificate;     // verify() of uv
  std::vector<int> folded_constraints;  // constrained vertices with a flipped or degenerate
                               // triangle of P in their fan, in increasing order (empty on
                               // success): the targets to move or drop first. In 30 of the
                               // benchmark's 31 failures (791bf3a) these fans held every flip left
  std::vector<StageStats> stages;  // in pipeline order; flip_removal/remesh once per round
  int remesh_rounds = 0;
  int flips_after_move = -1;   // flipped or degenerate triangles of P ∪ S after step 4
  double initial_energy = 0;   // SD energy of the unconstrained P0
  double energy = 0;           // SD energy of uv
  double seconds = 0;
};

Result solve(Mesh& mesh, const ConstraintMap& constraints, const Options& options = {});
Result solve(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const ConstraintMap& constraints,
             const Options& options = {});
Result solve(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::VectorXi& b,
             const Eigen::MatrixX2d& bc, const Options& options = {});

}  // namespace injective_param
