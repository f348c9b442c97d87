// Interactive-editing pattern: solve, then drag one constrained vertex far across the layout
// and solve again; print how the certificate holds at each step.
//   drag_constraint MESH
#include <injective_param/injective_param.hpp>

#include <iostream>

int main(int argc, char** argv) {
  namespace ip = injective_param;
  if (argc != 2) {
    std::cerr << "usage: drag_constraint MESH\n";
    return 1;
  }
  ip::apply_process_settings();  // one BLAS thread, malloc kept for large meshes (process_settings.hpp)
  try {
    const ip::MeshData data = ip::read_mesh(argv[1]);
    // Unconstrained layout first, to pick targets inside it.
    const ip::Result free = ip::solve(data.V, data.F, ip::ConstraintMap{});
    const Eigen::RowVector2d lo = free.uv.colwise().minCoeff(), hi = free.uv.colwise().maxCoeff();
    auto at = [&](double s, double t) { return Eigen::Vector2d(lo.x() + s * (hi.x() - lo.x()), lo.y() + t * (hi.y() - lo.y())); };

    // Pin the vertices nearest to three spots, then drag the first across the layout.
    auto nearest = [&](const Eigen::Vector2d& p) {
      Eigen::Index best;
      (free.uv.rowwise() - p.transpose()).rowwise().squaredNorm().minCoeff(&best);
      return static_cast<int>(best);
    };
    const int dragged = nearest(at(0.25, 0.5));
    ip::ConstraintMap constraints{{dragged, at(0.25, 0.5)},
                                  {nearest(at(0.75, 0.5)), at(0.75, 0.5)},
                                  {nearest(at(0.5, 0.8)), at(0.5, 0.8)}};
    int failures = 0;
    for (int step = 0; step <= 4; ++step) {
      constraints[dragged] = at(0.25 + 0.15 * step, 0.5 - 0.1 * step);
      const ip::Result result = ip::solve(data.V, data.F, constraints);
      std::cout << "step " << step << ": vertex " << dragged << " at (" << constraints[dragged].x() << ", "
                << constraints[dragged].y() << "): " << (result.success ? "certified" : "NOT certified") << ", "
                << result.certificate.summary() << "\n";
      failures += result.success ? 0 : 1;
    }
    return failures == 0 ? 0 : 2;
  } catch (const ip::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
