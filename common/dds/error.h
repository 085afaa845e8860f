// Cyclone DDS return codes turned into exceptions that say what was being done.
#pragma once

#include <stdexcept>
#include <string>

#include <dds/dds.h>

namespace cimarl::dds {

// Raised for every failed Cyclone call and every refused DDS configuration.
class DdsError : public std::runtime_error {
 public:
  DdsError(const std::string& what, dds_return_t code);
  explicit DdsError(const std::string& what);  // not from a Cyclone call (code = ERROR)
  dds_return_t code() const { return code_; }

 private:
  dds_return_t code_;
};

// Returns `entity` if it is a valid handle; otherwise throws "doing: <retcode name>".
dds_entity_t check_entity(dds_entity_t entity, const std::string& doing);

// Throws "doing: <retcode name>" unless `ret` is >= 0; returns `ret`.
dds_return_t check_return(dds_return_t ret, const std::string& doing);

}  // namespace cimarl::dds
