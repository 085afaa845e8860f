// DDS Security (`--secure DIR`, deploy/make-security.sh): a secure `cimarl launch` trains;
// a participant without a certificate and one whose permissions do not allow publishing
// transitions take no part; the payload on the wire is encrypted (Cyclone's own packet
// capture of this process, with a plain run as the control). Refused peers never match, so
// the assertions are on matched counts and on the counters launch writes to status.jsonl.
#include <sys/stat.h>
#include <csignal>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/config.h"
#include "common/dds/dds_config.h"
#include "common/dds/endpoint.h"
#include "common/dds/error.h"
#include "common/dds/messages.h"
#include "common/dds/participant.h"
#include "common/files.h"
#include "distributed/service_context.h"
#include "tests/support/transition_rows.h"
#include "tests/system/system_test_util.h"

namespace cimarl {
namespace {

using nlohmann::json;
using std::chrono::milliseconds;
using std::chrono::seconds;
using system_testing::last_json_line;
using system_testing::launch_argv;
using system_testing::LaunchProcess;
using system_testing::temp_dir;
using system_testing::wait_until;
using ::testing::HasSubstr;

// Claimed test domains (tests/support/test_domains.h: 20..199, inside the 0..230 that the
// governance document of deploy/make-security.sh covers); keys 10..15 are this file's.
int secure_domain(int index) { return system_testing::test_domain(10 + index); }

// A `cimarl launch` of 1 worker that trains until stopped, secure unless `secure_dir` is empty.
class LaunchedRun {
 public:
  LaunchedRun(const std::string& name, int domain, const std::string& secure_dir,
              const std::string& run_id = "")
      : dir_(temp_dir("secure_" + name)), domain_(domain) {
    std::vector<std::string> args = launch_argv(
        dir_, domain, 1,
        {"--episodes", "10000000", "--eval-episodes", "10", "--set", "train.batch_size=128",
         "--set", "train.warmup_transitions=500", "--set", "dds.status_period_ms=100"});
    if (!secure_dir.empty()) {
      args.emplace_back("--secure");
      args.push_back(secure_dir);
    }
    if (!run_id.empty()) {
      args.emplace_back("--run-id");
      args.push_back(run_id);
    }
    process_ = std::make_unique<LaunchProcess>(args, dir_ + "/launch.out");
  }

  json status() const { return last_json_line(dir_ + "/status.jsonl"); }
  int64_t counter(const char* key) const {
    const json s = status();
    return s.is_null() ? -1 : s[key].get<int64_t>();
  }
  bool wait_for_updates(int64_t n, seconds timeout) const {
    return wait_until([&] { return counter("updates") >= n; }, timeout);
  }
  // The run's identity (run id, fingerprint) from the config launch wrote.
  ServiceContext context() const { return make_service_context(load_config_file(config_path())); }
  std::string config_path() const { return dir_ + "/config.pbtxt"; }
  // SIGTERM: workers stop, replay drains, the final line goes to status.jsonl; exit code.
  int stop() {
    kill(process_->pid(), SIGTERM);
    return process_->wait_exit(seconds(60));
  }
  std::string output() const { return read_file(dir_ + "/launch.out"); }
  const std::string& dir() const { return dir_; }
  int domain() const { return domain_; }

