#pragma once
// A small work queue for sweeps: positions 0..count-1 are computed on `jobs` std::threads and handed to a sink
// strictly in position order on the calling thread, so what the sink writes does not depend on the number of
// threads. Completions ahead of the next position are buffered (at most max_ahead of them).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

namespace imualign {

struct OrderedRunOptions {
  int jobs = 1;                             ///< worker threads; at least 1
  std::size_t max_ahead = 0;                ///< positions started beyond the next one to sink; 0: 4 x jobs
  const std::atomic<bool>* stop = nullptr;  ///< when it becomes true no new position starts (e.g. SIGINT)
};

struct OrderedRunSummary {
  std::size_t sunk = 0;     ///< positions handed to the sink: always the prefix [0, sunk)
  std::size_t dropped = 0;  ///< finished after a stop but not sunk because an earlier position never finished
  bool stopped = false;     ///< the stop flag ended the run early
};

/// Runs work(p) -> T for every position on worker threads and sink(p, T&&) in order on this thread.
/// After a stop, in-flight positions finish and the contiguous prefix is sunk; later results are dropped.
/// The first exception of work or sink (lowest position) is rethrown after every worker joined, once the
/// positions before it were sunk.
template <typename T, typename Work, typename Sink>
OrderedRunSummary run_in_order(std::size_t count, const OrderedRunOptions& options, Work work, Sink sink) {
  const std::size_t jobs = static_cast<std::size_t>(std::max(1, options.jobs));
  const std::size_t max_ahead = options.max_ahead > 0 ? options.max_ahead : 4 * jobs;
  auto stop_requested = [&] { return options.stop && options.stop->load(); };

  std::mutex mutex;
  std::condition_variable changed;
  std::size_t next_start = 0;
  std::size_t next_sink = 0;
  std::map<std::size_t, T> done;
  std::size_t error_position = count;
  std::exception_ptr error;
  std::size_t running_workers = std::min(jobs, count);
  bool halt = false;  // set by the sink side on an error

  auto worker = [&] {
    for (;;) {
      std::size_t p = 0;
      {
        std::unique_lock lock(mutex);
        // Short waits so a stop flag set by a signal handler is seen without a notification.
        while (!halt && !stop_requested() && error_position == count && next_start < count &&
               next_start >= next_sink + max_ahead)
          changed.wait_for(lock, std::chrono::milliseconds(50));
        if (halt || stop_requested() || error_position < count || next_start >= count) break;
        p = next_start++;
      }
      try {
        T value = work(p);
        std::lock_guard lock(mutex);
        done.emplace(p, std::move(value));
      } catch (...) {
        std::lock_guard lock(mutex);
        if (p < error_position) {
          error_position = p;
          error = std::current_exception();
        }
      }
      changed.notify_all();
    }
    std::lock_guard lock(mutex);
    --running_workers;
    changed.notify_all();
  };

  std::vector<std::thread> pool;
  for (std::size_t w = 0; w < std::min(jobs, count); ++w) pool.emplace_back(worker);

  OrderedRunSummary summary;
  std::exception_ptr sink_error;
  {
    std::unique_lock lock(mutex);
    while (next_sink < count && next_sink < error_position) {
      auto it = done.find(next_sink);
      if (it == done.end()) {
        if (running_workers == 0) break;
        changed.wait_for(lock, std::chrono::milliseconds(50));
        continue;
      }
      T value = std::move(it->second);
      done.erase(it);
      lock.unlock();
      try {
        sink(next_sink, std::move(value));
      } catch (...) {
        sink_error = std::current_exception();
      }
      lock.lock();
      if (sink_error) {
        halt = true;
        break;
      }
      ++next_sink;
      changed.notify_all();
    }
    halt = true;
    changed.notify_all();
  }
  for (auto& t : pool) t.join();
  summary.sunk = next_sink;
  summary.dropped = done.size();
  summary.stopped = stop_requested() && next_sink < count;
  if (sink_error) std::rethrow_exception(sink_error);
  if (error && next_sink == error_position) std::rethrow_exception(error);
  return summary;
}

}  // namespace imualign
