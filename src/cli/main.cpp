// injective-param — command-line front end. Exit codes: 0 success, 1 bad input or usage (or out
// of memory, or an output that cannot be written), 2 ran but the layout is not certified (not
// injective or a constraint is not met), 3 internal error.
#include <injective_param/injective_param.hpp>
#include <injective_param/report.hpp>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <regex>
#include <stdexcept>
#include <string>
#include <vector>

#include <fcntl.h>
#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

namespace ip = injective_param;
namespace fs = std::filesystem;

namespace {

constexpr int kExitSuccess = 0;
constexpr int kExitBadInput = 1;
constexpr int kExitNotCertified = 2;

struct UsageError : ip::InputError {
  using ip::InputError::InputError;
};

const char* kMainHelp =
    "usage: injective-param <command> [arguments]\n"
    "\n"
    "Globally injective parameterization of disk meshes with positional constraints.\n"
    "\n"
    "commands:\n"
    "  solve MESH CONSTRAINTS -o OUT.obj      injective layout meeting every constraint\n"
    "  info MESH                              topology of a mesh: is it a disk, and if not, why\n"
    "  tutte MESH -o OUT.obj                  Tutte embedding (injective, no constraints)\n"
    "  check MESH CONSTRAINTS RESULT.obj      exact certificate of a layout\n"
    "\n"
    "Run 'injective-param <command> --help' (or 'injective-param help <command>') for a command's\n"
    "options. An option's value follows it or an '=' (--time-limit=60); an output named - is\n"
    "standard output.\n"
    "Exit codes: 0 success, 1 bad input or usage (or out of memory, or an output that cannot be\n"
    "written, standard output included), 2 layout not certified, 3 internal error.\n"
    "'injective-param --version' prints the version.\n";

const char* kSolveHelp =
    "usage: injective-param solve MESH CONSTRAINTS -o OUT.obj [--report OUT.json] [--svg OUT.svg]\n"
    "                             [--time-limit S] [--init-iterations K] [--sd-tolerance T]\n"
    "                             [--sd-iterations N] [--threads N] [--quiet]\n"
    "\n"
    "Computes a globally injective layout of the disk MESH (OBJ, OFF or PLY) in which every vertex\n"
    "listed in CONSTRAINTS (lines 'vertex u v', 0-based file order) sits exactly at its target,\n"
    "with low symmetric Dirichlet distortion, and certifies it with exact predicates.\n"
    "Exit 0 when certified, 2 when not (the files are still written and the report says why),\n"
    "1 for bad input or usage (or out of memory, or an output that cannot be written), 3 for an\n"
    "internal error.\n"
    "\n"
    "  -o, --output OUT.obj   the layout: MESH's vertex positions (the same doubles; colours and w\n"
    "                         dropped), one vt per vertex, f a/a b/b c/c\n"
    "  --report OUT.json      JSON report: success, certificate, per-stage statistics\n"
    "  --svg OUT.svg          picture of the layout (flipped triangles in red, targets circled)\n"
    "  --time-limit S         stop S seconds after the start, reading the input included, with\n"
    "                         the best layout so far (default: none); the initial Tutte layout\n"
    "                         is always computed, and the files are written after the stop\n"
    "  --init-iterations K    SCAF iterations of the initial layout (default 5): -1 to\n"
    "                         convergence (at most 1000), 0 = Tutte only (on a unit circle:\n"
    "                         with fewer than two constraints, far from the mesh's size)\n"
    "  --sd-tolerance T       the final distortion descent stops at the first iteration that\n"
    "                         lowers the energy by T or less, relative (default 1e-4); a\n"
    "                         smaller T often finds a lower energy after a plateau, slower;\n"
    "                         0 stops only when no step lowers the energy, or after N\n"
    "  --sd-iterations N      at most N iterations of that descent (default 1000; 0 = none)\n"
    "  --threads N            attempts at the targets run N at a time (default 0: one per\n"
    "                         core, at most 4); the layout is the same for every N\n"
    "  -q, --quiet            no progress and no summary\n"
    "An option's value follows it or an '=' (--time-limit=60); an output named - is standard\n"
    "output.\n"
    "\n"
    "Ctrl-C (SIGINT) or SIGTERM during the solve stops it as the time limit does: the files are\n"
    "written with the best layout so far, and the exit code says whether it is certified. After\n"
    "the solve, while the files are written, it ends the program once they are (exit 130 or\n"
    "143). A second one ends the program at once, writing nothing more.\n";

const char* kInfoHelp =
    "usage: injective-param info MESH\n"
    "\n"
    "Prints vertex, face and edge counts, boundary loops, Euler characteristic and connected\n"
    "components of MESH (OBJ, OFF or PLY), whether it is a topological disk (and why not), and\n"
    "whether solve and tutte accept it (and why not: a face of zero area, coordinates out of range).\n"
    "Exit 0 when MESH was read, a disk or not; 1 when it cannot be read or for bad usage (or\n"
    "out of memory, or a standard output that cannot be written), 3 for an internal error.\n";

const char* kTutteHelp =
    "usage: injective-param tutte MESH -o OUT.obj [--weights mean-value|uniform]\n"
    "\n"
    "Maps the boundary of the disk MESH onto a circle and every interior vertex to a weighted\n"
    "average of its neighbours, writes the layout as OUT.obj (one vt per vertex) and prints its\n"
    "exact certificate. Exit 0 when certified injective, 2 when not (OUT.obj is still written),\n"
    "1 for bad input or usage (or out of memory, or an output that cannot be written), 3 for an\n"
    "internal error.\n"
    "\n"
    "  -o, --output OUT.obj    result file (never one of the inputs; - = standard output)\n"
    "  --weights W             mean-value (default) or uniform\n";

const char* kCheckHelp =
    "usage: injective-param check MESH CONSTRAINTS RESULT.obj [--json] [--tolerance T]\n"
    "\n"
    "Certifies the UV layout stored in RESULT.obj (its vt coordinates, one per vertex of MESH)\n"
    "with exact predicates: no flipped or degenerate triangle, a simple boundary, and every\n"
    "constraint of CONSTRAINTS (lines 'vertex u v') met to T relative to the layout's size.\n"
    "Exit 0 when injective and every constraint holds, 2 when not, 1 for bad input or usage (or\n"
    "out of memory, or a standard output that cannot be written), 3 for an internal error.\n"
    "\n"
    "  --json          print the certificate as JSON on stdout\n"
    "  --tolerance T   relative constraint tolerance (default 1e-9)\n";

struct Args {
  std::vector<std::string> positional;
  std::map<std::string, std::string> values;  // --name value
  std::vector<std::string> flags;             // --name
  bool has(const std::string& flag) const { return std::find(flags.begin(), flags.end(), flag) != flags.end(); }
};

// Options taking a value are listed in `with_value`; aliases map short names to long ones.
Args parse_args(int argc, char** argv, int first, const std::vector<std::string>& with_value,
                const std::vector<std::string>& flags, const std::map<std::string, std::string>& aliases = {}) {
  Args args;
  for (int i = first; i < argc; ++i) {
    std::string typed = argv[i];  // messages about its value say "-o" when "-o" was typed
    // --name=value, as GNU tools take it, is --name value.
    std::optional<std::string> attached;
    if (const std::size_t equals = typed.find('='); typed.rfind("--", 0) == 0 && equals != std::string::npos)
      attached = typed.substr(equals + 1), typed.erase(equals);
    const std::string a = aliases.count(typed) ? aliases.at(typed) : typed;
    if (a.size() > 1 && a[0] == '-') {
      if (std::find(with_value.begin(), with_value.end(), a) != with_value.end()) {
        if (!attached && i + 1 >= argc) throw UsageError("option " + typed + " needs a value");
        if (args.values.count(a)) throw UsageError("option " + a + " is given twice");  // -o and --output alike
        const std::string value = attached ? *attached : argv[++i];
        // "-o --quiet" (or "-o --time-limit=60") is a forgotten value, not a file named so; "" is
        // no file at all.
        const std::string name = value.rfind("--", 0) == 0 ? value.substr(0, value.find('=')) : value;
        const bool is_option = aliases.count(name) ||
                               std::find(with_value.begin(), with_value.end(), name) != with_value.end() ||
                               std::find(flags.begin(), flags.end(), name) != flags.end();
        if (is_option) throw UsageError("option " + typed + " needs a value, got the option '" + value + "'");
        if (value.empty()) throw UsageError("option " + typed + " needs a value, got an empty one");
        args.values[a] = value;
      } else if (std::find(flags.begin(), flags.end(), a) != flags.end()) {
        if (attached) throw UsageError("option " + typed + " takes no value, got '" + *attached + "'");
        args.flags.push_back(a);
      } else {
        throw UsageError("unknown option '" + a + "'");
      }
    } else {
      args.positional.push_back(a);
    }
  }
  return args;
}

// Decimal only, as in the input files: stod would also take hexadecimal ("0x10" = 16).
double parse_number(const std::string& option, const std::string& text) {
  if (text.find_first_of("xX") == std::string::npos) {
    try {
      size_t used = 0;
      const double x = std::stod(text, &used);
      if (used == text.size() && std::isfinite(x)) return x;
    } catch (const std::out_of_range&) {  // 1e309, 1e-400: a number, but not a double
      throw UsageError("option " + option + " expects a number within double's range, got '" + text + "'");
    } catch (const std::exception&) {
    }
  }
  throw UsageError("option " + option + " expects a number, got '" + text + "'");
}

// io's warnings already name the file; validation's get `prefix` ("path: ").
void print_warnings(const std::vector<std::string>& warnings, const std::string& prefix = "") {
  for (const auto& w : warnings) std::cerr << "warning: " << prefix << w << "\n";
}

// A check's message counts faces in F; after fan triangulation those are triangles, not the
// file's faces: each "face N" it names is told as the file's face and line it was cut from.
std::string with_file_faces(const std::string& message, const ip::MeshData& mesh) {
  if (mesh.source_face.empty()) return message;
  std::vector<long long> named;
  for (std::size_t at = message.find("face "); at != std::string::npos; at = message.find("face ", at + 1)) {
    if (at > 0 && std::isalpha(static_cast<unsigned char>(message[at - 1]))) continue;  // "surface 3"
    std::size_t end = at + 5;
    while (end < message.size() && std::isdigit(static_cast<unsigned char>(message[end]))) ++end;
    if (end == at + 5 || end - at > 15) continue;
    const long long f = std::stoll(message.substr(at + 5, end - at - 5));
    if (f < static_cast<long long>(mesh.source_face.size()) && std::find(named.begin(), named.end(), f) == named.end())
      named.push_back(f);
  }
  if (named.empty()) return message;
  std::string notes;
  for (const long long f : named) {
    notes += (notes.empty() ? "" : "; ") + std::string("face ") + std::to_string(f) + " is cut from the file's face " +
             std::to_string(mesh.source_face[f]);
    if (mesh.source_line[f] > 0) notes += " (line " + std::to_string(mesh.source_line[f]) + ")";
  }
  return message + " [the polygons were fan-triangulated: " + notes + "]";
}

// Reads MESH and checks it is a usable disk; problems are reported with the file name.
ip::MeshData load_disk_mesh(const std::string& path) {
  ip::MeshData data = ip::read_mesh(path);
  print_warnings(data.warnings);
  try {
    print_warnings(ip::validate_disk_mesh(data.V, data.F), path + ": ");
  } catch (const ip::InputError& e) {
    throw ip::InputError(path + ": " + with_file_faces(e.what(), data));
  }
  return data;
}

// Validation names constrained vertices ("vertex 3 is constrained but ...", "face 0 (vertices 0,
// 1, 38): all three corners are constrained ..."), not the lines they come from: "PATH:LINE: "
// before a message about one of them, their lines after one about several.
std::string at_constraint_lines(const std::string& path, const std::string& message,
                                const std::map<int, int>& line_of) {
  std::vector<int> named;
  static const std::regex one(R"(\bvertex (\d{1,9})\b)"), face(R"(\(vertices (\d{1,9}), (\d{1,9}), (\d{1,9})\))");
  for (const std::regex& pattern : {one, face})
    for (auto it = std::sregex_iterator(message.begin(), message.end(), pattern); it != std::sregex_iterator(); ++it)
      for (std::size_t k = 1; k < it->size(); ++k)
        if (const int v = std::stoi((*it)[k]); line_of.count(v) && std::find(named.begin(), named.end(), v) == named.end())
          named.push_back(v);
  if (named.size() == 1) return path + ":" + std::to_string(line_of.at(named[0])) + ": " + message;
  std::string lines;
  for (const int v : named)
    lines += (lines.empty() ? "" : ", ") + std::string("vertex ") + std::to_string(v) + " on line " +
             std::to_string(line_of.at(v));
  return path + ": " + message + (lines.empty() ? "" : " (" + lines + ")");
}

// Reads CONSTRAINTS for `mesh` and refuses what solve() would refuse, naming the file and lines.
// for_solve: also what only solve() refuses (validate_for_solve); check verifies any layout.
ip::ConstraintMap load_constraints(const std::string& path, const ip::MeshData& mesh, bool for_solve) {
  std::map<int, int> line_of;
  const ip::ConstraintMap constraints = ip::read_constraints(path, static_cast<int>(mesh.V.rows()), &line_of);
  try {
    ip::validate_constraints(mesh.F, static_cast<int>(mesh.V.rows()), constraints);
    if (for_solve) ip::validate_for_solve(mesh.V, mesh.F, constraints);
  } catch (const ip::InputError& e) {
    throw ip::InputError(at_constraint_lines(path, with_file_faces(e.what(), mesh), line_of));
  }
  return constraints;
}

// Where writing `p` lands (ip::written_path); empty when that cannot be worked out.
fs::path landing(const std::string& p) {
  try {
    return ip::written_path(p);
  } catch (const ip::InputError&) {
    return {};
  }
}

// Whether an output goes out through stdout (/dev/stdout, /dev/fd/1) into a file or a pipe: the
// summary then goes to stderr, not into that output. (On a terminal both may share it.)
bool summary_to_stderr(const std::vector<std::string>& outputs) {
  struct stat st {};
  const bool terminal_or_device = ::fstat(STDOUT_FILENO, &st) == 0 && S_ISCHR(st.st_mode);
  return !terminal_or_device && std::any_of(outputs.begin(), outputs.end(), [](const std::string& output) {
    return ip::descriptor_alias(output) == STDOUT_FILENO;
  });
}

// Whether two paths name one file, existing or not ("out.obj", "./out.obj", a link to it). By
// device and inode when both exist: std::filesystem::equivalent says no for FIFOs.
bool same_file(const std::string& a, const std::string& b) {
  struct stat sa {}, sb {};
  if (::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0)
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  const fs::path la = landing(a), lb = landing(b);
  return !la.empty() && la == lb;
}

// Whether `output` can be written, tried before any work: an existing file must be writable,
// and where a new one (or write_text_file's temporary) goes, a file must be creatable.
std::string why_not_writable(const std::string& output) {
  if (const int fd = ip::descriptor_alias(output); fd >= 0) return ip::descriptor_problem(fd);
  struct stat st {};
  const bool exists = ::stat(output.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode)) return "it is a directory";
  if (exists && ::access(output.c_str(), W_OK) != 0) return std::strerror(errno);
  // A device or FIFO is written in place; so is a writable file that cannot be replaced.
  if (exists) return "";
  fs::path target;
  try {
    target = ip::written_path(output);
  } catch (const ip::InputError& e) {
    throw UsageError(e.what());  // "cannot write 'OUTPUT': why"
  }
  const fs::path directory = target.parent_path();
  std::error_code ec;
  if (fs::exists(directory, ec) && !fs::is_directory(directory, ec))
    return "'" + directory.string() + "' is not a directory";
  if (!fs::is_directory(directory, ec)) return "directory '" + directory.string() + "' does not exist";
  const std::string probe = (directory / (".injective-param-probe-" + std::to_string(::getpid()))).string();
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) return "cannot create a file in '" + directory.string() + "': " + std::strerror(errno);
  ::close(fd);
  ::unlink(probe.c_str());
  return "";
}

