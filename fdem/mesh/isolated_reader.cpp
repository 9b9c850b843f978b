#include "mesh/isolated_reader.h"

#include "core/error.h"

#include <fcntl.h>
#include <linux/audit.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <poll.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <limits>
#include <new>
#include <stdexcept>
#include <thread>
#include <vector>

namespace fdem::mesh
{

namespace
{
using Clock = std::chrono::steady_clock;
using Status = ChildResult::Status;

// The child's answer on the pipe: magic, status (1 byte), length (8 bytes),
// data. Anything shorter is no answer.
constexpr char frame_magic[4] = {'f', 'd', 'm', 'c'};
constexpr std::size_t frame_header = sizeof(frame_magic) + 1 + sizeof(std::uint64_t);

std::string frame(Status s, std::string_view data)
{
  std::string f(frame_magic, sizeof(frame_magic));
  f.push_back(static_cast<char>(s));
  const std::uint64_t n = data.size();
  f.append(reinterpret_cast<const char*>(&n), sizeof(n));
  f.append(data);
  return f;
}

/// The length of the frame at the start of `buf` once it is complete, else 0.
std::size_t complete_frame(const std::string& buf)
{
  if (buf.size() < frame_header || std::memcmp(buf.data(), frame_magic, sizeof(frame_magic)) != 0)
    return 0;
  std::uint64_t n = 0;
  std::memcpy(&n, buf.data() + sizeof(frame_magic) + 1, sizeof(n));
  return buf.size() - frame_header >= n ? frame_header + n : 0;
}

bool write_all(int fd, const char* p, std::size_t n)
{
  while (n > 0)
  {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR)
      continue;
    if (w <= 0)
      return false;
    p += w;
    n -= static_cast<std::size_t>(w);
  }
  return true;
}

// --- In the child -----------------------------------------------------------

/// The pipe of the child process, for the new-handler (which takes no
/// argument). Set in the child only, after fork; the parent never uses it.
int child_result_fd = -1;

/// Operator new failed (the memory limit): answer out_of_memory with what
/// needs no allocation and end the child.
void out_of_memory_handler()
{
  constexpr char f[frame_header] = {'f', 'd', 'm', 'c', static_cast<char>(Status::out_of_memory)};
  write_all(child_result_fd, f, sizeof(f));
  ::_exit(1);
}

/// Make starting a program (execve, execveat) and changing files (opening
/// one for writing, creating, removing or renaming files and folders) fail
/// with EPERM in this process and in all it starts: a mesh file from
/// someone else can neither run a command nor write into the user's
/// folders. The filter is inherited and cannot be removed. False (errno
/// set) when the kernel refuses it.
bool block_exec_and_writes()
{
#if defined(__x86_64__) || defined(__aarch64__)
#if defined(__x86_64__)
  constexpr std::uint32_t arch = AUDIT_ARCH_X86_64;
#else
  constexpr std::uint32_t arch = AUDIT_ARCH_AARCH64;
#endif
  constexpr std::uint32_t deny = SECCOMP_RET_ERRNO | (EPERM & SECCOMP_RET_DATA);
  constexpr std::uint32_t allow = SECCOMP_RET_ALLOW;
  // Calls refused whatever their arguments.
  const std::vector<std::uint32_t> refused = {
      __NR_execve,   __NR_execveat, __NR_unlinkat,  __NR_renameat2,
      __NR_mkdirat,  __NR_linkat,   __NR_symlinkat, __NR_truncate,
#ifdef __NR_creat
      __NR_creat,
#endif
#ifdef __NR_unlink
      __NR_unlink,
#endif
#ifdef __NR_rename
      __NR_rename,
#endif
#ifdef __NR_renameat
      __NR_renameat,
#endif
#ifdef __NR_mkdir
      __NR_mkdir,
#endif
#ifdef __NR_rmdir
      __NR_rmdir,
#endif
#ifdef __NR_link
      __NR_link,
#endif
#ifdef __NR_symlink
      __NR_symlink,
#endif
#ifdef __NR_openat2
      __NR_openat2, // its flags are in a struct: refused (glibc's fopen uses openat)
#endif
  };
  // Opening for writing: the flags argument (index 1 of open, 2 of openat).
  constexpr std::uint32_t write_flags = O_WRONLY | O_RDWR | O_CREAT | O_TRUNC | O_APPEND;
  auto arg_low = [](int k)
  { return static_cast<std::uint32_t>(offsetof(seccomp_data, args) + 8 * k); }; // little endian
  std::vector<sock_filter> f;
  auto stmt = [&](std::uint16_t code, std::uint32_t k) { f.push_back(BPF_STMT(code, k)); };
  auto jump = [&](std::uint16_t code, std::uint32_t k, std::uint8_t jt, std::uint8_t jf)
  { f.push_back(BPF_JUMP(code, k, jt, jf)); };
  stmt(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, arch));
  jump(BPF_JMP | BPF_JEQ | BPF_K, arch, 1, 0); // another ABI (32-bit calls): deny all
  stmt(BPF_RET | BPF_K, deny);
  stmt(BPF_LD | BPF_W | BPF_ABS, offsetof(seccomp_data, nr));
#if defined(__x86_64__)
  jump(BPF_JMP | BPF_JGE | BPF_K, 0x40000000u, 0, 1); // the x32 ABI (bit 30): deny all
  stmt(BPF_RET | BPF_K, deny);
#endif
  for (const std::uint32_t nr : refused)
  {
    jump(BPF_JMP | BPF_JEQ | BPF_K, nr, 0, 1);
    stmt(BPF_RET | BPF_K, deny);
  }
  auto check_flags = [&](std::uint32_t nr, int arg)
  {
    // nr: load the flags; any write flag denies; else allow.
    jump(BPF_JMP | BPF_JEQ | BPF_K, nr, 0, 4);
    stmt(BPF_LD | BPF_W | BPF_ABS, arg_low(arg));
    jump(BPF_JMP | BPF_JSET | BPF_K, write_flags, 0, 1);
    stmt(BPF_RET | BPF_K, deny);
    stmt(BPF_RET | BPF_K, allow);
  };
#ifdef __NR_open
  check_flags(__NR_open, 1);
#endif
  check_flags(__NR_openat, 2);
  stmt(BPF_RET | BPF_K, allow);
  sock_fprog prog{static_cast<unsigned short>(f.size()), f.data()};
  if (::prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0)
    return false;
  return ::prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &prog) == 0;
