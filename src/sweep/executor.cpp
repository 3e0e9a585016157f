#include "sweep/executor.h"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace seedsim::sweep {

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// The last `lines` non-empty lines of a text (a child's stderr), trimmed to `max_chars`.
std::string tail_lines(const std::string& text, std::size_t lines, std::size_t max_chars) {
  std::vector<std::string> all;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    if (const auto cr = l.rfind('\r'); cr != std::string::npos) l = l.substr(cr + 1);
    if (!l.empty()) all.push_back(l);
  }
  std::string out;
  for (std::size_t i = all.size() > lines ? all.size() - lines : 0; i < all.size(); ++i)
    out.append(out.empty() ? "" : "\n").append(all[i]);
  if (out.size() > max_chars) out = "..." + out.substr(out.size() - max_chars);
  return out;
}

std::string describe_status(int status) {
  if (WIFEXITED(status)) return "exit status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    const char* name = sigabbrev_np(sig);
    return "killed by signal " + std::to_string(sig) +
           (name ? std::string(" (SIG") + name + ")" : "");
  }
  return "ended with wait status " + std::to_string(status);
}

// Fork and exec; the child dies with its parent. Returns the pid.
int spawn(const Job& job) {
  std::filesystem::create_directories(job.run_dir);
  std::error_code ec;
  std::filesystem::remove(job.summary, ec);
  const std::string out = (job.run_dir / "stdout.txt").string();
  const std::string err = (job.run_dir / "stderr.txt").string();
  std::vector<std::string> argv_s{job.exe.string()};
  argv_s.insert(argv_s.end(), job.args.begin(), job.args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string threads = std::to_string(job.threads);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("sweep: fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    // Child: only async-signal-safe calls until exec.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(126);  // the parent died before prctl
    const int fo = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int fe = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int fi = ::open("/dev/null", O_RDONLY);
    if (fo >= 0) ::dup2(fo, 1);
    if (fe >= 0) ::dup2(fe, 2);
    if (fi >= 0) ::dup2(fi, 0);
    ::setenv("OMP_NUM_THREADS", threads.c_str(), 0);
    ::execv(argv[0], argv.data());
    const char msg[] = "sweep: cannot execute the scenario executable\n";
    if (::write(2, msg, sizeof msg - 1) < 0) {
    }
    ::_exit(127);
  }
  return pid;
}

JobResult finish(const Job& job, int status, double wall) {
  JobResult r;
  r.run = job.run;
  r.wall_time_s = wall;
  const bool exited_ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
  std::string summary;
  if (exited_ok && std::filesystem::exists(job.summary)) summary = read_file(job.summary);
  const auto parsed = nlohmann::json::parse(summary, nullptr, false);
  if (exited_ok && parsed.is_object()) {
    r.ok = true;
    r.summary_json = summary;
    if (!job.keep_run_dir) {
      std::error_code ec;
      std::filesystem::remove_all(job.run_dir, ec);
    }
    return r;
  }
  std::string what = describe_status(status);
  if (exited_ok) what = "exit status 0 but no valid JSON summary in " + job.summary.string();
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127)
    what += " (executable " + job.exe.string() + ")";
  const std::string tail = tail_lines(read_file(job.run_dir / "stderr.txt"), 6, 1500);
  r.error = what + (tail.empty() ? "" : ": " + tail);
  return r;
}

}  // namespace

LocalExecutor::LocalExecutor(std::size_t slots) : slots_(slots == 0 ? 1 : slots) {}

LocalExecutor::~LocalExecutor() {
  kill_all();
}

void LocalExecutor::start(const Job& job) {
  if (running_.size() >= slots_) throw std::logic_error("LocalExecutor::start: no free slot");
  const int pid = spawn(job);
  running_[pid] = {job, now_s()};
}

std::vector<JobResult> LocalExecutor::poll(int timeout_ms) {
  std::vector<JobResult> done;
  const double until = now_s() + 1e-3 * timeout_ms;
  while (true) {
    for (auto it = running_.begin(); it != running_.end();) {
      int status = 0;
      const pid_t r = ::waitpid(it->first, &status, WNOHANG);
      if (r == it->first) {
        done.push_back(finish(it->second.job, status, now_s() - it->second.started));
        it = running_.erase(it);
      } else {
        ++it;
      }
    }
    if (!done.empty() || running_.empty() || now_s() >= until) return done;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void LocalExecutor::kill_all() {
  for (auto& [pid, r] : running_) ::kill(pid, SIGKILL);
  for (auto& [pid, r] : running_) {
    int status = 0;
    ::waitpid(pid, &status, 0);
  }
  running_.clear();
}

JobResult run_job_blocking(const Job& job) {
  const double t0 = now_s();
  const int pid = spawn(job);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  return finish(job, status, now_s() - t0);
}

// The wire format of a job and its result between MPI ranks: one JSON object each, every field
// required on reading.
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(Job, run, exe, args, run_dir, summary, keep_run_dir, threads)
NLOHMANN_DEFINE_TYPE_NON_INTRUSIVE(JobResult, run, ok, error, summary_json, wall_time_s)

std::string to_json(const Job& job) {
  return nlohmann::json(job).dump();
}

Job job_from_json(const std::string& text) {
  return nlohmann::json::parse(text).get<Job>();
}

std::string to_json(const JobResult& r) {
  return nlohmann::json(r).dump();
}

JobResult job_result_from_json(const std::string& text) {
  return nlohmann::json::parse(text).get<JobResult>();
}

}  // namespace seedsim::sweep