// An output named "-" is standard output, as for most tools (not a file named "-").
std::string output_path(const std::string& given) { return given == "-" ? "/dev/stdout" : given; }

// -o writes OBJ whatever the name says: a name that promises another format the tool reads
// (OFF, PLY) would give a file that readers of that format reject, or misread.
void require_obj_name(const std::string& output) {
  const std::string format = ip::mesh_format(output);
  if (!format.empty() && format != "obj")
    throw UsageError("-o writes an OBJ file (positions and vt texture coordinates), but '" + output +
                     "' is named as " + format + "; name it .obj");
}

// Before any work: an output must not replace an input (the user did not ask for that) or
// another output, and must be writable, so that a long solve is not lost at the end.
void check_output_paths(const std::vector<std::string>& outputs, const std::vector<std::string>& inputs) {
  for (size_t i = 0; i < outputs.size(); ++i) {
    const std::string& output = outputs[i];
    for (const auto& in : inputs)
      if (same_file(output, in))
        throw UsageError("output '" + output + "' is the input file '" + in + "'; choose another name");
    std::error_code ec;
    const bool discard = fs::is_character_file(output, ec);  // /dev/null twice clobbers nothing
    for (size_t j = 0; j < i; ++j)
      if (!discard && same_file(output, outputs[j]))
        throw UsageError("'" + output + "' and '" + outputs[j] + "' are the same file, given for two outputs");
    const std::string why = why_not_writable(output);
    if (!why.empty()) throw UsageError("cannot write '" + output + "': " + why);
  }
}