#else
  errno = ENOSYS;
  return false;
#endif
}

/// The address space of this process, in bytes (/proc/self/statm), or 0.
std::uint64_t address_space()
{
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (!f)
    return 0;
  unsigned long long pages = 0;
  const int n = std::fscanf(f, "%llu", &pages);
  std::fclose(f);
  return n == 1 ? pages * static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE)) : 0;
}

/// Set up the child's process state; a message when a limit cannot be set.
std::string setup_child(pid_t parent, int result_fd, const ChildLimits& limits)
{
  ::setpgid(0, 0);
  // Die with the parent (a Ctrl-C of fdem does not reach this process group).
  ::prctl(PR_SET_PDEATHSIG, SIGKILL, 0, 0, 0);
  if (::getppid() != parent)
    ::_exit(1);
  for (int sig : {SIGINT, SIGTERM, SIGPIPE, SIGHUP, SIGSEGV, SIGBUS, SIGABRT, SIGFPE})
    std::signal(sig, SIG_DFL);
  sigset_t none;
  sigemptyset(&none);
  ::sigprocmask(SIG_SETMASK, &none, nullptr);
  const int null_fd = ::open("/dev/null", O_RDWR);
  if (null_fd >= 0)
  {
    for (int fd = 0; fd <= 2; ++fd)
      ::dup2(null_fd, fd);
    if (null_fd > 2)
      ::close(null_fd);
  }
  const rlimit no_core{0, 0};
  ::setrlimit(RLIMIT_CORE, &no_core);
  if (limits.memory_bytes > 0)
  {
    const std::uint64_t have = address_space();
    const std::uint64_t cap = std::numeric_limits<rlim_t>::max();
    const std::uint64_t want = have > cap - limits.memory_bytes ? cap : have + limits.memory_bytes;
    // A limit the parent already has (ulimit -v, a test harness) is kept
    // when it is lower: a process may lower its limits, never raise them.
    rlimit as{static_cast<rlim_t>(want), static_cast<rlim_t>(want)};
    rlimit current{};
    if (::getrlimit(RLIMIT_AS, &current) == 0)
    {
      as.rlim_cur = std::min(as.rlim_cur, current.rlim_cur);
      as.rlim_max = std::min(as.rlim_max, current.rlim_max);
    }
    if (::setrlimit(RLIMIT_AS, &as) != 0)
      return std::string("cannot limit the memory of the process that reads the mesh: ") +
             std::strerror(errno);
  }
  if (!limits.allow_exec && !block_exec_and_writes())
    return std::string("cannot keep the process that reads the mesh from starting programs and "
                       "writing files (seccomp: ") +
           std::strerror(errno) + ")";
  child_result_fd = result_fd;
  std::set_new_handler(out_of_memory_handler);
  return {};
}

