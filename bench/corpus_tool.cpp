// ip-corpus — the geometric half of the benchmark's corpus builder (bench/make_corpus.py drives it).
//
//   ip-corpus patch MESH SEED FACES OUT.off      a disk grown from face SEED of MESH: faces are added
//                                                in breadth-first order, each only if the patch stays
//                                                a topological disk, until FACES faces (a warning
//                                                when it runs out of such faces first).
//   ip-corpus cut MESH OUT.off                   a closed genus-0 MESH cut open along the shortest
//                                                path between two far-apart vertices; the seam's
//                                                inner vertices are duplicated (copies appended).
//   ip-corpus subdivide MESH LEVELS OUT.off      LEVELS rounds of Loop subdivision (OpenMesh);
//                                                vertex i of MESH stays vertex i.
//   ip-corpus reference MESH OUT.obj             the reference layout the targets are drawn from:
//                                                Tutte, then free-boundary SCAF (the solver's P0).
//   ip-corpus constraints MESH REF.obj REGIME SEED OUT.constraints
//                                                constrained vertices (pairwise graph distance >= 3)
//                                                and distinct targets for one regime: perturb, fold,
//                                                boundary, similarity, dense; or twist
//                                                (twisted_layout) or drag (the reference pulled by
//                                                pull_to_targets): targets read off an injective
//                                                layout, which is certified and written beside OUT
//                                                as NAME.witness.obj: the case is feasible.
// Every command prints one line `key=value ...` describing what it made, for the manifest.
// Randomness is a seeded mt19937_64 mapped to doubles by hand, salted by fixed numbers
// (regime_salt), so a seed draws the same numbers with any standard library; the cases made
// from them are as portable as the floating-point math (cos, sin, exp, log) is. No expression
// makes two draws, whose order C++ leaves to the compiler: each is named first, in the order
// GCC 12 made them when the published corpus was drawn.
#include <injective_param/detail/sparse_cholesky.hpp>
#include <injective_param/init.hpp>
#include <injective_param/io.hpp>
#include <injective_param/mesh.hpp>
#include <injective_param/process_settings.hpp>
#include <injective_param/sd_optimizer.hpp>
#include <injective_param/verify.hpp>

#include <OpenMesh/Tools/Subdivider/Uniform/LoopT.hh>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <queue>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace ip = injective_param;

namespace {

struct Rng {
  std::mt19937_64 engine;
  explicit Rng(unsigned long long seed) : engine(seed) {}
  double uniform(double lo = 0, double hi = 1) {
    return lo + (hi - lo) * static_cast<double>(engine() >> 11) * 0x1.0p-53;
  }
  int integer(int lo, int hi) {  // inclusive
    return lo + static_cast<int>(engine() % static_cast<unsigned long long>(hi - lo + 1));
  }
  double sign() { return uniform() < 0.5 ? -1 : 1; }
  void shuffle(std::vector<int>& items) {  // Fisher-Yates
    for (size_t i = items.size(); i > 1; --i) std::swap(items[i - 1], items[integer(0, static_cast<int>(i) - 1)]);
  }
};

void write_off(const std::string& path, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  FILE* out = std::fopen(path.c_str(), "w");
  if (!out) throw std::runtime_error("cannot write " + path);
  std::fprintf(out, "OFF\n%d %d 0\n", static_cast<int>(V.rows()), static_cast<int>(F.rows()));
  for (Eigen::Index i = 0; i < V.rows(); ++i) std::fprintf(out, "%.17g %.17g %.17g\n", V(i, 0), V(i, 1), V(i, 2));
  for (Eigen::Index f = 0; f < F.rows(); ++f) std::fprintf(out, "3 %d %d %d\n", F(f, 0), F(f, 1), F(f, 2));
  if (std::fclose(out) != 0) throw std::runtime_error("cannot write " + path);
}

ip::MeshData read(const std::string& path, bool uv = false) {
  ip::ReadOptions options;
  options.read_uv = uv;
  return ip::read_mesh(path, options);
}

void require_disk(const Eigen::MatrixXi& F, int n, const std::string& what) {
  const ip::Topology topology = ip::analyze_topology(F, n);
  if (!topology.is_disk()) throw std::runtime_error(what + " is not a disk: " + topology.why_not_disk());
}

// Keeps the listed faces and the vertices they use, renumbered in order of first use.
void extract(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const std::vector<int>& keep,
             Eigen::MatrixXd& V_out, Eigen::MatrixXi& F_out) {
  std::vector<int> new_index(V.rows(), -1);
  std::vector<int> order;
  F_out.resize(static_cast<Eigen::Index>(keep.size()), 3);
  for (size_t k = 0; k < keep.size(); ++k)
    for (int c = 0; c < 3; ++c) {
      int& id = new_index[F(keep[k], c)];
      if (id < 0) {
        id = static_cast<int>(order.size());
        order.push_back(F(keep[k], c));
      }
      F_out(static_cast<Eigen::Index>(k), c) = id;
    }
  V_out.resize(static_cast<Eigen::Index>(order.size()), 3);
  for (size_t i = 0; i < order.size(); ++i) V_out.row(static_cast<Eigen::Index>(i)) = V.row(order[i]);
}

using EdgeFaces = std::map<std::pair<int, int>, std::vector<int>>;  // (min, max) -> faces

EdgeFaces edge_faces(const Eigen::MatrixXi& F) {
  EdgeFaces edges;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      int a = F(f, c), b = F(f, (c + 1) % 3);
      edges[{std::min(a, b), std::max(a, b)}].push_back(static_cast<int>(f));
    }
  return edges;
}

