// Mesh, constraint and result I/O in double precision.
//
// Every reader is hand-written: OpenMesh's readers parse coordinates as float, and a verdict
// on a mesh read in float is a verdict on another mesh. Numbers go through std::from_chars /
// std::to_chars, which ignore the C locale (a "," decimal-point locale must not change what a
// file means) and round-trip doubles exactly.
#include <injective_param/io.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <random>
#include <string_view>
#include <utility>

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

namespace injective_param {
namespace {

// ---------------------------------------------------------------------------------------------
// Errors and number formatting

// Where a problem is: "path:LINE" in a text file, "path: vertex 12 (byte 345)" in binary PLY,
// or just "path". Turned into a string only when an error is raised, so that parsing a large
// file does not build one per number.
struct Location {
  const std::string* path = nullptr;
  int line = 0;                   // > 0 in text
  const char* element = nullptr;  // binary PLY: element name, instance and byte offset
  long long index = 0;
  size_t byte = 0;

  std::string str() const {
    if (line > 0) return *path + ":" + std::to_string(line);
    if (element)
      return *path + ": " + element + " " + std::to_string(index) + " (byte " + std::to_string(byte) + ")";
    return *path;
  }
};

Location at_line(const std::string& path, int line) { return Location{&path, line}; }

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw InputError(where + ": " + what);
}
[[noreturn]] void fail(const Location& where, const std::string& what) { fail(where.str(), what); }

// Shortest text that reads back as the same double: messages show what the file said.
// Whole numbers (indices, counts) in plain digits rather than "4e+09".
std::string format_number(double value) {
  char buffer[400];
  const bool whole = std::isfinite(value) && std::floor(value) == value && std::abs(value) < 1e15;
  const auto result = whole ? std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::fixed)
                            : std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

std::string format_point(double u, double v) {
  return "(" + format_number(u) + ", " + format_number(v) + ")";
}

// A token as the file had it, but printable: a control byte (a NUL would end the message that
// what() returns) shows as \xNN, and a very long token by its first 64 bytes.
std::string in_quotes(std::string_view token) {
  constexpr std::size_t shown = 64;
  std::string out = "'";
  for (const char c : token.substr(0, shown)) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte >= 0x20 && byte != 0x7f) {
      out += c;
      continue;
    }
    char escaped[8];
    std::snprintf(escaped, sizeof escaped, "\\x%02x", byte);
    out += escaped;
  }
  return out + (token.size() > shown ? "...'" : "'");
}

// ---------------------------------------------------------------------------------------------
// Number parsing

enum class ParseStatus { Ok, NotANumber, OutOfRange };

// from_chars rejects a leading '+', which some writers emit.
std::string_view without_plus(std::string_view token) {
  if (token.size() > 1 && token[0] == '+' && token[1] != '-' && token[1] != '+') token.remove_prefix(1);
  return token;
}

template <class T>
ParseStatus parse_number(std::string_view token, T& value) {
  token = without_plus(token);
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, value);
  if (result.ec == std::errc::result_out_of_range) return ParseStatus::OutOfRange;
  if (result.ec != std::errc() || result.ptr != end) return ParseStatus::NotANumber;
  return ParseStatus::Ok;
}

// `what` names the number in the error ("x coordinate"). NaN and infinity parse: callers that
// need finite values check, so that the message can say which vertex is affected.
double require_double(std::string_view token, const Location& where, const char* what) {
  double value = 0;
  const ParseStatus status = parse_number(token, value);
  if (status == ParseStatus::Ok) return value;
  if (status == ParseStatus::OutOfRange)
    fail(where, std::string(what) + " " + in_quotes(token) + " is out of the range of double");
  fail(where, std::string(what) + " " + in_quotes(token) + " is not a number");
}

long long require_integer(std::string_view token, const Location& where, const char* what) {
  long long value = 0;
  const ParseStatus status = parse_number(token, value);
  if (status == ParseStatus::Ok) return value;
  if (status == ParseStatus::OutOfRange) fail(where, std::string(what) + " " + in_quotes(token) + " is too large");
  fail(where, std::string(what) + " " + in_quotes(token) + " is not an integer");
}

int require_count(std::string_view token, const Location& where, const char* what) {
  const long long count = require_integer(token, where, what);
  if (count < 0 || count > INT_MAX) fail(where, std::string(what) + " " + in_quotes(token) + " is not a valid count");
  return static_cast<int>(count);
}

// The first `count` tokens after the keyword are coordinates (a line like `v 1 2`, or `v 1 a 2`,
// gets "expected 3 coordinates after 'v'").
void require_coordinates(const std::vector<std::string_view>& tokens, size_t count, const Location& where,
                         double* out) {
  const auto expected = [&] {
    return "expected " + std::to_string(count) + " coordinates after " + in_quotes(tokens[0]);
  };
  if (tokens.size() < count + 1) fail(where, expected() + ", found " + std::to_string(tokens.size() - 1));
  for (size_t k = 0; k < count; ++k) {
    const ParseStatus status = parse_number(tokens[k + 1], out[k]);
    if (status == ParseStatus::NotANumber) fail(where, expected() + ", " + in_quotes(tokens[k + 1]) + " is not a number");
    if (status == ParseStatus::OutOfRange)
      fail(where, "coordinate " + in_quotes(tokens[k + 1]) + " is out of the range of double");
  }
}

// ---------------------------------------------------------------------------------------------
// Whole-file reading and line splitting

// What read_file checks as it reads, so that an endless stream given as a file (/dev/zero,
// /dev/urandom) stops within its first bytes instead of filling the memory: a text format has no
// NUL byte, and a PLY file starts with the line "ply" (after a UTF-8 byte order mark, if any).
enum class FileKind { text, ply };

class ReadCheck {
 public:
  ReadCheck(const std::string& path, FileKind kind) : path_(path), kind_(kind) {}
  // The next `n` bytes of the file, which follow the `offset` bytes checked so far.
  void operator()(const char* data, std::size_t n, std::size_t offset) {
    if (kind_ == FileKind::text) {
      const char* nul = static_cast<const char*>(std::memchr(data, '\0', n));
      const char* end = nul ? nul : data + n;
      lines_ += std::count(data, end, '\n');
      if (nul)
        fail(at_line(path_, static_cast<int>(std::min<long long>(lines_ + 1, INT_MAX))),
             "byte " + std::to_string(offset + static_cast<std::size_t>(nul - data)) +
                 " is a NUL byte: this is not a text file");
    } else if (offset == 0) {
      std::string_view start(data, n);
      if (start.substr(0, 3) == "\xEF\xBB\xBF") start.remove_prefix(3);
      if (start.size() >= 4 && start.substr(0, 4) != "ply\n" && start.substr(0, 4) != "ply\r")
        fail(at_line(path_, 1), "not a PLY file (the first line must be 'ply')");
    }
  }

 private:
  const std::string& path_;
  FileKind kind_;
  long long lines_ = 0;  // newlines before the bytes to check
};

std::string read_file(const std::string& path, FileKind kind) {
  const std::string cannot_open = "cannot open '" + path + "'";
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail(cannot_open, "is a directory");
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (!file) fail(cannot_open, std::strerror(errno));
  struct Closer {
    std::FILE* file;
    ~Closer() { std::fclose(file); }
  } closer{file};
  ReadCheck check(path, kind);
  constexpr std::size_t chunk = std::size_t{1} << 24;
  std::string content;
  std::size_t have = 0;
  try {
    // A file of known size goes straight into the string: its first chunk, checked before the
    // rest is allocated (a 1 TB sparse file of zeros stops there), then the rest at once.
    std::error_code size_error;
    const auto size = std::filesystem::file_size(path, size_error);
    if (!size_error && size > 0) {
      content.resize(std::min<std::size_t>(size, chunk));
      have = std::fread(content.data(), 1, content.size(), file);
      check(content.data(), have, 0);
      if (have == content.size() && size > have) {
        content.resize(size);
        const std::size_t got = std::fread(content.data() + have, 1, size - have, file);
        check(content.data() + have, got, have);
        have += got;
      }
      content.resize(have);
    }
    // What follows (all of a pipe or a device, or what a file gained meanwhile) comes in blocks,
    // joined once at the end: about twice its size at the peak, not three times.
    std::vector<std::string> blocks;
    std::size_t more = 0;
    for (;;) {
      char probe[1 << 12];  // most files end here: no block allocated to find that out
      std::size_t got = std::fread(probe, 1, sizeof probe, file);
      if (got == 0) break;
      std::string block(probe, got);
      if (got == sizeof probe) {
        block.resize(chunk);
        got += std::fread(block.data() + got, 1, chunk - got, file);
        block.resize(got);
      }
      check(block.data(), got, have + more);
      more += got;
      blocks.push_back(std::move(block));
    }
    if (more > 0) {
      content.reserve(have + more);
      for (const std::string& block : blocks) content += block;
      have += more;
    }
  } catch (const std::bad_alloc&) {
    fail(path, "too large to read into memory (" + std::to_string(have) + " bytes read)");
  }
  if (std::ferror(file)) fail("cannot read '" + path + "'", std::strerror(errno));
  // Otherwise the whole file is one line, and the message would be about its second keyword.
  if (kind == FileKind::text && content.find('\n') == std::string::npos && content.find('\r') != std::string::npos)
    fail(path, "its lines end in a carriage return alone (classic Mac OS line endings), which is not supported: "
               "convert them to LF or CR LF");
  return content;
}