// Ctrl-C or SIGTERM: the solve stops with its best layout (Options::stop_requested) and the files
// are still written, which a job killed at its wall-time limit, or a user who has waited long
// enough, wants more than nothing. A second signal of either kind ends the program: the flag
// tells it from the first whichever thread each lands on (sa_mask holds the other signal back on
// the running handler's thread only), and the first puts the default actions back. SA_RESTART
// keeps a write under way from failing with EINTR, and the handler keeps errno, which the writers
// read after a failure.
std::atomic<bool> stop_requested{false};
constexpr std::array<int, 2> kStopSignals = {SIGINT, SIGTERM};
std::array<std::atomic<bool>, 2> stop_signal_handled{};  // set while both signals are blocked
std::atomic<bool> announce_stop{true};
// Once solve() has returned there is nothing left to stop: a first signal then quits, but only
// when the files under way are written (files_written()), so that none is left half-made as a
// temporary file beside its target.
std::atomic<bool> writing_files{false};
std::atomic<int> first_signal{0};       // the signal that asked for the stop
std::atomic<int> quit_when_written{0};  // the signal to end the program with, once they are
static_assert(std::atomic<bool>::is_always_lock_free && std::atomic<int>::is_always_lock_free,
              "a signal handler may only touch lock-free atomics");

