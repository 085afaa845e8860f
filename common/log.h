// Logging goes through spdlog; this header sets the project's format and level once.
#pragma once

#include <string>

#include <spdlog/spdlog.h>

namespace cimarl {

// Sets the pattern and level ("trace".."off"); an unknown level name throws.
void init_logging(const std::string& level = "info");

}  // namespace cimarl
