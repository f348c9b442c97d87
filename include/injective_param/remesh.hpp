// injective_param/remesh.hpp — edge-based remeshing of the scaffold's interior, in the current
// (possibly flipped) layout, to give flip removal room to work (Botsch–Kobbelt 2004 style).
// Pipeline step 6: runs when flip removal on P ∪ S stalls.
//
//   stats = remesh_scaffold(UV, S, opts, control)
//
// Inputs
//   UV   n×2 positions of P's vertices (n = S.num_mesh_vertices). Never moved: S's inner
//        boundary vertices are P's boundary vertices and keep these positions.
//   S    scaffold in union numbering (scaffold.hpp), consistently oriented, with two boundary
//        loops as a surface of its own: the box (outer) and P's boundary (inner). The box vertices
//        must be S.points rows 0..B-1, i.e. S.box_vertices = {n, ..., n+B-1} in any order.
// Output (S, in place)
//   - box: same ids, bit-identical S.points rows 0..B-1, same boundary edges;
//   - inner boundary: exactly P's boundary (same vertices, same edges, same direction);
//   - interior scaffold points: S.points rows B.. (compact; unreferenced input rows dropped);
//   - S.faces: new connectivity of the same annulus, in union numbering, with the input's
//     combinatorial orientation (kept even where the geometry is flipped).
//   Throws InputError when UV does not have n rows, S.faces has an index out of range or cannot be
//   built into a manifold halfedge mesh, the box rows are not first, or an option is out of range
//   (validate_options: split_ratio <= 0, collapse_ratio < 0, growth < 1, max_faces_factor <= 0, or
//   not finite; a negative pass or iteration count).
//   A layout with a non-finite corner in S is left untouched (those triangles count as flipped).
// Stats: stage "remesh"; iterations = completed rounds; history = S's face count after each round;
//   flips_before/after = S's triangles with non-positive signed area (exact predicate) in the
//   layout [UV; S.points]; stopped_by_time when the deadline cut the rounds short. The deadline is
//   checked between smoothing sweeps and rounds: an already expired control returns at once with S
//   untouched, a later expiry returns the (valid) intermediate scaffold.
//
// Algorithm. Locked vertices: all boundary vertices of S (box and P's boundary); only vertices
// strictly inside S move. L = mean edge length of S (all edges, input layout); at the start of a
// round, L is multiplied by opts.growth if S has reached cap = opts.max_faces_factor × its input
// face count. Smooth smoothing_passes times, then `iterations` rounds of
//   1. split at the midpoint every interior edge whose two ends are locked (its triangles have a
//      single movable corner each: that is what pins a scaffold squeezed between a moved inner
//      boundary and the box; the paper names inner-boundary pairs, box–box and box–inner chords
//      pin the same way), and every interior edge longer than split_ratio·L while S is below
//      the cap; at most 10 sweeps over the edges. (Sweeps and cap are what make this terminate:
//      next to a locked edge longer than 2·split_ratio·L no edge ever gets short enough.)
//   2. collapse interior edges shorter than collapse_ratio·L, always a free vertex into its
//      neighbour (locked vertices never move), if OpenMesh's is_collapse_ok agrees, no new edge
//      is longer than split_ratio·L (otherwise step 1 would undo it) and no new interior edge joins
//      two locked vertices;
//   3. flip interior edges when the sum of |valence − target| over the four vertices decreases
//      (target 6 inside, 4 on the boundary), never creating an interior edge between two locked
//      vertices;
//   4. smooth iteration_smoothing_passes times.
// Smoothing is Gauss–Seidel in vertex order, towards the uniform barycentre of the 1-ring
// (tangential smoothing is plain barycentric smoothing in 2D).
// Geometry guard: the layout may already be flipped, so no step assumes positive areas. A
// collapse, flip or smoothing move is accepted only if, over the triangles it changes, it adds no
// nearly degenerate triangle (exactly collinear or |area| < 1e-12·L²) and either (a) they had no
// non-positive triangle (exact orientation) and still have none, or (b) they had some and their
// total inverted area does not grow. (b) rather than "no more flipped triangles": inside a fold,
// most moves that untangle it change which triangles are flipped before they reduce how many.
// A smoothing move that fails is retried at 1/2 and 1/4 of the step. Splits are always done: a
// midpoint split keeps each triangle's sign up to the rounding of the midpoint, which matters only
// for triangles already ~1e-16·L² thin. Hence a scaffold without flipped (or nearly degenerate)
// triangles stays without flipped triangles, while a fold's inverted area can only shrink under
// collapses, flips and smoothing. Splitting inside a fold multiplies its triangles, so the number
// of flipped triangles (flips_after) may grow even as the fold shrinks.
// Deterministic: every pass visits elements in index order; no hashing, no threads.
// Cost: linear in S's size per sweep; about 1 s for a 60k-face scaffold with the defaults
// (10 + 10 smoothing sweeps, 10 rounds), a few ms for a few hundred faces.
#pragma once

#include <injective_param/scaffold.hpp>
#include <injective_param/stage.hpp>

#include <Eigen/Core>

#include <string>

namespace injective_param {

struct RemeshOptions {
  int smoothing_passes = 10;          // initial smoothing sweeps (paper: 10); 0–1000
  int iterations = 10;                // split/collapse/flip/smooth rounds (paper: 10); 0–1000
  double split_ratio = 7.0 / 3;       // split edges longer than this × L (paper: 7L/3)
  double collapse_ratio = 2.0 / 5;    // collapse edges shorter than this × L (paper: 2L/5)
  double max_faces_factor = 4.0;      // cap = this × input face count: no long-edge split past it,
                                      // and L grows while S is at it (our choice; paper: "if too
                                      // large"); (0, 100]
  double growth = 1.2;                // factor applied to L per round while S is at the cap (our choice)
  int iteration_smoothing_passes = 1; // smoothing sweeps at the end of each round (Botsch–Kobbelt: 1); 0–1000
};

StageStats remesh_scaffold(const Eigen::MatrixX2d& UV, Scaffold& S, const RemeshOptions& options = {},
                           const StageControl& control = {});

// InputError naming the first option out of range, as `name`.field (remesh_scaffold checks its
// own; solve() checks Options::remesh up front).
void validate_options(const RemeshOptions& options, const std::string& name);

}  // namespace injective_param