void reset_to_default(int signal) {  // async-signal-safe
  struct sigaction default_action {};
  default_action.sa_handler = SIG_DFL;
  sigemptyset(&default_action.sa_mask);
  sigaction(signal, &default_action, nullptr);
}

void restore_default_actions() {
  for (std::size_t i = 0; i < kStopSignals.size(); ++i)
    if (stop_signal_handled[i]) reset_to_default(kStopSignals[i]);
}

extern "C" void request_stop(int signal) {
  const int saved_errno = errno;
  if (stop_requested.exchange(true)) {  // the second: its default action, once this handler returns
    reset_to_default(signal);
    raise(signal);
    errno = saved_errno;
    return;
  }
  first_signal = signal;
  const bool writing = writing_files;
  if (writing) quit_when_written = signal;
  restore_default_actions();
  if (announce_stop) {
    static const char stopping[] =
        "\ninjective-param: stopping with the best layout so far (again to quit at once)\n";
    static const char quitting[] =
        "\ninjective-param: quitting once the files are written (again to quit at once)\n";
    // async-signal-safe
    [[maybe_unused]] const ssize_t written = writing ? write(STDERR_FILENO, quitting, sizeof quitting - 1)
                                                     : write(STDERR_FILENO, stopping, sizeof stopping - 1);
  }
  errno = saved_errno;
}

