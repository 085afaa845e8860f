// Distributed-system subcommands: the roles `worker`, `replay` and `learner` (each one
// process), `launch` (cli/launch.cc) and `dds-config`, the Cyclone configuration for
// running roles on several hosts.
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "cli/commands.h"
#include "cli/flag_checks.h"
#include "cli/launch.h"
#include "cli/secure_option.h"
#include "common/config.h"
#include "common/dds/allocator.h"
#include "common/dds/dds_config.h"
#include "common/dds/participant.h"
#include "common/files.h"
#include "common/random_streams.h"
#include "common/run_folder.h"
#include "distributed/learner_service.h"
#include "distributed/replay_service.h"
#include "distributed/rollout_service.h"
#include "distributed/service_context.h"
#include "sim/env.h"

namespace cimarl::cli {
namespace {

struct DdsConfigArgs {
  std::string interface_name;
  std::string peers;  // comma-separated
  std::string out;
  int max_participants = 32;
  double lease_duration_s = 0;  // 0: Cyclone's 10 s
  int domain = -1;              // -1: any domain, ports not checked
  std::string secure;           // --secure DIR
  std::string role;             // --role: whose identity the configuration carries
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
  config.lease_duration_s = args.lease_duration_s;
  config.domain_id = args.domain;
  if (!args.secure.empty()) {
    if (args.role.empty()) throw std::invalid_argument("dds-config: --secure needs --role ROLE");
    config.secure = true;
    config.security = dds::SecurityFiles::in_directory(args.secure, args.role);
    config.security.check_readable();
  } else if (!args.role.empty()) {
    throw std::invalid_argument("dds-config: --role " + args.role + " needs --secure DIR");
  }
  config.validate();  // throws naming the field, before this host is looked at
  dds::check_peers_on_interface(
      config.peers, dds::interface_broadcast_addresses(args.interface_name), args.interface_name);
  char hostname[256] = {};
  if (gethostname(hostname, sizeof(hostname) - 1) != 0) hostname[0] = '\0';
  const dds::CompletedPeers completed = dds::complete_peers(
      config.peers, dds::interface_addresses(args.interface_name), hostname, args.interface_name);
  config.peers = completed.peers;
  if (!completed.added.empty()) {
    std::fprintf(stderr,
                 "cimarl dds-config: added this host's address %s (interface %s) to the peers, "
                 "so that roles on this host find each other\n",
                 completed.added.c_str(), args.interface_name.c_str());
  }
  if (!completed.warning.empty()) {
    std::fprintf(stderr, "cimarl dds-config: warning: %s\n", completed.warning.c_str());
  }
  const dds::DiscoveryLoad load = dds::discovery_load(config);
  if (load.datagrams_per_announcement > dds::kDiscoveryDatagramsWarning) {
    std::fprintf(stderr,
                 "cimarl dds-config: warning: %zu peers x %d participant indices: every process "
                 "sends %lld discovery datagrams every %.1f s (%.0f/s); lower "
                 "--max-participants to the processes per host, or list fewer peers "
                 "(docs/SCALING.md)\n",
                 config.peers.size(), config.max_participants,
                 static_cast<long long>(load.datagrams_per_announcement),
                 load.announcement_period_s, load.datagrams_per_s);
  }
  const std::string xml = dds::multihost_config_xml(config);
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

std::atomic<bool> g_role_stop{false};
void on_role_signal(int /*sig*/) { g_role_stop.store(true); }

enum class Role { kWorker, kReplay, kLearner };

struct RoleArgs {
  std::string config;
  std::string out;  // run directory (snapshots, checkpoints, metrics)
  std::vector<std::string> sets;
  std::string dds_config;
  int domain = -1;
  std::string run_id;
  int max_participants = 32;
  uint32_t worker_id = 0;
  uint64_t incarnation = 0;
  int64_t max_episodes = -1;  // worker: stop stepping after this many episodes (-1: never)
  bool fresh = false;         // learner / replay: ignore checkpoints and snapshots in --out
  std::string secure;         // --secure DIR
};

void add_role_options(CLI::App* cmd, RoleArgs& a, Role role) {
  cmd->add_option("config", a.config, "Experiment config (configs/*.pbtxt)")->required();
  cmd->add_option("--set", a.sets, "Override a config field: field.path=value (repeatable)");
  cmd->add_option("--dds-config", a.dds_config,
                  "Cyclone XML configuration (default: CYCLONEDDS_URI, else built-in loopback)");
  cmd->add_option("--domain", a.domain, "DDS domain id 0..232 (default: the config's dds.domain)")
      ->check(in_range(0, dds::kMaxDomainId));
  cmd->add_option("--run-id", a.run_id,
                  "Run id shared by every role of the run (default: the config's dds.run_id)");
  cmd->add_option("--max-participants", a.max_participants,
                  "MaxAutoParticipantIndex of the built-in loopback configuration")
      ->capture_default_str()
      ->check(in_range(1, dds::kMaxParticipants));
  add_secure_option(cmd, a.secure);
  if (role == Role::kWorker) {
    cmd->add_option("--worker-id", a.worker_id, "This worker's id (the same after a restart)")
        ->capture_default_str()
        ->check(in_range(0, static_cast<int64_t>(streams::kMaxWorkerId)));
    cmd->add_option("--incarnation", a.incarnation,
                    "Restart count of this worker (other episodes after a restart)")
        ->capture_default_str()
        ->check(in_range(0, static_cast<int64_t>(streams::kMaxIncarnation)));
    cmd->add_option("--max-episodes", a.max_episodes,
                    "Stop stepping after this many episodes (then only report Status until "
                    "stopped; launch gives each worker its share of --episodes). Default: no "
                    "limit")
        ->check(at_least(0));
    cmd->add_option("--out", a.out,
                    "Run directory: TensorBoard events go to tb/worker<id>/ (default: none)");
  } else {
    cmd->add_option("--out", a.out,
                    role == Role::kReplay ? "Run directory: replay_service.snapshot is kept here"
                                          : "Run directory: checkpoints/, metrics.csv, tb/learner/")
        ->required();
    cmd->add_flag("--fresh", a.fresh,
                  role == Role::kReplay ? "Do not restore the snapshot in --out"
                                        : "Do not resume from the checkpoints in --out");
  }
}

void run_role(const RoleArgs& a, Role role, CommandContext& ctx) {
  dds::configure_allocator_for_dds();
  std::signal(SIGINT, on_role_signal);
  std::signal(SIGTERM, on_role_signal);
  config::ExperimentConfig cfg = load_config_file(a.config);
  apply_overrides(cfg, a.sets);
  if (!a.run_id.empty()) cfg.mutable_dds()->set_run_id(a.run_id);
  if (a.domain >= 0) cfg.mutable_dds()->set_domain(a.domain);
  if (!a.dds_config.empty()) cfg.mutable_dds()->set_config_file(a.dds_config);
  validate(cfg, a.config);
  sim::check_env(cfg, a.config);
  const ServiceContext service = make_service_context(cfg);
  dds::ParticipantOptions po;
  po.domain_id = cfg.dds().domain();
  po.config_file = cfg.dds().config_file();
  po.max_participants = a.max_participants;
  po.security_dir = a.secure;
  po.security_role =
      role == Role::kWorker ? "worker" : (role == Role::kReplay ? "replay" : "learner");
  // One writer per role and folder, claimed before anything is read or written there.
  std::unique_ptr<RoleLock> folder_lock;
  if (!a.out.empty()) {
    folder_lock = std::make_unique<RoleLock>(
        a.out, role == Role::kWorker ? "worker" + std::to_string(a.worker_id)
                                     : (role == Role::kReplay ? "replay" : "learner"));
  }
  dds::Participant participant(po);
  spdlog::info("{} of run {} on domain {} ({}): {}",
               role == Role::kWorker ? "worker " + std::to_string(a.worker_id)
                                     : (role == Role::kReplay ? "replay" : "learner"),
               service.identity.run_id, po.domain_id, participant.domain().config().source,
               service.experiment_text);
  switch (role) {
    case Role::kWorker: {
      RolloutServiceOptions o;
      o.worker_id = a.worker_id;
      o.incarnation = a.incarnation;
      o.max_episodes = a.max_episodes;
      o.run_dir = a.out;
      RolloutService worker(service, participant, o);
      worker.run(g_role_stop);
      const RolloutCounters c = worker.counters();
      spdlog::info("worker {}: stopped after {} env steps, {} episodes, {} transitions published",
                   a.worker_id, c.env_steps, c.episodes, c.transitions_published);
      break;
    }
    case Role::kReplay: {
      ReplayServiceOptions o;
      o.run_dir = a.out;
      o.restore = !a.fresh;
      ReplayService replay(service, participant, o);
      replay.run(g_role_stop);
      break;
    }
    case Role::kLearner: {
      LearnerServiceOptions o;
      o.run_dir = a.out;
      o.resume = !a.fresh;
      LearnerService learner(service, participant, o);
      learner.run(g_role_stop);
      break;
    }
  }
  ctx.exit_code = 0;
}

}  // namespace

void register_dds_commands(CLI::App& app, CommandContext& ctx) {
  struct RoleSpec {
    const char* name;
    const char* help;
    Role role;
  };
  const RoleSpec roles[] = {
      {"worker",
       "Rollout worker: steps rollout.envs environments with the latest actors and publishes "
       "transitions over DDS until SIGINT/SIGTERM",
       Role::kWorker},
      {"replay",
       "Replay service: stores transitions, serves sample batches under the samples-per-insert "
       "limit, snapshots to --out and restores on start",
       Role::kReplay},
      {"learner",
       "Learner: requests batches, updates, publishes weights, checkpoints to --out and resumes "
       "from the latest checkpoint there",
       Role::kLearner},
  };
  for (const RoleSpec& spec : roles) {
    auto args = std::make_shared<RoleArgs>();
    CLI::App* cmd = app.add_subcommand(spec.name, spec.help);
    add_role_options(cmd, *args, spec.role);
    const Role role = spec.role;
    cmd->callback([args, role, &ctx] { run_role(*args, role, ctx); });
  }
  register_launch_command(app, ctx);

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
                  "included (if this host is missing, its address on --interface is added; a "
                  "warning says so when it has none)")
      ->required();
  cmd->add_option("--out", args->out, "file to write atomically (default: print to stdout)");
  cmd->add_option("--max-participants", args->max_participants,
                  "MaxAutoParticipantIndex: at least the cimarl processes (and DDS tools) on the "
                  "busiest host on this domain; at most 120, as participant index i uses ports "
                  "7400 + 250 x domain + 10 + 2i and + 11 of a domain's 250")
      ->capture_default_str()
      ->check(in_range(1, dds::kMaxParticipants));
  cmd->add_option("--lease-duration", args->lease_duration_s,
                  "seconds a silent peer counts as alive before its readers and writers are "
                  "dropped (default: Cyclone's 10); processes announce themselves every 0.8 x "
                  "lease, so a host that comes back is found again within that")
      ->check(in_real_range(dds::kMinLeaseDurationS, dds::kMaxLeaseDurationS));
  cmd->add_option("--domain", args->domain,
                  "the domain id the run uses: the file is then for that domain only, and the "
                  "ports of --max-participants are checked against it (default: any domain)")
      ->check(in_range(0, dds::kMaxDomainId));
  add_secure_option(cmd, args->secure);
  cmd->add_option("--role", args->role,
                  "with --secure: the role whose identity this host's processes use (worker, "
                  "replay, learner, launcher)");
  cmd->callback([args] { run_dds_config(*args); });
}

}  // namespace cimarl::cli
