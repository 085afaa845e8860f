// `--secure DIR` of the distributed commands (worker, replay, learner, launch, dds-config):
// DDS Security with the identities in a directory made by deploy/make-security.sh.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace cimarl::cli {

// Adds `--secure DIR` to `cmd`; the directory is stored in `dir` (empty: no security).
// Given, it sets the umask to 077: the run's files are written 0600, its folders 0700.
void add_secure_option(CLI::App* cmd, std::string& dir);

// Throws naming the file if an identity of `roles` in `dir` is missing or unreadable, so that
// nothing starts with a half-usable directory.
void check_security_dir(const std::string& dir, const std::vector<std::string>& roles);

}  // namespace cimarl::cli