// Grows the patch one face at a time. Adding a face keeps a disk a disk exactly when the face
// meets the patch in a path of its own edges: one edge with the opposite corner outside the
// patch, or two edges. One edge with the opposite corner already in the patch would pinch it,
// three would close it.
int cmd_patch(const std::string& in, int seed, int target_faces, const std::string& out) {
  const ip::MeshData mesh = read(in);
  const Eigen::MatrixXi& F = mesh.F;
  const int m = static_cast<int>(F.rows());
  if (target_faces < 1 || target_faces > m) throw std::runtime_error("FACES must be in [1, " + std::to_string(m) + "]");
  const EdgeFaces edges = edge_faces(F);
  auto neighbour = [&](int f, int c) {  // the face across edge c of f, or -1
    int a = F(f, c), b = F(f, (c + 1) % 3);
    const std::vector<int>& fs = edges.at({std::min(a, b), std::max(a, b)});
    for (int g : fs)
      if (g != f) return g;
    return -1;
  };
  std::vector<char> in_patch(m, 0);
  std::vector<int> vertex_use(mesh.V.rows(), 0);
  std::vector<int> patch;
  std::deque<int> queue;
  auto add = [&](int f) {
    in_patch[f] = 1;
    patch.push_back(f);
    for (int c = 0; c < 3; ++c) {
      ++vertex_use[F(f, c)];
      int g = neighbour(f, c);
      if (g >= 0 && !in_patch[g]) queue.push_back(g);
    }
  };
  if (seed < 0 || seed >= m)
    throw std::runtime_error("SEED is the seed face's index: it must be in [0, " + std::to_string(m - 1) + "]");
  add(seed);
  while (static_cast<int>(patch.size()) < target_faces && !queue.empty()) {
    const int f = queue.front();
    queue.pop_front();
    if (in_patch[f]) continue;
    int shared = 0, shared_edge = -1;
    for (int c = 0; c < 3; ++c) {
      int g = neighbour(f, c);
      if (g >= 0 && in_patch[g]) ++shared, shared_edge = c;
    }
    const bool ok = shared == 2 || (shared == 1 && vertex_use[F(f, (shared_edge + 2) % 3)] == 0);
    if (ok) add(f);  // a rejected face is queued again when another neighbour joins
  }
  Eigen::MatrixXd V_out;
  Eigen::MatrixXi F_out;
  std::sort(patch.begin(), patch.end());
  extract(mesh.V, F, patch, V_out, F_out);
  require_disk(F_out, static_cast<int>(V_out.rows()), "the grown patch");
  // A patch that ran out of faces it could add while staying a disk (a small component, or the
  // last faces of a closed surface) is still a patch, but not the one asked for.
  if (static_cast<int>(F_out.rows()) < target_faces)
    std::fprintf(stderr, "warning: %s: the patch stopped at %d faces of the %d asked for (no face left that keeps it a disk)\n",
                 in.c_str(), static_cast<int>(F_out.rows()), target_faces);
  write_off(out, V_out, F_out);
  std::printf("vertices=%d faces=%d\n", static_cast<int>(V_out.rows()), static_cast<int>(F_out.rows()));
  return 0;
}

