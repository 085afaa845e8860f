// Range checks for the numeric flags of every command. Each numeric option declares its
// range where it is added (`->check(at_least(1))`); CLI11 applies the check while parsing,
// so a bad value is refused before any command starts, with a message naming the flag and
// the value ("--workers: 0 is not allowed, must be >= 1"). `require_range_checks` makes the
// rule hold for every command: main() refuses to run if a numeric option has no range.
#pragma once

#include <cstdint>

#include <CLI/CLI.hpp>

namespace cimarl::cli {

// Integers >= min.
CLI::Validator at_least(int64_t min);
// Integers in min..max.
CLI::Validator in_range(int64_t min, int64_t max);
// Reals > min (durations, tolerances).
CLI::Validator above(double min);
// Reals >= min.
CLI::Validator at_least_real(double min);
// Reals in min..max.
CLI::Validator in_real_range(double min, double max);

// Throws std::logic_error naming the command and the option if a numeric option of `app` or
// of any of its subcommands has none of the checks above.
void require_range_checks(const CLI::App& app);

}  // namespace cimarl::cli
