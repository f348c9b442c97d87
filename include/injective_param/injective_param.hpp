// injective_param/injective_param.hpp — umbrella header: solve(), Options, Result.
//
//   result = solve(mesh, constraints, options)
//       mesh         disk-topology OpenMesh triangle mesh (mesh.hpp); on return its vertex
//                    texcoords hold result.uv.
//       constraints  vertex index -> target (u, v); met exactly (bit for bit) on success.
//   result = solve(V, F, constraints, options)   the same on Eigen matrices: V n×3, F m×3; the UVs
//                    are in result.uv (n×2).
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
// from there: each route harder each time (Options::pull_strengths), the routes in turn
// (straight, farthest first, along turning paths of pull_path.hpp, each constrained vertex with
// its rings carried as a handle), all of them with the first step rule of
// Options::pull_methods, then again with the next; if all of that fails, it starts over from
// P0s made by other inits (Options::restart_inits). The jump and the pulls from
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

#include <atomic>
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

struct Options {  // the measurements behind the defaults that are ours: docs/defaults.md
  InitOptions init;
  SimilarityFitOptions similarity;
  ScaffoldOptions scaffold;
  FlipRemovalOptions flips;
  RemeshOptions remesh;
  SdOptions sd;  // init, pulls and step 7; the init and the pulls take exact Newton steps (they
                 // ignore sd.pcg_iterations: which folds a case keeps is chaotic in their path,
                 // solve.cpp), the init its tolerance from init, the pulls their step rule from
                 // pull_methods
  int max_remesh_rounds = 10;    // remesh + flip-removal rounds before giving up (paper: 10); >= 0
  int remesh_stall_rounds = 1;   // ... or after this many rounds in a row without fewer flips;
                                 // 0 = never
  int max_pull_iterations = 1000;  // SCAF iterations of one pull (step 5'; a path's legs before the
                                 // last get a share each), which also stops when it stalls; >= 1
  std::vector<double> pull_strengths = {1, 10, 100};  // the pull's weight relative to E_mesh, tried
                                 // in turn from the fitted P0: a harder pull gets closer before it
                                 // stalls
  int pull_groups = 3;           // then the same pulls farthest first, the constrained vertices
                                 // joining in this many groups (at most one per vertex); <= 1 =
                                 // none, <= 1000
  int pull_path_steps = 5;       // then along turning as-rigid-as-possible paths of this many legs
                                 // (pull_path.hpp); <= 1 = none, <= 1000
  int pull_handle_rings = 1;     // then with each constrained vertex's rings within this many carried
                                 // along at their offsets first (a rigid handle, not a point); 0 =
                                 // none, <= 1000
  std::vector<SdMethod> pull_methods = {SdMethod::ProjectedNewton, SdMethod::Hybrid};  // every pull
                                 // above with each step rule in turn; empty = no pulls
  double compare_routes_above = 10;  // a success more distorted than this × the fitted P0 after step
                                 // 7 is compared with the first pull of each route and step rule
                                 // still to come (not the certifying pair's later strengths), and
                                 // the least distorted is kept; 0 = never
  std::vector<int> restart_inits = {0, -1, 3, 20};  // when all of that fails: steps 2–5' again from
                                 // P0s of these InitOptions::scaf_iterations (0 = Tutte, -1 =
                                 // converged), in turn; empty = none
  double time_limit_s = 0;       // wall-clock budget of the whole solve, input checks and final exact
                                 // check included; 0 or a budget beyond the clock's range
                                 // (centuries) = none; < 0 is an InputError. The Tutte
                                 // embedding always runs to its end (288k vertices: 7 s)
  int threads = 0;  // the jump and the pulls from one P0 run this many at a time, in their order,
                    // each on its own thread with its own copy of the problem (memory grows with
                    // it); the outcome is that of running them one by one (only a time limit or
                    // a stop request can tell the difference); 0 = one per core, at most 4; 1 =
                    // the calling thread alone; up to 256; always 1 with OpenBLAS's serial build,
                    // which two threads cannot share
  std::function<void(const Progress&)> progress;  // called one call at a time, possibly from one of
                    // solve()'s threads; an exception it throws stops the solve and propagates (a
                    // way to cancel, with no result)
  const std::atomic<bool>* stop_requested = nullptr;  // optional: once it reads true (set from any
                    // thread or a signal handler), the solve stops as at time_limit_s (once the
                    // step under way ends) and returns the best layout so far, certified or not,
                    // Result::interruption saying stop_request; it must outlive the call
};

// What ended a solve before it had done all it would have done: its attempts at the targets, the
// comparison of Options::compare_routes_above, or step 7.
enum class Interruption {
  none,          // nothing: it ran to its end (a success, or every attempt failed)
  time_limit,    // Options::time_limit_s
  stop_request,  // Options::stop_requested, as read when the solve ends: it wins when both
                 // have come by then, whichever came first
};

struct Result {
  bool success = false;        // certified: injective and every constraint met
  std::string message;         // what happened, or what is left when success is false
  Interruption interruption = Interruption::none;  // also named at the start of the message
  std::vector<std::string> warnings;  // about the input, e.g. vertices of no face (set to (0, 0))
  Eigen::MatrixX2d uv;         // the best layout found, n×2 (also on failure)
  Certificate certificate;     // verify() of uv
  std::vector<int> folded_constraints;  // constrained vertices with a flipped or degenerate
                               // triangle of P in their fan, in increasing order (empty on
                               // success): the targets to move or drop first. In each of the
                               // benchmark's 27 failures at cf25137 they held every flip left in P
  std::vector<StageStats> stages;  // in pipeline order; flip_removal/remesh once per round
  int remesh_rounds = 0;
  int flips_after_move = -1;   // flipped or degenerate triangles of P ∪ S after step 4; -1 when
                               // the solve stopped before it
  double initial_energy = 0;   // SD energy of the unconstrained P0
  double energy = 0;           // SD energy of uv
  double seconds = 0;          // wall-clock time of solve(V, F, constraints), input checks and the
                               // final certificate included (the other overloads' conversions
                               // before and after it aside)
};

Result solve(Mesh& mesh, const ConstraintMap& constraints, const Options& options = {});
Result solve(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const ConstraintMap& constraints,
             const Options& options = {});
Result solve(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::VectorXi& b,
             const Eigen::MatrixX2d& bc, const Options& options = {});

}  // namespace injective_param
