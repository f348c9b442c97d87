// Reads a mesh and a constraint file, solves, writes the layout as OBJ.
//   solve_obj MESH CONSTRAINTS OUT.obj
#include <injective_param/injective_param.hpp>

#include <iostream>

int main(int argc, char** argv) {
  namespace ip = injective_param;
  if (argc != 4) {
    std::cerr << "usage: solve_obj MESH CONSTRAINTS OUT.obj\n";
    return 1;
  }
  ip::apply_process_settings();  // one BLAS thread, malloc kept for large meshes (process_settings.hpp)
  try {
    const ip::MeshData data = ip::read_mesh(argv[1]);
    ip::Mesh mesh = ip::build_mesh(data.V, data.F);
    const ip::ConstraintMap constraints = ip::read_constraints(argv[2], static_cast<int>(mesh.n_vertices()));
    const ip::Result result = ip::solve(mesh, constraints);  // also writes the mesh's texcoords
    ip::write_obj(argv[3], data.V, data.F, ip::texcoords(mesh));
    std::cout << result.message << "\n";
    return result.success ? 0 : 2;
  } catch (const ip::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
}
