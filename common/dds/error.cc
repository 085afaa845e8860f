#include "common/dds/error.h"

namespace cimarl::dds {

DdsError::DdsError(const std::string& what, dds_return_t code)
    : std::runtime_error("dds: " + what + ": " + dds_strretcode(code)), code_(code) {}

DdsError::DdsError(const std::string& what)
    : std::runtime_error("dds: " + what), code_(DDS_RETCODE_ERROR) {}

dds_entity_t check_entity(dds_entity_t entity, const std::string& doing) {
  if (entity < 0) throw DdsError(doing, entity);
  return entity;
}

dds_return_t check_return(dds_return_t ret, const std::string& doing) {
  if (ret < 0) throw DdsError(doing, ret);
  return ret;
}

}  // namespace cimarl::dds
