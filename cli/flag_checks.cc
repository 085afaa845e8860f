#include "cli/flag_checks.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace cimarl::cli {
namespace {

// The name every range check carries, looked for by require_range_checks.
constexpr const char* kRangeCheck = "cimarl-range";

// Parses the whole of `text` as a decimal integer in the 64-bit range: no base prefix
// (CLI11 itself would read 0x10 as 16), no sign but '-', no spaces. False otherwise.
bool parse_integer(const std::string& text, long long& value) {
  const size_t digits = !text.empty() && text[0] == '-' ? 1 : 0;
  if (text.size() == digits) return false;
  for (size_t i = digits; i < text.size(); ++i) {
    if (text[i] < '0' || text[i] > '9') return false;
  }
  errno = 0;
  char* end = nullptr;
  value = std::strtoll(text.c_str(), &end, 10);
  return errno == 0 && end != nullptr && *end == '\0';
}

// A decimal real in the double range: digits, one sign, '.', an exponent; no hex, no
// inf or nan (CLI11 would read those), nothing that overflows.
bool parse_real(const std::string& text, double& value) {
  if (text.empty()) return false;
  for (const char c : text) {
    const bool allowed =
        (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E';
    if (!allowed) return false;
  }
  errno = 0;
  char* end = nullptr;
  value = std::strtod(text.c_str(), &end);
  return errno == 0 && end != nullptr && *end == '\0';
}

std::string refused(const std::string& value, const std::string& rule) {
  return value + " is not allowed, must be " + rule;
}

CLI::Validator named(CLI::Validator v) {
  v.name(kRangeCheck);
  return v;
}

CLI::Validator integer_check(int64_t min, int64_t max, const std::string& rule) {
  return named(CLI::Validator(
      [min, max, rule](std::string& text) -> std::string {
        // Anything but a decimal integer in range is refused here, before CLI11 converts
        // it (it would take hex, and wrap a negative number for an unsigned option).
        long long value = 0;
        if (!parse_integer(text, value)) return refused(text, rule + " (a decimal integer)");
        return value < min || value > max ? refused(text, rule) : std::string();
      },
      rule));
}

CLI::Validator real_check(double min, bool inclusive, const std::string& rule,
                          double max = HUGE_VAL) {
  return named(CLI::Validator(
      [min, inclusive, rule, max](std::string& text) -> std::string {
        double value = 0;
        if (!parse_real(text, value)) return refused(text, rule + " (a decimal number)");
        const bool ok =
            std::isfinite(value) && (inclusive ? value >= min : value > min) && value <= max;
        return ok ? std::string() : refused(text, rule);
      },
      rule));
}

bool is_numeric(const CLI::Option& option) {
  if (option.get_type_size() == 0) return false;  // a flag without a value
  std::string type = option.get_type_name();
  type = type.substr(0, type.find(':'));  // the validators' descriptions follow
  return type == "INT" || type == "UINT" || type == "FLOAT" || type == "NUMBER";
}

bool has_range_check(CLI::Option& option) {
  try {
    return option.get_validator(kRangeCheck) != nullptr;
  } catch (const CLI::OptionNotFound&) {
    return false;
  }
}

void check_app(const CLI::App& app, const std::string& path) {
  for (const CLI::Option* option : app.get_options()) {
    if (!is_numeric(*option)) continue;
    if (!has_range_check(const_cast<CLI::Option&>(*option))) {
      throw std::logic_error(path + " " + option->get_name() +
                             ": numeric option without a range check (cli/flag_checks.h)");
    }
  }
  for (const CLI::App* sub : app.get_subcommands({})) {
    check_app(*sub, path + " " + sub->get_name());
  }
}

std::string integer_text(int64_t v) { return std::to_string(v); }

std::string real_text(double v) {
  std::string s = std::to_string(v);
  s.erase(s.find_last_not_of('0') + 1);
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s;
}

}  // namespace

CLI::Validator at_least(int64_t min) {
  return integer_check(min, INT64_MAX, ">= " + integer_text(min));
}

CLI::Validator in_range(int64_t min, int64_t max) {
  return integer_check(min, max, "in " + integer_text(min) + ".." + integer_text(max));
}

CLI::Validator above(double min) { return real_check(min, false, "> " + real_text(min)); }

CLI::Validator at_least_real(double min) { return real_check(min, true, ">= " + real_text(min)); }

CLI::Validator in_real_range(double min, double max) {
  return real_check(min, true, "in " + real_text(min) + ".." + real_text(max), max);
}

void require_range_checks(const CLI::App& app) { check_app(app, "cimarl"); }

}  // namespace cimarl::cli
