// Users who include the umbrella header must not pay CGAL's compile time, nor need CHOLMOD's
// headers (CHOLMOD is linked through the library, see detail/sparse_cholesky.hpp).
#include <injective_param/injective_param.hpp>

#if defined(CGAL_VERSION) || defined(CGAL_VERSION_NR)
#error "injective_param.hpp pulls in CGAL"
#endif
#if defined(CHOLMOD_MAIN_VERSION) || defined(EIGEN_CHOLMODSUPPORT_MODULE_H)
#error "injective_param.hpp pulls in CHOLMOD"
#endif

#include <catch2/catch.hpp>

TEST_CASE("the umbrella header compiles without CGAL or CHOLMOD", "[headers]") {
  SUCCEED("compiled test_headers.cpp without CGAL or CHOLMOD macros");
}

// docs/defaults.md keeps the measurements behind the defaults; a default changed in a header
// without its page would leave the page arguing for a value the code no longer has.
#include <fstream>
#include <iomanip>
#include <map>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

std::string written(double v) {  // every digit: two different doubles never read the same
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}
std::string written(injective_param::SdMethod m) {
  using injective_param::SdMethod;
  return m == SdMethod::ProjectedNewton ? "ProjectedNewton" : m == SdMethod::Slim ? "Slim" : "Hybrid";
}
template <typename T>
std::string written(const std::vector<T>& v) {
  std::string s = "{";
  for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + written(v[i]);
  return s + "}";
}

// "Struct.member" -> value as written, from the page's "## `Struct` (...)" sections and the
// "**`member = value`**" (or "**`a = 1`, `b = 2`**") that open its paragraphs.
std::map<std::string, std::string> documented_defaults(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in);
  std::map<std::string, std::string> found;
  std::string line, section;
  const std::regex heading(R"(^## `(\w+)`)"), bold(R"(^\*\*(.*?)\*\*)"), entry(R"(`(\w+) = ([^`]+)`)");
  while (std::getline(in, line)) {
    std::smatch m;
    if (std::regex_search(line, m, heading)) section = m[1];
    if (!std::regex_search(line, m, bold)) continue;
    const std::string names = m[1];
    for (std::sregex_iterator it(names.begin(), names.end(), entry), end; it != end; ++it) {
      std::string value = (*it)[2].str();
      size_t used = 0;
      try {  // a number as the code writes it: "1e-4" and 0.0001 are the same default
        const double number = std::stod(value, &used);
        if (used == value.size()) value = written(number);
      } catch (const std::exception&) {
      }
      const std::string name = section + "." + (*it)[1].str();
      INFO(name << " on the page twice");
      CHECK(found.count(name) == 0);
      found[name] = value;
    }
  }
  return found;
}

}  // namespace

TEST_CASE("docs/defaults.md gives the defaults the headers have", "[headers]") {
  const auto page = documented_defaults(INJECTIVE_PARAM_DATA_DIR "/../../docs/defaults.md");
  const injective_param::Options o;
  const std::map<std::string, std::string> code = {
      {"Options.remesh_stall_rounds", written(o.remesh_stall_rounds)},
      {"Options.pull_strengths", written(o.pull_strengths)},
      {"Options.pull_groups", written(o.pull_groups)},
      {"Options.pull_path_steps", written(o.pull_path_steps)},
      {"Options.pull_handle_rings", written(o.pull_handle_rings)},
      {"Options.pull_methods", written(o.pull_methods)},
      {"Options.compare_routes_above", written(o.compare_routes_above)},
      {"Options.restart_inits", written(o.restart_inits)},
      {"Options.threads", written(o.threads)},
      {"InitOptions.scaf_iterations", written(o.init.scaf_iterations)},
      {"FlipRemovalOptions.distortion_bound", written(o.flips.distortion_bound)},
      {"FlipRemovalOptions.relaxation", written(o.flips.relaxation)},
      {"FlipRemovalOptions.momentum", written(o.flips.momentum)},
      {"FlipRemovalOptions.winslow_rounds", written(o.flips.winslow_rounds)},
      {"SdOptions.max_iterations", written(o.sd.max_iterations)},
      {"SdOptions.relative_tolerance", written(o.sd.relative_tolerance)},
  };
  for (const auto& [name, value] : page) {
    INFO(name << " = " << value << " on the page");
    REQUIRE(code.count(name) == 1);  // a documented default this test does not know is checked nowhere
    CHECK(code.at(name) == value);
  }
  CHECK(page.size() == code.size());  // every default the page argues for is on it
}
