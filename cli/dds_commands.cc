// Distributed-system subcommands. For now: `dds-config`, the Cyclone configuration for
// running roles on several hosts (worker, replay, learner and launch come with the roles).
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "common/dds/dds_config.h"
#include "common/files.h"

namespace cimarl::cli {
namespace {

struct DdsConfigArgs {
  std::string interface_name;
  std::string peers;  // comma-separated
  std::string out;
  int max_participants = 32;
};

std::vector<std::string> split_peers(const std::string& list) {
  std::vector<std::string> peers;
  std::stringstream in(list);
  std::string peer;
  while (std::getline(in, peer, ',')) {
    if (!peer.empty()) peers.push_back(peer);
  }
  return peers;
}

void run_dds_config(const DdsConfigArgs& args) {
  dds::MultiHostConfig config;
  config.interface_name = args.interface_name;
  config.peers = split_peers(args.peers);
  config.max_participants = args.max_participants;
  const std::string xml = dds::multihost_config_xml(config);  // validates, throws naming field
  if (args.out.empty()) {
    std::fputs(xml.c_str(), stdout);
    return;
  }
  write_file_atomic(args.out, xml);
  std::fprintf(stderr,
               "wrote %s: pass it with --dds-config %s (or CYCLONEDDS_URI=file://%s) on every "
               "host\n",
               args.out.c_str(), args.out.c_str(), args.out.c_str());
}

}  // namespace

void register_dds_commands(CLI::App& app, CommandContext& /*ctx*/) {
  auto args = std::make_shared<DdsConfigArgs>();
  CLI::App* cmd = app.add_subcommand(
      "dds-config",
      "Write the Cyclone DDS configuration for multi-host runs: one network interface, no "
      "multicast, unicast discovery of the listed peers. Prints it unless --out is given.");
  cmd->add_option("--interface", args->interface_name,
                  "network interface to use on this host (e.g. eth0, or lo for a local test)")
      ->required();
  cmd->add_option("--peers", args->peers,
                  "comma-separated hosts or addresses of every machine in the run, this one "
                  "included")
      ->required();
  cmd->add_option("--out", args->out, "file to write atomically (default: print to stdout)");
  cmd->add_option("--max-participants", args->max_participants,
                  "participants (processes) per host and domain, 1..120")
      ->capture_default_str();
  cmd->callback([args] { run_dds_config(*args); });
}

}  // namespace cimarl::cli