// solve() has returned `result`: from now on a first signal quits once the files are written. So
// does one that came too late to cut the solve short (during its final certificate), which the
// message then does not name.
void writing_begins(const ip::Result& result) {
  writing_files = true;
  int none = 0;
  if (const int signal = first_signal; signal != 0 && result.interruption != ip::Interruption::stop_request)
    quit_when_written.compare_exchange_strong(none, signal);
}

// The files are written: signals take their default actions again (nothing is left to save),
// and a quit asked for while they were written ends the program now, as that signal would have.
void files_written() {
  restore_default_actions();
  if (const int signal = quit_when_written) raise(signal);
}

void stop_on_interrupt(bool announce) {
  announce_stop = announce;
  sigset_t both, before;
  sigemptyset(&both);
  for (const int signal : kStopSignals) sigaddset(&both, signal);
  // Neither handler runs before both are installed and recorded.
  pthread_sigmask(SIG_BLOCK, &both, &before);
  struct sigaction action {};
  action.sa_handler = request_stop;
  action.sa_mask = both;
  action.sa_flags = SA_RESTART;
  // A signal the program was started ignoring (a script's background job ignores SIGINT) stays
  // ignored, as the shell that set it up expects.
  for (std::size_t i = 0; i < kStopSignals.size(); ++i) {
    struct sigaction inherited {};
    if (sigaction(kStopSignals[i], nullptr, &inherited) != 0 || inherited.sa_handler == SIG_IGN) continue;
    stop_signal_handled[i] = true;
    sigaction(kStopSignals[i], &action, nullptr);
  }
  pthread_sigmask(SIG_SETMASK, &before, nullptr);
}

int parse_int(const std::string& option, const std::string& text) {
  const double x = parse_number(option, text);
  if (x != std::floor(x) || std::abs(x) > 1e9) throw UsageError("option " + option + " expects an integer, got '" + text + "'");
  return static_cast<int>(x);
}

