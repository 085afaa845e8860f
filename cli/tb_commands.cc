// `cimarl tb-dump`: the scalars of a TensorBoard event file, every record's CRCs checked.
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "common/tensorboard/event_reader.h"

namespace cimarl::cli {
namespace {

struct TbDumpArgs {
  std::string file;
  bool json = false;
};

const char* status_name(tfrecord::ScanStatus s) {
  switch (s) {
    case tfrecord::ScanStatus::kComplete:
      return "complete";
    case tfrecord::ScanStatus::kTruncatedTail:
      return "truncated";
    case tfrecord::ScanStatus::kCorrupt:
      return "corrupt";
  }
  return "?";
}

void run_tb_dump(const TbDumpArgs& a, CommandContext& ctx) {
  const EventFileContents c = read_event_file(a.file);
  if (a.json) {
    nlohmann::json j;
    j["file"] = a.file;
    j["file_version"] = c.file_version;
    j["records"] = c.records;
    j["status"] = status_name(c.status);
    j["problem"] = c.problem;
    nlohmann::json scalars = nlohmann::json::array();
    for (const ScalarPoint& p : c.scalars) {
      scalars.push_back(
          {{"step", p.step}, {"wall_time", p.wall_time}, {"tag", p.tag}, {"value", p.value}});
    }
    j["scalars"] = std::move(scalars);
    std::printf("%s\n", j.dump().c_str());
  } else {
    for (const ScalarPoint& p : c.scalars) {
      std::printf("%lld %s %.9g\n", static_cast<long long>(p.step), p.tag.c_str(),
                  static_cast<double>(p.value));
    }
  }
  std::fflush(stdout);
  switch (c.status) {
    case tfrecord::ScanStatus::kComplete:
      ctx.exit_code = 0;
      break;
    case tfrecord::ScanStatus::kTruncatedTail:
      // What a crash while writing leaves: everything before it is good.
      std::fprintf(stderr, "cimarl tb-dump: %s; stopped after %lld complete records\n",
                   c.problem.c_str(), static_cast<long long>(c.records));
      ctx.exit_code = 0;
      break;
    case tfrecord::ScanStatus::kCorrupt:
      std::fprintf(stderr,
                   "cimarl tb-dump: corrupt record: %s; stopped after %lld good records, "
                   "the rest of the file is not read\n",
                   c.problem.c_str(), static_cast<long long>(c.records));
      ctx.exit_code = 1;
      break;
  }
}

}  // namespace

void register_tb_commands(CLI::App& app, CommandContext& ctx) {
  auto args = std::make_shared<TbDumpArgs>();
  CLI::App* cmd = app.add_subcommand(
      "tb-dump",
      "Print the scalars of a TensorBoard event file (<run>/tb/<role>/events.out.tfevents.*) "
      "as 'step tag value' lines, checking every record's CRCs. A truncated last record (a "
      "crash while writing) is reported and ends the dump; a corrupt record exits with 1.");
  cmd->add_option("file", args->file, "Event file")->required()->check(CLI::ExistingFile);
  cmd->add_flag("--json", args->json,
                "One JSON object: file_version, records, status, problem, scalars "
                "[{step, wall_time, tag, value}]");
  cmd->callback([args, &ctx] { run_tb_dump(*args, ctx); });
}

}  // namespace cimarl::cli