// Dijkstra over edge lengths from `source`; returns distances and predecessors.
void dijkstra(const Eigen::MatrixXd& V, const std::vector<std::vector<int>>& adjacency, int source,
              std::vector<double>& dist, std::vector<int>& previous) {
  const int n = static_cast<int>(adjacency.size());
  dist.assign(n, std::numeric_limits<double>::infinity());
  previous.assign(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  dist[source] = 0;
  heap.push({0, source});
  while (!heap.empty()) {
    auto [d, v] = heap.top();
    heap.pop();
    if (d > dist[v]) continue;
    for (int w : adjacency[v]) {
      double nd = d + (V.row(v) - V.row(w)).norm();
      if (nd < dist[w]) {
        dist[w] = nd;
        previous[w] = v;
        heap.push({nd, w});
      }
    }
  }
}

std::vector<std::vector<int>> vertex_adjacency(const Eigen::MatrixXi& F, int n) {
  std::vector<std::set<int>> sets(n);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      sets[F(f, c)].insert(F(f, (c + 1) % 3));
      sets[F(f, (c + 1) % 3)].insert(F(f, c));
    }
  std::vector<std::vector<int>> adjacency(n);
  for (int v = 0; v < n; ++v) adjacency[v].assign(sets[v].begin(), sets[v].end());
  return adjacency;
}

int farthest(const std::vector<double>& dist) {
  int best = 0;
  for (int v = 1; v < static_cast<int>(dist.size()); ++v)
    if (std::isfinite(dist[v]) && dist[v] > dist[best]) best = v;
  return best;
}

// Cutting a sphere along a simple path gives a disk. At each inner seam vertex p, the faces met
// turning counter-clockwise from the next seam edge to the previous one lie left of the seam and
// keep p; the others (right of the seam) get p's copy. The seam's two ends stay single.
int cmd_cut(const std::string& in, const std::string& out) {
  const ip::MeshData mesh = read(in);
  const Eigen::MatrixXi& F = mesh.F;
  const int n = static_cast<int>(mesh.V.rows());
  const ip::Topology topology = ip::analyze_topology(F, n);
  if (topology.num_boundary_loops != 0 || topology.euler_characteristic != 2 || topology.num_components != 1 ||
      topology.num_nonmanifold_edges + topology.num_misoriented_edges + topology.num_nonmanifold_vertices > 0) {
    std::string why;
    auto add = [&why](const std::string& what) { why += (why.empty() ? "" : "; ") + what; };
    if (topology.num_components != 1) add(std::to_string(topology.num_components) + " connected components");
    if (topology.num_boundary_loops != 0) add(std::to_string(topology.num_boundary_loops) + " boundary loop(s)");
    // The genus only means something for an oriented manifold (then χ = 2 - 2g).
    if (topology.num_nonmanifold_edges + topology.num_misoriented_edges + topology.num_nonmanifold_vertices > 0)
      add("not an oriented manifold");
    else if (topology.num_components == 1 && topology.num_boundary_loops == 0)
      add("genus " + std::to_string((2 - topology.euler_characteristic) / 2));
    throw std::runtime_error(in + " is not a closed genus-0 surface: " + why);
  }
  const auto adjacency = vertex_adjacency(F, n);
  std::vector<double> dist;
  std::vector<int> previous;
  dijkstra(mesh.V, adjacency, F(0, 0), dist, previous);
  const int a = farthest(dist);
  dijkstra(mesh.V, adjacency, a, dist, previous);
  const int b = farthest(dist);
  std::vector<int> seam;  // a ... b
  for (int v = b; v >= 0; v = previous[v]) seam.push_back(v);
  std::reverse(seam.begin(), seam.end());
  if (seam.size() < 3) throw std::runtime_error("seam too short to cut");

  // corner_face[(p, q)] = the face whose corner after p is q (one per directed edge on a manifold).
  std::map<std::pair<int, int>, int> corner_face;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) corner_face[{F(f, c), F(f, (c + 1) % 3)}] = static_cast<int>(f);
  auto third = [&](int f, int p, int q) {
    for (int c = 0; c < 3; ++c)
      if (F(f, c) != p && F(f, c) != q) return F(f, c);
    return -1;
  };
  Eigen::MatrixXi F_out = F;
  Eigen::MatrixXd V_out(n + static_cast<Eigen::Index>(seam.size()) - 2, 3);
  V_out.topRows(n) = mesh.V;
  for (size_t i = 1; i + 1 < seam.size(); ++i) {
    const int p = seam[i], next = seam[i + 1], prev = seam[i - 1];
    const int copy = n + static_cast<int>(i) - 1;
    V_out.row(copy) = mesh.V.row(p);
    std::set<int> left;
    for (int q = next, steps = 0; q != prev; ++steps) {
      if (steps > static_cast<int>(adjacency[p].size())) throw std::runtime_error("non-manifold fan while cutting");
      const int f = corner_face.at({p, q});
      left.insert(f);
      q = third(f, p, q);
    }
    for (int w : adjacency[p]) {
      auto it = corner_face.find({p, w});
      if (it == corner_face.end() || left.count(it->second)) continue;
      for (int c = 0; c < 3; ++c)
        if (F_out(it->second, c) == p) F_out(it->second, c) = copy;
    }
  }
  require_disk(F_out, static_cast<int>(V_out.rows()), "the cut mesh");
  write_off(out, V_out, F_out);
  std::printf("vertices=%d faces=%d seam_edges=%d\n", static_cast<int>(V_out.rows()), static_cast<int>(F_out.rows()),
              static_cast<int>(seam.size()) - 1);
  return 0;
}