 private:
  std::string dir_;
  int domain_;
  std::unique_ptr<LaunchProcess> process_;
};

// Publishes `batches` batches as worker `worker_id`; returns how many were written.
int publish_transitions(dds::Writer<cimarl_msg_TransitionBatch>& writer, const ServiceContext& ctx,
                        uint32_t worker_id, int batches, uint32_t count) {
  // Valid values for the run: they would be stored if used.
  const std::vector<float> rows =
      test_support::filled_rows(ctx.layout, count, {0.25f, 0.1f, -1.0f, 0.25f});
  int written = 0;
  for (int k = 0; k < batches; ++k) {
    cimarl_msg_TransitionBatch t{};
    t.run_id = const_cast<char*>(ctx.identity.run_id.c_str());
    t.fingerprint = ctx.identity.fingerprint;
    t.worker_id = worker_id;
    t.sequence_number = static_cast<uint64_t>(k);
    t.transitions = dds::borrow_rows(ctx.layout, rows.data(), count);
    if (writer.write(t) == dds::WriteResult::kWritten) ++written;
  }
  return written;
}

class SystemSecure : public ::testing::Test {
 protected:
  // One security directory for the whole binary, made by the script users run.
  static void SetUpTestSuite() {
    dir_ = new std::string(temp_dir("secure_dir") + "/security");
    const std::string cmd = "bash " + std::string(CIMARL_SOURCE_DIR) + "/deploy/make-security.sh " +
                            *dir_ + " --roles replay,learner,worker,launcher,observer > " + *dir_ +
                            ".log 2>&1";
    script_status_ = std::system(cmd.c_str());
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  void SetUp() override {
    ASSERT_EQ(script_status_, 0) << "deploy/make-security.sh failed: " << read_file(*dir_ + ".log");
  }
  static dds::ParticipantOptions member(int domain, const std::string& role) {
    dds::ParticipantOptions po;
    po.domain_id = domain;
    po.max_participants = 8;
    po.security_dir = *dir_;
    po.security_role = role;
    return po;
  }

  static std::string* dir_;
  static int script_status_;
};
std::string* SystemSecure::dir_ = nullptr;
int SystemSecure::script_status_ = -1;

// 1. Transitions reach replay, the learner updates, and its weights reach the worker, whose
//    Status (read here with the subscribe-only observer identity) reports their version.
TEST_F(SystemSecure, SecureLaunchTrainsAndWeightsReachTheWorker) {
  LaunchedRun run("trains", secure_domain(0), *dir_);
  ASSERT_TRUE(run.wait_for_updates(10, seconds(40)))
      << "no updates; last status " << run.status() << "\n"
      << run.output();
  EXPECT_GT(run.counter("transitions_stored"), 0);
  EXPECT_GT(run.counter("policy_version"), 0);
  EXPECT_EQ(run.counter("transition_gaps"), 0);

  dds::Participant observer(member(run.domain(), "observer"));
  dds::Reader<cimarl_msg_Status> status(observer);
  const std::string run_id = run.context().identity.run_id;
  uint64_t worker_version = 0;
  EXPECT_TRUE(wait_until(
      [&] {
        status.take([&](const cimarl_msg_Status& m) {
          if (m.run_id != nullptr && run_id == m.run_id && m.role != nullptr &&
              std::string(m.role) == "worker") {
            worker_version = std::max(worker_version, m.policy_version);
          }
        });
        return worker_version > 0;
      },
      seconds(10)))
      << "the observer saw no worker status with weights (matched writers "
      << status.matched_writers() << ")";
  EXPECT_EQ(run.stop(), 130);
  EXPECT_EQ(run.counter("transitions_stored"), run.counter("transitions_published"));
  // Under --secure the run's files are the owner's only: checkpoints, the replay snapshot,
  // logs, metrics, events (0600) and their folders (0700). launch.out is this test's.
  int checked = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(run.dir())) {
    if (entry.path().filename() == "launch.out") continue;
    struct stat st {};
    ASSERT_EQ(::lstat(entry.path().c_str(), &st), 0) << entry.path();
    EXPECT_EQ(st.st_mode & 077, 0u) << entry.path() << " mode " << std::oct << (st.st_mode & 0777);
    ++checked;
  }
  EXPECT_GT(checked, 5);
  EXPECT_TRUE(std::filesystem::exists(run.dir() + "/checkpoints"));
}

// 2. A participant without a certificate (the plain loopback configuration) on the run's
//    domain matches no reader and no writer; nothing it publishes is stored.
TEST_F(SystemSecure, ParticipantWithoutCertificateTakesNoPart) {
  LaunchedRun run("unauthenticated", secure_domain(1), *dir_);
  ASSERT_TRUE(run.wait_for_updates(5, seconds(40))) << run.status() << "\n" << run.output();
  const ServiceContext ctx = run.context();
  dds::ParticipantOptions plain;
  plain.domain_id = run.domain();
  plain.max_participants = 8;
  dds::Participant rogue(plain);
  dds::Writer<cimarl_msg_TransitionBatch> transitions(rogue);
  dds::Reader<cimarl_msg_Status> status(rogue);
  // Secure discovery takes ~0.1 s; a member would have matched long before this.
  EXPECT_FALSE(transitions.wait_for_readers(1, seconds(3)));
  EXPECT_EQ(status.matched_writers(), 0u);
  EXPECT_EQ(publish_transitions(transitions, ctx, 1000, 20, 10), 20);
  std::this_thread::sleep_for(milliseconds(1000));
  EXPECT_EQ(transitions.matched_readers(), 0u);
  EXPECT_EQ(run.stop(), 130);
  const json last = run.status();
  ASSERT_FALSE(last.is_null());
  EXPECT_GT(last["transitions_published"].get<int64_t>(), 0);
  EXPECT_EQ(last["transitions_stored"], last["transitions_published"]) << last;
  EXPECT_EQ(last["transition_gaps"].get<int64_t>(), 0);
  for (const auto& [reason, n] : last["dropped"].items()) EXPECT_EQ(n.get<int64_t>(), 0) << reason;
}

// 3. A participant with a certificate of the same CA whose permissions only subscribe
//    (observer) cannot create a transitions writer: "Not Allowed By Security".
TEST_F(SystemSecure, MemberWithoutPublishPermissionCannotWriteTransitions) {
  LaunchedRun run("observer", secure_domain(2), *dir_);
  ASSERT_TRUE(run.wait_for_updates(5, seconds(40))) << run.status() << "\n" << run.output();
  dds::Participant observer(member(run.domain(), "observer"));
  dds::Reader<cimarl_msg_Status> status(observer);  // what it may do works
  EXPECT_TRUE(status.wait_for_writers(3, seconds(5))) << status.matched_writers();
  EXPECT_THROW(dds::Writer<cimarl_msg_TransitionBatch> w(observer), dds::DdsError);
  EXPECT_THROW(dds::Writer<cimarl_msg_PolicyWeights> w(observer), dds::DdsError);
  EXPECT_THROW(dds::Writer<cimarl_msg_Status> w(observer), dds::DdsError);
  EXPECT_THROW(dds::Writer<cimarl_msg_InsertBudget> w(observer), dds::DdsError);
  EXPECT_THROW(dds::Writer<cimarl_msg_WorkerProgress> w(observer), dds::DdsError);
  std::this_thread::sleep_for(milliseconds(300));
  EXPECT_EQ(run.stop(), 130);
  const json last = run.status();
  ASSERT_FALSE(last.is_null());
  EXPECT_EQ(last["transitions_stored"], last["transitions_published"]) << last;
}

// The message of the DdsError that creating a writer of T on `p` throws; "" if none.
template <class T>
std::string writer_refusal(const dds::Participant& p) {
  try {
    const dds::Writer<T> w(p);
  } catch (const dds::DdsError& e) {
    return e.what();
  }
  return "";
}

// 3b. The control topics have one writing role each (deploy/make-security.sh): only replay's
//     identity may write cimarl/insert_budget, only a worker's cimarl/worker_progress. What
//     Cyclone does with a member of another role is refuse the writer where it is created
//     ("Not Allowed By Security"), so nothing of its reaches the run's readers; the run's
//     own replay and worker are matched by a reader of the role that reads each topic.
TEST_F(SystemSecure, ControlTopicsAreWritableOnlyByTheirRole) {
  LaunchedRun run("control", secure_domain(6), *dir_);
  ASSERT_TRUE(run.wait_for_updates(3, seconds(40))) << run.status() << "\n" << run.output();
  // One identity per domain in a process: each role's member in turn.
  {
    dds::Participant worker(member(run.domain(), "worker"));
    dds::Reader<cimarl_msg_InsertBudget> budgets(worker);  // the run's replay writes it
    EXPECT_TRUE(budgets.wait_for_writers(1, seconds(10))) << budgets.matched_writers();
    EXPECT_THAT(writer_refusal<cimarl_msg_InsertBudget>(worker),
                HasSubstr("Not Allowed By Security"));
    EXPECT_NO_THROW(dds::Writer<cimarl_msg_WorkerProgress> w(worker));  // its own role's topic
  }
  {
    dds::Participant learner(member(run.domain(), "learner"));
    dds::Reader<cimarl_msg_WorkerProgress> progress(learner);  // the run's worker writes it
    EXPECT_TRUE(progress.wait_for_writers(1, seconds(10))) << progress.matched_writers();
    EXPECT_THAT(writer_refusal<cimarl_msg_InsertBudget>(learner),
                HasSubstr("Not Allowed By Security"));
    EXPECT_THAT(writer_refusal<cimarl_msg_WorkerProgress>(learner),
                HasSubstr("Not Allowed By Security"));
  }
  {
    dds::Participant launcher(member(run.domain(), "launcher"));
    EXPECT_THAT(writer_refusal<cimarl_msg_InsertBudget>(launcher),
                HasSubstr("Not Allowed By Security"));
    EXPECT_THAT(writer_refusal<cimarl_msg_WorkerProgress>(launcher),
                HasSubstr("Not Allowed By Security"));
  }
  {
    dds::Participant replay(member(run.domain(), "replay"));
    EXPECT_THAT(writer_refusal<cimarl_msg_WorkerProgress>(replay),
                HasSubstr("Not Allowed By Security"));
    EXPECT_NO_THROW(dds::Writer<cimarl_msg_InsertBudget> w(replay));  // its own role's topic
  }
  EXPECT_EQ(run.stop(), 130);
  const json last = run.status();
  ASSERT_FALSE(last.is_null());
  EXPECT_EQ(last["transitions_stored"], last["transitions_published"]) << last;
  for (const auto& [reason, n] : last["dropped"].items()) EXPECT_EQ(n.get<int64_t>(), 0) << reason;
}

// Occurrences of `marker` in a file.
int count_in_file(const std::string& path, const std::string& marker) {
  const std::string bytes = read_file(path);
  int n = 0;
  for (size_t at = bytes.find(marker); at != std::string::npos; at = bytes.find(marker, at + 1)) {
    ++n;
  }
  return n;
}

// This process joins a run as a worker (member identity in the secure case) with Cyclone's
// packet capture on, publishes transitions carrying the run id `marker`, and returns the
// number of times the marker appears in the capture. The transitions must be stored.
int marker_on_the_wire(const std::string& name, int domain, const std::string& secure_dir,
                       const std::string& marker) {
  LaunchedRun run(name, domain, secure_dir, marker);
  EXPECT_TRUE(run.wait_for_updates(3, seconds(40))) << run.status() << "\n" << run.output();
  const ServiceContext ctx = run.context();
  const std::string pcap = run.dir() + "/this_process.pcap";
  std::string xml = dds::loopback_config_xml(8);
  xml.insert(xml.rfind("  </Domain>"),
             "    <Tracing><PacketCaptureFile>" + pcap + "</PacketCaptureFile></Tracing>\n");
  const std::string config = run.dir() + "/capture.xml";
  write_file_atomic(config, xml);
  int found = -1;
  {
    dds::ParticipantOptions po;
    po.domain_id = domain;
    po.max_participants = 8;
    po.config_file = config;  // --dds-config; with security: plus the <Security> fragment
    if (!secure_dir.empty()) {
      po.security_dir = secure_dir;
      po.security_role = "worker";
    }
    dds::Participant participant(po);
    dds::Writer<cimarl_msg_TransitionBatch> writer(participant);
    EXPECT_TRUE(writer.wait_for_readers(1, seconds(5)));
    EXPECT_EQ(publish_transitions(writer, ctx, 1000, 20, 10), 20);
    EXPECT_TRUE(writer.wait_for_acks(seconds(5)));  // in replay's reader: it takes them
  }  // the participant's domain closes: the capture file is complete
  found = count_in_file(pcap, marker);
  EXPECT_GT(read_file(pcap).size(), 10000u) << "capture " << pcap << " holds almost nothing";
  EXPECT_EQ(run.stop(), 130);
  // Replay stored ours (worker 1000) besides everything the run's worker published.
  const json last = run.status();
  EXPECT_FALSE(last.is_null());
  if (!last.is_null()) {
    EXPECT_EQ(last["transitions_stored"].get<int64_t>(),
              last["transitions_published"].get<int64_t>() + 200)
        << last;
  }
  return found;
}

// 4. The payload on the wire: the run id is plaintext in every transition batch of a plain
//    run (control) and appears nowhere in the capture of a secure one.
TEST_F(SystemSecure, PayloadOnTheWireIsEncrypted) {
  const std::string marker = "plaintext-marker-" + std::to_string(::getpid());
  EXPECT_GE(marker_on_the_wire("wire_plain", secure_domain(3), "", marker), 20);
  EXPECT_EQ(marker_on_the_wire("wire_secure", secure_domain(4), *dir_, marker), 0);
}

// 5. Refused peers are counted (Cyclone 0.10.2 only logs them; common/dds/dds_log.h): one with
//    a certificate of another CA fails the handshake, a member of the run's CA under a
//    weaker governance (topics unprotected) has every endpoint refused. Both show in
//    status.jsonl's security_refused; nothing of theirs is stored.
TEST_F(SystemSecure, RefusedHandshakesAndEndpointsAreCountedInStatusJsonl) {
  const std::string scratch = temp_dir("secure_refusal_identities");
  const std::string foreign = scratch + "/foreign", weak = scratch + "/weak";
  const std::string make = "bash " + std::string(CIMARL_SOURCE_DIR) + "/deploy/make-security.sh " +
                           foreign + " --roles learner > " + scratch + "/make.log 2>&1";
  ASSERT_EQ(std::system(make.c_str()), 0) << read_file(scratch + "/make.log");
  // The run's CA and identities, with a governance of unprotected topics signed by that CA.
  const std::string weaken =
      "cp -r " + *dir_ + " " + weak + " && sed -i -e 's#>true</enable_#>false</enable_#' -e " +
      "'s#<metadata_protection_kind>ENCRYPT#<metadata_protection_kind>NONE#' -e " +
      "'s#<data_protection_kind>ENCRYPT#<data_protection_kind>NONE#' " + weak +
      "/governance.xml && openssl smime -sign -text -in " + weak + "/governance.xml -out " + weak +
      "/governance.p7s -signer " + weak + "/ca.pem -inkey " + weak + "/ca.key > " + scratch +
      "/weak.log 2>&1";
  ASSERT_EQ(std::system(weaken.c_str()), 0) << read_file(scratch + "/weak.log");

  LaunchedRun run("refused", secure_domain(5), *dir_);
  ASSERT_TRUE(run.wait_for_updates(3, seconds(40))) << run.status() << "\n" << run.output();
  auto refused = [&](const char* kind) -> int64_t {
    const json s = run.status();
    return s.is_null() ? -1 : s["security_refused"][kind].get<int64_t>();
  };
  EXPECT_EQ(refused("handshakes"), 0);
  EXPECT_EQ(refused("permissions"), 0);
  // Each joins as a role's process would (`cimarl <role> --secure DIR`), after the run's roles.
  // A refused handshake is logged by the side with the larger adjusted GUID (its high bits are
  // the SHA-256 of the certificate's subject): CN=cimarl-worker's is the largest of
  // make-security.sh's subjects, so the run's worker logs an outsider that is not a worker.
  const std::string run_id = run.context().identity.run_id;
  auto join = [&](const std::string& security_dir, const std::string& role) {
    std::vector<std::string> args = {CIMARL_BINARY,
                                     role,
                                     run.config_path(),
                                     "--domain",
                                     std::to_string(run.domain()),
                                     "--max-participants",
                                     "8",
                                     "--secure",
                                     security_dir,
                                     "--run-id",
                                     run_id};
    if (role == "worker") {
      args.insert(args.end(), {"--worker-id", "1002"});
    } else {
      args.insert(args.end(), {"--out", scratch + "/" + role + "_run"});
    }
    return std::make_unique<LaunchProcess>(args, scratch + "/" + role + ".out");
  };
  {
    const auto outsider = join(foreign, "learner");
    EXPECT_TRUE(wait_until([&] { return refused("handshakes") > 0; }, seconds(30)))
        << run.status() << "\n"
        << read_file(scratch + "/learner.out");
  }
  {
    const auto weak_member = join(weak, "worker");
    EXPECT_TRUE(wait_until([&] { return refused("permissions") > 0; }, seconds(30)))
        << run.status() << "\n"
        << read_file(scratch + "/worker.out");
  }
  EXPECT_EQ(run.stop(), 130);
  const json last = run.status();
  ASSERT_FALSE(last.is_null());
  EXPECT_EQ(last["transitions_stored"], last["transitions_published"]) << last;
  std::filesystem::remove_all(scratch);
  std::filesystem::remove_all(run.dir());
}

// Refused before anything starts, naming the file.
TEST_F(SystemSecure, MissingIdentityFileIsNamed) {
  dds::ParticipantOptions po = member(secure_domain(5), "nosuchrole");
  try {
    dds::Participant p(po);
    FAIL() << "a participant was created without identity files";
  } catch (const dds::DdsError& e) {
    EXPECT_NE(std::string(e.what()).find(*dir_ + "/nosuchrole/cert.pem"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace cimarl