// Yields lines without their terminator ("\n" or "\r\n") and counts them from 1.
class LineReader {
 public:
  explicit LineReader(std::string_view text) : text_(text) {
    if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;  // UTF-8 byte order mark
  }
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    size_t end = text_.find('\n', pos_);
    const size_t next_pos = end == std::string_view::npos ? text_.size() : end + 1;
    if (end == std::string_view::npos) end = text_.size();
    line = text_.substr(pos_, end - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = next_pos;
    ++line_number_;
    return true;
  }
  int line_number() const { return line_number_; }  // of the last line returned
  size_t offset() const { return pos_; }            // first byte after the last line returned

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int line_number_ = 0;
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string_view strip_comment(std::string_view line) {
  const size_t hash = line.find('#');
  return hash == std::string_view::npos ? line : line.substr(0, hash);
}

// Splits into `tokens` (reused between lines to avoid reallocating).
void split(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
}

std::string lowercase(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

// ---------------------------------------------------------------------------------------------
// Accumulating the mesh

std::string fewer_than_3_corners(long long corners) {
  return "face has fewer than 3 corners (" + std::to_string(corners) + ")";
}

// A polygon must not name a vertex twice: its fan would contain a degenerate triangle.
// `file_base` is 1 for OBJ, whose indices in the file are 1-based.
void check_distinct_corners(const std::vector<int>& corners, const Location& where, int file_base) {
  for (size_t a = 0; a < corners.size(); ++a)
    for (size_t b = a + 1; b < corners.size(); ++b)
      if (corners[a] == corners[b])
        fail(where, "face uses vertex " + std::to_string(corners[a]) +
                        (file_base ? " (file index " + std::to_string(corners[a] + file_base) + ")" : "") +
                        " twice (corners " + std::to_string(a + 1) + " and " + std::to_string(b + 1) + ")");
}

// Vertices and triangles in file order. Vectors rather than matrices sized from a header
// count: a corrupt count must not allocate gigabytes before the truncation is noticed.
struct MeshBuilder {
  std::vector<double> coords;  // 3 per vertex
  std::vector<int> triangles;  // 3 per triangle
  int polygons_fanned = 0;
  std::vector<int> source_face, source_line;  // per triangle (MeshData's, kept when polygons are fanned)
  int num_faces = 0;                          // of the file, so far

  int num_vertices() const { return static_cast<int>(coords.size() / 3); }

  // Counts come from a header; every element takes at least one byte of the file, which caps
  // what a corrupt count can make us allocate.
  void reserve(long long vertices, long long faces, size_t file_size) {
    const auto cap = [&](long long count) { return static_cast<size_t>(std::min<long long>(count, file_size)); };
    coords.reserve(3 * cap(vertices));
    triangles.reserve(3 * cap(faces));
  }

  void add_vertex(const double xyz[3], const Location& where) {
    if (!(std::isfinite(xyz[0]) && std::isfinite(xyz[1]) && std::isfinite(xyz[2])))
      fail(where, "vertex " + std::to_string(num_vertices()) + " has a non-finite coordinate (" +
                      format_number(xyz[0]) + ", " + format_number(xyz[1]) + ", " + format_number(xyz[2]) + ")");
    coords.insert(coords.end(), xyz, xyz + 3);
  }

  // Corners are 0-based and already checked. Fanned around the first corner (which folds a polygon
  // not star-shaped from it, as always), unless that fan has a triangle of zero area (a straight
  // angle next to it, as where a quad's edge carries a midpoint), which the validation would
  // refuse: then around the first corner whose fan turns every triangle the polygon's way (its
  // Newell normal), so that this choice at least folds nothing. Only once the corners' vertices
  // are read (a PLY may list its faces first).
  void add_polygon(const std::vector<int>& corners, int line) {
    const size_t n = corners.size();
    size_t apex = 0;
    if (n > 3) {
      ++polygons_fanned;
      const bool points_read =
          std::all_of(corners.begin(), corners.end(), [&](int corner) { return corner < num_vertices(); });
      if (points_read) apex = fan_apex(corners);
    }
    for (size_t k = 1; k + 1 < n; ++k) {
      triangles.insert(triangles.end(), {corners[apex], corners[(apex + k) % n], corners[(apex + k + 1) % n]});
      source_face.push_back(num_faces);
      source_line.push_back(line);
    }
    ++num_faces;
  }

  size_t fan_apex(const std::vector<int>& corners) const {
    const size_t n = corners.size();
    auto point = [&](size_t k) { return Eigen::Vector3d(&coords[3 * static_cast<size_t>(corners[k % n])]); };
    auto fan_has_zero_area = [&](size_t apex) {
      for (size_t k = 1; k + 1 < n; ++k)
        if (has_zero_area(point(apex), point(apex + k), point(apex + k + 1))) return true;
      return false;
    };
    if (!fan_has_zero_area(0)) return 0;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    // Newell's sum taken from corner 0, so that it does not cancel far from the origin.
    for (size_t k = 1; k + 1 < n; ++k) normal += (point(k) - point(0)).cross(point(k + 1) - point(0));
    if (!(normal.norm() > 0)) return 0;
    normal.normalize();
    auto fan_keeps_orientation = [&](size_t apex) {
      for (size_t k = 1; k + 1 < n; ++k)
        if (!turns_along(point(apex), point(apex + k), point(apex + k + 1), normal)) return false;
      return true;
    };
    for (size_t apex = 1; apex < n; ++apex)
      if (fan_keeps_orientation(apex)) return apex;
    return 0;
  }

  MeshData finish(const std::string& path) const {
    if (coords.empty()) fail(path, "mesh has no vertices");
    if (triangles.empty()) fail(path, "mesh has no faces");
    using RowsOf3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
    using RowsOf3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;
    MeshData data;
    data.V = Eigen::Map<const RowsOf3d>(coords.data(), num_vertices(), 3);
    data.F = Eigen::Map<const RowsOf3i>(triangles.data(), static_cast<Eigen::Index>(triangles.size() / 3), 3);
    if (polygons_fanned > 0) {
      data.warnings.push_back(path + ": " + std::to_string(polygons_fanned) +
                              " polygons with more than 3 corners were fan-triangulated");
      data.source_face = source_face;
      data.source_line = source_line;
    }
    return data;
  }
};

// ---------------------------------------------------------------------------------------------
// OBJ

// A face corner as written: v, v/t, v/t/n or v//n. Relative indices are resolved when read;
// positive ones are range-checked at the end, when every element has been counted.
struct ObjCorner {
  long long vertex = 0;   // 1-based
  long long texture = 0;  // 1-based, 0 when absent
  long long normal = 0;   // 1-based, 0 when absent; never read, only checked
};

struct ObjPolygon {
  int line = 0;
  size_t first_corner = 0;
  size_t num_corners = 0;
};

class ObjReader {
 public:
  ObjReader(const std::string& path, const ReadOptions& options) : path_(path), options_(options) {}

  MeshData read(std::string_view text) {
    reserve_for(text);
    LineReader lines(text);
    std::string_view line;
    std::vector<std::string_view> tokens;
    while (lines.next(line)) {
      split(strip_comment(line), tokens);
      if (!tokens.empty()) parse_line(tokens, at_line(path_, lines.line_number()));
    }
    if (unknown_keywords_.empty()) return assemble();
    // A file of lines that are not OBJ ("V 0 0 0", a PLY named .obj) has no vertices or no
    // faces: the lines ignored say why.
    if (builder_.num_vertices() == 0 || polygons_.empty())
      fail(path_, std::string(builder_.num_vertices() == 0 ? "mesh has no vertices" : "mesh has no faces") + "; " +
                      unknown_keywords());
    MeshData data = assemble();
    data.warnings.push_back(path_ + ": " + unknown_keywords());
    return data;
  }

 private:
  // Growing the arrays line by line costs more than a quick scan counting `v` and `f` lines
  // (faces assumed triangles; more corners just grow the vector).
  void reserve_for(std::string_view text) {
    size_t vertices = 0, faces = 0;
    for (size_t pos = 0; pos + 1 < text.size();) {
      if (text[pos + 1] == ' ' || text[pos + 1] == '\t') {
        vertices += text[pos] == 'v';
        faces += text[pos] == 'f';
      }
      const size_t end = text.find('\n', pos);
      if (end == std::string_view::npos) break;
      pos = end + 1;
    }
    builder_.reserve(static_cast<long long>(vertices), static_cast<long long>(faces), text.size());
    polygons_.reserve(faces);
    corners_.reserve(3 * faces);
  }

  void parse_line(const std::vector<std::string_view>& tokens, const Location& where) {
    const std::string_view keyword = tokens[0];
    // A trailing backslash joins the next line to this one in the OBJ specification; few
    // writers use it, and reading it would cost every line a look ahead.
    if ((keyword == "v" || keyword == "vt" || keyword == "f") && tokens.back().back() == '\\')
      fail(where, "a line ending in '\\' (continued on the next line) is not supported: join the lines");
    if (keyword == "v") parse_vertex(tokens, where);
    else if (keyword == "vt") parse_texcoord(tokens, where);
    else if (keyword == "f") parse_face(tokens, where);
    else if (keyword == "vn") ++num_normals_;
    else if (!is_ignored_keyword(keyword)) ++unknown_keywords_[std::string(keyword)];
  }

  // Grouping, materials, smoothing, parameter-space vertices, lines and points: none of them
  // change the surface's vertices or triangles.
  static bool is_ignored_keyword(std::string_view keyword) {
    static const char* const ignored[] = {"g", "o", "s", "usemtl", "mtllib", "l", "p", "vp", "mg"};
    return std::any_of(std::begin(ignored), std::end(ignored),
                       [&](const char* name) { return keyword == name; });
  }

  // `v x y z`, optionally followed by w or an RGB colour, both irrelevant here.
  void parse_vertex(const std::vector<std::string_view>& tokens, const Location& where) {
    double xyz[3];
    require_coordinates(tokens, 3, where, xyz);
    for (size_t k = 4; k < tokens.size(); ++k) require_double(tokens[k], where, "extra vertex value");
    builder_.add_vertex(xyz, where);
  }

  // Texture coordinates matter only when the caller asked for them; otherwise they are only
  // counted (for relative indices), so that e.g. 1D `vt u` lines do not reject a usable mesh.
  void parse_texcoord(const std::vector<std::string_view>& tokens, const Location& where) {
    if (!options_.read_uv) {
      ++num_skipped_texcoords_;
      return;
    }
    double uv[2];
    require_coordinates(tokens, 2, where, uv);
    for (size_t k = 3; k < tokens.size(); ++k) require_double(tokens[k], where, "extra texture value");
    if (!(std::isfinite(uv[0]) && std::isfinite(uv[1])))
      fail(where, "texture coordinate " + std::to_string(num_texcoords() + 1) + " is not finite " +
                      format_point(uv[0], uv[1]));
    texcoords_.insert(texcoords_.end(), uv, uv + 2);
  }

  long long num_texcoords() const { return static_cast<long long>(texcoords_.size() / 2) + num_skipped_texcoords_; }

  // Negative indices count back from the elements defined so far (-1 = the last one).
  long long parse_index(std::string_view token, std::string_view corner, long long defined,
                        const char* element, const Location& where) const {
    long long index = 0;
    const ParseStatus status = parse_number(token, index);
    if (status != ParseStatus::Ok)
      fail(where, token.empty() ? "face corner " + in_quotes(corner) + " has an empty " + element + " index"
                                : std::string(element) + " index " + in_quotes(token) + " in corner " +
                                      in_quotes(corner) +
                                      (status == ParseStatus::OutOfRange ? " is too large" : " is not an integer"));
    if (index == 0)
      fail(where, std::string(element) + " index 0 in corner " + in_quotes(corner) +
                      " is invalid (OBJ indices start at 1)");
    if (index > 0) return index;
    if (index < -defined)  // not -index > defined: -LLONG_MIN overflows
      fail(where, "relative " + std::string(element) + " index " + std::to_string(index) + " in corner " +
                      in_quotes(corner) + " refers before the first " + element + " (" + std::to_string(defined) +
                      " defined so far)");
    return defined + index + 1;
  }

  ObjCorner parse_corner(std::string_view corner, const Location& where) const {
    constexpr auto none = std::string_view::npos;
    const size_t slash1 = corner.find('/');
    const size_t slash2 = slash1 == none ? none : corner.find('/', slash1 + 1);
    if (slash2 != none && corner.find('/', slash2 + 1) != none)
      fail(where, "face corner " + in_quotes(corner) + " has more than 3 fields");
    ObjCorner result;
    result.vertex = parse_index(corner.substr(0, slash1), corner, builder_.num_vertices(), "vertex", where);
    if (slash1 == none) return result;
    const std::string_view texture = corner.substr(slash1 + 1, slash2 == none ? none : slash2 - slash1 - 1);
    if (!texture.empty()) result.texture = parse_index(texture, corner, num_texcoords(), "texture", where);
    if (slash2 != none)  // the normal: checked, otherwise unused
      result.normal = parse_index(corner.substr(slash2 + 1), corner, num_normals_, "normal", where);
    return result;
  }

  void parse_face(const std::vector<std::string_view>& tokens, const Location& where) {
    if (tokens.size() < 4) fail(where, fewer_than_3_corners(static_cast<long long>(tokens.size()) - 1));
    polygons_.push_back(ObjPolygon{where.line, corners_.size(), tokens.size() - 1});
    for (size_t k = 1; k < tokens.size(); ++k) {
      corners_.push_back(parse_corner(tokens[k], where));
      if (corners_.back().texture != 0) ++corners_with_texture_;
    }
  }

  MeshData assemble() {
    const long long n = builder_.num_vertices();
    std::vector<int> corners;
    for (const ObjPolygon& polygon : polygons_) {
      const Location where = at_line(path_, polygon.line);
      corners.clear();
      for (size_t k = 0; k < polygon.num_corners; ++k) {
        const ObjCorner& corner = corners_[polygon.first_corner + k];
        if (corner.vertex > n)
          fail(where, "face index " + std::to_string(corner.vertex) + " out of range (file has " +
                          std::to_string(n) + " vertices)");
        corners.push_back(static_cast<int>(corner.vertex - 1));
      }
      check_distinct_corners(corners, where, 1);
      builder_.add_polygon(corners, polygon.line);
    }
    MeshData data = builder_.finish(path_);
    if (options_.read_uv) data.UV = per_vertex_uv(data.warnings);  // refuses a vt it does not have
    if (const std::string missing = missing_references(); !missing.empty()) data.warnings.push_back(missing);
    return data;
  }

  // Texture coordinates (when not read) and normals are ignored, but a corner citing one the file
  // does not have says the file is not what its writer meant: a warning, with the first such line.
  std::string missing_references() const {
    long long count = 0;
    int first_line = 0;
    for (const ObjPolygon& polygon : polygons_)
      for (size_t k = 0; k < polygon.num_corners; ++k) {
        const ObjCorner& corner = corners_[polygon.first_corner + k];
        if (corner.texture > num_texcoords() || corner.normal > num_normals_) {
          if (count++ == 0) first_line = polygon.line;
        }
      }
    if (count == 0) return "";
    return path_ + ":" + std::to_string(first_line) + ": " + std::to_string(count) +
           " face corner(s) cite a 'vt' or 'vn' the file does not have (" + std::to_string(num_texcoords()) +
           " 'vt', " + std::to_string(num_normals_) + " 'vn' lines); ignored";
  }

  Eigen::MatrixX2d per_vertex_uv(std::vector<std::string>& warnings) const {
    const int n = builder_.num_vertices();
    if (num_texcoords() == 0) fail(path_ + " has no texture coordinates", "the file has no 'vt' lines");
    if (corners_with_texture_ > 0) return uv_from_corners(warnings);
    // Some writers emit one vt per v, in the same order, and faces without /t.
    if (num_texcoords() != n)
      fail(path_, "faces reference no texture coordinates, and the file's " + std::to_string(num_texcoords()) +
                      " 'vt' lines cannot be matched to its " + std::to_string(n) + " vertices");
    return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>>(texcoords_.data(), n, 2);
  }

  std::string vertex_name(int vertex) const {
    return "vertex " + std::to_string(vertex) + " (file index " + std::to_string(vertex + 1) + ")";
  }

  // Each vertex takes the vt of its corners. Corners may cite different vt lines, but not
  // different values: that is a seam, which a per-vertex UV cannot represent.
  Eigen::MatrixX2d uv_from_corners(std::vector<std::string>& warnings) const {
    const int n = builder_.num_vertices();
    Eigen::MatrixX2d UV = Eigen::MatrixX2d::Zero(n, 2);
    std::vector<long long> source(n, 0);  // the vt that gave the vertex its UV, 0 = none yet
    std::vector<int> source_line(n, 0);
    for (const ObjPolygon& polygon : polygons_) {
      const Location where = at_line(path_, polygon.line);
      for (size_t k = 0; k < polygon.num_corners; ++k) {
        const ObjCorner& corner = corners_[polygon.first_corner + k];
        if (corner.texture == 0) continue;
        if (corner.texture > num_texcoords())
          fail(where, "texture index " + std::to_string(corner.texture) + " out of range (file has " +
                          std::to_string(num_texcoords()) + " 'vt' lines)");
        const int vertex = static_cast<int>(corner.vertex - 1);
        const double u = texcoords_[2 * (corner.texture - 1)], v = texcoords_[2 * (corner.texture - 1) + 1];
        if (source[vertex] == 0) {
          UV.row(vertex) << u, v;
          source[vertex] = corner.texture;
          source_line[vertex] = polygon.line;
        } else if (UV(vertex, 0) != u || UV(vertex, 1) != v) {
          fail(where, vertex_name(vertex) + " has two different UVs (seam): " +
                          format_point(UV(vertex, 0), UV(vertex, 1)) + " from vt " + std::to_string(source[vertex]) +
                          " at line " + std::to_string(source_line[vertex]) + ", and " + format_point(u, v) +
                          " from vt " + std::to_string(corner.texture));
        }
      }
    }
    for (const ObjPolygon& polygon : polygons_)
      for (size_t k = 0; k < polygon.num_corners; ++k) {
        const int vertex = static_cast<int>(corners_[polygon.first_corner + k].vertex - 1);
        if (source[vertex] == 0)
          fail(at_line(path_, polygon.line),
               vertex_name(vertex) + " has no texture coordinate: none of its face corners has a vt index");
      }
    const long long unused = std::count(source.begin(), source.end(), 0);
    if (unused > 0)
      warnings.push_back(path_ + ": " + std::to_string(unused) +
                         " vertices used by no face have no texture coordinate; their UV is set to (0, 0)");
    return UV;
  }

  std::string unknown_keywords() const {
    constexpr std::size_t listed = 8;  // a binary file read as OBJ has thousands
    std::string list;
    std::size_t k = 0;
    for (const auto& [keyword, count] : unknown_keywords_) {
      if (k++ == listed) break;
      list += (list.empty() ? "" : ", ") + in_quotes(keyword) + " (" + std::to_string(count) + "x)";
    }
    if (unknown_keywords_.size() > listed)
      list += " and " + std::to_string(unknown_keywords_.size() - listed) + " other keywords";
    return "ignored lines with unknown keywords: " + list;
  }

  const std::string& path_;
  ReadOptions options_;
  MeshBuilder builder_;
  std::vector<double> texcoords_;  // 2 per vt line, with read_uv
  long long num_skipped_texcoords_ = 0;  // vt lines, without read_uv
  long long num_normals_ = 0;
  std::vector<ObjCorner> corners_;
  std::vector<ObjPolygon> polygons_;
  long long corners_with_texture_ = 0;
  std::map<std::string, int> unknown_keywords_;
};

// ---------------------------------------------------------------------------------------------
// OFF

// The header keyword of the 3D ASCII variants, [ST][C][N]OFF. Texture, colour and normal data
// follow the coordinates on a vertex line and are skipped.
bool is_off_keyword(std::string_view token) {
  if (token.size() < 3 || token.substr(token.size() - 3) != "OFF") return false;
  std::string_view prefix = token.substr(0, token.size() - 3);
  if (prefix.substr(0, 2) == "ST") prefix.remove_prefix(2);
  if (!prefix.empty() && prefix[0] == 'C') prefix.remove_prefix(1);
  if (!prefix.empty() && prefix[0] == 'N') prefix.remove_prefix(1);
  return prefix.empty();
}

// Line-based: one vertex or face per line, which is what every writer does and lets errors
// name the line.
class OffReader {
 public:
  explicit OffReader(const std::string& path) : path_(path) {}

  MeshData read(std::string_view text) {
    LineReader lines(text);
    read_header(lines);
    MeshBuilder builder;
    builder.reserve(num_vertices_, num_faces_, text.size());
    while (builder.num_vertices() < num_vertices_) {
      if (!next_content_line(lines)) truncated(lines, builder.num_vertices(), num_vertices_, "vertices");
      read_vertex(at_line(path_, lines.line_number()), builder);
    }
    std::vector<int> corners;
    for (int f = 0; f < num_faces_; ++f) {
      if (!next_content_line(lines)) truncated(lines, f, num_faces_, "faces");
      read_face(at_line(path_, lines.line_number()), corners);
      builder.add_polygon(corners, lines.line_number());
    }
    MeshData data = builder.finish(path_);
    if (long_vertex_lines_ > 0)
      data.warnings.push_back(path_ + ": " + long_vertex_text() +
                              ", though the header (OFF, or none) declares no colour, normal or texture "
                              "coordinate; only the first 3 are read");
    if (long_face_lines_ > 0)
      data.warnings.push_back(path_ + ": " + long_face_text() + "; only the corners are read");
    if (next_content_line(lines))
      data.warnings.push_back(at_line(path_, lines.line_number()).str() + ": content after the last face ignored");
    return data;
  }

 private:
  // Leaves the next non-blank, non-comment line's tokens in tokens_.
  bool next_content_line(LineReader& lines) {
    std::string_view line;
    while (lines.next(line)) {
      split(strip_comment(line), tokens_);
      if (!tokens_.empty()) return true;
    }
    return false;
  }

  [[noreturn]] void truncated(const LineReader& lines, int found, int expected, const char* what) const {
    // Lines holding more than one element explain a file that ends early: say which.
    fail(path_, "expected " + std::to_string(expected) + " " + what + ", found " + std::to_string(found) +
                    ": file ends at line " + std::to_string(lines.line_number()) +
                    (long_vertex_lines_ > 0 ? "; " + long_vertex_text() + ", though OFF has one vertex per line"
                                            : "") +
                    (long_face_lines_ > 0 ? "; " + long_face_text() : ""));
  }

  std::string long_vertex_text() const {
    return std::to_string(long_vertex_lines_) + " vertex line(s) with more than 3 values (first: line " +
           std::to_string(first_long_vertex_line_) + ")";
  }

  // The face lines whose values after the corners are no colour, as a message.
  std::string long_face_text() const {
    return std::to_string(long_face_lines_) + " face line(s) with values after the corners that are no colour "
           "(1, 3 or 4 numbers) or look like another face, though OFF has one face per line (first: line " +
           std::to_string(first_long_face_line_) + ", " + std::to_string(first_long_face_extra_) +
           (first_long_face_extra_ == 1 ? " value" : " values") + " after the corners)";
  }

  // The keyword is optional, and the counts may follow it on the same line.
  void read_header(LineReader& lines) {
    if (!next_content_line(lines)) fail(path_, "mesh has no vertices (the file is empty)");
    Location where = at_line(path_, lines.line_number());
    size_t first = 0;
    plain_vertices_ = true;  // without a keyword too: nothing declares colours
    if (is_off_keyword(tokens_[0])) {
      first = 1;
      plain_vertices_ = tokens_[0] == "OFF";
    } else if (lowercase(std::string(tokens_[0])).find("off") != std::string::npos) {  // 4OFF, nOFF, off
      fail(where, "unsupported OFF variant " + in_quotes(tokens_[0]) + " (supported: 3D ASCII [ST][C][N]OFF)");
    }
    if (first < tokens_.size() && tokens_[first] == "BINARY") fail(where, "binary OFF is not supported");
    if (first == tokens_.size()) {
      if (!next_content_line(lines)) fail(path_, "file ends before the counts line 'vertices faces edges'");
      where = at_line(path_, lines.line_number());
      first = 0;
    }
    const size_t num_counts = tokens_.size() - first;
    if (num_counts < 2 || num_counts > 3)
      fail(where, "expected counts 'vertices faces [edges]', found " + std::to_string(num_counts) + " values");
    num_vertices_ = require_count(tokens_[first], where, "vertex count");
    num_faces_ = require_count(tokens_[first + 1], where, "face count");
    if (num_counts == 3) require_count(tokens_[first + 2], where, "edge count");
    if (num_vertices_ == 0) fail(path_, "mesh has no vertices");
    if (num_faces_ == 0) fail(path_, "mesh has no faces");
  }

  void read_vertex(const Location& where, MeshBuilder& builder) {
    if (tokens_.size() < 3)
      fail(where, "expected 3 coordinates for vertex " + std::to_string(builder.num_vertices()) + ", found " +
                      std::to_string(tokens_.size()));
    const double xyz[3] = {require_double(tokens_[0], where, "x coordinate"),
                           require_double(tokens_[1], where, "y coordinate"),
                           require_double(tokens_[2], where, "z coordinate")};
    builder.add_vertex(xyz, where);
    if (plain_vertices_ && tokens_.size() > 3 && long_vertex_lines_++ == 0) first_long_vertex_line_ = where.line;
  }

  // `k i0 ... i(k-1)`, optionally followed by a colour.
  void read_face(const Location& where, std::vector<int>& corners) {
    const long long k = require_integer(tokens_[0], where, "corner count");
    if (k < 3) fail(where, fewer_than_3_corners(k));
    if (static_cast<long long>(tokens_.size()) - 1 < k)
      fail(where, "face announces " + std::to_string(k) + " corners but lists " + std::to_string(tokens_.size() - 1));
    corners.clear();
    for (long long c = 0; c < k; ++c) {
      const long long index = require_integer(tokens_[c + 1], where, "face index");
      if (index < 0 || index >= num_vertices_)
        fail(where, "face index " + std::to_string(index) + " out of range (file has " +
                        std::to_string(num_vertices_) + " vertices)");
      corners.push_back(static_cast<int>(index));
    }
    check_distinct_corners(corners, where, 0);
    // Values after the corners are a colour (1, 3 or 4 numbers) or nothing. Integers that count
    // themselves, like `3 0 2 3`, are more likely a second face on the line than an RGBA.
    const long long extra = static_cast<long long>(tokens_.size()) - 1 - k;
    // Whether every value after the corners reads as a T (long long: integers; double: numbers).
    const auto all_read_as = [&](auto value) {
      return std::all_of(tokens_.begin() + k + 1, tokens_.end(),
                         [&](std::string_view token) { return parse_number(token, value) == ParseStatus::Ok; });
    };
    long long count = 0;
    const bool another_face = extra >= 4 && all_read_as(0LL) && parse_number(tokens_[k + 1], count) == ParseStatus::Ok &&
                              count == extra - 1;
    const bool colour = (extra == 1 || extra == 3 || extra == 4) && all_read_as(0.0);
    if (extra != 0 && (!colour || another_face) && long_face_lines_++ == 0)
      first_long_face_line_ = where.line, first_long_face_extra_ = extra;
  }

  const std::string& path_;
  int num_vertices_ = 0;
  int num_faces_ = 0;
  bool plain_vertices_ = false;  // header 'OFF' or none: vertex lines hold x y z only
  int long_vertex_lines_ = 0, first_long_vertex_line_ = 0;
  int long_face_lines_ = 0, first_long_face_line_ = 0;
  long long first_long_face_extra_ = 0;
  std::vector<std::string_view> tokens_;
};

// ---------------------------------------------------------------------------------------------
// PLY

enum class PlyKind { Signed, Unsigned, Float };
struct PlyType {
  PlyKind kind = PlyKind::Signed;
  int size = 0;  // bytes
};

bool find_ply_type(std::string_view name, PlyType& type) {
  static const std::pair<const char*, PlyType> types[] = {
      {"char", {PlyKind::Signed, 1}},     {"int8", {PlyKind::Signed, 1}},
      {"uchar", {PlyKind::Unsigned, 1}},  {"uint8", {PlyKind::Unsigned, 1}},
      {"short", {PlyKind::Signed, 2}},    {"int16", {PlyKind::Signed, 2}},
      {"ushort", {PlyKind::Unsigned, 2}}, {"uint16", {PlyKind::Unsigned, 2}},
      {"int", {PlyKind::Signed, 4}},      {"int32", {PlyKind::Signed, 4}},
      {"uint", {PlyKind::Unsigned, 4}},   {"uint32", {PlyKind::Unsigned, 4}},
      {"float", {PlyKind::Float, 4}},     {"float32", {PlyKind::Float, 4}},
      {"double", {PlyKind::Float, 8}},    {"float64", {PlyKind::Float, 8}},
  };
  for (const auto& [type_name, t] : types)
    if (name == type_name) {
      type = t;
      return true;
    }
  return false;
}

struct PlyProperty {
  std::string name;
  PlyType type;        // of the value, or of the list items
  bool is_list = false;
  PlyType count_type;  // lists only
};

struct PlyElement {
  std::string name;
  int count = 0;
  std::vector<PlyProperty> properties;
  int line = 0;  // of its header line
};

enum class PlyFormat { Ascii, BinaryLittleEndian, BinaryBigEndian };

bool host_is_little_endian() {
  const std::uint16_t probe = 1;
  unsigned char first = 0;
  std::memcpy(&first, &probe, 1);
  return first == 1;
}

template <class T>
T load(const unsigned char* bytes) {
  T value;
  std::memcpy(&value, bytes, sizeof value);
  return value;
}

// Every PLY integer type fits exactly in a double, so one value type serves all properties.
double decode(const unsigned char* bytes, const PlyType& type) {
  switch (type.kind) {
    case PlyKind::Float:
      return type.size == 8 ? load<double>(bytes) : static_cast<double>(load<float>(bytes));
    case PlyKind::Signed:
      return type.size == 1 ? load<std::int8_t>(bytes)
                            : type.size == 2 ? load<std::int16_t>(bytes) : load<std::int32_t>(bytes);
    case PlyKind::Unsigned:
      return type.size == 1 ? load<std::uint8_t>(bytes)
                            : type.size == 2 ? load<std::uint16_t>(bytes) : load<std::uint32_t>(bytes);
  }
  return 0;
}

// What a value is, for error messages: "property 'x'", "the length of list 'vertex_indices'".
struct PlyValueName {
  const char* role;
  const std::string* property = nullptr;
  std::string str() const { return property ? std::string(role) + " '" + *property + "'" : std::string(role); }
};

// The values of one element instance: the tokens of one ASCII line, or the next binary bytes.
class PlyValues {
 public:
  PlyValues(const std::vector<std::string_view>& tokens, const Location& where)
      : tokens_(&tokens), where_(where) {}
  PlyValues(std::string_view data, size_t& offset, bool swap, const Location& where)
      : data_(data), offset_(&offset), swap_(swap), where_(where) {}

  double next(const PlyType& type, const PlyValueName& name) {
    return tokens_ ? next_token(type, name) : next_bytes(type, name);
  }
  void finish() const {
    if (tokens_ && token_ != tokens_->size())
      fail(where_, "expected " + std::to_string(token_) + " values, found " + std::to_string(tokens_->size()));
  }
  const Location& where() const { return where_; }

 private:
  double next_token(const PlyType& type, const PlyValueName& name) {
    if (token_ >= tokens_->size())
      fail(where_, "line ends before " + name.str() + " (value " + std::to_string(token_ + 1) + ")");
    const std::string_view token = (*tokens_)[token_++];
    if (type.kind == PlyKind::Float) {
      double value = 0;
      if (parse_number(token, value) != ParseStatus::Ok)
        fail(where_, name.str() + " " + in_quotes(token) + " is not a number in the range of double");
      return value;
    }
    long long value = 0;
    const int bits = 8 * type.size;
    const bool fits = parse_number(token, value) == ParseStatus::Ok &&
                      (type.kind == PlyKind::Signed ? value >= -(1LL << (bits - 1)) && value < (1LL << (bits - 1))
                                                    : value >= 0 && value < (1LL << bits));
    if (!fits) fail(where_, name.str() + " " + in_quotes(token) + " is not an integer of its declared type");
    return static_cast<double>(value);
  }

  double next_bytes(const PlyType& type, const PlyValueName& name) {
    if (*offset_ + type.size > data_.size()) fail(where_, "binary data ends inside " + name.str());
    unsigned char bytes[8];
    std::memcpy(bytes, data_.data() + *offset_, type.size);
    *offset_ += type.size;
    if (swap_) std::reverse(bytes, bytes + type.size);
    return decode(bytes, type);
  }

  const std::vector<std::string_view>* tokens_ = nullptr;
  size_t token_ = 0;
  std::string_view data_;
  size_t* offset_ = nullptr;
  bool swap_ = false;
  Location where_;
};

// The roles of the vertex element's properties, by position.
struct PlyVertexLayout {
  int coordinate[3] = {-1, -1, -1};
  int texture[2] = {-1, -1};
};

class PlyReader {
 public:
  PlyReader(const std::string& path, const ReadOptions& options) : path_(path), options_(options) {}

  MeshData read(std::string_view text) {
    LineReader lines(text);
    read_header(lines);
    interpret_header();
    builder_.reserve(elements_[vertex_element_].count, elements_[face_element_].count, text.size());
    size_t offset = lines.offset();
    for (size_t e = 0; e < elements_.size(); ++e) {
      const PlyElement& element = elements_[e];
      // Binary instances without properties take no bytes: nothing to read, however many.
      if (format_ != PlyFormat::Ascii && element.properties.empty()) continue;
      for (int i = 0; i < element.count; ++i) {
        if (format_ == PlyFormat::Ascii) {
          if (!next_content_line(lines))
            fail(path_, "expected " + std::to_string(element.count) + " " + element.name + " elements, found " +
                            std::to_string(i) + ": file ends at line " + std::to_string(lines.line_number()));
          PlyValues values(tokens_, at_line(path_, lines.line_number()));
          read_instance(e, values);
        } else {
          PlyValues values(text, offset, swap_bytes_, Location{&path_, 0, element.name.c_str(), i, offset});
          read_instance(e, values);
        }
      }
    }
    MeshData data = builder_.finish(path_);
    // As in OFF: more data than the header announces means counts that do not match the data.
    if (format_ == PlyFormat::Ascii && next_content_line(lines))
      data.warnings.push_back(at_line(path_, lines.line_number()).str() +
                              ": content after the header's last element ignored (do its element counts match the data?)");
    if (format_ != PlyFormat::Ascii && offset < text.size())
      data.warnings.push_back(path_ + ": " + std::to_string(text.size() - offset) +
                              " byte(s) after the header's last element ignored (do its element counts match the data?)");
    if (options_.read_uv)
      data.UV = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>>(
          uv_.data(), builder_.num_vertices(), 2);
    return data;
  }

 private:
  Location where(int line) const { return at_line(path_, line); }

  bool next_content_line(LineReader& lines) {
    std::string_view line;
    while (lines.next(line)) {
      split(line, tokens_);
      if (!tokens_.empty()) return true;
    }
    return false;
  }

  void read_header(LineReader& lines) {
    std::string_view line;
    if (!lines.next(line) || line != "ply") fail(where(1), "not a PLY file (the first line must be 'ply')");
    bool has_format = false;
    while (true) {
      if (!lines.next(line)) fail(path_, "PLY header has no 'end_header' line");
      const Location at = where(lines.line_number());
      split(line, tokens_);
      if (tokens_.empty()) continue;
      const std::string_view keyword = tokens_[0];
      if (keyword == "end_header") break;
      if (keyword == "comment" || keyword == "obj_info") continue;
      if (keyword == "format") {
        if (has_format) fail(at, "a second 'format' line");
        read_format(at);
        has_format = true;
      } else if (keyword == "element") {
        read_element(at);
      } else if (keyword == "property") {
        read_property(at);
      } else {
        fail(at, "unknown PLY header keyword " + in_quotes(keyword));
      }
    }
    if (!has_format) fail(path_, "PLY header has no 'format' line");
  }

  void read_format(const Location& at) {
    if (tokens_.size() != 3 || tokens_[2] != "1.0")
      fail(at, "expected 'format ascii|binary_little_endian|binary_big_endian 1.0'");
    if (tokens_[1] == "ascii") format_ = PlyFormat::Ascii;
    else if (tokens_[1] == "binary_little_endian") format_ = PlyFormat::BinaryLittleEndian;
    else if (tokens_[1] == "binary_big_endian") format_ = PlyFormat::BinaryBigEndian;
    else fail(at, "unknown PLY format " + in_quotes(tokens_[1]));
    swap_bytes_ = format_ != PlyFormat::Ascii && (format_ == PlyFormat::BinaryLittleEndian) != host_is_little_endian();
  }

  void read_element(const Location& at) {
    if (tokens_.size() != 3) fail(at, "expected 'element <name> <count>'");
    for (const PlyElement& earlier : elements_)  // the two this reader reads must be unambiguous
      if (earlier.name == tokens_[1] && (earlier.name == "vertex" || earlier.name == "face"))
        fail(at, "element " + in_quotes(tokens_[1]) + " is declared twice (first at line " +
                     std::to_string(earlier.line) + ")");
    elements_.push_back(PlyElement{std::string(tokens_[1]), require_count(tokens_[2], at, "element count"), {}, at.line});
  }

  PlyType require_type(std::string_view name, const Location& at) const {
    PlyType type;
    if (!find_ply_type(name, type)) fail(at, "unknown PLY property type " + in_quotes(name));
    return type;
  }

  void read_property(const Location& at) {
    if (elements_.empty()) fail(at, "'property' before any 'element'");
    PlyProperty property;
    if (tokens_.size() >= 2 && tokens_[1] == "list") {
      if (tokens_.size() != 5) fail(at, "expected 'property list <count type> <item type> <name>'");
      property.is_list = true;
      property.count_type = require_type(tokens_[2], at);
      if (property.count_type.kind == PlyKind::Float)
        fail(at, "list count type " + in_quotes(tokens_[2]) + " must be an integer type");
      property.type = require_type(tokens_[3], at);
      property.name = std::string(tokens_[4]);
    } else {
      if (tokens_.size() != 3) fail(at, "expected 'property <type> <name>'");
      property.type = require_type(tokens_[1], at);
      property.name = std::string(tokens_[2]);
    }
    for (const PlyProperty& earlier : elements_.back().properties)
      if (earlier.name == property.name)
        fail(at, "property " + in_quotes(property.name) + " of element " + in_quotes(elements_.back().name) +
                     " is declared twice");
    elements_.back().properties.push_back(property);
  }

  void interpret_header() {
    for (size_t e = 0; e < elements_.size(); ++e) {
      if (elements_[e].name == "vertex" && vertex_element_ < 0) vertex_element_ = static_cast<int>(e);
      if (elements_[e].name == "face" && face_element_ < 0) face_element_ = static_cast<int>(e);
    }
    if (vertex_element_ < 0) fail(path_, "PLY header declares no 'vertex' element");
    find_vertex_layout(elements_[vertex_element_]);
    if (face_element_ < 0) fail(path_, "mesh has no faces (PLY header declares no 'face' element)");
    find_face_list(elements_[face_element_]);
    if (options_.read_uv && layout_.texture[0] < 0)
      fail(path_ + " has no texture coordinates", "the vertex element has no u/v (or s/t) properties");
  }

  void find_vertex_layout(const PlyElement& vertex) {
    const auto position = [&](const char* name) {
      for (size_t p = 0; p < vertex.properties.size(); ++p)
        if (vertex.properties[p].name == name && !vertex.properties[p].is_list) return static_cast<int>(p);
      return -1;
    };
    static const char* const axis[] = {"x", "y", "z"};
    for (int k = 0; k < 3; ++k) {
      layout_.coordinate[k] = position(axis[k]);
      if (layout_.coordinate[k] < 0)
        fail(where(vertex.line), std::string("vertex element has no scalar property '") + axis[k] + "'");
    }
    static const char* const texture_names[][2] = {
        {"u", "v"}, {"s", "t"}, {"texture_u", "texture_v"}, {"texture_s", "texture_t"}};
    for (const auto& names : texture_names)
      if (position(names[0]) >= 0 && position(names[1]) >= 0) {
        layout_.texture[0] = position(names[0]);
        layout_.texture[1] = position(names[1]);
        return;
      }
  }

  void find_face_list(const PlyElement& face) {
    for (size_t p = 0; p < face.properties.size(); ++p) {
      const PlyProperty& property = face.properties[p];
      if (property.name != "vertex_indices" && property.name != "vertex_index") continue;
      if (!property.is_list) fail(where(face.line), "face property '" + property.name + "' must be a list");
      if (property.type.kind == PlyKind::Float)
        fail(where(face.line), "face property '" + property.name + "' must hold integers");
      face_list_ = static_cast<int>(p);
      return;
    }
    fail(where(face.line), "face element has no list property 'vertex_indices' (or 'vertex_index')");
  }

  void read_instance(size_t element, PlyValues& values) {
    if (static_cast<int>(element) == vertex_element_) read_vertex(values);
    else if (static_cast<int>(element) == face_element_) read_face(values);
    else skip_instance(elements_[element], values);
    values.finish();
  }

  void read_vertex(PlyValues& values) {
    const PlyElement& element = elements_[vertex_element_];
    double xyz[3] = {0, 0, 0}, uv[2] = {0, 0};
    for (size_t p = 0; p < element.properties.size(); ++p) {
      const PlyProperty& property = element.properties[p];
      if (property.is_list) {
        skip_list(property, values);
        continue;
      }
      const double value = values.next(property.type, {"property", &property.name});
      for (int k = 0; k < 3; ++k)
        if (layout_.coordinate[k] == static_cast<int>(p)) xyz[k] = value;
      for (int k = 0; k < 2; ++k)
        if (layout_.texture[k] == static_cast<int>(p)) uv[k] = value;
    }
    builder_.add_vertex(xyz, values.where());
    if (!options_.read_uv) return;
    if (!(std::isfinite(uv[0]) && std::isfinite(uv[1])))
      fail(values.where(), "vertex " + std::to_string(builder_.num_vertices() - 1) + " has a non-finite UV " +
                               format_point(uv[0], uv[1]));
    uv_.insert(uv_.end(), uv, uv + 2);
  }

  // Faces may precede vertices in a PLY file: the range check uses the header's vertex count.
  void read_face(PlyValues& values) {
    const PlyElement& element = elements_[face_element_];
    const int num_vertices = elements_[vertex_element_].count;
    for (size_t p = 0; p < element.properties.size(); ++p) {
      const PlyProperty& property = element.properties[p];
      if (static_cast<int>(p) != face_list_) {
        skip_property(property, values);
        continue;
      }
      const double count = values.next(property.count_type, {"the corner count"});
      if (count < 3) fail(values.where(), fewer_than_3_corners(static_cast<long long>(count)));
      // Distinct corners cannot outnumber the vertices; this also bounds the loop below.
      if (count > num_vertices)
        fail(values.where(), "face has " + format_number(count) + " corners but the file has only " +
                                 std::to_string(num_vertices) + " vertices");
      corners_.clear();
      for (int c = 0; c < static_cast<int>(count); ++c) {
        const double vertex = values.next(property.type, {"a vertex index"});
        if (vertex < 0 || vertex >= num_vertices)
          fail(values.where(), "face index " + format_number(vertex) + " out of range (file has " +
                                   std::to_string(num_vertices) + " vertices)");
        corners_.push_back(static_cast<int>(vertex));
      }
      check_distinct_corners(corners_, values.where(), 0);
      builder_.add_polygon(corners_, values.where().line);
    }
  }

  static void skip_instance(const PlyElement& element, PlyValues& values) {
    for (const PlyProperty& property : element.properties) skip_property(property, values);
  }

  static void skip_property(const PlyProperty& property, PlyValues& values) {
    if (!property.is_list) {
      values.next(property.type, {"property", &property.name});
      return;
    }
    skip_list(property, values);
  }

  static void skip_list(const PlyProperty& property, PlyValues& values) {
    const double count = values.next(property.count_type, {"the length of list", &property.name});
    if (count < 0) fail(values.where(), "negative length of list '" + property.name + "'");
    for (long long k = 0; k < static_cast<long long>(count); ++k)
      values.next(property.type, {"an item of list", &property.name});
  }

  const std::string& path_;
  ReadOptions options_;
  PlyFormat format_ = PlyFormat::Ascii;
  bool swap_bytes_ = false;
  std::vector<PlyElement> elements_;
  int vertex_element_ = -1;
  int face_element_ = -1;
  int face_list_ = -1;
  PlyVertexLayout layout_;
  MeshBuilder builder_;
  std::vector<double> uv_;  // 2 per vertex, only with read_uv
  std::vector<std::string_view> tokens_;
  std::vector<int> corners_;
};

// ---------------------------------------------------------------------------------------------
// Output

// %.17g, without the C locale's say over the decimal point.
void append_number(std::string& out, double value) {
  char buffer[64];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value, std::chars_format::general, 17);
  out.append(buffer, result.ptr);
}

void check_writable(const std::string& path, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                    const Eigen::MatrixX2d& UV) {
  const std::string where = "cannot write '" + path + "'";
  if (V.cols() != 3) fail(where, "vertex matrix has " + std::to_string(V.cols()) + " columns, expected 3");
  if (F.cols() != 3) fail(where, "face matrix has " + std::to_string(F.cols()) + " columns, expected 3");
  if (UV.rows() != V.rows())
    fail(where, "UV has " + std::to_string(UV.rows()) + " rows for " + std::to_string(V.rows()) + " vertices");
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c)
      if (F(f, c) < 0 || F(f, c) >= V.rows())
        fail(where, "face " + std::to_string(f) + " has vertex index " + std::to_string(F(f, c)) +
                        " out of range (" + std::to_string(V.rows()) + " vertices)");
  // read_mesh rejects non-finite numbers; a file that cannot be read back is worse than none.
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    if (!V.row(i).allFinite()) fail(where, "vertex " + std::to_string(i) + " has a non-finite coordinate");
    if (!UV.row(i).allFinite()) fail(where, "vertex " + std::to_string(i) + " has a non-finite UV");
  }
}

