// ip-peak-rss — runs one command and reports its exit status, peak memory and CPU time
// (bench/run.py runs every solve through it).
//
//   ip-peak-rss OUT.txt COMMAND [ARGS...]
//
// writes `exit=E signal=S maxrss_kb=K user_s=U sys_s=Y` to OUT.txt (exit=-1 when killed by signal
// S) and exits with the command's status (128 + S when it was killed).
//
// Why not os.wait4 in Python: Linux carries a process's peak RSS across execve, so a command
// forked from the Python runner reports at least the runner's own resident size (tens of MB),
// whatever it really used. This helper is small, so the command it forks starts from its few
// hundred kilobytes instead.
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: ip-peak-rss OUT.txt COMMAND [ARGS...]\n");
    return 125;
  }
  const pid_t pid = fork();
  if (pid < 0) {
    std::perror("ip-peak-rss: fork");
    return 125;
  }
  if (pid == 0) {
    execvp(argv[2], argv + 2);
    std::fprintf(stderr, "ip-peak-rss: cannot run %s: %s\n", argv[2], std::strerror(errno));
    _exit(127);
  }
  int status = 0;
  struct rusage usage;
  while (wait4(pid, &status, 0, &usage) < 0) {
    if (errno != EINTR) {
      std::perror("ip-peak-rss: wait4");
      return 125;
    }
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const int sig = WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  if (FILE* out = std::fopen(argv[1], "w")) {
    std::fprintf(out, "exit=%d signal=%d maxrss_kb=%ld user_s=%.6f sys_s=%.6f\n", code, sig, usage.ru_maxrss,
                 usage.ru_utime.tv_sec + usage.ru_utime.tv_usec * 1e-6,
                 usage.ru_stime.tv_sec + usage.ru_stime.tv_usec * 1e-6);
    std::fclose(out);
  } else {
    std::fprintf(stderr, "ip-peak-rss: cannot write %s\n", argv[1]);
  }
  return sig ? 128 + sig : code;
}
