#include <injective_param/report.hpp>

#include <injective_param/io.hpp>

#include <cmath>
#include <cstdio>
#include <sstream>

namespace injective_param {
namespace {

std::string json_number(double x) {
  if (!std::isfinite(x)) return "null";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", x);
  return buffer;
}

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buffer[8];
          std::snprintf(buffer, sizeof buffer, "\\u%04x", c);
          out += buffer;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string stage_json(const StageStats& s) {
  std::ostringstream o;
  o << "{\"stage\": " << json_string(s.stage) << ", \"seconds\": " << json_number(s.seconds)
    << ", \"iterations\": " << s.iterations << ", \"flips_before\": " << s.flips_before
    << ", \"flips_after\": " << s.flips_after << ", \"energy_before\": " << json_number(s.energy_before)
    << ", \"energy_after\": " << json_number(s.energy_after)
    << ", \"stopped_by_time\": " << (s.stopped_by_time ? "true" : "false") << ", \"history\": [";
  for (size_t i = 0; i < s.history.size(); ++i) o << (i ? ", " : "") << json_number(s.history[i]);
  o << "]}";
  return o.str();
}

const char* interruption_name(Interruption interruption) {
  switch (interruption) {
    case Interruption::time_limit: return "time_limit";
    case Interruption::stop_request: return "stop_request";
    case Interruption::none: break;
  }
  return "none";
}

}  // namespace

std::string to_json(const Result& result) {
  std::ostringstream o;
  o << "{\n  \"success\": " << (result.success ? "true" : "false")
    << ",\n  \"message\": " << json_string(result.message)
    << ",\n  \"interruption\": " << json_string(interruption_name(result.interruption))
    << ",\n  \"warnings\": [";
  for (size_t i = 0; i < result.warnings.size(); ++i) o << (i ? ", " : "") << json_string(result.warnings[i]);
  o << "]"
    << ",\n  \"seconds\": " << json_number(result.seconds)
    << ",\n  \"initial_energy\": " << json_number(result.initial_energy)
    << ",\n  \"energy\": " << json_number(result.energy)
    << ",\n  \"flips_after_move\": " << result.flips_after_move
    << ",\n  \"remesh_rounds\": " << result.remesh_rounds
    << ",\n  \"folded_constraints\": [";
  for (size_t i = 0; i < result.folded_constraints.size(); ++i) o << (i ? ", " : "") << result.folded_constraints[i];
  o << "]"
    << ",\n  \"certificate\": " << to_json(result.certificate) << ",\n  \"stages\": [";
  for (size_t i = 0; i < result.stages.size(); ++i)
    o << (i ? ",\n    " : "\n    ") << stage_json(result.stages[i]);
  o << "\n  ]\n}\n";
  return o.str();
}

std::string svg_text(const Eigen::MatrixXi& F, const Eigen::MatrixX2d& UV, const ConstraintMap& constraints,
                     const SvgOptions& options) {
  // Frame the faces and the targets, with a margin; SVG's y axis points down.
  Eigen::RowVector2d lo = Eigen::RowVector2d::Constant(INFINITY), hi = -lo;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) lo = lo.cwiseMin(UV.row(F(f, c))), hi = hi.cwiseMax(UV.row(F(f, c)));
  for (const auto& [v, target] : constraints) lo = lo.cwiseMin(target.transpose()), hi = hi.cwiseMax(target.transpose());
  const double extent = std::max((hi - lo).maxCoeff(), 1e-300);
  lo.array() -= 0.05 * extent;
  hi.array() += 0.05 * extent;
  const double scale = options.size / (hi - lo).x();
  const double height = std::max(1.0, (hi - lo).y() * scale);
  auto X = [&](double u) { return (u - lo.x()) * scale; };
  auto Y = [&](double v) { return (hi.y() - v) * scale; };
  auto point = [&](int v) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, "%.2f,%.2f", X(UV(v, 0)), Y(UV(v, 1)));
    return std::string(buffer);
  };

  const Certificate certificate = verify(F, UV);
  const Topology topology = analyze_topology(F, static_cast<int>(UV.rows()));
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << options.size << "\" height=\"" << std::lround(height)
    << "\" viewBox=\"0 0 " << options.size << " " << std::lround(height) << "\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<g fill=\"#dfe8f5\" stroke=\"" << (options.draw_edges ? "#7a8aa0" : "none") << "\" stroke-width=\"0.3\">\n";
  std::vector<Eigen::Index> bad;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const Eigen::RowVector2d a = UV.row(F(f, 0)), b = UV.row(F(f, 1)), c = UV.row(F(f, 2));
    const double twice_area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    // The floating-point sign only picks the colour; the exact verdict is in the certificate.
    if (twice_area <= 0) bad.push_back(f);
    else o << "<polygon points=\"" << point(F(f, 0)) << " " << point(F(f, 1)) << " " << point(F(f, 2)) << "\"/>\n";
  }
  o << "</g>\n<g fill=\"#e02020\" fill-opacity=\"0.8\" stroke=\"#a00000\" stroke-width=\"0.5\">\n";
  for (const Eigen::Index f : bad)
    o << "<polygon points=\"" << point(F(f, 0)) << " " << point(F(f, 1)) << " " << point(F(f, 2)) << "\"/>\n";
  o << "</g>\n<g fill=\"none\" stroke=\"black\" stroke-width=\"1.2\">\n";
  for (const auto& loop : topology.boundary_loops) {
    o << "<polygon points=\"";
    for (size_t k = 0; k < loop.size(); ++k) o << (k ? " " : "") << point(loop[k]);
    o << "\"/>\n";
  }
  o << "</g>\n<g stroke=\"#d07000\" stroke-width=\"1\">\n";
  for (const auto& [v, target] : constraints)
    if ((UV.row(v).transpose() - target).norm() > 0)
      o << "<line x1=\"" << X(UV(v, 0)) << "\" y1=\"" << Y(UV(v, 1)) << "\" x2=\"" << X(target.x()) << "\" y2=\""
        << Y(target.y()) << "\"/>\n";
  o << "</g>\n<g fill=\"none\" stroke=\"#d07000\" stroke-width=\"1.5\">\n";
  for (const auto& [v, target] : constraints)
    o << "<circle cx=\"" << X(target.x()) << "\" cy=\"" << Y(target.y()) << "\" r=\"5\"/>\n";
  o << "</g>\n<g fill=\"#1040c0\">\n";
  for (const auto& [v, target] : constraints)
    o << "<circle cx=\"" << X(UV(v, 0)) << "\" cy=\"" << Y(UV(v, 1)) << "\" r=\"2.5\"/>\n";
  o << "</g>\n<text x=\"8\" y=\"18\" font-family=\"sans-serif\" font-size=\"13\" fill=\"#333\">"
    << (certificate.injective ? "injective" : "NOT injective") << ": " << certificate.flipped << " flipped, "
    << certificate.degenerate << " degenerate, " << certificate.boundary_intersections
    << " boundary intersections</text>\n</svg>\n";
  return o.str();
}

}  // namespace injective_param
