#include <injective_param/init.hpp>
#include <injective_param/io.hpp>
#include <injective_param/verify.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

using namespace injective_param;

namespace {

std::vector<std::string> example_meshes() {
  std::vector<std::string> paths;
  for (const auto& entry : std::filesystem::directory_iterator(INJECTIVE_PARAM_DATA_DIR)) {
    const std::string ext = entry.path().extension().string();
    if (ext == ".obj" || ext == ".off" || ext == ".ply") paths.push_back(entry.path().string());
  }
  std::sort(paths.begin(), paths.end());
  return paths;
}

}  // namespace

TEST_CASE("Tutte embedding is certified injective on every example mesh", "[init]") {
  const auto paths = example_meshes();
  REQUIRE(paths.size() >= 5);
  for (const auto& path : paths) {
    for (const TutteWeights weights : {TutteWeights::MeanValue, TutteWeights::Uniform}) {
      INFO(path << (weights == TutteWeights::Uniform ? " (uniform)" : " (mean value)"));
      const MeshData data = read_mesh(path);
      validate_disk_mesh(data.V, data.F);
      TutteOptions options;
      options.weights = weights;
      const Eigen::MatrixX2d UV = tutte_embedding(data.V, data.F, options);
      const Certificate certificate = verify(data.V, data.F, UV, {});
      CHECK(certificate.flipped == 0);
      CHECK(certificate.degenerate == 0);
      CHECK(certificate.simple_boundary);
      CHECK(certificate.injective);
      CHECK(std::isfinite(certificate.sd_energy));

      // The boundary lies on the unit circle and every vertex inside the closed disk.
      const Topology topology = analyze_topology(data.F, static_cast<int>(data.V.rows()));
      for (int v : topology.boundary_loops.front()) CHECK(UV.row(v).norm() == Approx(1.0).epsilon(1e-12));
      CHECK(UV.rowwise().norm().maxCoeff() <= 1.0 + 1e-12);
    }
  }
}

TEST_CASE("Tutte embedding spaces the boundary by arc length", "[init]") {
  // A square of side 1 split in two: the four corners get quarter turns of the circle.
  Eigen::MatrixXd V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 0, 2, 3;
  const Eigen::MatrixX2d UV = tutte_embedding(V, F);
  for (int k = 0; k < 4; ++k) {
    const double angle = std::atan2(UV(k, 1), UV(k, 0)) - std::atan2(UV(0, 1), UV(0, 0));
    const double expected = std::remainder(angle - k * M_PI / 2, 2 * M_PI);
    CHECK(std::abs(expected) < 1e-12);
  }
}

TEST_CASE("Tutte mean-value weights stay finite at a corner of nearly 180 degrees", "[init]") {
  // Vertex 2 sits 1e-10 above edge (0, 1): its angle in face (0, 1, 2) is pi - 4e-10, where
  // |a||b| + a.b rounds to 0. The mesh passes validation (the face's area is not zero).
  Eigen::MatrixXd V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0.5, 1e-10, 0, 0.5, 1, 0;
  Eigen::MatrixXi F(3, 3);
  F << 0, 1, 2, 0, 2, 3, 2, 1, 3;
  REQUIRE(validate_disk_mesh(V, F).empty());
  const Eigen::MatrixX2d UV = tutte_embedding(V, F);
  REQUIRE(UV.allFinite());
  const Certificate certificate = verify(V, F, UV, {});
  INFO(certificate.summary());
  CHECK(certificate.injective);

  V(2, 1) = 0;  // exactly on the edge: no weight exists, and tutte_embedding says so
  REQUIRE_THROWS_WITH(tutte_embedding(V, F), Catch::Contains("face 0") && Catch::Contains("straight angle at vertex 2"));
  V(2, 1) = std::nan("");  // not a straight angle: not a number
  REQUIRE_THROWS_WITH(tutte_embedding(V, F), Catch::Contains("vertex 2 is not finite"));
  V(2, 1) = 0.5;  // nor a mesh beyond the supported range, whose products overflowed into "straight"
  REQUIRE_THROWS_WITH(tutte_embedding(1e100 * V, F), Catch::Contains("vertex 1 is not finite or beyond the supported range"));
}

TEST_CASE("Tutte embedding of a non-disk is an input error", "[init]") {
  Eigen::MatrixXd V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  Eigen::MatrixXi T(4, 3);
  T << 0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2;
  REQUIRE_THROWS_WITH(tutte_embedding(V, T), Catch::Contains("not a topological disk") && Catch::Contains("no boundary"));
}

TEST_CASE("Tutte embedding refuses weights that are neither Uniform nor MeanValue", "[init]") {
  const MeshData mesh = read_mesh(std::string(INJECTIVE_PARAM_DATA_DIR) + "/saddle.obj");
  TutteOptions options;
  options.weights = static_cast<TutteWeights>(7);  // used to be taken as MeanValue
  REQUIRE_THROWS_AS(tutte_embedding(mesh.V, mesh.F, options), InputError);
  REQUIRE_THROWS_WITH(tutte_embedding(mesh.V, mesh.F, options),
                      Catch::Contains("TutteOptions.weights must be Uniform or MeanValue, got 7"));
  options.weights = TutteWeights::Uniform;
  CHECK(verify(mesh.F, tutte_embedding(mesh.V, mesh.F, options)).injective);
}