int cmd_solve(int argc, char** argv) {
  const Args args = parse_args(argc, argv, 2, {"--output", "--report", "--svg", "--time-limit", "--init-iterations",
                                                "--sd-tolerance", "--sd-iterations", "--threads"},
                               {"--help", "--quiet"}, {{"-o", "--output"}, {"-h", "--help"}, {"-q", "--quiet"}});
  if (args.has("--help")) return std::cout << kSolveHelp, kExitSuccess;
  if (args.positional.size() != 2 || !args.values.count("--output"))
    throw UsageError("solve expects MESH CONSTRAINTS -o OUT.obj\n" + std::string(kSolveHelp));
  const std::string &mesh_path = args.positional[0], &constraints_path = args.positional[1];
  const std::string output = output_path(args.values.at("--output"));
  const std::string report = args.values.count("--report") ? output_path(args.values.at("--report")) : "";
  const std::string svg = args.values.count("--svg") ? output_path(args.values.at("--svg")) : "";
  std::vector<std::string> outputs{output};
  for (const auto& extra : {report, svg})
    if (!extra.empty()) outputs.push_back(extra);
  require_obj_name(output);
  check_output_paths(outputs, {mesh_path, constraints_path});

  ip::Options options;
  if (args.values.count("--time-limit")) {
    options.time_limit_s = parse_number("--time-limit", args.values.at("--time-limit"));
    if (options.time_limit_s <= 0) throw UsageError("--time-limit must be positive");
  }
  if (args.values.count("--init-iterations")) {
    options.init.scaf_iterations = parse_int("--init-iterations", args.values.at("--init-iterations"));
    if (options.init.scaf_iterations < -1) throw UsageError("--init-iterations must be -1 or more");
  }
  if (args.values.count("--sd-tolerance")) {
    options.sd.relative_tolerance = parse_number("--sd-tolerance", args.values.at("--sd-tolerance"));
    if (!(options.sd.relative_tolerance >= 0)) throw UsageError("--sd-tolerance must not be negative");
  }
  if (args.values.count("--sd-iterations")) {
    options.sd.max_iterations = parse_int("--sd-iterations", args.values.at("--sd-iterations"));
    if (options.sd.max_iterations < 0) throw UsageError("--sd-iterations must not be negative");
  }
  if (args.values.count("--threads")) {
    options.threads = parse_int("--threads", args.values.at("--threads"));
    if (options.threads < 0 || options.threads > 256) throw UsageError("--threads must be 0 (one per core) to 256");
  }

  const auto start = std::chrono::steady_clock::now();
  const ip::MeshData mesh = load_disk_mesh(mesh_path);
  const ip::ConstraintMap constraints = load_constraints(constraints_path, mesh, true);
  // The limit counts from the command's start: reading a 288k-vertex mesh takes half a second.
  // (A budget already spent still leaves solve() a limit, which then returns its first layout.)
  if (options.time_limit_s > 0)
    options.time_limit_s = std::max(options.time_limit_s - ip::seconds_since(start), 1e-9);

  // Progress only once a run has lasted a second, and then at most twice a second, whatever the
  // stage: attempts that fail fast change stage many times a second.
  auto last = start;
  if (!args.has("--quiet"))
    options.progress = [&](const ip::Progress& p) {
      const auto now = std::chrono::steady_clock::now();
      const double elapsed = std::chrono::duration<double>(now - start).count();
      if (elapsed < 1.0 || now - last < std::chrono::milliseconds(500)) return;
      last = now;
      std::fprintf(stderr, "[%6.1fs] %-15s %3.0f%%", elapsed, p.stage.c_str(), 100 * p.fraction);
      if (p.attempt > 1) {
        if (p.stage == "sd_optimizer") std::fprintf(stderr, "   after attempt %d", p.attempt);
        else std::fprintf(stderr, "   attempt %d of at most %d", p.attempt, p.attempts);
      }
      std::fputc('\n', stderr);
    };

  // Only now: an interrupt while the input is read has nothing to save.
  options.stop_requested = &stop_requested;
  stop_on_interrupt(!args.has("--quiet"));
  const ip::Result result = ip::solve(mesh.V, mesh.F, constraints, options);
  writing_begins(result);
  // All made before any is written: one that fails leaves the others' old files in place.
  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back(output, ip::obj_text(mesh.V, mesh.F, result.uv, output));
  if (!report.empty()) {
    // The reader's warnings too (polygons fan-triangulated: the report's faces are triangles).
    ip::Result reported = result;
    reported.warnings.insert(reported.warnings.begin(), mesh.warnings.begin(), mesh.warnings.end());
    files.emplace_back(report, ip::to_json(reported));
  }
  if (!svg.empty()) files.emplace_back(svg, ip::svg_text(mesh.F, result.uv, constraints));
  ip::write_text_files(files);
  files_written();
  if (!args.has("--quiet")) {
    std::ostream& summary = summary_to_stderr(outputs) ? std::cerr : std::cout;
    char figures[256];
    std::snprintf(figures, sizeof figures, "%.3f s; SD energy %.6g (unconstrained %.6g); ", result.seconds,
                  result.energy, result.initial_energy);
    std::string moved = "constraints never moved (stopped before step 4)";  // flips_after_move < 0
    if (result.flips_after_move >= 0)
      moved = std::to_string(result.flips_after_move) + " flips after moving the constraints";
    summary << (result.success ? "success" : "FAILED") << ": " << with_file_faces(result.message, mesh) << "\n"
            << figures << moved << ", " << result.remesh_rounds << " remesh round(s)\n";
    // "-" became /dev/stdout: said as what the user meant.
    auto shown = [](const std::string& path) { return path == "/dev/stdout" ? std::string("standard output") : path; };
    summary << "wrote " << shown(output);
    for (const auto& extra : {report, svg})
      if (!extra.empty()) summary << ", " << shown(extra);
    summary << "\n";
  }
  return result.success ? kExitSuccess : kExitNotCertified;
}

int cmd_info(int argc, char** argv) {
  const Args args = parse_args(argc, argv, 2, {}, {"--help"}, {{"-h", "--help"}});
  if (args.has("--help")) return std::cout << kInfoHelp, kExitSuccess;
  if (args.positional.size() != 1) throw UsageError("info expects one MESH argument\n" + std::string(kInfoHelp));
  const std::string& path = args.positional[0];
  const ip::MeshData data = ip::read_mesh(path);
  print_warnings(data.warnings);
  const ip::Topology t = ip::analyze_topology(data.F, static_cast<int>(data.V.rows()));
  std::cout << "mesh: " << path << "\n"
            << "vertices: " << t.num_vertices;
  if (t.num_referenced_vertices != t.num_vertices)
    std::cout << " (" << t.num_vertices - t.num_referenced_vertices << " in no face)";
  std::cout << "\nfaces: " << t.num_faces << "\nedges: " << t.num_edges
            << "\nconnected components: " << t.num_components
            << "\nboundary loops: " << t.num_boundary_loops;
  if (t.num_boundary_loops > 0) {
    std::cout << " (vertices per loop:";
    for (const auto& loop : t.boundary_loops) std::cout << " " << loop.size();
    std::cout << ")";
  }
  std::cout << "\nEuler characteristic: " << t.euler_characteristic << "\n";
  if (!t.is_disk()) {
    std::cout << "disk: no — " << with_file_faces(t.why_not_disk(), data) << "\n";
    return kExitSuccess;
  }
  std::cout << "disk: yes\n";
  // A disk that solve and tutte still refuse (a face of zero area, coordinates out of range)
  // says so here rather than at the first solve.
  try {
    ip::validate_disk_mesh(data.V, data.F);
    std::cout << "usable by solve: yes\n";
  } catch (const ip::InputError& e) {
    std::cout << "usable by solve: no — " << with_file_faces(e.what(), data) << "\n";
  }
  return kExitSuccess;
}

