#include "sweep/runner.h"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>

namespace seedsim::sweep {

namespace {

std::atomic<int> g_signal{0};
void on_signal(int sig) {
  g_signal = sig;
}

std::string clock_text(double s) {
  if (!(s >= 0) || s > 1e8) return "?";
  const long long t = static_cast<long long>(s + 0.5);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%lldh%02lldm", t / 3600, (t / 60) % 60);
  else if (t >= 60)
    std::snprintf(buf, sizeof buf, "%lldm%02llds", t / 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%llds", t);
  return buf;
}

// Restores the previous SIGINT/SIGTERM handlers when the sweep ends.
struct SignalGuard {
  struct sigaction old_int {
  }, old_term{};
  SignalGuard() {
    g_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
  }
  ~SignalGuard() {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
  }
};

}  // namespace

Job make_job(const SweepSpec& spec, std::size_t run, const RunOptions& o) {
  Job j;
  j.run = run;
  j.exe = spec.scenario.exe;
  j.run_dir = o.work_dir / ("run_" + std::to_string(run));
  j.summary = j.run_dir / "summary.json";
  j.keep_run_dir = o.keep_run_dirs;
  j.threads = o.threads_per_run;
  auto& a = j.args;
  a = {"--preset", spec.scenario.preset};
  if (!spec.scenario.params.empty()) a.insert(a.end(), {"--params", spec.scenario.params});
  if (!spec.scenario.contacts.empty()) a.insert(a.end(), {"--contacts", spec.scenario.contacts});
  if (!spec.scenario.cache_dir.empty())
    a.insert(a.end(), {"--cache-dir", spec.scenario.cache_dir.string()});
  for (const auto& s : spec.assignments(run)) a.insert(a.end(), {"--set", s});
  a.insert(a.end(), {"--out", j.run_dir.string(), "--summary", j.summary.string(), "--quiet"});
  return j;
}

RunStats run_sweep(SweepFile& file, Executor& exec, const RunOptions& o) {
  const SweepSpec& spec = file.spec();
  if (spec.scenario.exe.empty() || !std::filesystem::exists(spec.scenario.exe))
    throw std::runtime_error("sweep: scenario executable '" + spec.scenario.exe.string() +
                             "' not found (build it, or name it with --exe)");
  RunStats st;
  st.total = spec.run_count();
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < st.total; ++i) {
    const Status s = file.results()[i].status;
    if (s == Status::done || (s == Status::failed && !o.retry_failed))
      ++st.done_before;
    else
      todo.push_back(i);
  }
  if (!std::filesystem::exists(file.path())) file.write();  // the spec is on disk from the start
  if (o.progress)
    std::fprintf(stderr,
                 "%s: %zu runs, %zu already recorded (%zu failed), %zu to run on %zu slots\n",
                 o.label.c_str(), st.total, st.done_before, file.count(Status::failed), todo.size(),
                 exec.slots());
  const bool tty = ::isatty(2) != 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto last_print = t0 - std::chrono::seconds(10);
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const auto print = [&](bool force) {
    if (!o.progress) return;
    const auto now = std::chrono::steady_clock::now();
    // On a terminal the line is redrawn every second; in a log only when a run finishes
    // (and every 30 s), so a log stays readable.
    if (!force && now - last_print < std::chrono::seconds(tty ? 1 : 30)) return;
    last_print = now;
    const std::size_t recorded = file.count(Status::done) + file.count(Status::failed);
    const std::size_t finished_now = st.done + st.failed;
    const std::size_t left = st.total - std::min(st.total, recorded);
    // Time left: this session's rate of finished runs; unknown until one has finished.
    const double eta =
        finished_now > 0 ? elapsed() / static_cast<double>(finished_now) * static_cast<double>(left)
                         : -1.0;
    std::fprintf(stderr, "%s%s: %zu/%zu done, %zu failed, %zu running, elapsed %s, eta %s%s",
                 tty ? "\r" : "", o.label.c_str(), file.count(Status::done), st.total,
                 file.count(Status::failed), exec.busy(), clock_text(elapsed()).c_str(),
                 left == 0 ? "0s" : clock_text(eta).c_str(), tty ? "   " : "\n");
    std::fflush(stderr);
  };
  SignalGuard guard;
  std::size_t next = 0;
  while (next < todo.size() || exec.busy() > 0) {
    if (g_signal != 0) {
      exec.kill_all();
      if (o.progress && tty) std::fprintf(stderr, "\n");
      throw Interrupted(o.label + ": interrupted by signal " + std::to_string(g_signal.load()) +
                        "; " + std::to_string(file.count(Status::done)) + " of " +
                        std::to_string(st.total) + " runs recorded in " + file.path().string() +
                        "; run the same command again to resume");
    }
    const auto refill = [&] {
      while (next < todo.size() && exec.busy() < exec.slots()) {
        exec.start(make_job(spec, todo[next++], o));
        ++st.started;
      }
    };
    refill();
    bool any = false;
    for (JobResult& r : exec.poll(200)) {
      RunResult rr;
      rr.wall_time_s = r.wall_time_s;
      if (r.ok) {
        rr.status = Status::done;
        rr.summary_json = std::move(r.summary_json);
        ++st.done;
      } else {
        rr.status = Status::failed;
        rr.error = std::move(r.error);
        ++st.failed;
        if (o.progress)
          std::fprintf(stderr, "%s%s: run %zu failed: %s\n", tty ? "\n" : "", o.label.c_str(),
                       r.run, rr.error.c_str());
      }
      file.record(r.run, std::move(rr));
      any = true;
    }
    if (g_signal == 0) refill();
    print(any);
  }
  if (o.progress && tty) std::fprintf(stderr, "\n");
  return st;
}

}  // namespace seedsim::sweep
