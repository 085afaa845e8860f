// The receipt of a Status by the learner and the launcher (on_status,
// take_statuses): validate against the scenario's metric count, then role, counters and
// the metrics copied.
#include <cmath>
#include <map>
#include <string>
#include <tuple>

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
  // The launcher's table of the latest status per (role, instance, process), bounded here.
  static std::map<std::tuple<std::string, uint64_t, int32_t>, std::vector<double>> latest;
  fuzz::with_message<cimarl_msg_Status>(
      data, size, cimarl_msg_Status_desc, [&](const cimarl_msg_Status& msg) {
        const dds::DropReason reason = dds::validate(msg, e.identity, e.n_metrics);
        drops.count(reason, "topic cimarl/status");
        if (reason != dds::DropReason::kNone) return;
        CIMARL_FUZZ_CHECK(msg.role != nullptr && msg.experiment != nullptr);
        const std::string role(msg.role);
        CIMARL_FUZZ_CHECK(std::isfinite(msg.episode_return));
        const uint32_t n = msg.episode_metrics._length;
        CIMARL_FUZZ_CHECK(n == 0 || n == e.n_metrics);
        std::vector<double> metrics(msg.episode_metrics._buffer, msg.episode_metrics._buffer + n);
        for (double m : metrics) CIMARL_FUZZ_CHECK(std::isfinite(m));
        if (latest.size() > 1000) latest.clear();
        latest[{role, msg.instance_id, msg.process_id}] = std::move(metrics);
      });
  return 0;
}