std::string unchecked_obj_text(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixX2d& UV) {
  std::string out;
  out.reserve(static_cast<size_t>(V.rows()) * 110 + static_cast<size_t>(F.rows()) * 40);
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    out += 'v';
    for (int k = 0; k < 3; ++k) {
      out += ' ';
      append_number(out, V(i, k));
    }
    out += '\n';
  }
  for (Eigen::Index i = 0; i < UV.rows(); ++i) {
    out += "vt ";
    append_number(out, UV(i, 0));
    out += ' ';
    append_number(out, UV(i, 1));
    out += '\n';
  }
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    out += 'f';
    for (int c = 0; c < 3; ++c) {
      const std::string index = std::to_string(F(f, c) + 1);
      out += ' ' + index + '/' + index;
    }
    out += '\n';
  }
  return out;
}

// A fresh name in `directory`, short whatever the output's name: an output name near the 255
// bytes a name may have leaves no room for a suffix.
std::string temporary_name_in(const std::filesystem::path& directory) {
  std::random_device device;
  const unsigned long long token = (static_cast<unsigned long long>(device()) << 32) ^ device();
  char name[48];
  std::snprintf(name, sizeof name, ".injective-param-%016llx.tmp", token);
  return (directory / name).string();
}

// write() until everything is written; errno of the failure, or 0. The descriptor stays open.
int write_all(int fd, const std::string& content) {
  std::size_t done = 0;
  while (done < content.size()) {
    const ssize_t n = ::write(fd, content.data() + done, content.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {  // a non-blocking descriptor we were given
      pollfd ready{fd, POLLOUT, 0};
      ::poll(&ready, 1, -1);
      continue;
    }
    if (n <= 0) return n < 0 ? errno : EIO;
    done += static_cast<std::size_t>(n);
  }
  return 0;
}

// write_all, then close: errno of the first failure, or 0 (a full disk may show only at close).
int write_and_close(int fd, const std::string& content) {
  const int error = write_all(fd, content);
  return ::close(fd) != 0 && error == 0 ? errno : error;
}

// ---------------------------------------------------------------------------------------------
// Constraints

struct Constraint {
  int vertex = 0;
  Eigen::Vector2d target;
  int line = 0;
};

// `vertex_index u v` from one line's tokens.
Constraint parse_constraint(const std::vector<std::string_view>& tokens, const Location& where, int num_vertices) {
  if (tokens.size() < 3)
    fail(where, "expected 'vertex_index u v', found " + std::to_string(tokens.size()) +
                    (tokens.size() == 1 ? " value" : " values"));
  if (tokens.size() > 3) fail(where, "unexpected " + in_quotes(tokens[3]) + " after 'vertex_index u v'");
  const long long index = require_integer(tokens[0], where, "vertex index");
  if (index < 0) fail(where, "vertex index " + std::to_string(index) + " is negative");
  if (index >= num_vertices)
    fail(where, "vertex index " + std::to_string(index) + " out of range (mesh has " + std::to_string(num_vertices) +
                    " vertices)");
  const Eigen::Vector2d target(require_double(tokens[1], where, "target u"), require_double(tokens[2], where, "target v"));
  if (!target.allFinite())
    fail(where, "target " + format_point(target.x(), target.y()) + " of vertex " + std::to_string(index) +
                    " is not finite");
  if (target.cwiseAbs().maxCoeff() > largest_coordinate)
    fail(where, "target " + format_point(target.x(), target.y()) + " of vertex " + std::to_string(index) +
                    " is beyond " + supported_range("|u|, |v|", largest_coordinate));
  return Constraint{static_cast<int>(index), target, where.line};
}

// A vertex listed twice must name one target; two vertices pinned to one point would force a
// degenerate triangle or an overlap.
void check_against_earlier(const Constraint& c, const std::map<int, Constraint>& by_vertex,
                           const std::map<std::pair<double, double>, Constraint>& by_target,
                           const std::string& path) {
  const auto same_vertex = by_vertex.find(c.vertex);
  if (same_vertex != by_vertex.end() && same_vertex->second.target != c.target) {
    const Constraint& first = same_vertex->second;
    fail(at_line(path, c.line), "vertex " + std::to_string(c.vertex) + " is constrained twice with different targets: " +
                                    format_point(first.target.x(), first.target.y()) + " at line " +
                                    std::to_string(first.line) + " and " + format_point(c.target.x(), c.target.y()) +
                                    " at line " + std::to_string(c.line));
  }
  const auto same_target = by_target.find({c.target.x(), c.target.y()});
  if (same_target != by_target.end() && same_target->second.vertex != c.vertex) {
    const Constraint& first = same_target->second;
    fail(at_line(path, c.line), "vertices " + std::to_string(first.vertex) + " and " + std::to_string(c.vertex) +
                                    " are both constrained to " + format_point(c.target.x(), c.target.y()) +
                                    ": lines " + std::to_string(first.line) + " and " + std::to_string(c.line));
  }
}

}  // namespace

