// Tests of io.hpp: the three mesh readers agree bit-exactly, write_obj round-trips doubles, and
// every kind of bad input gets a message naming the file, the line and the problem.
#include <injective_param/io.hpp>

#include <Eigen/Geometry>

#include <catch2/catch.hpp>

#include <atomic>
#include <cfloat>
#include <climits>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <csignal>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <sys/resource.h>

namespace fs = std::filesystem;
using namespace injective_param;
using Catch::Contains;
using Catch::EndsWith;

namespace {

// A fresh directory per test, removed afterwards.
struct TempDir {
  fs::path path;
  TempDir() {
    static std::atomic<int> counter{0};
    const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
    path = fs::temp_directory_path() /
           ("injective_param_io_" + std::to_string(stamp) + "_" + std::to_string(counter++));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  std::string file(const std::string& name, const std::string& content) const {
    const std::string full = (path / name).string();
    std::ofstream(full, std::ios::binary) << content;
    return full;
  }
  std::string name(const std::string& name) const { return (path / name).string(); }
};

std::string exact(double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 17);
  return std::string(buffer, result.ptr);
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

template <class A, class B>
bool bit_identical(const A& a, const B& b) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return false;
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (Eigen::Index j = 0; j < a.cols(); ++j)
      if (!same_bits(a(i, j), b(i, j))) return false;
  return true;
}

// Four vertices, two triangles; coordinates that float cannot represent and that %.6f would
// round, so that any float or short-format detour changes them.
Eigen::MatrixXd sample_vertices() {
  Eigen::MatrixXd V(4, 3);
  V << 0.1, std::nextafter(0.1, 1.0), 1e-300,                         //
      1.0 / 3.0, -3.0000000000000004, 123456789.01234567,             //
      std::nextafter(1.0, 2.0), 2.5e-17, -0.7000000000000001,         //
      -1e300, 0.30000000000000004, 4.9406564584124654e-324;
  return V;
}

Eigen::MatrixXi sample_faces() {
  Eigen::MatrixXi F(2, 3);
  F << 0, 1, 2, 0, 2, 3;
  return F;
}

std::string obj_of(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  std::string text = "# sample\n";
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    text += "v " + exact(V(i, 0)) + " " + exact(V(i, 1)) + " " + exact(V(i, 2)) + "\n";
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    text += "f " + std::to_string(F(f, 0) + 1) + " " + std::to_string(F(f, 1) + 1) + " " +
            std::to_string(F(f, 2) + 1) + "\n";
  return text;
}

std::string off_of(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  std::string text = "OFF\n# comment\n" + std::to_string(V.rows()) + " " + std::to_string(F.rows()) + " 0\n";
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    text += exact(V(i, 0)) + " " + exact(V(i, 1)) + " " + exact(V(i, 2)) + "\n";
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    text += "3 " + std::to_string(F(f, 0)) + " " + std::to_string(F(f, 1)) + " " + std::to_string(F(f, 2)) +
            " 255 0 0\n";  // trailing colour
  return text;
}

std::string ply_ascii_of(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F) {
  std::string text = "ply\nformat ascii 1.0\ncomment made by test_io\n";
  text += "element vertex " + std::to_string(V.rows()) + "\n";
  text += "property double x\nproperty double y\nproperty uchar red\nproperty double z\n";
  text += "element face " + std::to_string(F.rows()) + "\n";
  text += "property list uchar int vertex_indices\nproperty int flags\n";
  text += "element edge 1\nproperty int vertex1\nproperty int vertex2\n";
  text += "end_header\n";
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    text += exact(V(i, 0)) + " " + exact(V(i, 1)) + " 200 " + exact(V(i, 2)) + "\n";
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    text += "3 " + std::to_string(F(f, 0)) + " " + std::to_string(F(f, 1)) + " " + std::to_string(F(f, 2)) + " 7\n";
  text += "0 1\n";
  return text;
}

// Binary PLY writer for tests: appends values in the requested byte order.
struct BinaryWriter {
  bool big_endian = false;
  std::string bytes;
  template <class T>
  void put(T value) {
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    const std::uint16_t probe = 1;
    const bool host_little = *reinterpret_cast<const unsigned char*>(&probe) == 1;
    if (host_little == big_endian) std::reverse(raw, raw + sizeof(T));
    bytes.append(reinterpret_cast<const char*>(raw), sizeof(T));
  }
};

// Vertex: float quality (skipped), double x y z, a list of doubles (skipped). Face: uchar flags
// (skipped), list uchar uint vertex_indices. A "material" element before the vertices checks
// that unknown elements are skipped by their type sizes.
std::string ply_binary_of(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, bool big_endian) {
  std::string text = "ply\nformat ";
  text += big_endian ? "binary_big_endian" : "binary_little_endian";
  text += " 1.0\nelement material 2\nproperty short shininess\nproperty list int uchar name\n";
  text += "element vertex " + std::to_string(V.rows()) + "\n";
  text += "property float quality\nproperty double x\nproperty double y\nproperty double z\n";
  text += "property list uchar double extra\n";
  text += "element face " + std::to_string(F.rows()) + "\n";
  text += "property uchar flags\nproperty list uchar uint vertex_indices\nend_header\n";
  BinaryWriter out;
  out.big_endian = big_endian;
  for (int m = 0; m < 2; ++m) {
    out.put<std::int16_t>(static_cast<std::int16_t>(-5 * m));
    out.put<std::int32_t>(3);
    for (char c : std::string("abc")) out.put<std::uint8_t>(static_cast<std::uint8_t>(c));
  }
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    out.put<float>(0.5f);
    for (int k = 0; k < 3; ++k) out.put<double>(V(i, k));
    out.put<std::uint8_t>(2);
    out.put<double>(42.0);
    out.put<double>(-1.0);
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    out.put<std::uint8_t>(9);
    out.put<std::uint8_t>(3);
    for (int c = 0; c < 3; ++c) out.put<std::uint32_t>(static_cast<std::uint32_t>(F(f, c)));
  }
  return text + out.bytes;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Reading

TEST_CASE("OBJ, OFF and PLY read the same mesh bit-exactly", "[io]") {
  TempDir dir;
  const Eigen::MatrixXd V = sample_vertices();
  const Eigen::MatrixXi F = sample_faces();
  REQUIRE(V(0, 0) != static_cast<double>(static_cast<float>(V(0, 0))));  // not float-representable

  const std::vector<std::string> paths = {
      dir.file("m.obj", obj_of(V, F)),
      dir.file("m.off", off_of(V, F)),
      dir.file("m.ply", ply_ascii_of(V, F)),
      dir.file("le.ply", ply_binary_of(V, F, false)),
      dir.file("be.ply", ply_binary_of(V, F, true)),
      // Elements without properties take no bytes, whatever their count (2^31 - 1 each).
      dir.file("empty-elements.ply", [&] {
        std::string text = ply_binary_of(V, F, false);
        const std::string junk = "element junk 2147483647\n";
        return text.insert(text.find("end_header"), junk + junk + junk);
      }()),
  };
  for (const std::string& path : paths) {
    INFO(path);
    const MeshData data = read_mesh(path);
    CHECK(bit_identical(data.V, V));
    CHECK(data.F == F);
    CHECK_FALSE(data.UV.has_value());
    CHECK(data.warnings.empty());
  }
}

TEST_CASE("PLY float properties widen exactly and integer properties convert", "[io]") {
  TempDir dir;
  const std::string path = dir.file("f.ply",
                                    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                    "property short y\nproperty uint z\nelement face 1\n"
                                    "property list int ushort vertex_index\nend_header\n"
                                    "0.1 -7 4000000000\n1 2 3\n4 5 6\n3 2 1 0\n");
  const MeshData data = read_mesh(path);
  CHECK(data.V(0, 0) == 0.1);  // ASCII text is read as written, whatever the declared type
  CHECK(data.V(0, 1) == -7.0);
  CHECK(data.V(0, 2) == 4000000000.0);
  CHECK(data.F(0, 0) == 2);
  CHECK(data.F(0, 2) == 0);
}

TEST_CASE("PLY binary float vertex data and u/v texture coordinates", "[io]") {
  TempDir dir;
  BinaryWriter out;
  const float xyz[3][3] = {{0.1f, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const double uv[3][2] = {{0.1, 0.2}, {0.7, 1e-20}, {-3, 4}};
  for (int i = 0; i < 3; ++i) {
    for (float c : xyz[i]) out.put<float>(c);
    out.put<double>(uv[i][0]);
    out.put<double>(uv[i][1]);
  }
  out.put<std::uint8_t>(3);
  for (int c = 0; c < 3; ++c) out.put<std::int32_t>(c);
  const std::string path = dir.file("uv.ply",
                                    "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
                                    "property float x\nproperty float y\nproperty float z\n"
                                    "property double u\nproperty double v\nelement face 1\n"
                                    "property list uchar int vertex_indices\nend_header\n" + out.bytes);
  const MeshData data = read_mesh(path, ReadOptions{true});
  REQUIRE(data.UV.has_value());
  CHECK(data.V(0, 0) == static_cast<double>(0.1f));
  for (int i = 0; i < 3; ++i) {
    CHECK(same_bits((*data.UV)(i, 0), uv[i][0]));
    CHECK(same_bits((*data.UV)(i, 1), uv[i][1]));
  }
  CHECK_FALSE(read_mesh(path).UV.has_value());  // only on request
}

TEST_CASE("vertex order is file order even when faces cite vertices out of order", "[io]") {
  TempDir dir;
  const std::string path = dir.file("order.obj",
                                    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 2 2\n"
                                    "f 5 3 1\nf 4 1 3\n");
  const MeshData data = read_mesh(path);
  REQUIRE(data.V.rows() == 5);
  for (int i = 0; i < 5; ++i) CHECK(data.V(i, 0) == (i == 1 || i == 2 ? 1.0 : i == 4 ? 2.0 : 0.0));
  Eigen::MatrixXi expected(2, 3);
  expected << 4, 2, 0, 3, 0, 2;
  CHECK(data.F == expected);
}

TEST_CASE("OBJ polygons are fan-triangulated with a warning", "[io]") {
  TempDir dir;
  const MeshData data = read_mesh(dir.file("quad.obj",
                                           "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 2 0\n"
                                           "f 1 2 3 4\nf 4 3 5\n"));
  Eigen::MatrixXi expected(3, 3);
  expected << 0, 1, 2, 0, 2, 3, 3, 2, 4;
  CHECK(data.F == expected);
  REQUIRE(data.warnings.size() == 1);
  CHECK_THAT(data.warnings[0], Contains("1 polygons with more than 3 corners were fan-triangulated"));
  // Each triangle knows the file's face and line it comes from; a mesh of triangles needs no such map.
  CHECK(data.source_face == std::vector<int>{0, 0, 1});
  CHECK(data.source_line == std::vector<int>{6, 6, 7});
  const MeshData triangles = read_mesh(dir.file("tri.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"));
  CHECK(triangles.source_face.empty());
  CHECK(triangles.source_line.empty());
}

TEST_CASE("A polygon with a straight angle is fanned around a corner whose fan has no flat triangle", "[io]") {
  TempDir dir;
  // Corner 2 of the pentagon is a straight angle: the fan around corner 1 would hold the flat
  // triangle (1, 2, 3), which validate_disk_mesh refuses; around corner 2 it holds none.
  const std::string pentagon = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 2 1 0\nv 0 1 0\n";
  const MeshData data = read_mesh(dir.file("pentagon.obj", pentagon + "f 1 2 3 4 5\n"));
  Eigen::MatrixXi expected(3, 3);
  expected << 1, 2, 3, 1, 3, 4, 1, 4, 0;
  CHECK(data.F == expected);
  CHECK_NOTHROW(validate_disk_mesh(data.V, data.F));
  // The same in PLY, where the faces may come before the vertices: then the first corner's fan.
  const MeshData ply = read_mesh(dir.file("pentagon.ply",
                                          "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int vertex_indices\n"
                                          "element vertex 5\nproperty double x\nproperty double y\nproperty double z\n"
                                          "end_header\n5 0 1 2 3 4\n0 0 0\n1 0 0\n2 0 0\n2 1 0\n0 1 0\n"));
  CHECK(ply.F.row(0) == Eigen::RowVector3i(0, 1, 2));
  REQUIRE_THROWS_WITH(validate_disk_mesh(ply.V, ply.F), Contains("zero 3D area") && Contains("face 0"));
  // An L with a midpoint on its bottom edge (corners numbered as in the file): the fans around
  // corners 1–3 hold a flat triangle, corner 4's folds (2,1), (1,1), (1,2) back over the L
  // (clockwise); the reflex corner 5's does neither.
  const MeshData ell = read_mesh(dir.file("ell.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\n"
                                                     "f 1 2 3 4 5 6 7\n"));
  Eigen::MatrixXi around_5(5, 3);
  around_5 << 4, 5, 6, 4, 6, 0, 4, 0, 1, 4, 1, 2, 4, 2, 3;
  CHECK(ell.F == around_5);
  for (Eigen::Index f = 0; f < ell.F.rows(); ++f) {  // every triangle counter-clockwise, as the L
    const Eigen::Vector3d a = ell.V.row(ell.F(f, 0)), b = ell.V.row(ell.F(f, 1)), c = ell.V.row(ell.F(f, 2));
    CHECK((b - a).cross(c - a).z() > 0);
  }
  // The same L far from the origin gets the same triangles (a polygon normal summed from the
  // origin cancels there: no corner passed, and the flat fan of corner 1 was kept).
  const MeshData far = read_mesh(dir.file("far.obj", "v 1000000000 1500000000.25 0\nv 1000000001 1500000000.25 0\n"
                                                     "v 1000000002 1500000000.25 0\nv 1000000002 1500000001.25 0\n"
                                                     "v 1000000001 1500000001.25 0\nv 1000000001 1500000002.25 0\n"
                                                     "v 1000000000 1500000002.25 0\nf 1 2 3 4 5 6 7\n"));
  CHECK(far.F == around_5);
}

TEST_CASE("OFF polygons are fan-triangulated too; counts may share the OFF line", "[io]") {
  TempDir dir;
  const MeshData data =
      read_mesh(dir.file("quad.off", "COFF 4 1 0\n0 0 0\n1 0 0 1 1 1\n1 1 0\n0 1 0\n4 0 1 2 3\n"));
  CHECK(data.F.rows() == 2);
  CHECK_THAT(data.warnings.at(0), Contains("fan-triangulated"));
}

TEST_CASE("OBJ relative indices and v/t/n corner forms", "[io]") {
  TempDir dir;
  SECTION("negative indices count back from the vertices read so far") {
    const MeshData data = read_mesh(dir.file("neg.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"
                                                        "v 5 5 5\nf -4 -1 -2\n"));
    Eigen::MatrixXi expected(2, 3);
    expected << 0, 1, 2, 0, 3, 2;
    CHECK(data.F == expected);
  }
  SECTION("a/t/n, a//n and a/t") {
    const std::string path = dir.file("forms.obj",
                                      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\n"
                                      "vn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf 2//1 4//1 3//1\nf 2/2 4/4 3/-2\n");
    const MeshData data = read_mesh(path, ReadOptions{true});
    CHECK(data.F.rows() == 3);
    REQUIRE(data.UV.has_value());
    CHECK((*data.UV)(3, 0) == 1.0);
    CHECK((*data.UV)(3, 1) == 1.0);
    CHECK((*data.UV)(2, 1) == 1.0);
  }
  SECTION("texture/normal fields are ignored without read_uv, and extra v values too") {
    const MeshData data =
        read_mesh(dir.file("rgb.obj", "v 0 0 0 1 0 0\nv 1 0 0 0.5\nv 0 1 0\nvt 0.5\nf 1/1 2/1 3/-1\n"));
    CHECK(data.V.rows() == 3);
    CHECK_FALSE(data.UV.has_value());
    // A 1D texture coordinate is fine until a UV is asked of it.
    REQUIRE_THROWS_WITH(read_mesh(dir.name("rgb.obj"), ReadOptions{true}),
                        Contains(":4: expected 2 coordinates after 'vt', found 1"));
  }
  SECTION("... but a corner citing a vt or vn the file does not have is warned about") {
    const std::string path = dir.file("cites.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\n"
                                                   "f 1//1 2//1 3//1\nf 2/9/1 4/9/2 3//1\n");
    const MeshData data = read_mesh(path);
    CHECK(data.F.rows() == 2);
    REQUIRE(data.warnings.size() == 1);
    CHECK(data.warnings[0] == path + ":7: 2 face corner(s) cite a 'vt' or 'vn' the file does not have (0 'vt', 1 'vn' lines); ignored");
  }
}

TEST_CASE("OBJ ignores grouping and lines, warns once about unknown keywords", "[io]") {
  TempDir dir;
  const MeshData data = read_mesh(dir.file("misc.OBJ",  // extension case does not matter
                                           "mtllib a.mtl\r\no thing\r\ng group\r\ns 1\r\nusemtl m\r\n"
                                           "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nl 1 2\r\n"
                                           "cstype bezier\r\ncstype bezier\r\nfoo\r\n\r\nf 1 2 3 # tail\r\n"));
  CHECK(data.F.rows() == 1);
  REQUIRE(data.warnings.size() == 1);
  CHECK_THAT(data.warnings[0], Contains("unknown keywords") && Contains("'cstype' (2x)") && Contains("'foo' (1x)"));
}

TEST_CASE("OBJ per-vertex UV", "[io]") {
  TempDir dir;
  const std::string header = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\n";
  SECTION("corners citing different vt lines with the same value are no seam") {
    const MeshData data = read_mesh(
        dir.file("ok.obj", header + "vt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvt 1 0\nf 1/1 2/2 3/3\nf 2/5 4/4 3/3\n"),
        ReadOptions{true});
    REQUIRE(data.UV.has_value());
    CHECK((*data.UV)(1, 0) == 1.0);
  }
  SECTION("one vt per v without face references") {
    const MeshData data = read_mesh(
        dir.file("pervertex.obj", header + "vt 0.5 0.25\nvt 1 0\nvt 0 1\nvt 1 1\nf 1 2 3\nf 2 4 3\n"),
        ReadOptions{true});
    REQUIRE(data.UV.has_value());
    CHECK((*data.UV)(0, 0) == 0.5);
    CHECK((*data.UV)(0, 1) == 0.25);
  }
  SECTION("a vertex used by no face gets (0, 0) and a warning") {
    const MeshData data =
        read_mesh(dir.file("unused.obj", header + "v 9 9 9\nvt 0.5 0.5\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"),
                  ReadOptions{true});
    REQUIRE(data.UV.has_value());
    CHECK(data.UV->rows() == 5);
    CHECK(data.UV->row(3).isZero());
    CHECK(data.UV->row(4).isZero());
    REQUIRE(data.warnings.size() == 1);
    CHECK_THAT(data.warnings[0], Contains("2 vertices used by no face have no texture coordinate"));
  }
  SECTION("a seam is an error naming the vertex") {
    const std::string path =
        dir.file("seam.obj", header + "vt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvt 2 0\nf 1/1 2/2 3/3\nf 2/5 4/4 3/3\n");
    REQUIRE_THROWS_WITH(read_mesh(path, ReadOptions{true}),
                        Contains(path + ":11:") && Contains("vertex 1 (file index 2) has two different UVs (seam)") &&
                            Contains("(1, 0) from vt 2 at line 10") && Contains("(2, 0) from vt 5"));
    CHECK_NOTHROW(read_mesh(path));  // a seam matters only when UVs are read
  }
  SECTION("a vertex used by faces but given no vt") {
    const std::string path = dir.file("missing.obj", header + "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\nf 2/2 4 3/3\n");
    REQUIRE_THROWS_WITH(read_mesh(path, ReadOptions{true}),
                        Contains(path + ":9:") && Contains("vertex 3 (file index 4) has no texture coordinate"));
  }
  SECTION("no vt at all") {
    const std::string path = dir.file("novt.obj", header + "f 1 2 3\n");
    REQUIRE_THROWS_WITH(read_mesh(path, ReadOptions{true}), Contains(path + " has no texture coordinates"));
  }
  SECTION("vt lines that cannot be matched to vertices") {
    const std::string path = dir.file("fewvt.obj", header + "vt 0 0\nf 1 2 3\n");
    REQUIRE_THROWS_WITH(read_mesh(path, ReadOptions{true}), Contains("cannot be matched"));
  }
  SECTION("texture index out of range") {
    const std::string path = dir.file("vtrange.obj", header + "vt 0 0\nf 1/1 2/1 3/9\n");
    REQUIRE_THROWS_WITH(read_mesh(path, ReadOptions{true}),
                        Contains(path + ":6:") && Contains("texture index 9 out of range (file has 1 'vt' lines)"));
  }
  SECTION("OFF has no UV") {
    const std::string path = dir.file("m.off", off_of(sample_vertices(), sample_faces()));
    REQUIRE_THROWS_WITH(read_mesh(path, ReadOptions{true}), Contains("has no texture coordinates"));
  }
}

// ---------------------------------------------------------------------------------------------
// Writing

TEST_CASE("write_obj then read_mesh round-trips V and UV bit-exactly", "[io]") {
  TempDir dir;
  std::mt19937_64 random(20240611);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  const int n = 300;
  Eigen::MatrixXd V(n, 3);
  Eigen::MatrixX2d UV(n, 2);
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < 3; ++k) V(i, k) = std::ldexp(mantissa(random), exponent(random) / 3);
    for (int k = 0; k < 2; ++k) UV(i, k) = std::ldexp(mantissa(random), exponent(random));
  }
  // Extremes: subnormal, largest, negative zero, values needing all 17 digits.
  UV.row(0) << 4.9406564584124654e-324, -DBL_MAX;
  UV.row(1) << -0.0, DBL_MIN;
  UV.row(2) << 0.1 + 0.2, 1.0 / 3.0;
  V.row(0) << DBL_MAX, -2.2250738585072014e-308, -0.0;
  Eigen::MatrixXi F(n - 2, 3);
  for (int f = 0; f < n - 2; ++f) F.row(f) << f, f + 2, f + 1;

  const std::string path = dir.name("out.obj");
  write_obj(path, V, F, UV);
  const MeshData data = read_mesh(path, ReadOptions{true});
  CHECK(bit_identical(data.V, V));
  REQUIRE(data.UV.has_value());
  CHECK(bit_identical(*data.UV, UV));
  CHECK(data.F == F);
  CHECK(std::signbit((*data.UV)(1, 0)));

  // Exactly the result file: the temporary was renamed, not left behind.
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 1);

