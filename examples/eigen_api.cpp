// The libigl-style overload: plain Eigen matrices in and out.
//   eigen_api MESH
// Pins two boundary vertices far apart and one interior vertex between them.
#include <injective_param/injective_param.hpp>

#include <iostream>

int main(int argc, char** argv) {
  namespace ip = injective_param;
  if (argc != 2) {
    std::cerr << "usage: eigen_api MESH\n";
    return 1;
  }
  ip::apply_process_settings();  // one BLAS thread, malloc kept for large meshes (process_settings.hpp)
  try {
    const ip::MeshData data = ip::read_mesh(argv[1]);
    const ip::Topology topology = ip::analyze_topology(data.F, static_cast<int>(data.V.rows()));
    if (!topology.is_disk()) throw ip::InputError(topology.why_not_disk());
    const std::vector<int>& loop = topology.boundary_loops.front();
    int interior = 0;
    while (std::find(loop.begin(), loop.end(), interior) != loop.end()) ++interior;

    Eigen::VectorXi b(3);
    Eigen::MatrixX2d bc(3, 2);
    b << loop.front(), loop[loop.size() / 2], interior;
    bc << 0, 0, 4, 0, 1, 1.5;
    const ip::Result result = ip::solve(data.V, data.F, b, bc);
    std::cout << result.message << "\n";
    for (Eigen::Index j = 0; j < b.size(); ++j)
      std::cout << "vertex " << b(j) << " -> (" << result.uv(b(j), 0) << ", " << result.uv(b(j), 1) << ")\n";
    return result.success ? 0 : 2;
  } catch (const ip::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