std::string written_path(const std::string& path) {
  namespace fs = std::filesystem;
  const std::string cannot_write = "cannot write '" + path + "'";
  if (path.empty()) fail(cannot_write, "the file name is empty");
  std::error_code ec;
  fs::path x = fs::absolute(path, ec);
  if (ec) fail(cannot_write, ec.message());
  // By hand, so that a link to a file not yet written resolves too.
  for (int hops = 0; fs::is_symlink(fs::symlink_status(x, ec)); ++hops) {
    if (hops == 40) fail(cannot_write, std::strerror(ELOOP));
    const fs::path to = fs::read_symlink(x, ec);
    if (ec) fail(cannot_write, ec.message());
    x = to.is_absolute() ? to : x.parent_path() / to;
  }
  if (x.filename().string().size() > NAME_MAX) fail(cannot_write, std::strerror(ENAMETOOLONG));
  // weakly_canonical takes "missing/.." as nothing; the kernel cannot pass a missing directory.
  fs::path existing = x, rest;
  while (!fs::exists(existing, ec) && existing.has_relative_path())
    rest = existing.filename() / rest, existing = existing.parent_path();
  for (const fs::path& part : rest)
    if (part == "..") fail(cannot_write, std::strerror(ENOENT));
  const fs::path canonical = fs::weakly_canonical(x, ec);
  if (ec) fail(cannot_write, ec.message());
  return canonical.string();
}

