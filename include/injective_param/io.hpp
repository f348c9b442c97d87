// injective_param/io.hpp — read meshes and constraints, write the result OBJ. Double precision.
//
//   read_mesh(path, opts)    OBJ, OFF or PLY (by extension, case-insensitive) -> MeshData.
//                            Coordinates are parsed as double (locale-independent); vertex i is
//                            the i-th vertex of the file, unreferenced ones included. Polygons
//                            with more than three corners are fan-triangulated around their first
//                            corner or, when that fan has a flat triangle, around the first corner
//                            whose fan folds nothing (a warning says how many). NaN/inf coordinates, face indices
//                            out of range, faces with < 3 corners or a repeated corner are errors.
//                            OBJ: v/vt/f with a, a/t, a/t/n, a//n and negative indices; vn, g, o,
//                            s, l, usemtl, mtllib ignored, other keywords ignored with a warning,
//                            as are corners citing a vt or vn the file does not have.
//                            OFF: [ST][C][N]OFF, ASCII. PLY: ascii, binary little/big endian, any
//                            scalar type for x y z (ASCII numbers are taken as written, binary
//                            float is widened exactly), face list vertex_indices / vertex_index.
//   mesh_format(path)        the format read_mesh reads `path` as, by its extension: "obj", "off",
//                            "ply", or "" for none of them.
//   opts.read_uv             OBJ: the vt of each vertex's face corners (or vt i for vertex i when
//                            faces cite no vt and the counts match); a vertex given two different
//                            UV values is a seam -> error, a face vertex without vt -> error,
//                            vertices used by no face get (0, 0) and a warning. PLY: vertex
//                            properties u v (or s t, texture_u texture_v). OFF: none -> error.
//   read_constraints(path, n)    lines `vertex_index u v`; `#` comments (also trailing) and blank
//                            lines skipped. Errors: bad syntax, index outside [0, n), non-finite
//                            target or one beyond largest_coordinate (mesh.hpp), one vertex with
//                            two different targets, two vertices with one target. A repeated
//                            identical line is accepted; an empty file is valid. With line_of,
//                            also each constrained vertex's line (its first), for messages.
//   write_obj(path, V, F, UV)    `v` lines in order, one `vt` per vertex (vt index = vertex
//                            index), `f a/a b/b c/c`, every number printed as %.17g so that a
//                            UV written and read back is bit-identical. Written as
//                            write_text_file writes. Non-finite V or UV is refused (read_mesh
//                            would reject the file). Does not check whether `path` is an input.
//   write_text_file(path, text)  how write_obj writes. A regular file (or a new name): to a
//                            temporary file in the directory of written_path(path), renamed over
//                            that file, so that a failure leaves no partial file and a symbolic
//                            link on the way stays a link, now to the new content; where that
//                            directory takes no new file or the rename is refused, an existing
//                            writable file is rewritten in place. A name for one of the process's
//                            descriptors (descriptor_alias: /dev/stdout, /dev/fd/3): written
//                            through that descriptor where it stands (`>>` appends). A FIFO or a
//                            character device (/dev/null): in place. A FIFO with no reader, a
//                            directory, a block device or a closed descriptor is an InputError.
//   write_text_files({{path, text}, ...})   several files as write_text_file writes each, all or
//                            none where it can: every regular file's temporary is written in full
//                            before any replaces its file, so that one that cannot be written (a
//                            full disk) leaves the others as they were; then the files rewritten
//                            in place (where the directory takes no temporary: a failure there
//                            cuts that file), the renames, and last every descriptor, FIFO or
//                            device (a reader of one finds the files in place; one that fails,
//                            such as /dev/full, fails after the files were replaced).
//   text = obj_text(V, F, UV, path)   what write_obj writes to `path` (named in its errors).
//   written_path(path)       the regular file write_text_file(path) replaces or creates: `path`
//                            made absolute, its symbolic links followed (a dangling link's target
//                            too). InputError when that cannot be worked out: a loop of links, a
//                            name longer than NAME_MAX, a missing directory followed by "..".
//   descriptor_alias(path)   N when `path` names descriptor N of this process (/dev/stdin,
//                            /dev/stdout, /dev/stderr, /dev/fd/N, /proc/self/fd/N), else -1.
//   descriptor_problem(fd)   why descriptor fd cannot be written to ("standard output is closed",
//                            "... is not open for writing"), or "" when it can.
// All readers throw InputError naming the file and the line of the problem ("path:LINE: what";
// binary PLY names the element and byte offset). A NUL byte in a text file (OBJ, OFF, constraints)
// and a .ply that does not start with "ply" are refused within the first 16 MB read, so that an
// endless stream given as a file (/dev/zero) stops there. Data after what the OFF or PLY header
// announces is ignored with a warning. Warnings start with the path. None of them
// judge topology: build_mesh / validate_disk_mesh (mesh.hpp) do that.
#pragma once

#include <injective_param/mesh.hpp>

#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace injective_param {

struct MeshData {
  Eigen::MatrixXd V;                 // n×3
  Eigen::MatrixXi F;                 // m×3, file order, input orientation
  std::optional<Eigen::MatrixX2d> UV;  // n×2, set exactly when options.read_uv
  std::vector<std::string> warnings;   // e.g. polygons triangulated, unknown OBJ keywords
  // When polygons were fan-triangulated, per face of F: the file's face it was cut from (0-based,
  // in file order) and that face's line (0 in a binary PLY); empty when F is the file's faces.
  std::vector<int> source_face, source_line;
};

struct ReadOptions {
  bool read_uv = false;  // read per-vertex UV (OBJ `vt`, PLY u/v); error on seams or none
};

MeshData read_mesh(const std::string& path, const ReadOptions& options = {});

std::string mesh_format(const std::string& path);

ConstraintMap read_constraints(const std::string& path, int num_vertices, std::map<int, int>* line_of = nullptr);

void write_obj(const std::string& path, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
               const Eigen::MatrixX2d& UV);

void write_text_file(const std::string& path, const std::string& text);

void write_text_files(const std::vector<std::pair<std::string, std::string>>& files);

std::string obj_text(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixX2d& UV,
                     const std::string& path);

std::string written_path(const std::string& path);

int descriptor_alias(const std::string& path);

std::string descriptor_problem(int fd);

}  // namespace injective_param