  std::ifstream in(path);
  std::string first_line, face_line, line;
  std::getline(in, first_line);
  while (std::getline(in, line))
    if (line.rfind("f ", 0) == 0 && face_line.empty()) face_line = line;
  CHECK(first_line.rfind("v ", 0) == 0);
  CHECK(face_line == "f 1/1 3/3 2/2");
}

TEST_CASE("write_obj replaces an existing file and reports failures without leaving files", "[io]") {
  TempDir dir;
  const Eigen::MatrixXd V = sample_vertices();
  const Eigen::MatrixXi F = sample_faces();
  Eigen::MatrixX2d UV = Eigen::MatrixX2d::Zero(4, 2);
  UV << 0, 0, 1, 0, 1, 1, 0, 1;

  const std::string path = dir.file("out.obj", "old content\n");
  write_obj(path, V, F, UV);
  CHECK(read_mesh(path).V.rows() == 4);

  const std::string unreachable = dir.name("no/such/dir/out.obj");
  REQUIRE_THROWS_WITH(write_obj(unreachable, V, F, UV),
                      Contains("cannot write '" + unreachable + "'") && Contains("No such file or directory"));

  Eigen::MatrixX2d bad = UV;
  bad(2, 1) = std::numeric_limits<double>::quiet_NaN();
  REQUIRE_THROWS_WITH(write_obj(path, V, F, bad), Contains("vertex 2 has a non-finite UV"));
  CHECK(*read_mesh(path, ReadOptions{true}).UV == UV);  // the previous file is intact
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 1);

  REQUIRE_THROWS_WITH(write_obj(path, V, F, Eigen::MatrixX2d::Zero(3, 2)), Contains("UV has 3 rows for 4 vertices"));
}

