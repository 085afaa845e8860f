// Weight broadcast latency learner -> worker over DDS, between two processes: the parent
// publishes PolicyWeights of the real actor size (the bench stores the send time in
// `version`), the forked child takes them and reports median and 99th percentile latency.
// Usage: distributed_weights_bench [--config F] [--domain D] [--dds-config X] [--count N]
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include "common/config.h"
#include "common/dds/allocator.h"
#include "common/dds/endpoint.h"
#include "common/dds/messages.h"
#include "common/dds/participant.h"
#include "distributed/service_context.h"
#include "learner/algorithm.h"

namespace {

int64_t realtime_ns() {
  timespec t{};
  clock_gettime(CLOCK_REALTIME, &t);
  return static_cast<int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace cimarl;
  std::string config_path, dds_config;
  int domain = 213, count = 300;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--config") {
      config_path = argv[i + 1];
    } else if (a == "--domain") {
      domain = std::stoi(argv[i + 1]);
    } else if (a == "--dds-config") {
      dds_config = argv[i + 1];
    } else if (a == "--count") {
      count = std::stoi(argv[i + 1]);
    }
  }
  dds::configure_allocator_for_dds();
  config::ExperimentConfig cfg;
  if (!config_path.empty()) cfg = load_config_file(config_path);
  cfg.mutable_dds()->set_run_id("weights-bench-" + std::to_string(getpid()));
  dds::ParticipantOptions po;
  po.domain_id = domain;
  po.config_file = dds_config;
  po.max_participants = 8;

  const pid_t child = fork();  // before any DDS entity exists in this process
  const ServiceContext ctx = make_service_context(cfg);
  const size_t num_params =
      static_cast<size_t>(make_algorithm(cfg, ctx.layout)->policy().num_params());
  if (child == 0) {
    dds::Participant participant(po);
    dds::Reader<cimarl_msg_PolicyWeights> reader(participant);
    std::vector<double> latencies_ms;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (static_cast<int>(latencies_ms.size()) < count &&
           std::chrono::steady_clock::now() < deadline) {
      reader.take_wait(
          [&](const cimarl_msg_PolicyWeights& m) {
            if (dds::validate(m, ctx.identity, static_cast<uint32_t>(num_params)) ==
                dds::DropReason::kNone) {
              latencies_ms.push_back((realtime_ns() - static_cast<int64_t>(m.version)) / 1e6);
            }
          },
          std::chrono::milliseconds(100));
    }
    std::sort(latencies_ms.begin(), latencies_ms.end());
    if (latencies_ms.empty()) {
      std::printf("no weights received\n");
      _exit(1);
    }
    const size_t n = latencies_ms.size();
    std::printf(
        "weights %zu floats (%zu bytes), %zu samples: median %.3f ms, p99 %.3f ms, max %.3f ms\n",
        num_params, num_params * 4, n, latencies_ms[n / 2],
        latencies_ms[std::min(n - 1, n * 99 / 100)], latencies_ms.back());
    std::fflush(stdout);
    _exit(0);
  }
  dds::Participant participant(po);
  dds::Writer<cimarl_msg_PolicyWeights> writer(participant);
  if (!writer.wait_for_readers(1, std::chrono::seconds(10))) {
    std::fprintf(stderr, "no reader matched\n");
    kill(child, SIGKILL);
    return 1;
  }
  std::vector<float> params(num_params, 0.01f);
  int status = 0;
  for (int i = 0; i < count + 20; ++i) {
    const cimarl_msg_PolicyWeights m = dds::borrow_policy_weights(
        ctx.identity.run_id, ctx.identity.fingerprint, static_cast<uint64_t>(realtime_ns()),
        params.data(), params.size());
    writer.write(m);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));  // as a round every ~10 ms
    if (waitpid(child, &status, WNOHANG) == child) return WEXITSTATUS(status);
  }
  waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 1;
}
