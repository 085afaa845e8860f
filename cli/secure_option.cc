#include "cli/secure_option.h"

#include <sys/stat.h>

#include "common/dds/security.h"

namespace cimarl::cli {

void add_secure_option(CLI::App* cmd, std::string& dir) {
  cmd->add_option("--secure", dir,
                  "DDS Security directory from deploy/make-security.sh: authenticated, "
                  "access-controlled, encrypted DDS with this role's identity (DIR/<role>/); "
                  "only members of the run take part. Files the run writes (checkpoints, "
                  "snapshots, logs, metrics) are then 0600, its folders 0700")
      ->type_name("DIR")
      // umask 077 from the parse on: every file and folder this process and its children
      // (launch's roles) create is the owner's only.
      ->each([](const std::string& value) {
        if (!value.empty()) ::umask(077);
      });
}

void check_security_dir(const std::string& dir, const std::vector<std::string>& roles) {
  for (const std::string& role : roles) {
    dds::SecurityFiles::in_directory(dir, role).check_readable();
  }
}

}  // namespace cimarl::cli
