#include "common/tensorboard/tags.h"

namespace cimarl {

std::string metric_tag(const std::string& name) {
  const std::string intrinsic = "intrinsic/";
  if (name.rfind(intrinsic, 0) == 0) return "explore/" + name.substr(intrinsic.size());
  if (name.rfind("eval/", 0) == 0 || name.rfind("eval2/", 0) == 0) return name;
  return "train/" + name;
}

}  // namespace cimarl