int cmd_subdivide(const std::string& in, int levels, const std::string& out) {
  const ip::MeshData data = read(in);
  ip::Mesh mesh = ip::build_mesh(data.V, data.F);
  OpenMesh::Subdivider::Uniform::LoopT<ip::Mesh, double> loop;
  loop.attach(mesh);
  loop(static_cast<size_t>(levels));
  loop.detach();
  mesh.garbage_collection();
  const Eigen::MatrixXd V = ip::vertices(mesh);
  const Eigen::MatrixXi F = ip::faces(mesh);
  require_disk(F, static_cast<int>(V.rows()), "the subdivided mesh");
  write_off(out, V, F);
  std::printf("vertices=%d faces=%d\n", static_cast<int>(V.rows()), static_cast<int>(F.rows()));
  return 0;
}

int cmd_reference(const std::string& in, const std::string& out) {
  const ip::MeshData mesh = read(in);
  ip::validate_disk_mesh(mesh.V, mesh.F);
  Eigen::MatrixX2d UV;
  ip::InitOptions init;
  init.scaf_iterations = -1;  // to convergence, whatever the solver's default: the corpus stays put
  ip::SdOptions sd;
  sd.pcg_iterations = 0;  // exact Newton steps, as when the published corpus was drawn
  const ip::StageStats stats = ip::initial_layout(mesh.V, mesh.F, UV, init, sd);
  ip::write_obj(out, mesh.V, mesh.F, UV);
  std::printf("reference_energy=%.17g scaf_iterations=%d\n", stats.energy_after, stats.iterations);
  return 0;
}

// Marks v and every vertex within 2 edges of it.
void mark_within_two(const std::vector<std::vector<int>>& adjacency, int v, std::vector<char>& marks) {
  marks[v] = 1;
  for (int w : adjacency[v]) {
    marks[w] = 1;
    for (int x : adjacency[w]) marks[x] = 1;
  }
}

