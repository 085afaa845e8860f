// A TensorBoard event file of scalars, written by a thread of its own so that the training
// loop only queues values: <dir>/events.out.tfevents.<unix seconds>.<host>.<pid>.cimarl,
// first record an Event with file_version "brain.Event:2", then one Event per add().
// Each record is written whole, so a crash leaves a file readable up to the last flush.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace cimarl {

struct Scalar {
  std::string tag;
  double value = 0;  // stored as float (TensorBoard's simple_value)
};

class EventFileWriter {
 public:
  static constexpr const char* kFileVersion = "brain.Event:2";

  // Creates `dir` and a new event file in it, writes and flushes the file_version record,
  // starts the writer thread. Throws std::runtime_error naming the path on failure.
  // `queue_capacity`: events waiting for the thread; beyond it add() drops (and counts).
  explicit EventFileWriter(const std::string& dir, size_t queue_capacity = 256);
  ~EventFileWriter();
  EventFileWriter(const EventFileWriter&) = delete;
  EventFileWriter& operator=(const EventFileWriter&) = delete;

  // Queues one Event of `scalars` at `step`, wall time now. Never blocks on I/O: returns
  // false (and counts a drop) when the queue is full or the writer is closed.
  bool add(int64_t step, std::vector<Scalar> scalars);
  // Asks the thread to flush to the OS once what is queued now is written (no wait).
  void flush();
  // Writes everything queued, flushes, joins the thread, closes the file. Idempotent.
  void close();

  // Throws std::runtime_error naming the file and the first failed write, flush or close
  // (disk full, file size limit) if there was one: callers stop the run with it.
  void check() const;

  const std::string& path() const { return path_; }
  uint64_t dropped() const { return dropped_.load(); }
  uint64_t write_errors() const { return write_errors_.load(); }

 private:
  struct Pending {
    int64_t step = 0;
    double wall_time = 0;
    std::vector<Scalar> scalars;
    bool flush = false;  // a flush request, no event
  };
  void write_loop();
  void write_bytes(const std::string& bytes);
  void note_write_error(const char* what);

  std::string path_;
  std::FILE* file_ = nullptr;
  size_t capacity_;
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Pending> queue_;
  bool closing_ = false;
  std::atomic<uint64_t> dropped_{0}, write_errors_{0};
  std::string first_error_;  // guarded by mutex_
  std::thread thread_;
};

// The event file name for a writer started now in this process.
std::string event_file_name();

}  // namespace cimarl