TEST_CASE("write_text_file keeps a symbolic link a link, to the new content; written_path follows links", "[io]") {
  TempDir dir;
  const std::string target = dir.file("target.txt", "old\n");
  const std::string link = dir.name("link.txt");
  fs::create_symlink("target.txt", link);
  write_text_file(link, "new\n");
  CHECK(fs::is_symlink(link));
  std::ifstream in(target);
  std::string line;
  std::getline(in, line);
  CHECK(line == "new");
  CHECK(written_path(link) == fs::weakly_canonical(target).string());
  // A dangling link: its target is created.
  const std::string dangling = dir.name("dangling.txt");
  fs::create_symlink("later.txt", dangling);
  CHECK(written_path(dangling) == (fs::weakly_canonical(dir.path) / "later.txt").string());
  write_text_file(dangling, "x\n");
  CHECK(fs::is_symlink(dangling));
  CHECK(fs::is_regular_file(dir.name("later.txt")));
  // No temporary file left behind, whatever the name's length (one of NAME_MAX bytes fits).
  write_text_file(dir.name(std::string(NAME_MAX - 4, 'n') + ".txt"), "long\n");
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 5);
  // Names that cannot be written: a loop of links, a name longer than NAME_MAX.
  fs::create_symlink("loop-b", dir.name("loop-a"));
  fs::create_symlink("loop-a", dir.name("loop-b"));
  REQUIRE_THROWS_WITH(written_path(dir.name("loop-a")), Contains("Too many levels of symbolic links"));
  REQUIRE_THROWS_WITH(write_text_file(dir.name(std::string(NAME_MAX + 1, 'n')), "x"), Contains("File name too long"));
}