int cmd_tutte(int argc, char** argv) {
  const Args args = parse_args(argc, argv, 2, {"--output", "--weights"}, {"--help"},
                               {{"-o", "--output"}, {"-h", "--help"}});
  if (args.has("--help")) return std::cout << kTutteHelp, kExitSuccess;
  if (args.positional.size() != 1 || !args.values.count("--output"))
    throw UsageError("tutte expects MESH and -o OUT.obj\n" + std::string(kTutteHelp));
  const std::string& path = args.positional[0];
  const std::string output = output_path(args.values.at("--output"));
  ip::TutteOptions options;
  if (args.values.count("--weights")) {
    const std::string& w = args.values.at("--weights");
    if (w == "uniform") options.weights = ip::TutteWeights::Uniform;
    else if (w == "mean-value") options.weights = ip::TutteWeights::MeanValue;
    else throw UsageError("--weights expects mean-value or uniform, got '" + w + "'");
  }
  require_obj_name(output);
  check_output_paths({output}, {path});
  const ip::MeshData data = load_disk_mesh(path);
  const Eigen::MatrixX2d UV = ip::tutte_embedding(data.V, data.F, options);
  const ip::Certificate certificate = ip::verify(data.V, data.F, UV, {});
  ip::write_obj(output, data.V, data.F, UV);
  (summary_to_stderr({output}) ? std::cerr : std::cout) << "wrote " << output << "\n" << with_file_faces(certificate.summary(), data) << "\n";
  return certificate.success() ? kExitSuccess : kExitNotCertified;
}

// A triangle rotated to start at its smallest corner, so that the same oriented triangle
// written from another corner compares equal.
std::array<int, 3> canonical_face(int a, int b, int c) {
  if (b < a && b < c) return {b, c, a};
  if (c < a && c < b) return {c, a, b};
  return {a, b, c};
}

// Why RESULT's faces are not MESH's (empty when they are the same oriented triangles): the first
// face of RESULT that MESH lacks or that repeats an earlier one, or else the counts. A layout
// written by solve or tutte has them all, in MESH's order; one written by another tool may list
// them in any order, from any corner. Vertex ids 0-based, as everywhere in messages.
std::string face_difference(const Eigen::MatrixXi& result, const Eigen::MatrixXi& mesh) {
  std::vector<std::array<int, 3>> faces(mesh.rows());
  for (Eigen::Index f = 0; f < mesh.rows(); ++f) faces[f] = canonical_face(mesh(f, 0), mesh(f, 1), mesh(f, 2));
  std::sort(faces.begin(), faces.end());
  std::map<std::array<int, 3>, Eigen::Index> seen;
  for (Eigen::Index f = 0; f < result.rows(); ++f) {
    const std::array<int, 3> face = canonical_face(result(f, 0), result(f, 1), result(f, 2));
    auto named = [&] {
      return "face " + std::to_string(f) + " (vertices " + std::to_string(result(f, 0)) + " " +
             std::to_string(result(f, 1)) + " " + std::to_string(result(f, 2)) + ")";
    };
    if (!std::binary_search(faces.begin(), faces.end(), face)) {
      const bool reversed =
          std::binary_search(faces.begin(), faces.end(), canonical_face(result(f, 0), result(f, 2), result(f, 1)));
      return named() + " is " + (reversed ? "reversed from the mesh's" : "none of the mesh's");
    }
    if (const auto [at, first] = seen.emplace(face, f); !first)
      return named() + " repeats face " + std::to_string(at->second);
  }
  // Every face of RESULT is one of MESH's, once: only fewer of them can differ.
  return result.rows() == mesh.rows() ? ""
                                      : std::to_string(result.rows()) + " faces against the mesh's " +
                                            std::to_string(mesh.rows());
}

