#pragma once
// Logging goes to stderr only (stdout carries data). Levels: trace, debug, info, warn, error, off.
#include <string>

namespace tasc {
// Installs the stderr logger as spdlog's default. Throws UsageError on an unknown level name.
void configure_logging(const std::string& level);
}  // namespace tasc
