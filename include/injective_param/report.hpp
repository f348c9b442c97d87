// injective_param/report.hpp — what solve() produced, for people and programs.
//
//   to_json(result)      the JSON report: success, message, interruption ("none", "time_limit",
//                        "stop_request"), warnings, certificate, energies, per-stage
//                        statistics (time, iterations, flips before/after, energy history).
//   svg_text(F, UV, constraints, opts)   a picture of the layout: faces, boundary,
//                        constrained vertices and their targets (joined by a line when they
//                        differ), faces filled red where their floating-point signed area
//                        is <= 0 (the caption gives the exact certificate's counts).
// Write either with io.hpp's write_text_file (or write_text_files, with the OBJ's obj_text).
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

std::string svg_text(const Eigen::MatrixXi& F, const Eigen::MatrixX2d& UV, const ConstraintMap& constraints,
                     const SvgOptions& options = {});

}  // namespace injective_param