int descriptor_alias(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p = fs::path(path).lexically_normal();
  if (p == "/dev/stdin") return STDIN_FILENO;
  if (p == "/dev/stdout") return STDOUT_FILENO;
  if (p == "/dev/stderr") return STDERR_FILENO;
  const fs::path parent = p.parent_path();
  const bool fd_directory = parent == "/dev/fd" || parent == "/proc/self/fd" ||
                            parent == "/proc/" + std::to_string(::getpid()) + "/fd";
  if (!fd_directory) return -1;
  const std::string name = p.filename().string();
  int fd = -1;
  const auto [end, error] = std::from_chars(name.data(), name.data() + name.size(), fd);
  return error == std::errc() && end == name.data() + name.size() && fd >= 0 ? fd : -1;
}

std::string descriptor_problem(int fd) {
  const int flags = ::fcntl(fd, F_GETFL);
  const std::string which = fd == STDOUT_FILENO ? "standard output"
                            : fd == STDERR_FILENO ? "standard error"
                                                  : "descriptor " + std::to_string(fd);
  if (flags < 0) return which + " is closed";
  if ((flags & O_ACCMODE) == O_RDONLY) return which + " is not open for writing";
  return "";
}

namespace {

// In place: the file keeps its inode (links, owner, mode), but a failure midway leaves it cut.
void write_in_place(const std::string& path, const std::string& content, int extra_flags) {
  const std::string cannot_write = "cannot write '" + path + "'";
  // Non-blocking open: a FIFO that no process reads is an error, not a wait forever.
  const int fd = ::open(path.c_str(), O_WRONLY | O_CLOEXEC | O_NONBLOCK | extra_flags);
  if (fd < 0) fail(cannot_write, errno == ENXIO ? "it is a FIFO that no process reads" : std::strerror(errno));
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  if (const int error = write_and_close(fd, content)) fail(cannot_write, std::strerror(error));
}

}  // namespace

