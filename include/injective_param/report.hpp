// injective_param/report.hpp — what solve() produced, for people and programs.
//
//   to_json(result)      the JSON report: success, message, interruption ("none", "time_limit",
//                        "stop_request"), warnings, certificate, energies, per-stage
//                        statistics (time, iterations, flips before/after, energy history).
//   write_svg(path, F, UV, constraints, opts)   a picture of the layout: faces, boundary,
//                        constrained vertices and their targets (joined by a line when they
//                        differ), faces filled red where their floating-point signed area
//                        is <= 0 (the caption gives the exact certificate's counts).
// write_svg throws InputError when the file cannot be written (write the JSON with io.hpp's
// write_text_file).
#pragma once

#include <injective_param/injective_param.hpp>

#include <string>

namespace injective_param {

std::string to_json(const Result& result);

struct SvgOptions {
  int size = 1024;  // width of the picture in pixels; the height follows the layout's aspect
  bool draw_edges = true;  // outline every face (off: filled faces only, clearer where edges are
                           // denser than pixels; the file keeps its size, a polygon per face)
};

void write_svg(const std::string& path, const Eigen::MatrixXi& F, const Eigen::MatrixX2d& UV,
               const ConstraintMap& constraints, const SvgOptions& options = {});

}  // namespace injective_param
