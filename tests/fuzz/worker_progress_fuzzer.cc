// The learner's receipt of a WorkerProgress (distributed/learner_service.cc on_progress):
// validate against the scenario's metric count, then the counts summed and the metrics
// copied into a bounded table.
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include <spdlog/spdlog.h>

#include "tests/fuzz/dds_fuzz.h"

using namespace cimarl;

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  spdlog::set_level(spdlog::level::off);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const fuzz::FuzzExperiment& e = fuzz::fuzz_experiment();
  static dds::DropCounter drops("fuzz learner");
  static std::map<std::pair<uint32_t, int32_t>, std::vector<double>> workers;
  fuzz::with_message<cimarl_msg_WorkerProgress>(
      data, size, cimarl_msg_WorkerProgress_desc, [&](const cimarl_msg_WorkerProgress& msg) {
        const dds::DropReason reason = dds::validate(msg, e.identity, e.n_metrics);
        drops.count(reason, "topic cimarl/worker_progress");
        if (reason != dds::DropReason::kNone) return;
        CIMARL_FUZZ_CHECK(msg.episodes < dds::kMaxCount && msg.env_steps < dds::kMaxCount);
        CIMARL_FUZZ_CHECK(std::isfinite(msg.episode_return));
        const uint32_t n = msg.episode_metrics._length;
        CIMARL_FUZZ_CHECK(n == 0 || n == e.n_metrics);
        std::vector<double> metrics(msg.episode_metrics._buffer, msg.episode_metrics._buffer + n);
        for (double m : metrics) CIMARL_FUZZ_CHECK(std::isfinite(m));
        if (workers.size() > 1000) workers.clear();
        workers[{msg.worker_id, msg.process_id}] = std::move(metrics);
      });
  return 0;
}