// A regular file (or a new name) is written to a temporary file in the directory of the file it
// lands on (written_path) and renamed over that file: a failure midway leaves no partial file, a
// reader never sees one, and a symbolic link on the way stays a link to the new content. Where
// that directory takes no new file, or the rename is refused (a sticky directory, a file of
// another owner), an existing writable file is rewritten in place instead. A name for one of our
// descriptors (/dev/stdout, /dev/fd/3) is written through it, where it stands: opened anew it
// would be truncated under the shell's `>>`, or be another file than the descriptor's. A FIFO or
// a character device (/dev/null) is written in place: a rename would replace it.
// Several files are written in passes, so that a regular file that cannot be written (a full
// disk) leaves the others as they were: every temporary in full, then the in-place rewrites, then
// the renames, and last every descriptor, FIFO or device, so that a reader of one of those finds
// the files in place (as when they were written one after the other).
namespace {

class FileBatch {
 public:
  ~FileBatch() {
    std::error_code ignored;
    for (const Pending& file : files_)
      if (!file.temporary.empty()) std::filesystem::remove(file.temporary, ignored);
  }

  // The first pass, one file at a time; commit() makes the others.
  void add(const std::string& path, const std::string& content) { stage(TextFile{path, content}); }
  void commit() {
    for (Pending& file : files_)
      if (file.in_place) write_in_place(file.file.path, file.file.content, O_TRUNC);
    for (Pending& file : files_)
      if (!file.stream && !file.in_place) land(file);
    for (Pending& file : files_)
      if (file.stream) write_stream(file);
  }