// Chooses up to `count` vertices among `candidates` (in random order), no two within graph
// distance 2 of each other, so no face or edge joins two constrained vertices.
// `chosen`: vertices already constrained (kept and counted; the caller keeps them apart).
std::vector<int> pick_spread(const std::vector<std::vector<int>>& adjacency, std::vector<int> candidates, int count,
                             Rng& rng, std::vector<int> chosen = {}) {
  rng.shuffle(candidates);
  std::vector<char> blocked(adjacency.size(), 0);
  for (int v : chosen) mark_within_two(adjacency, v, blocked);
  for (int v : candidates) {
    if (static_cast<int>(chosen.size()) >= count) break;
    if (blocked[v]) continue;
    chosen.push_back(v);
    mark_within_two(adjacency, v, blocked);
  }
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

// Vertices at graph distance exactly `d` from v.
std::vector<int> ring(const std::vector<std::vector<int>>& adjacency, int v, int d) {
  std::vector<int> front{v}, seen{v};
  for (int k = 0; k < d; ++k) {
    std::vector<int> next;
    for (int u : front)
      for (int w : adjacency[u])
        if (std::find(seen.begin(), seen.end(), w) == seen.end()) seen.push_back(w), next.push_back(w);
    front = std::move(next);
  }
  return front;
}

// The `twist` regime's layout: R moved everywhere, then twisted locally around close pairs.
// Everywhere: an area-preserving stretch by 1.2-1.6 along a random axis, then one wide twist
// (radius 0.3-0.6 of the diagonal, 45-120 degrees either way) about a random vertex. Locally: up
// to `count` disjoint twists, each centred midway between two interior vertices 3 edges apart
// (its `pairs` entry; pairs at least 3 edges from each other), radius 4-10 local edge lengths,
// 150-220 degrees either way, its disk off the boundary. A twist turns the points at distance r
// from its centre by angle·(1 - r/radius)²: a homeomorphism of the plane, so the layout stays
// injective unless a triangle flips (exact test) or (the wide twist, which may move the
// boundary) two boundary edges cross. A twist that would is tried again at 85% and 70% of its
// angle, then dropped; the caller certifies the result exactly.
Eigen::MatrixX2d twisted_layout(const Eigen::MatrixX2d& R, const Eigen::MatrixXi& F,
                                const std::vector<std::vector<int>>& adjacency, const std::vector<char>& on_boundary,
                                int count, Rng& rng, std::vector<std::pair<int, int>>& pairs) {
  const int n = static_cast<int>(R.rows());
  std::vector<std::vector<int>> faces_of(n);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) faces_of[F(f, c)].push_back(static_cast<int>(f));
  std::vector<int> used, order;  // vertices of some face; those off the boundary, shuffled
  for (int v = 0; v < n; ++v)
    if (!adjacency[v].empty()) {
      used.push_back(v);
      if (!on_boundary[v]) order.push_back(v);
    }
  rng.shuffle(order);

  const double axis = rng.uniform(0, M_PI), stretch = rng.uniform(1.2, 1.6);
  const Eigen::Matrix2d turn = Eigen::Rotation2Dd(axis).toRotationMatrix();
  const Eigen::Matrix2d affine = turn * Eigen::Vector2d(stretch, 1 / stretch).asDiagonal() * turn.transpose();
  Eigen::MatrixX2d W = R * affine.transpose();

  // W twisted about `centre`, or nothing (empty) when a face of a moved vertex stops being positive.
  auto twisted = [&](const Eigen::Vector2d& centre, double radius, double angle, bool* moved_boundary) {
    Eigen::MatrixX2d trial = W;
    std::vector<int> inside;
    std::vector<char> touched(F.rows(), 0);
    for (int u : used) {
      const Eigen::Vector2d d = W.row(u).transpose() - centre;
      if (d.norm() >= radius) continue;
      const double s = 1 - d.norm() / radius;
      trial.row(u) = (centre + Eigen::Rotation2Dd(angle * s * s) * d).transpose();
      inside.push_back(u);
      *moved_boundary = *moved_boundary || on_boundary[u];
    }
    std::vector<int> faces;
    for (int u : inside)
      for (int f : faces_of[u])
        if (!touched[f]) touched[f] = 1, faces.push_back(f);
    Eigen::MatrixXi moved(faces.size(), 3);
    for (size_t k = 0; k < faces.size(); ++k) moved.row(k) = F.row(faces[k]);
    return ip::count_nonpositive_triangles(moved, trial) == 0 ? trial : Eigen::MatrixX2d();
  };

  const Eigen::Vector2d lo = W.colwise().minCoeff(), hi = W.colwise().maxCoeff();
  const Eigen::Vector2d wide_centre = W.row(used[rng.integer(0, static_cast<int>(used.size()) - 1)]).transpose();
  const double wide_radius = rng.uniform(0.3, 0.6) * (hi - lo).norm();
  const double wide_sign = rng.sign();
  const double wide_angle = wide_sign * rng.uniform(45, 120) * M_PI / 180;
  for (double scale : {1.0, 0.85, 0.7}) {
    bool moved_boundary = false;
    const Eigen::MatrixX2d trial = twisted(wide_centre, wide_radius, scale * wide_angle, &moved_boundary);
    if (trial.rows() > 0 && (!moved_boundary || ip::verify(F, trial).injective)) {
      W = trial;
      break;
    }
  }

  std::vector<std::pair<Eigen::Vector2d, double>> twists;  // centre, radius
  std::vector<char> near_pair(n, 0);  // within 2 edges of a paired vertex
  const int tries = std::min<int>(static_cast<int>(order.size()), 100 * count);
  for (int i = 0; i < tries && static_cast<int>(pairs.size()) < count; ++i) {
    const int v = order[i];
    if (near_pair[v]) continue;
    std::vector<int> far;
    for (int w : ring(adjacency, v, 3))
      if (!on_boundary[w] && !near_pair[w]) far.push_back(w);
    if (far.empty()) continue;
    const int w = far[rng.integer(0, static_cast<int>(far.size()) - 1)];
    double edge_sum = 0;
    int edges = 0;
    for (int u : {v, w})
      for (int x : adjacency[u]) edge_sum += (W.row(u) - W.row(x)).norm(), ++edges;
    const double radius = rng.uniform(4, 10) * edge_sum / edges;
    const double sign = rng.sign();
    const double angle = sign * rng.uniform(150, 220) * M_PI / 180;
    const Eigen::Vector2d centre = 0.5 * (W.row(v) + W.row(w)).transpose();
    bool apart = true;
    for (const auto& [c, r] : twists) apart = apart && (centre - c).norm() >= radius + r;
    if (!apart) continue;
    for (double scale : {1.0, 0.85, 0.7}) {
      bool moved_boundary = false;
      const Eigen::MatrixX2d trial = twisted(centre, radius, scale * angle, &moved_boundary);
      if (moved_boundary) break;
      if (trial.rows() == 0) continue;
      W = trial;
      twists.push_back({centre, radius});
      pairs.push_back({v, w});
      for (int u : {v, w}) mark_within_two(adjacency, u, near_pair);
      break;
    }
  }
  return W;
}

