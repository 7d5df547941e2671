// The persistent thread pool behind rtw::parallel_for and its variants (rtw/parallel.hpp).
#include "rtw/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace rtw {

namespace {

// Set on a thread while it runs a job: a nested call must not wait for the busy pool.
thread_local bool in_job = false;

class JobScope {
 public:
  JobScope() : outer_(in_job) { in_job = true; }
  ~JobScope() { in_job = outer_; }
  JobScope(const JobScope&) = delete;
  JobScope& operator=(const JobScope&) = delete;

 private:
  bool outer_;
};

// Workers wait for a job generation; job t of T runs on worker t - 1 (the caller runs job 0).
class Pool {
 public:
  ~Pool() {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }

  void run(std::size_t jobs, const std::function<void(std::size_t)>& job) {
    std::unique_lock run_lock(run_mutex_);  // one call at a time from unrelated threads
    while (workers_.size() + 1 < jobs) {
      const std::size_t id = workers_.size() + 1;
      std::uint64_t current;
      {
        std::lock_guard lock(mutex_);
        current = generation_;
      }
      workers_.emplace_back([this, id, current] { loop(id, current); });
    }
    std::vector<std::exception_ptr> errors(jobs);
    {
      std::lock_guard lock(mutex_);
      job_ = [&](std::size_t t) {
        JobScope scope;
        try {
          job(t);
        } catch (...) {
          errors[t] = std::current_exception();
        }
      };
      jobs_ = jobs;
      pending_ = jobs - 1;
      ++generation_;
    }
    wake_.notify_all();
    job_(0);
    {
      std::unique_lock lock(mutex_);
      done_.wait(lock, [&] { return pending_ == 0; });
    }
    for (auto& e : errors)
      if (e) std::rethrow_exception(e);
  }

 private:
  void loop(std::size_t id, std::uint64_t seen) {
    for (;;) {
      std::function<void(std::size_t)> job;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
        if (id >= jobs_) continue;
        job = job_;
      }
      job(id);  // never throws: job_ keeps the exception
      std::lock_guard lock(mutex_);
      if (--pending_ == 0) done_.notify_one();
    }
  }

  std::mutex run_mutex_, mutex_;
  std::condition_variable wake_, done_;
  std::vector<std::thread> workers_;
  std::function<void(std::size_t)> job_;
  std::size_t jobs_ = 0, pending_ = 0;
  std::uint64_t generation_ = 0;
  bool stop_ = false;
};

std::size_t thread_count(int threads, std::size_t n) {
  return std::min<std::size_t>(threads < 1 ? 1 : static_cast<std::size_t>(threads), n);
}

}  // namespace

void parallel_jobs(std::size_t jobs, const std::function<void(std::size_t)>& job) {
  if (jobs == 0) return;
  if (jobs == 1 || in_job) {
    // Serially, with the same rule for exceptions: every job runs, the lowest one's is rethrown.
    std::exception_ptr first;
    for (std::size_t t = 0; t < jobs; ++t) try {
        job(t);
      } catch (...) {
        if (!first) first = std::current_exception();
      }
    if (first) std::rethrow_exception(first);
    return;
  }
  static Pool pool;
  pool.run(jobs, job);
}

void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& fn) {
  const std::size_t T = thread_count(threads, n);
  if (T <= 1) {
    for (std::size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  parallel_jobs(T, [&](std::size_t t) {
    for (std::size_t i = t; i < n; i += T) fn(i);
  });
}

void parallel_ranges(std::size_t n, int parts,
                     const std::function<void(std::size_t, std::size_t)>& fn) {
  const auto P = static_cast<std::size_t>(std::max(parts, 1));
  parallel_jobs(P, [&](std::size_t p) { fn(n * p / P, n * (p + 1) / P); });
}

void parallel_queue(std::size_t n, int threads,
                    const std::function<void(std::size_t, std::size_t)>& fn) {
  const std::size_t T = thread_count(threads, n);
  if (T <= 1) {
    for (std::size_t i = 0; i < n; ++i) fn(i, 0);
    return;
  }
  std::atomic<std::size_t> next{0};
  parallel_jobs(T, [&](std::size_t worker) {
    for (std::size_t i; (i = next++) < n;) fn(i, worker);
  });
}

}  // namespace rtw
