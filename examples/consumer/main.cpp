// Reads a disk mesh, lays it out with a Tutte embedding and prints its exact certificate; with a
// constraints file as well, solves with them and prints the result's certificate.
#include <injective_param/injective_param.hpp>

#include <iostream>

int main(int argc, char** argv) {
  if (argc != 2 && argc != 3) {
    std::cerr << "usage: consumer MESH [CONSTRAINTS]\n";
    return 1;
  }
  injective_param::apply_process_settings();  // one BLAS thread, malloc kept for large meshes
  try {
    const injective_param::MeshData data = injective_param::read_mesh(argv[1]);
    injective_param::validate_disk_mesh(data.V, data.F);
    injective_param::Mesh mesh = injective_param::build_mesh(data.V, data.F);
    const Eigen::MatrixX2d uv = injective_param::tutte_embedding(data.V, data.F);
    injective_param::set_texcoords(mesh, uv);
    const auto certificate = injective_param::verify(data.V, data.F, uv, {});
    std::cout << mesh.n_vertices() << " vertices: " << certificate.summary() << "\n";
    if (!certificate.injective) return 2;
    if (argc == 3) {
      // The result's matrices are allocated inside the library and freed here: the two must
      // agree on Eigen's allocator whatever flags this program is compiled with.
      const injective_param::Result result = injective_param::solve(
          mesh, injective_param::read_constraints(argv[2], static_cast<int>(data.V.rows())));
      std::cout << "solve: " << result.message << "\n";
      return result.success ? 0 : 2;
    }
    return 0;
  } catch (const injective_param::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
