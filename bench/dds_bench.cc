// Transition throughput over DDS between two processes on loopback: a writer publishing
// TransitionBatch messages as fast as KEEP_ALL allows and a reader that validates each one
// and copies its rows (one memcpy, what the replay service does into its ring). Compare with
// ddsperf: bench/dds_vs_ddsperf.sh.
//
//   dds_bench [--seconds S] [--transitions N] [--domain D] [--dds-config FILE]
//             [--role both|writer|reader] [--default-allocator] [--print-loopback-config]
// Default role `both` forks: the child reads, the parent writes. Prints one result line.
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/dds/allocator.h"
#include "common/dds/endpoint.h"
#include "common/dds/messages.h"
#include "common/dds/participant.h"
#include "common/dds/validation.h"
#include "common/transition.h"

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using namespace cimarl::dds;

constexpr cimarl::TransitionLayout kSimpleSpread{3, 18, 5};  // 3 agents, 18 obs, 5 act
constexpr uint64_t kFingerprint = 0x5eed;

struct BenchArgs {
  double seconds = 5;
  uint32_t transitions = 100;
  int domain_id = 201;
  std::string dds_config;
  std::string role = "both";
  bool tune_allocator = true;
  bool print_loopback_config = false;
};

BenchArgs parse_args(int argc, char** argv) {
  BenchArgs args;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--print-loopback-config") {
      args.print_loopback_config = true;
      continue;
    }
    if (flag == "--default-allocator") {
      args.tune_allocator = false;
      continue;
    }
    if (i + 1 >= argc) throw std::runtime_error("missing value after " + flag);
    const std::string value = argv[++i];
    if (flag == "--seconds") {
      args.seconds = std::stod(value);
    } else if (flag == "--transitions") {
      args.transitions = static_cast<uint32_t>(std::stoul(value));
    } else if (flag == "--domain") {
      args.domain_id = std::stoi(value);
    } else if (flag == "--dds-config") {
      args.dds_config = value;
    } else if (flag == "--role") {
      args.role = value;
    } else {
      throw std::runtime_error("unknown flag " + flag);
    }
  }
  if (args.role != "both" && args.role != "writer" && args.role != "reader") {
    throw std::runtime_error("--role must be both, writer or reader");
  }
  return args;
}

ParticipantOptions participant_options(const BenchArgs& args) {
  ParticipantOptions options;
  options.domain_id = args.domain_id;
  options.config_file = args.dds_config;
  return options;
}

const std::string kRunId = "dds-bench";

int run_writer(const BenchArgs& args) {
  Participant participant(participant_options(args));
  Writer<cimarl_msg_TransitionBatch> writer(participant);
  Writer<cimarl_msg_Status> done_writer(participant);
  if (!writer.wait_for_readers(1, 20s) || !done_writer.wait_for_readers(1, 20s)) {
    std::fprintf(stderr, "dds_bench writer: no reader within 20 s\n");
    return 1;
  }
  const size_t width = static_cast<size_t>(kSimpleSpread.row_width());
  std::vector<float> rows(args.transitions * width, 0.0f);  // actions 0, not terminal
  for (size_t t = 0; t < args.transitions; ++t) {
    for (int k = 0; k < kSimpleSpread.joint_obs_dim(); ++k) {
      rows[t * width + kSimpleSpread.obs_offset() + k] = 0.001f * (t * width + k);
    }
  }
  cimarl_msg_TransitionBatch msg;
  msg.run_id = const_cast<char*>(kRunId.c_str());
  msg.fingerprint = kFingerprint;
  msg.worker_id = 0;
  msg.policy_version = 0;
  msg.transitions = borrow_rows(kSimpleSpread, rows.data(), args.transitions);

  uint64_t written = 0;
  const auto end = Clock::now() + std::chrono::duration<double>(args.seconds);
  while (Clock::now() < end) {
    msg.sequence_number = written;
    if (writer.write(msg) == WriteResult::kWritten) ++written;  // timed out: retry same number
  }
  writer.wait_for_acks(10s);
  std::string role = "bench-writer", experiment = "dds_bench";
  cimarl_msg_Status done{};
  done.run_id = msg.run_id;
  done.fingerprint = kFingerprint;
  done.experiment = const_cast<char*>(experiment.c_str());
  done.role = const_cast<char*>(role.c_str());
  done.process_id = ::getpid();
  done.transitions_published = written;
  done.write_timeouts = writer.timeouts();
  done_writer.write_retrying(done, 10);
  done_writer.wait_for_acks(5s);
  return 0;
}

