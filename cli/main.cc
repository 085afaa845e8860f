// The `cimarl` command: one program, one subcommand per job.
#include <cstdio>
#include <exception>
#include <string>

#include "cli/commands.h"
#include "cli/flag_checks.h"
#include "common/build_info.h"
#include "common/config.h"
#include "common/log.h"

namespace {

int run(int argc, char** argv) {
  CLI::App app{
      "cimarl: multi-agent reinforcement learning with curiosity (CIMADDPG) for sparse-reward\n"
      "cooperative tasks, trained single-process or as a distributed actor/learner system\n"
      "over Cyclone DDS."};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("cimarl ") + cimarl::build_describe() +
                                        " (commit " + cimarl::build_commit() + ")");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error or off")
      ->capture_default_str();
  double log_max_mb = 0;
  app.add_option("--log-max-mb", log_max_mb,
                 "When stderr is a file: past this many MB it is renamed to <file>.1 and a new "
                 "one begun (launch passes its own --log-max-mb to the roles); 0: never")
      ->capture_default_str()
      ->check(cimarl::cli::in_real_range(0, 1e6));

  cimarl::cli::CommandContext ctx;
  cimarl::cli::register_sim_commands(app, ctx);
  cimarl::cli::register_bench_commands(app, ctx);
  cimarl::cli::register_train_commands(app, ctx);
  cimarl::cli::register_dds_commands(app, ctx);
  cimarl::cli::register_experiment_commands(app, ctx);
  cimarl::cli::register_tb_commands(app, ctx);
  cimarl::cli::register_render_commands(app, ctx);
  cimarl::cli::register_report_commands(app, ctx);
  cimarl::cli::register_ros2_commands(app, ctx);
  // Every numeric flag of every command is range-checked while parsing (cli/flag_checks.h).
  cimarl::cli::require_range_checks(app);

  app.parse_complete_callback([&] {
    cimarl::init_logging(log_level);
    cimarl::set_log_max_bytes(static_cast<uint64_t>(log_max_mb * 1024 * 1024));
  });
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    // A value out of range exits like every other refused argument (2), as before the checks.
    return code == static_cast<int>(CLI::ExitCodes::ValidationError) ? 2 : code;
  } catch (const std::exception& e) {
    std::string cmd = "cimarl";
    for (const auto* sub : app.get_subcommands()) {
      cmd += " " + sub->get_name();
      for (const auto* subsub : sub->get_subcommands()) cmd += " " + subsub->get_name();
    }
    std::fprintf(stderr, "%s: error: %s\n", cmd.c_str(), e.what());
    return 2;
  }
  return ctx.exit_code;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {  // before parsing: setting up the commands
    std::fprintf(stderr, "cimarl: error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "cimarl: error: unexpected exception\n");
  }
  return 2;
}