// Largest turn (degrees) of the segment joining a pair, from layout A to layout B.
double largest_turn(const Eigen::MatrixX2d& A, const Eigen::MatrixX2d& B, const std::vector<std::pair<int, int>>& pairs) {
  double largest = 0;
  for (const auto& [v, w] : pairs) {
    const Eigen::Vector2d a = A.row(w) - A.row(v), b = B.row(w) - B.row(v);
    largest = std::max(largest, std::abs(std::atan2(a.x() * b.y() - a.y() * b.x(), a.dot(b))) * 180 / M_PI);
  }
  return largest;
}

// Each regime's part of a case's seed: std::hash<std::string>{}(regime) % 1000003 as GCC 12's
// libstdc++ computed it when the corpus was made, written out because std::hash is the standard
// library's own choice, and a seed must mean the same case with any of them.
unsigned long long regime_salt(const std::string& regime) {
  static const std::map<std::string, unsigned long long> salt = {
      {"perturb", 224430}, {"fold", 316696},  {"boundary", 343232},
      {"similarity", 529086}, {"dense", 513940}, {"twist", 938300}, {"drag", 771113}};  // drag's: any fixed number
  const auto found = salt.find(regime);
  if (found == salt.end())
    throw std::runtime_error("unknown regime '" + regime + "' (perturb, fold, boundary, similarity, dense, twist, drag)");
  return found->second;
}