 private:
  struct TextFile {
    const std::string& path;
    const std::string& content;
  };
  struct Pending {
    explicit Pending(TextFile f) : file(f) {}
    TextFile file;
    bool stream = false;       // a descriptor, FIFO or device: written in the last pass
    int descriptor = -1;       // the descriptor a stream names (descriptor_alias), written through
    std::string temporary;     // renamed over `target` ("" once renamed or removed)
    std::filesystem::path target;
    bool rewritable = false;   // an existing writable file: rewritten in place where its
                               // directory refuses the temporary or the rename
    bool in_place = false;     // no temporary could be made: rewritten in place, before the renames
  };

  static std::string cannot_write(const TextFile& file) { return "cannot write '" + file.path + "'"; }
  static bool refused(int error) { return error == EACCES || error == EPERM; }

  void stage(const TextFile& file) {
    Pending& pending = files_.emplace_back(file);
    const std::string& path = file.path;
    if (const int fd = descriptor_alias(path); fd >= 0) {
      if (const std::string problem = descriptor_problem(fd); !problem.empty()) fail(cannot_write(file), problem);
      pending.stream = true, pending.descriptor = fd;
      return;
    }
    struct stat st {};
    const bool exists = ::stat(path.c_str(), &st) == 0;  // of what the links lead to
    if (exists && S_ISDIR(st.st_mode)) fail(cannot_write(file), "it is a directory");
    if (exists && !S_ISREG(st.st_mode)) {
      if (!S_ISCHR(st.st_mode) && !S_ISFIFO(st.st_mode))
        fail(cannot_write(file), "it is neither a regular file, a character device nor a FIFO");
      pending.stream = true;
      return;
    }
    pending.target = written_path(path);
    pending.rewritable = exists && ::access(path.c_str(), W_OK) == 0;
    const std::string temporary = temporary_name_in(pending.target.parent_path());
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0) {
      const int error = errno;
      if (!(pending.rewritable && refused(error))) fail(cannot_write(file), std::strerror(error));
      pending.in_place = true;
      return;
    }
    pending.temporary = temporary;
    if (exists) {  // the new file takes the old one's mode (not set-id bits) and, for root, owner
      if (::geteuid() == 0) [[maybe_unused]] const int ignored = ::fchown(fd, st.st_uid, st.st_gid);
      ::fchmod(fd, st.st_mode & 0777);
    }
    if (const int error = write_and_close(fd, file.content)) fail(cannot_write(file), std::strerror(error));
  }