[[noreturn]] void run_child(pid_t parent, int result_fd, const std::function<std::string()>& work,
                            const ChildLimits& limits)
{
  std::string answer;
  try
  {
    const std::string setup = setup_child(parent, result_fd, limits);
    answer = setup.empty() ? frame(Status::ok, work()) : frame(Status::failure, setup);
  }
  catch (const InputError& e)
  {
    answer = frame(Status::input_error, e.what());
  }
  catch (const std::bad_alloc&)
  {
    answer = frame(Status::out_of_memory, {});
  }
  catch (const std::exception& e)
  {
    answer = frame(Status::failure, e.what());
  }
  catch (...)
  {
    answer = frame(Status::failure, "an exception of unknown type");
  }
  ::_exit(write_all(result_fd, answer.data(), answer.size()) ? 0 : 1);
}

// --- In the parent ----------------------------------------------------------

/// Milliseconds to `deadline`, at least 0, at most a minute (for poll).
int ms_until(Clock::time_point deadline)
{
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
  return static_cast<int>(std::clamp<long long>(ms.count(), 0, 60'000));
}

/// Read the child's answer until it is complete, the pipe closes or the
/// deadline passes (false).
bool read_answer(int fd, Clock::time_point deadline, std::string& buf)
{
  char chunk[1 << 16];
  while (complete_frame(buf) == 0)
  {
    if (Clock::now() >= deadline)
      return false;
    pollfd p{fd, POLLIN, 0};
    const int r = ::poll(&p, 1, ms_until(deadline));
    if (r < 0 && errno != EINTR)
      throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
    if (r <= 0)
      continue;
    const ssize_t n = ::read(fd, chunk, sizeof(chunk));
    if (n < 0 && (errno == EINTR || errno == EAGAIN))
      continue;
    if (n <= 0)
      return true; // closed (or failed): whatever came is all there is
    buf.append(chunk, static_cast<std::size_t>(n));
  }
  return true;
}

/// Wait until the child has ended (without reaping it) or the deadline passes.
bool wait_for_end(pid_t pid, Clock::time_point deadline)
{
  for (;;)
  {
    siginfo_t info{};
    const int r = ::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT);
    if ((r == 0 && info.si_pid == pid) || (r < 0 && errno == ECHILD))
      return true;
    if (Clock::now() >= deadline)
      return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

/// Kill the child's process group and reap the child; its wait status.
int kill_and_reap(pid_t pid)
{
  ::kill(-pid, SIGKILL);
  ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR)
  {
  }
  return status;
}

/// RAII for the read end of the pipe.
struct Fd
{
  int fd = -1;
  ~Fd()
  {
    if (fd >= 0)
      ::close(fd);
  }
};
} // namespace

std::string signal_name(int sig)
{
  const char* abbrev = ::sigabbrev_np(sig);
  return abbrev ? std::string("SIG") + abbrev : std::to_string(sig);
}

ChildResult run_isolated(const std::function<std::string()>& work, const ChildLimits& limits)
{
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  Fd read_end{fds[0]};
  std::fflush(nullptr); // nothing buffered is written twice
  const pid_t parent = ::getpid();
  const auto start = Clock::now();
  const pid_t pid = ::fork();
  if (pid < 0)
  {
    const int err = errno;
    ::close(fds[1]);
    throw std::runtime_error(std::string("cannot start the process that reads the mesh: ") +
                             std::strerror(err));
  }
  if (pid == 0)
  {
    ::close(fds[0]);
    run_child(parent, fds[1], work, limits);
  }
  ::close(fds[1]);
  ::setpgid(pid, pid); // also here: the child's own call may come later

  const double wall = std::min(limits.wall_seconds, 1e9);
  const auto deadline =
      start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(wall));
  std::string buf;
  bool in_time = false;
  try
  {
    in_time = read_answer(read_end.fd, deadline, buf) && wait_for_end(pid, deadline);
  }
  catch (...)
  {
    kill_and_reap(pid);
    throw;
  }
  const int status = kill_and_reap(pid);

  ChildResult result;
  if (const std::size_t n = complete_frame(buf); n > 0)
  {
    const auto s = static_cast<unsigned char>(buf[sizeof(frame_magic)]);
    result.status = s <= static_cast<unsigned char>(Status::timed_out) ? static_cast<Status>(s)
                                                                       : Status::failure;
    result.data = buf.substr(frame_header, n - frame_header);
  }
  else if (!in_time)
    result.status = Status::timed_out;
  else if (WIFSIGNALED(status))
  {
    result.status = Status::crashed;
    result.signal = WTERMSIG(status);
  }
  else
  {
    result.status = Status::exited;
    result.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  return result;
}

} // namespace fdem::mesh