int run_reader(const BenchArgs& args) {
  Participant participant(participant_options(args));
  Reader<cimarl_msg_TransitionBatch> reader(participant);
  Reader<cimarl_msg_Status> done_reader(participant);
  const RunIdentity self{kRunId, kFingerprint};
  SequenceTracker sequences;
  DropCounter drops("dds_bench reader");
  std::vector<float> copy(static_cast<size_t>(args.transitions) * kSimpleSpread.row_width());
  uint64_t received = 0, published = UINT64_MAX, write_timeouts = 0;
  Clock::time_point first{}, last{};
  const auto deadline = Clock::now() + std::chrono::duration<double>(args.seconds) + 40s;
  while (received < published && Clock::now() < deadline) {
    reader.take_wait(
        [&](const cimarl_msg_TransitionBatch& msg) {
          const DropReason reason = validate(msg, self, kSimpleSpread);
          if (reason != DropReason::kNone) {
            drops.count(reason, "cimarl/transitions");
            return;
          }
          if (copy.size() < msg.transitions.rows._length) copy.resize(msg.transitions.rows._length);
          std::memcpy(copy.data(), msg.transitions.rows._buffer,
                      msg.transitions.rows._length * sizeof(float));
          sequences.observe(msg.worker_id, msg.sequence_number);
          if (received++ == 0) first = Clock::now();
          last = Clock::now();
        },
        100ms);
    done_reader.take([&](const cimarl_msg_Status& status) {
      if (validate(status, self) != DropReason::kNone) return;
      published = status.transitions_published;
      write_timeouts = status.write_timeouts;
    });
  }
  const double seconds = std::chrono::duration<double>(last - first).count();
  // The first batch starts the clock, so it is not counted in the rate.
  const double batches_per_s = seconds > 0 ? (received - 1) / seconds : 0;
  const double bytes_per_batch =
      static_cast<double>(args.transitions) * kSimpleSpread.row_width() * sizeof(float);
  std::printf(
      "dds_bench: transitions/batch=%u bytes/batch=%.0f batches=%llu seconds=%.3f "
      "batches/s=%.0f transitions/s=%.0f MB/s=%.1f gaps=%llu dropped=%llu write_timeouts=%llu "
      "published=%llu\n",
      args.transitions, bytes_per_batch, static_cast<unsigned long long>(received), seconds,
      batches_per_s, batches_per_s * args.transitions, batches_per_s * bytes_per_batch / 1e6,
      static_cast<unsigned long long>(sequences.gaps()),
      static_cast<unsigned long long>(drops.foreign()) + drops.malformed(),
      static_cast<unsigned long long>(write_timeouts), static_cast<unsigned long long>(published));
  std::fflush(stdout);
  return received == published && sequences.gaps() == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const BenchArgs args = parse_args(argc, argv);
    if (args.print_loopback_config) {
      std::fputs(loopback_config_xml().c_str(), stdout);
      return 0;
    }
    if (args.tune_allocator) configure_allocator_for_dds();
    if (args.role == "writer") return run_writer(args);
    if (args.role == "reader") return run_reader(args);
    // Fork before any DDS call: Cyclone's threads do not survive fork.
    const pid_t child = ::fork();
    if (child < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
    if (child == 0) std::_Exit(run_reader(args));
    const int writer_status = run_writer(args);
    int reader_status = 0;
    ::waitpid(child, &reader_status, 0);
    return writer_status != 0 ? writer_status
                              : (WIFEXITED(reader_status) ? WEXITSTATUS(reader_status) : 1);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dds_bench: error: %s\n", e.what());
    return 2;
  }
}
