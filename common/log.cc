#include "common/log.h"

#include <stdexcept>

namespace cimarl {

void init_logging(const std::string& level) {
  const auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off") {
    throw std::invalid_argument("--log-level '" + level +
                                "': expected trace, debug, info, warn, error or off");
  }
  spdlog::set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  spdlog::set_level(lvl);
}

}  // namespace cimarl