// While it lives, files of more than `bytes` cannot be written: a write past it fails with EFBIG,
// as one on a full disk fails with ENOSPC (SIGXFSZ, which would end the process, is ignored).
struct FileSizeLimit {
  rlimit before{};
  void (*handler)(int) = SIG_DFL;
  explicit FileSizeLimit(rlim_t bytes) {
    getrlimit(RLIMIT_FSIZE, &before);
    handler = std::signal(SIGXFSZ, SIG_IGN);
    rlimit limit = before;
    limit.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &limit);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &before);
    std::signal(SIGXFSZ, handler);
  }
};

TEST_CASE("write_text_files replaces no file when one of them cannot be written in full", "[io]") {
  TempDir dir;
  const std::string a = dir.file("a.txt", "old a\n"), b = dir.file("b.txt", "old b\n");
  const std::string fresh = dir.name("fresh.txt");
  const auto content = [](const std::string& path) {
    std::ifstream in(path);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string large(100000, 'x');
  {
    const FileSizeLimit limit(10000);
    REQUIRE_THROWS_WITH(write_text_files({{a, "new a\n"}, {fresh, "new\n"}, {b, large}}),
                        Contains("cannot write '" + b + "'") && Contains("File too large"));
  }
  CHECK(content(a) == "old a\n");
  CHECK(content(b) == "old b\n");
  CHECK(!fs::exists(fresh));
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 2);  // no temporary left
  // A name that cannot be written, after one that can: found before anything is replaced either.
  REQUIRE_THROWS_WITH(write_text_files({{a, "new a\n"}, {dir.name("no/such/dir/c.txt"), "c"}}),
                      Contains("no/such/dir/c.txt") && Contains("No such file or directory"));
  CHECK(content(a) == "old a\n");
  // Streams come last, once the files are in place: /dev/full (ENOSPC) fails after them.
  if (fs::exists("/dev/full")) {
    REQUIRE_THROWS_WITH(write_text_files({{"/dev/full", "x"}, {a, "new a\n"}}),
                        Contains("cannot write '/dev/full'") && Contains("No space left on device"));
    CHECK(content(a) == "new a\n");
  }
  write_text_files({{a, "newer a\n"}, {fresh, "new\n"}, {"/dev/null", "gone"}});
  CHECK(content(a) == "newer a\n");
  CHECK(content(fresh) == "new\n");
  CHECK(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator()) == 3);
}

