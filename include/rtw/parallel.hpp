// The one parallel loop of librtw: jobs on a persistent pool of std::threads (persistent, so
// per-thread scratch buffers and caches survive between calls), exception-safe (a job's
// exception is rethrown on the calling thread once every job has returned). Three ways to divide
// the work, each deterministic in where results go, so outcomes never depend on scheduling.
#pragma once

#include <cstddef>
#include <functional>

namespace rtw {

// Runs job(t) for t in [0, jobs), job 0 on the calling thread and the others on pool threads,
// and returns when all have returned. If jobs throw, the exception of the lowest t is rethrown.
// A call made from inside a job (nested) runs its jobs one after another on that thread instead
// of waiting for a pool that is busy with the outer call.
void parallel_jobs(std::size_t jobs, const std::function<void(std::size_t)>& job);

// fn(i) for i in [0, n) on up to `threads` threads: thread t takes i = t, t + threads, ...
// Results must go to slot i.
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& fn);

// fn(lo, hi) on `parts` contiguous ranges [n p / parts, n (p + 1) / parts), one thread each
// (parts < 1 counts as 1).
void parallel_ranges(std::size_t n, int parts,
                     const std::function<void(std::size_t, std::size_t)>& fn);

// fn(i, worker) for i in [0, n) on up to `threads` threads that take the next i as they become
// free (uneven jobs balance themselves); worker in [0, min(threads, n)) names the thread, for
// per-thread scratch.
void parallel_queue(std::size_t n, int threads,
                    const std::function<void(std::size_t, std::size_t)>& fn);

}  // namespace rtw