  static void write_stream(const Pending& pending) {
    const TextFile& file = pending.file;
    if (pending.descriptor >= 0) {
      if (const int error = write_all(pending.descriptor, file.content)) fail(cannot_write(file), std::strerror(error));
    } else {
      write_in_place(file.path, file.content, 0);
    }
  }

  static void land(Pending& pending) {
    const TextFile& file = pending.file;
    std::error_code ec;
    std::filesystem::rename(pending.temporary, pending.target, ec);
    if (!ec) {
      pending.temporary.clear();
      return;
    }
    if (!(pending.rewritable && refused(ec.value()))) fail(cannot_write(file), ec.message());
    // The temporary goes first: the disk may not hold both.
    std::error_code ignored;
    std::filesystem::remove(pending.temporary, ignored);
    pending.temporary.clear();
    write_in_place(file.path, file.content, O_TRUNC);
  }

  std::vector<Pending> files_;
};

}  // namespace

void write_text_files(const std::vector<std::pair<std::string, std::string>>& files) {
  FileBatch batch;
  for (const auto& [path, content] : files) batch.add(path, content);
  batch.commit();
}

void write_text_file(const std::string& path, const std::string& content) {
  FileBatch batch;
  batch.add(path, content);
  batch.commit();
}

// ---------------------------------------------------------------------------------------------
// Public interface

std::string mesh_format(const std::string& path) {
  const std::string extension = lowercase(std::filesystem::path(path).extension().string());
  return extension == ".obj" || extension == ".off" || extension == ".ply" ? extension.substr(1) : "";
}

MeshData read_mesh(const std::string& path, const ReadOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) fail("cannot open '" + path + "'", "is a directory");
  const std::string format = mesh_format(path);
  if (format.empty()) {
    const std::string extension = std::filesystem::path(path).extension().string();
    fail(path, "unsupported mesh format " + in_quotes(extension.empty() ? "(no extension)" : extension) +
                   " (supported: .obj, .off, .ply)");
  }
  const std::string text = read_file(path, format == "ply" ? FileKind::ply : FileKind::text);
  if (format == "obj") return ObjReader(path, options).read(text);
  if (format == "ply") return PlyReader(path, options).read(text);
  if (options.read_uv) fail(path + " has no texture coordinates", "OFF files store none");
  return OffReader(path).read(text);
}

ConstraintMap read_constraints(const std::string& path, int num_vertices, std::map<int, int>* line_of) {
  const std::string text = read_file(path, FileKind::text);
  std::map<int, Constraint> by_vertex;
  std::map<std::pair<double, double>, Constraint> by_target;  // -0.0 and 0.0 are one target
  LineReader lines(text);
  std::string_view line;
  std::vector<std::string_view> tokens;
  while (lines.next(line)) {
    split(strip_comment(line), tokens);
    if (tokens.empty()) continue;
    const Constraint c = parse_constraint(tokens, at_line(path, lines.line_number()), num_vertices);
    check_against_earlier(c, by_vertex, by_target, path);
    by_vertex.emplace(c.vertex, c);  // keeps the first line of a repeated, identical constraint
    by_target.emplace(std::make_pair(c.target.x(), c.target.y()), c);
  }
  ConstraintMap constraints;
  for (const auto& [vertex, c] : by_vertex) constraints.emplace(vertex, c.target);
  if (line_of)
    for (const auto& [vertex, c] : by_vertex) (*line_of)[vertex] = c.line;
  return constraints;
}

std::string obj_text(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const Eigen::MatrixX2d& UV,
                     const std::string& path) {
  check_writable(path, V, F, UV);
  return unchecked_obj_text(V, F, UV);
}

void write_obj(const std::string& path, const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
               const Eigen::MatrixX2d& UV) {
  write_text_file(path, obj_text(V, F, UV, path));
}

}  // namespace injective_param