TEST_CASE("readers stop at binary data in text files and at a non-PLY start", "[io]") {
  TempDir dir;
  const std::string nul = dir.file("nul.obj", std::string("v 0 0 0\nv 1\0 0 0\n", 17));
  REQUIRE_THROWS_WITH(read_mesh(nul), Contains(nul + ":2: byte 11 is a NUL byte: this is not a text file"));
  const std::string constraints = dir.file("c.txt", std::string("0 0 0\n\0", 7));
  REQUIRE_THROWS_WITH(read_constraints(constraints, 3), Contains(":2: byte 6 is a NUL byte"));
  const std::string ply = dir.file("x.ply", std::string("\0\0\0\0\0", 5));
  REQUIRE_THROWS_WITH(read_mesh(ply), Contains(ply + ":1: not a PLY file"));
  // A byte order mark before "ply" is no reason to refuse (the header reader skips it too).
  const std::string bom = dir.file("bom.ply", "\xEF\xBB\xBFply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                            "property float y\nproperty float z\nelement face 1\n"
                                            "property list uchar int vertex_indices\nend_header\n"
                                            "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  CHECK(read_mesh(bom).F.rows() == 1);
  // A control byte in a token is shown escaped, so that the message is whole.
  const std::string control = dir.file("control.obj", "v 0 0 0\nv 1\x01 0 0\nv 0 1 0\nf 1 2 3\n");
  REQUIRE_THROWS_WITH(read_mesh(control), EndsWith("'1\\x01' is not a number"));
}

// ---------------------------------------------------------------------------------------------
// Bad mesh input: one message each

TEST_CASE("mesh files that cannot be read", "[io]") {
  TempDir dir;
  SECTION("missing file") {
    const std::string path = dir.name("absent.obj");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains("cannot open '" + path + "'") && Contains("No such file"));
  }
  SECTION("a directory") {
    fs::create_directory(dir.name("folder.obj"));
    REQUIRE_THROWS_WITH(read_mesh(dir.name("folder.obj")), Contains("cannot open") && Contains("is a directory"));
  }
  SECTION("unknown extension") {
    const std::string path = dir.file("mesh.stl", "solid\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path) && Contains("unsupported mesh format '.stl'") &&
                                             Contains("supported: .obj, .off, .ply"));
  }
}

