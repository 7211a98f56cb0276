#include "tasc/core/logging.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include "tasc/core/error.hpp"

namespace tasc {

void configure_logging(const std::string& level) {
  auto lvl = spdlog::level::from_str(level);
  if (lvl == spdlog::level::off && level != "off") {
    throw UsageError("--log-level",
                     "expected one of trace, debug, info, warn, error, off; got '" + level + "'");
  }
  auto logger = spdlog::get("tasc");
  if (!logger) logger = spdlog::stderr_color_mt("tasc");
  logger->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  logger->set_level(lvl);
  spdlog::set_default_logger(logger);
}

}  // namespace tasc