int cmd_check(int argc, char** argv) {
  const Args args = parse_args(argc, argv, 2, {"--tolerance"}, {"--help", "--json"}, {{"-h", "--help"}});
  if (args.has("--help")) return std::cout << kCheckHelp, kExitSuccess;
  if (args.positional.size() != 3)
    throw UsageError("check expects MESH CONSTRAINTS RESULT.obj\n" + std::string(kCheckHelp));
  const std::string &mesh_path = args.positional[0], &constraints_path = args.positional[1],
                    &result_path = args.positional[2];
  ip::VerifyOptions options;
  if (args.values.count("--tolerance")) {
    options.constraint_tolerance = parse_number("--tolerance", args.values.at("--tolerance"));
    if (options.constraint_tolerance < 0) throw UsageError("--tolerance must not be negative");
  }

  const ip::MeshData mesh = load_disk_mesh(mesh_path);
  const int n = static_cast<int>(mesh.V.rows());
  // The constraints solve would refuse as meaningless are refused here too: e.g. the layout of a
  // vertex of no face is not read (a result's UVs come from face corners), so a constraint on one
  // could only be judged against a made-up (0, 0). Not what validate_for_solve adds (a face
  // constrained clockwise, the solver's precision limits): exact predicates verify any layout,
  // and a layout meeting a clockwise face's targets is simply not injective.
  const ip::ConstraintMap constraints = load_constraints(constraints_path, mesh, false);
  ip::ReadOptions read_uv;
  read_uv.read_uv = true;
  const ip::MeshData result = ip::read_mesh(result_path, read_uv);
  print_warnings(result.warnings);
  if (result.V.rows() != n)
    throw ip::InputError(result_path + ": has " + std::to_string(result.V.rows()) + " vertices, " +
                         mesh_path + " has " + std::to_string(n));
  if (result.F.rows() > 0)
    if (const std::string why = face_difference(result.F, mesh.F); !why.empty())
      throw ip::InputError(result_path + ": its faces differ from those of " + mesh_path + ": " +
                           with_file_faces(why, result) + " (the layout must keep the mesh's connectivity and orientation)");

  const ip::Certificate certificate = ip::verify(mesh.V, mesh.F, *result.UV, constraints, options);
  if (args.has("--json")) std::cout << ip::to_json(certificate) << "\n";
  else std::cout << with_file_faces(certificate.summary(), mesh) << "\n";
  return certificate.success() ? kExitSuccess : kExitNotCertified;
}

// What went to stdout is buffered: a full disk or a closed stdout shows only once it is flushed.
// A command whose stdout was lost (check --json's certificate, say) has not done what it was asked.
// (A write that failed before, when the buffer filled, leaves the error flag but maybe no errno.)
int flushed(int code) {
  errno = 0;
  if (std::fflush(stdout) == 0 && !std::ferror(stdout) && std::cout.good()) return code;
  const int why = errno;
  std::cerr << "error: cannot write standard output" << (why ? std::string(": ") + std::strerror(why) : "") << "\n";
  return kExitBadInput;
}

}  // namespace

static int run_cli(int argc, char** argv) {
  // A reader that goes away (`... --report /dev/stdout | head`) is a write error with a message.
  std::signal(SIGPIPE, SIG_IGN);
  // Likewise a file-size limit (ulimit -f): EFBIG and a message, not death by SIGXFSZ with a
  // temporary file left behind.
  std::signal(SIGXFSZ, SIG_IGN);
  // One BLAS thread and malloc settings for large meshes (process_settings.hpp says why).
  ip::apply_process_settings();
  const std::map<std::string, std::function<int(int, char**)>> commands = {
      {"solve", cmd_solve}, {"info", cmd_info}, {"tutte", cmd_tutte}, {"check", cmd_check}};
  if (argc < 2) {
    std::cerr << kMainHelp;
    return kExitBadInput;
  }
  const std::string command = argv[1];
  if (command == "--help" || command == "-h" || command == "help") {
    // `help solve` is `solve --help`.
    if (command == "help" && argc == 3 && commands.count(argv[2])) {
      char help_flag[] = "--help";
      char* args[] = {argv[0], argv[2], help_flag, nullptr};
      return flushed(commands.at(argv[2])(3, args));
    }
    if (argc > 2) {
      std::cerr << "error: help takes one command name (solve, info, tutte or check)\n\n" << kMainHelp;
      return kExitBadInput;
    }
    return std::cout << kMainHelp, flushed(kExitSuccess);
  }
  if (command == "--version") return std::cout << "injective-param 0.1.0\n", flushed(kExitSuccess);
  const auto it = commands.find(command);
  if (it == commands.end()) {
    std::cerr << "error: unknown command '" << command << "'\n\n" << kMainHelp;
    return kExitBadInput;
  }
  try {
    return flushed(it->second(argc, argv));
  } catch (const ip::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "error: internal: " << e.what() << "\n";
    return 3;
  }
}

// The process ends without its exit handlers once everything is written and flushed: OpenBLAS's
// (libopenblas0-pthread) waits for its worker threads, which under an address-space limit
// (ulimit -v of about 150 MB, or less per thread on many cores) spin forever retrying the
// allocation of their buffers, so that a finished run never exited. Nothing of ours runs at exit.
int main(int argc, char** argv) {
  const int code = run_cli(argc, argv);
  std::cout.flush();
  std::fflush(nullptr);
  std::_Exit(code);
}