TEST_CASE("mesh_format names the reader a path goes to, by its extension in any case", "[io]") {
  CHECK(mesh_format("a/b.obj") == "obj");
  CHECK(mesh_format("B.OFF") == "off");
  CHECK(mesh_format("scan.Ply") == "ply");
  CHECK(mesh_format("mesh.stl") == "");
  CHECK(mesh_format("mesh") == "");
  CHECK(mesh_format("meshes.obj/mesh") == "");  // a directory's extension is not the file's
  CHECK(mesh_format(".obj") == "");             // a hidden file named obj, no extension
}

TEST_CASE("OBJ parse errors name the line", "[io]") {
  TempDir dir;
  const auto obj = [&](const std::string& body) { return dir.file("bad.obj", body); };
  SECTION("too few coordinates") {
    const std::string path = obj("v 0 0 0\nv 1 0 0\nv 1 2\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":3: expected 3 coordinates after 'v', found 2"));
  }
  SECTION("not a number") {
    const std::string path = obj("v 0 0 0\nv 1 0,5 0\n");
    REQUIRE_THROWS_WITH(read_mesh(path),
                        Contains(path + ":2: expected 3 coordinates after 'v', '0,5' is not a number"));
  }
  SECTION("NaN coordinate") {
    const std::string path = obj("v 0 0 0\n\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":3: vertex 1 has a non-finite coordinate (1, nan, 0)"));
  }
  SECTION("infinite coordinate") {
    const std::string path = obj("v 0 0 0\nv 1 0 0\nv 0 -inf 0\nf 1 2 3\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":3: vertex 2 has a non-finite coordinate (0, -inf, 0)"));
  }
  SECTION("coordinate overflowing double") {
    const std::string path = obj("v 0 0 1e400\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":1:") && Contains("out of the range of double"));
  }
  SECTION("face index out of range") {
    const std::string path = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 17\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":4: face index 17 out of range (file has 3 vertices)"));
  }
  SECTION("relative index before the first vertex") {
    const std::string path = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":4: relative vertex index -4"));
    // The most negative 64-bit index: its negation overflows.
    const std::string lowest = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -9223372036854775808\nv 1 1 0\n");
    REQUIRE_THROWS_WITH(read_mesh(lowest), Contains(lowest + ":4: relative vertex index -9223372036854775808"));
    const std::string lowest_vt = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/-9223372036854775808 3/1\n");
    REQUIRE_THROWS_WITH(read_mesh(lowest_vt), Contains(lowest_vt + ":5: relative texture index"));
  }
  SECTION("index 0") {
    const std::string path = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":4:") && Contains("OBJ indices start at 1"));
  }
  SECTION("malformed corner") {
    const std::string path = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x3\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":4:") && Contains("'x3' is not an integer"));
    const std::string empty_normal = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1/ 2/1/ 3/1/\n");
    REQUIRE_THROWS_WITH(read_mesh(empty_normal), Contains(empty_normal + ":5: face corner '1/1/' has an empty normal index"));
  }
  SECTION("lines ending in CR alone are named") {
    const std::string path = obj("v 0 0 0\rv 1 0 0\rv 0 1 0\rf 1 2 3\r");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ": its lines end in a carriage return alone"));
  }
  SECTION("line continuation is named") {
    const std::string vertex = obj("v 0 0 0\nv 1 0 \\\n0\nv 0 1 0\nf 1 2 3\n");
    REQUIRE_THROWS_WITH(read_mesh(vertex), Contains(vertex + ":2: a line ending in '\\' (continued on the next "
                                                             "line) is not supported"));
    const std::string face = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\\\r\n3\n");
    REQUIRE_THROWS_WITH(read_mesh(face), Contains(face + ":4: a line ending in '\\'"));
  }
  SECTION("fewer than 3 corners") {
    const std::string path = obj("v 0 0 0\nv 1 0 0\nf 1 2\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":3: face has fewer than 3 corners"));
  }
  SECTION("repeated corner") {
    const std::string path = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 1 2\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":4: face uses vertex 0 (file index 1) twice"));
  }
  SECTION("no faces") {
    const std::string path = obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ": mesh has no faces"));
  }
  SECTION("empty file") {
    const std::string path = obj("# nothing\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ": mesh has no vertices"));
  }
}

