#include "common/tensorboard/event_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <chrono>
#include <stdexcept>
#include <utility>

#include <spdlog/spdlog.h>

#include "common/files.h"
#include "common/proto/tensorboard_event.pb.h"
#include "common/tensorboard/tfrecord.h"

namespace cimarl {
namespace {

double wall_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

}  // namespace

std::string event_file_name() {
  char host[256] = "localhost";
  if (gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
  host[sizeof host - 1] = '\0';
  const auto secs = std::chrono::duration_cast<std::chrono::seconds>(
                        std::chrono::system_clock::now().time_since_epoch())
                        .count();
  return "events.out.tfevents." + std::to_string(secs) + "." + host + "." +
         std::to_string(::getpid()) + ".cimarl";
}

EventFileWriter::EventFileWriter(const std::string& dir, size_t queue_capacity)
    : capacity_(queue_capacity) {
  make_dirs(dir);
  path_ = dir + "/" + event_file_name();
  // Never through a symbolic link planted at the (predictable) name.
  const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_CLOEXEC, 0644);
  file_ = fd < 0 ? nullptr : ::fdopen(fd, "wb");
  if (file_ == nullptr) {
    const std::string why = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    throw std::runtime_error(path_ + ": cannot create the event file: " + why);
  }
  tensorboard::Event first;
  first.set_wall_time(wall_seconds());
  first.set_file_version(kFileVersion);
  std::string bytes;
  tfrecord::append_record(first.SerializeAsString(), bytes);
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size() ||
      std::fflush(file_) != 0) {
    std::fclose(file_);
    throw std::runtime_error(path_ + ": cannot write the event file");
  }
  thread_ = std::thread([this] { write_loop(); });
}

EventFileWriter::~EventFileWriter() { close(); }

bool EventFileWriter::add(int64_t step, std::vector<Scalar> scalars) {
  Pending p{step, wall_seconds(), std::move(scalars), false};
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closing_ || queue_.size() >= capacity_) {
      ++dropped_;
      return false;
    }
    queue_.push_back(std::move(p));
  }
  wake_.notify_one();
  return true;
}

void EventFileWriter::flush() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closing_) return;
    queue_.push_back(Pending{0, 0, {}, true});  // not counted against the capacity
  }
  wake_.notify_one();
}

void EventFileWriter::close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closing_) return;
    closing_ = true;
  }
  wake_.notify_one();
  if (thread_.joinable()) thread_.join();
  if (file_ != nullptr) {
    if (std::fflush(file_) != 0) note_write_error("flush");
    if (std::fclose(file_) != 0) note_write_error("close");
    file_ = nullptr;
  }
  if (dropped_ > 0 || write_errors_ > 0) {
    spdlog::warn("{}: {} events dropped (queue full), {} write errors", path_, dropped_.load(),
                 write_errors_.load());
  }
}

void EventFileWriter::note_write_error(const char* what) {
  const std::string why = std::strerror(errno);
  std::lock_guard<std::mutex> lock(mutex_);
  if (write_errors_++ == 0) {
    first_error_ = path_ + ": " + what + " failed: " + why;
    spdlog::warn("{}; TensorBoard events lost", first_error_);
  }
}

void EventFileWriter::check() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (write_errors_ > 0) {
    throw std::runtime_error(first_error_ + " (" + std::to_string(write_errors_.load()) +
                             " write errors)");
  }
}

void EventFileWriter::write_bytes(const std::string& bytes) {
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size()) note_write_error("write");
}

void EventFileWriter::write_loop() {
  std::deque<Pending> batch;
  std::string bytes, payload;
  tensorboard::Event event;
  for (;;) {
    bool closing = false;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, [this] { return closing_ || !queue_.empty(); });
      batch.swap(queue_);
      closing = closing_;
    }
    bool flush = false;
    bytes.clear();
    for (Pending& p : batch) {
      if (p.flush) {
        flush = true;
        continue;
      }
      event.Clear();
      event.set_wall_time(p.wall_time);
      event.set_step(p.step);
      tensorboard::Summary* summary = event.mutable_summary();
      for (const Scalar& s : p.scalars) {
        tensorboard::Summary::Value* v = summary->add_value();
        v->set_tag(s.tag);
        v->set_simple_value(static_cast<float>(s.value));
      }
      event.SerializeToString(&payload);
      tfrecord::append_record(payload, bytes);
    }
    batch.clear();
    // Whole records in one write: the file never ends inside one unless the process dies.
    if (!bytes.empty()) write_bytes(bytes);
    if (flush && std::fflush(file_) != 0) note_write_error("flush");
    if (closing) return;
  }
}

}  // namespace cimarl
