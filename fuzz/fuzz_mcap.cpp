// MCAP record parser (read_mcap, lib/tasc/bag): magic, records, chunks (CRC, zstd, lz4). Every
// message handed out is decoded when its channel's schema names a type the decoder knows.
#include <map>
#include <sstream>

#include "fuzz_support.hpp"
#include "tasc/bag/cdr.hpp"
#include "tasc/bag/mcap_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  tasc::fuzz::expect_clean([&] {
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    std::map<std::uint16_t, std::string> schemas, channels;
    tasc::McapHandler h;
    h.on_schema = [&](std::uint16_t id, const std::string& name, const std::string&,
                      const std::string&) { schemas[id] = name; };
    h.on_channel = [&](std::uint16_t id, std::uint16_t schema, const std::string&,
                       const std::string&) {
      channels[id] = schemas.count(schema) ? schemas[schema] : "";
    };
    h.on_message = [&](std::uint16_t channel, std::uint64_t, const std::uint8_t* p, std::size_t n) {
      const auto it = channels.find(channel);
      if (it == channels.end() || !tasc::has_message_definition(it->second)) return;
      try {
        (void)tasc::decode_cdr(it->second, p, n);
      } catch (const tasc::CdrError&) {
      }
    };
    tasc::read_mcap(in, "fuzz.mcap", h);
  });
  return 0;
}