TEST_CASE("OFF errors", "[io]") {
  TempDir dir;
  const auto off = [&](const std::string& body) { return dir.file("bad.off", body); };
  SECTION("truncated vertex list") {
    const std::string path = off("OFF\n5 1 0\n0 0 0\n1 0 0\n0 1 0\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ": expected 5 vertices, found 3: file ends at line 5"));
  }
  SECTION("truncated face list") {
    const std::string path = off("OFF\n3 2\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains("expected 2 faces, found 1: file ends at line 6"));
  }
  SECTION("face index out of range") {
    const std::string path = off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":6: face index 3 out of range (file has 3 vertices)"));
  }
  SECTION("face lists fewer indices than it announces") {
    const std::string path = off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":6: face announces 4 corners but lists 3"));
  }
  SECTION("two-corner face") {
    const std::string path = off("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":6: face has fewer than 3 corners"));
  }
  SECTION("NaN coordinate") {
    const std::string path = off("OFF\n3 1 0\n0 0 0\n1 NaN 0\n0 1 0\n3 0 1 2\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":4: vertex 1 has a non-finite coordinate"));
  }
  SECTION("bad counts line") {
    const std::string path = off("OFF\n3\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":2: expected counts 'vertices faces [edges]'"));
  }
  SECTION("no faces") {
    const std::string path = off("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ": mesh has no faces"));
  }
  SECTION("unsupported variant") {
    const std::string path = off("4OFF\n1 1 0\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":1: unsupported OFF variant '4OFF'"));
    const std::string lower = dir.file("lower.off", "off\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    REQUIRE_THROWS_WITH(read_mesh(lower), Contains(lower + ":1: unsupported OFF variant 'off'"));
  }
  SECTION("values beyond x y z under a plain OFF header are named, not silently dropped") {
    const std::string path = off("OFF\n4 1 0\n0 0 0\n1 0 0 1 0 0\n0 1 0\n1 1 0 7\n3 0 1 2\n");
    const MeshData data = read_mesh(path);
    REQUIRE(data.warnings.size() == 1);
    CHECK_THAT(data.warnings[0], Contains(path + ": 2 vertex line(s) with more than 3 values") &&
                                     Contains("(first: line 4)"));
    const std::string coloured = dir.file("c.off", "COFF\n3 1 0\n0 0 0 1 0 0 1\n1 0 0 1 0 0 1\n0 1 0 1 0 0 1\n3 0 1 2\n");
    CHECK(read_mesh(coloured).warnings.empty());
    // So under no keyword at all.
    const std::string bare = off("3 1 0\n0 0 0 5\n1 0 0\n0 1 0\n3 0 1 2\n");
    REQUIRE(read_mesh(bare).warnings.size() == 1);
    CHECK_THAT(read_mesh(bare).warnings[0], Contains(bare + ": 1 vertex line(s) with more than 3 values (first: line 2)"));
    // Two vertices on one line: a face line is then read as a vertex and the file ends early.
    const std::string packed = off("OFF\n4 2 0\n0 0 0 1 0 0\n0 1 0\n1 1 0\n3 0 1 3\n3 0 3 2\n");
    REQUIRE_THROWS_WITH(read_mesh(packed), Contains(packed + ": expected 2 faces, found 1: file ends at line 7; 2 vertex "
                                                             "line(s) with more than 3 values (first: line 3), though "
                                                             "OFF has one vertex per line"));
  }
  SECTION("face lines with more than a colour after the corners are named, not silently dropped") {
    const std::string square = "OFF\n4 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n";
    // Two faces on one line: the count is not met, and the message says why.
    const std::string shared = off(square + "3 0 1 2 3 0 2 3\n");
    REQUIRE_THROWS_WITH(read_mesh(shared), Contains(shared + ": expected 2 faces, found 1: file ends at line 7; 1 face "
                                                             "line(s) with values after the corners") &&
                                               Contains("(first: line 7, 4 values after the corners)"));
    // Five values are no colour.
    const std::string five = dir.file("five.off", square + "3 0 1 2 9 9 9 9 9\n3 0 2 3\n");
    const MeshData data = read_mesh(five);
    REQUIRE(data.warnings.size() == 1);
    CHECK_THAT(data.warnings[0], Contains(five + ": 1 face line(s)") && Contains("(first: line 7, 5 values") &&
                                     Contains("only the corners are read"));
    CHECK(data.F.rows() == 2);
    // Colours (RGBA, RGB, a colour-map index) are no warning.
    const std::string colours = dir.file("colours.off", square + "3 0 1 2 255 0 0 255\n3 0 2 3 0.5 0.5 0.5\n");
    CHECK(read_mesh(colours).warnings.empty());
    CHECK(read_mesh(dir.file("index.off", square + "3 0 1 2 7\n3 0 2 3\n")).warnings.empty());
    // A colour is numbers: a word in its place is named like any other stray value.
    const std::string word = dir.file("word.off", square + "3 0 1 2\n3 0 2 3 junk\n");
    const MeshData worded = read_mesh(word);
    REQUIRE(worded.warnings.size() == 1);
    CHECK_THAT(worded.warnings[0], Contains(word + ": 1 face line(s)") && Contains("(first: line 8, 1 value after the corners)"));
  }
}

TEST_CASE("PLY errors", "[io]") {
  TempDir dir;
  const auto ply = [&](const std::string& body) { return dir.file("bad.ply", body); };
  const std::string vertex_header = "element vertex 3\nproperty double x\nproperty double y\nproperty double z\n";
  const std::string face_header = "element face 1\nproperty list uchar int vertex_indices\n";
  SECTION("not a PLY file") {
    const std::string path = ply("PLY?\nformat ascii 1.0\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":1: not a PLY file"));
  }
  SECTION("unknown format") {
    const std::string path = ply("ply\nformat binary_middle_endian 1.0\nend_header\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":2: unknown PLY format 'binary_middle_endian'"));
  }
  SECTION("unknown property type") {
    const std::string path = ply("ply\nformat ascii 1.0\nelement vertex 3\nproperty quad x\nend_header\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":4: unknown PLY property type 'quad'"));
  }
  SECTION("header never ends") {
    const std::string path = ply("ply\nformat ascii 1.0\n" + vertex_header);
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ": PLY header has no 'end_header' line"));
  }
  SECTION("vertex without z") {
    const std::string path =
        ply("ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\nend_header\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":3: vertex element has no scalar property 'z'"));
  }
  SECTION("face without vertex_indices") {
    const std::string path = ply("ply\nformat ascii 1.0\n" + vertex_header +
                                 "element face 1\nproperty list uchar int corners\nend_header\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains("face element has no list property 'vertex_indices'"));
  }
  SECTION("ASCII line with too few values") {
    const std::string path =
        ply("ply\nformat ascii 1.0\n" + vertex_header + face_header + "end_header\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":11: line ends before property 'z'"));
  }
  SECTION("ASCII NaN") {
    const std::string path =
        ply("ply\nformat ascii 1.0\n" + vertex_header + face_header + "end_header\n0 0 0\n1 0 nan\n0 1 0\n3 0 1 2\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":11: vertex 1 has a non-finite coordinate"));
  }
  SECTION("ASCII face index out of range") {
    const std::string path =
        ply("ply\nformat ascii 1.0\n" + vertex_header + face_header + "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ":13: face index 5 out of range (file has 3 vertices)"));
  }
  SECTION("ASCII file ends early") {
    const std::string path = ply("ply\nformat ascii 1.0\n" + vertex_header + face_header + "end_header\n0 0 0\n1 0 0\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains("expected 3 vertex elements, found 2: file ends at line 11"));
  }
  SECTION("binary face with more corners than the file has vertices") {
    BinaryWriter out;
    for (int i = 0; i < 9; ++i) out.put<float>(static_cast<float>(i));
    out.put<std::uint32_t>(4000000000u);
    const std::string path = ply("ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
                                 "property float y\nproperty float z\nelement face 1\n"
                                 "property list uint int vertex_indices\nend_header\n" + out.bytes);
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ": face 0 (byte ") &&
                                             Contains("face has 4000000000 corners but the file has only 3 vertices"));
  }
  SECTION("binary data truncated") {
    std::string full = ply_binary_of(sample_vertices(), sample_faces(), false);
    full.resize(full.size() - 5);
    const std::string path = ply(full);
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ": face 1 (byte") &&
                                             Contains("binary data ends inside a vertex index"));
  }
  SECTION("binary NaN names the vertex") {
    Eigen::MatrixXd V = sample_vertices();
    V(2, 1) = std::numeric_limits<double>::quiet_NaN();
    const std::string path = ply(ply_binary_of(V, sample_faces(), true));
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ": vertex 2 (byte") &&
                                             Contains("vertex 2 has a non-finite coordinate"));
  }
  SECTION("no faces") {
    const std::string path = ply("ply\nformat ascii 1.0\n" + vertex_header + "end_header\n0 0 0\n1 0 0\n0 1 0\n");
    REQUIRE_THROWS_WITH(read_mesh(path), Contains(path + ": mesh has no faces"));
  }
}

// ---------------------------------------------------------------------------------------------
// Constraints

TEST_CASE("read_constraints reads vertex targets", "[io]") {
  TempDir dir;
  const std::string path = dir.file("c.txt",
                                    "# vertex u v\n\n3 0.5 0.25\n7\t-1e-3   1e25  # pinned corner, at the bound\n"
                                    "3 0.5 0.25\n0 0.1 0.30000000000000004\n");
  const ConstraintMap constraints = read_constraints(path, 10);
  REQUIRE(constraints.size() == 3);
  CHECK(constraints.at(3) == Eigen::Vector2d(0.5, 0.25));
  CHECK(constraints.at(7) == Eigen::Vector2d(-1e-3, 1e25));
  CHECK(same_bits(constraints.at(0).y(), 0.30000000000000004));
  // Each vertex's line, the first of a repeated one, for messages about it.
  std::map<int, int> line_of;
  CHECK(read_constraints(path, 10, &line_of) == constraints);
  CHECK(line_of == std::map<int, int>{{0, 6}, {3, 3}, {7, 4}});

  CHECK(read_constraints(dir.file("empty.txt", ""), 10).empty());
  CHECK(read_constraints(dir.file("comments.txt", "# none\n\n   \n"), 10).empty());
}

TEST_CASE("read_constraints errors", "[io]") {
  TempDir dir;
  const auto constraints = [&](const std::string& body) { return dir.file("c.txt", body); };
  SECTION("missing file") {
    const std::string path = dir.name("none.txt");
    REQUIRE_THROWS_WITH(read_constraints(path, 10), Contains("cannot open '" + path + "'"));
  }
  SECTION("index out of range") {
    const std::string path = constraints("1 0 0\n120 0.5 0.5\n");
    REQUIRE_THROWS_WITH(read_constraints(path, 100),
                        Contains(path + ":2: vertex index 120 out of range (mesh has 100 vertices)"));
  }
  SECTION("unparsable line") {
    const std::string path = constraints("1 0 0\n\n2 0.5\n");
    REQUIRE_THROWS_WITH(read_constraints(path, 10), Contains(path + ":3: expected 'vertex_index u v', found 2 values"));
  }
  SECTION("non-integer index") {
    const std::string path = constraints("1.5 0 0\n");
    REQUIRE_THROWS_WITH(read_constraints(path, 10), Contains(path + ":1: vertex index '1.5' is not an integer"));
  }
  SECTION("negative index") {
    const std::string path = constraints("-1 0 0\n");
    REQUIRE_THROWS_WITH(read_constraints(path, 10), Contains(path + ":1: vertex index -1 is negative"));
  }
  SECTION("unparsable target") {
    const std::string path = constraints("1 0 zero\n");
    REQUIRE_THROWS_WITH(read_constraints(path, 10), Contains(path + ":1: target v 'zero' is not a number"));
  }
  SECTION("non-finite target") {
    const std::string path = constraints("1 0 0\n2 inf 0\n");
    REQUIRE_THROWS_WITH(read_constraints(path, 10), Contains(path + ":2: target (inf, 0) of vertex 2 is not finite"));
  }
  SECTION("NaN target") {
    const std::string path = constraints("2 0 nan\n");
    REQUIRE_THROWS_WITH(read_constraints(path, 10), Contains(path + ":1: target (0, nan) of vertex 2 is not finite"));
  }
  SECTION("target beyond the supported range") {
    const std::string path = constraints("1 0 0\n2 0 -2e25\n");
    REQUIRE_THROWS_WITH(read_constraints(path, 10),
                        Contains(path + ":2: target (0, -2e+25) of vertex 2 is beyond the supported range"));
  }
  SECTION("extra tokens") {
    const std::string path = constraints("1 0 0 0\n");
    REQUIRE_THROWS_WITH(read_constraints(path, 10), Contains(path + ":1: unexpected '0' after 'vertex_index u v'"));
  }
  SECTION("same vertex, different targets") {
    const std::string path = constraints("4 0 0\n5 1 1\n4 0 1\n");
    REQUIRE_THROWS_WITH(read_constraints(path, 10),
                        Contains(path + ":3: vertex 4 is constrained twice with different targets: (0, 0) at line 1 "
                                        "and (0, 1) at line 3"));
  }
  SECTION("two vertices, one target") {
    const std::string path = constraints("# header\n3 0.5 0.5\n4 0 0\n\n7 0.5 0.5\n");
    REQUIRE_THROWS_WITH(read_constraints(path, 10),
                        Contains(path + ":5: vertices 3 and 7 are both constrained to (0.5, 0.5): lines 2 and 5"));
  }
}