int cmd_constraints(const std::string& mesh_path, const std::string& ref_path, const std::string& regime,
                    unsigned long long seed, const std::string& out) {
  const unsigned long long salt = regime_salt(regime);  // an unknown regime fails before any reading
  const ip::MeshData mesh = read(mesh_path);
  const ip::MeshData ref = read(ref_path, true);
  const int n = static_cast<int>(mesh.V.rows());
  if (ref.V.rows() != n || !ref.UV) throw std::runtime_error(ref_path + " is not a layout of " + mesh_path);
  const Eigen::MatrixX2d& R = *ref.UV;
  const ip::Topology topology = ip::analyze_topology(mesh.F, n);
  if (!topology.is_disk()) throw std::runtime_error(mesh_path + " is not a disk");
  std::vector<char> on_boundary(n, 0);
  for (int v : topology.boundary_loops.front()) on_boundary[v] = 1;
  const auto adjacency = vertex_adjacency(mesh.F, n);
  std::vector<int> interior, boundary, all;
  for (int v = 0; v < n; ++v) {
    if (adjacency[v].empty()) continue;
    all.push_back(v);
    (on_boundary[v] ? boundary : interior).push_back(v);
  }
  const Eigen::Vector2d lo = R.colwise().minCoeff(), hi = R.colwise().maxCoeff();
  const double diagonal = (hi - lo).norm();
  Rng rng(seed * 0x9E3779B97F4A7C15ull + salt);
  auto random_direction = [&] {
    double angle = rng.uniform(0, 2 * M_PI);
    return Eigen::Vector2d(std::cos(angle), std::sin(angle));
  };

  std::vector<int> chosen;
  std::vector<Eigen::Vector2d> targets;
  std::string detail;
  Eigen::MatrixX2d witness;  // twist, drag: an injective layout that meets every target
  // Random targets keep every pair at least a quarter of its reference distance apart (times the
  // similarity's scale): two targets drawn almost onto each other would ask for a 100-fold
  // compression of the mesh between them, a test of the draw rather than of the solver.
  auto draw_separated = [&](const std::vector<int>& candidates, double scale,
                            const std::function<Eigen::Vector2d(int)>& draw) {
    for (int v : candidates) {
      for (int attempt = 0; attempt < 100; ++attempt) {
        const Eigen::Vector2d t = draw(v);
        bool separated = true;
        for (size_t j = 0; j < chosen.size() && separated; ++j)
          separated = (t - targets[j]).norm() >= 0.25 * scale * (R.row(v) - R.row(chosen[j])).norm();
        if (!separated) continue;
        chosen.push_back(v);
        targets.push_back(t);
        break;
      }
    }
  };
  if (regime == "perturb" || regime == "dense") {
    const bool dense = regime == "dense";
    const auto picked = pick_spread(adjacency, all, dense ? rng.integer(40, 80) : rng.integer(1, 20), rng);
    draw_separated(picked, 1.0, [&](int v) -> Eigen::Vector2d {
      const Eigen::Vector2d direction = random_direction();
      return R.row(v).transpose() + diagonal * (dense ? rng.uniform(0.02, 0.10) : rng.uniform(0.05, 0.25)) * direction;
    });
  } else if (regime == "fold") {
    chosen = pick_spread(adjacency, interior, rng.integer(2, 20), rng);
    if (chosen.size() < 2) throw std::runtime_error("fold needs two interior vertices");
    const bool mirror = rng.uniform() < 0.5 && chosen.size() >= 3;
    if (mirror) {  // reflect the arrangement across a random line through its centroid
      Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
      for (int v : chosen) centroid += R.row(v).transpose();
      centroid /= static_cast<double>(chosen.size());
      const Eigen::Vector2d axis = random_direction();
      for (int v : chosen) {
        Eigen::Vector2d d = R.row(v).transpose() - centroid;
        targets.push_back(centroid + 2 * d.dot(axis) * axis - d);
      }
      detail = "mirror";
    } else {  // the constrained vertices trade positions (a cyclic shift of their own positions)
      std::vector<int> order(chosen.size());
      for (size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
      const int k = rng.integer(1, static_cast<int>(order.size()) - 1);
      std::rotate(order.begin(), order.begin() + k, order.end());
      for (size_t i = 0; i < chosen.size(); ++i) targets.push_back(R.row(chosen[order[i]]).transpose());
      detail = "swap";
    }
  } else if (regime == "boundary") {
    Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
    for (int v : boundary) centroid += R.row(v).transpose();
    centroid /= static_cast<double>(boundary.size());
    draw_separated(pick_spread(adjacency, boundary, rng.integer(1, 20), rng), 1.0, [&](int v) -> Eigen::Vector2d {
      const double sign = rng.sign();
      const double push = sign * rng.uniform(0.1, 0.4);
      return centroid + (1 + push) * (R.row(v).transpose() - centroid);
    });
  } else if (regime == "similarity") {
    const auto picked = pick_spread(adjacency, all, rng.integer(1, 20), rng);
    const double scale = std::exp(rng.uniform(std::log(0.5), std::log(2.0)));
    const double angle = rng.uniform(0, 2 * M_PI);
    const Eigen::Vector2d shift_direction = random_direction();
    const Eigen::Vector2d shift = diagonal * rng.uniform(0, 0.5) * shift_direction;
    const Eigen::Matrix2d rotation = Eigen::Rotation2Dd(angle).toRotationMatrix();
    draw_separated(picked, scale, [&](int v) -> Eigen::Vector2d {
      const Eigen::Vector2d direction = random_direction();
      return scale * rotation * R.row(v).transpose() + shift + diagonal * 0.02 * rng.uniform() * direction;
    });
  } else if (regime == "twist") {
    std::vector<std::pair<int, int>> pairs;
    witness = twisted_layout(R, mesh.F, adjacency, on_boundary, rng.integer(8, 12), rng, pairs);
    std::vector<int> paired;
    for (const auto& [v, w] : pairs) paired.push_back(v), paired.push_back(w);
    chosen = pick_spread(adjacency, all, rng.integer(40, 80), rng, paired);
    for (int v : chosen) targets.push_back(witness.row(v).transpose());
    char text[64];
    std::snprintf(text, sizeof text, "pairs=%d,turn=%.0f", static_cast<int>(pairs.size()), largest_turn(R, witness, pairs));
    detail = text;
  } else if (regime == "drag") {
    // The `drag` regime's layout: the reference pulled (pull_to_targets: SCAF with the listed
    // vertices drawn to points, through globally injective layouts only, stopping short where the
    // barrier holds them) by 8-16 spread vertices toward points 20-45% of the diagonal away in
    // random directions. Unlike twist it asks close constrained pairs to end many times their
    // distance apart (bench/README.md, hardest-pair stretch), where the benchmark's failures are.
    const std::vector<int> pulled = pick_spread(adjacency, all, rng.integer(8, 16), rng);
    ip::ConstraintMap goals;
    for (int v : pulled) {  // the direction drawn before the distance (as GCC 12 ordered the published
                            // set's draws), named so that any compiler keeps that order
      const Eigen::Vector2d direction = random_direction();
      const double distance = diagonal * rng.uniform(0.2, 0.45);
      goals.emplace(v, R.row(v).transpose() + distance * direction);
    }
    witness = R;
    ip::SdOptions sd;
    sd.pcg_iterations = 0;  // exact solves (no inexact CG steps), like the reference layout's
    sd.max_iterations = 300;
    const ip::StageStats stats = ip::pull_to_targets(mesh.V, mesh.F, witness, goals, 10.0, 1e-3 * diagonal, sd);
    chosen = pick_spread(adjacency, all, rng.integer(40, 80), rng);
    for (int v : chosen) targets.push_back(witness.row(v).transpose());
    detail = "pulled=" + std::to_string(pulled.size()) + ",iterations=" + std::to_string(stats.iterations);
  } else {
    throw std::logic_error("regime_salt knows regime '" + regime + "', which has no targets here");
  }
  if (chosen.empty()) throw std::runtime_error("no vertex could be constrained");
  for (size_t i = 0; i < targets.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      if ((targets[i] - targets[j]).norm() < 1e-9 * diagonal) throw std::runtime_error("two targets coincide");

  std::string witness_path;
  if (witness.rows() > 0) {
    ip::ConstraintMap map;
    for (size_t i = 0; i < chosen.size(); ++i) map.emplace(chosen[i], targets[i]);
    const ip::Certificate certificate = ip::verify(mesh.V, mesh.F, witness, map);
    if (!certificate.success())
      throw std::runtime_error("the " + regime + " regime's layout is not injective: " + certificate.summary());
    const std::string suffix = ".constraints";
    const bool named = out.size() > suffix.size() && out.compare(out.size() - suffix.size(), suffix.size(), suffix) == 0;
    witness_path = (named ? out.substr(0, out.size() - suffix.size()) : out) + ".witness.obj";
    ip::write_obj(witness_path, mesh.V, mesh.F, witness);
  }
  FILE* file = std::fopen(out.c_str(), "w");
  if (!file) throw std::runtime_error("cannot write " + out);
  // The reference by its file name, not its path, so that a corpus built in another directory
  // has the same files.
  std::fprintf(file, "# regime %s%s%s, seed %llu, from the reference layout %s\n", regime.c_str(),
               detail.empty() ? "" : " ", detail.c_str(), seed,
               std::filesystem::path(ref_path).filename().string().c_str());
  for (size_t i = 0; i < chosen.size(); ++i) std::fprintf(file, "%d %.17g %.17g\n", chosen[i], targets[i].x(), targets[i].y());
  if (std::fclose(file) != 0) throw std::runtime_error("cannot write " + out);
  std::printf("constraints=%d detail=%s\n", static_cast<int>(chosen.size()), detail.empty() ? "-" : detail.c_str());
  return 0;
}

// A whole decimal number in [lo, hi]: std::stoi alone takes "12abc" as 12, wraps "-1" for an
// unsigned seed, and says only "stoi" when there is no number.
long long whole_number(const std::string& text, const std::string& name, long long lo, long long hi) {
  std::size_t used = 0;
  long long value = 0;
  try {
    value = std::stoll(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || value < lo || value > hi)
    throw std::runtime_error(name + " must be a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                             "], got '" + text + "'");
  return value;
}

int usage() {
  std::fprintf(stderr,
               "usage: ip-corpus patch MESH SEED FACES OUT.off\n"
               "       ip-corpus cut MESH OUT.off\n"
               "       ip-corpus subdivide MESH LEVELS OUT.off\n"
               "       ip-corpus reference MESH OUT.obj\n"
               "       ip-corpus constraints MESH REF.obj REGIME SEED OUT.constraints\n");
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  // The published corpus's references (and so its targets) were drawn with a threaded OpenBLAS at
  // its default thread count on 2 cores, and CHOLMOD's supernodal factorizations give other bits
  // with another count (armadillo-patch1's reference: 1 thread and 2 differ). Pinned to 2, so that
  // the corpus does not depend on the machine's cores; with OpenBLAS's serial build or another
  // BLAS, the references of disks from 5–10k vertices on may still differ.
  ip::apply_process_settings();
  ip::detail::SparseCholesky::use_blas_threads(2);
  const std::vector<std::string> args(argv + 1, argv + argc);
  try {
    constexpr long long int_max = std::numeric_limits<int>::max();
    if (args.size() == 5 && args[0] == "patch")
      return cmd_patch(args[1], static_cast<int>(whole_number(args[2], "SEED", 0, int_max)),
                       static_cast<int>(whole_number(args[3], "FACES", 1, int_max)), args[4]);
    if (args.size() == 3 && args[0] == "cut") return cmd_cut(args[1], args[2]);
    // Each Loop level quadruples the faces: 8 levels make a 1k-face mesh 65M faces.
    if (args.size() == 4 && args[0] == "subdivide")
      return cmd_subdivide(args[1], static_cast<int>(whole_number(args[2], "LEVELS", 0, 8)), args[3]);
    if (args.size() == 3 && args[0] == "reference") return cmd_reference(args[1], args[2]);
    if (args.size() == 6 && args[0] == "constraints")
      return cmd_constraints(args[1], args[2], args[3],
                             static_cast<unsigned long long>(
                                 whole_number(args[4], "SEED", 0, std::numeric_limits<long long>::max())),
                             args[5]);
    return usage();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
