// Facts about the machine, printed by benchmarks next to their numbers.
#pragma once

#include <string>

namespace cimarl {

std::string cpu_model();  // "model name" from /proc/cpuinfo
int cpu_count();          // online cores
std::string host_name();

}  // namespace cimarl
