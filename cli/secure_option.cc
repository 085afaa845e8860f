#include "cli/secure_option.h"

#include "common/dds/security.h"

namespace cimarl::cli {

void add_secure_option(CLI::App* cmd, std::string& dir) {
  cmd->add_option("--secure", dir,
                  "DDS Security directory from deploy/make-security.sh: authenticated, "
                  "access-controlled, encrypted DDS with this role's identity (DIR/<role>/); "
                  "only members of the run take part")
      ->type_name("DIR");
}

void check_security_dir(const std::string& dir, const std::vector<std::string>& roles) {
  for (const std::string& role : roles)
    dds::SecurityFiles::in_directory(dir, role).check_readable();
}

}  // namespace cimarl::cli
