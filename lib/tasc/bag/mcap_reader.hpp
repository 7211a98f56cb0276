#pragma once
// MCAP record parser (https://mcap.dev/spec): magic, then records (opcode u8, length u64, body)
// up to the Footer and the closing magic. Streams the data section: Schema, Channel and Message
// records, inside Chunks or not, are handed to the handler in file order; a Chunk is read whole,
// checked (its CRC-32 when non-zero, its stated uncompressed size) and decompressed (none, zstd,
// lz4 frame) into one buffer that is reused, so memory is one chunk whatever the file's size.
// Index, statistics, attachment and metadata records are skipped unread.
//
// Throws InputError(source, field, problem): field names the record ("record 12 (Chunk)",
// "chunk at byte 4096"), problem what is wrong (truncated, CRC mismatch, unsupported compression).
#include <cstdint>
#include <functional>
#include <istream>
#include <string>

namespace tasc {

struct McapHandler {
  std::function<void(std::uint16_t id, const std::string& name, const std::string& encoding,
                     const std::string& data)>
      on_schema;
  std::function<void(std::uint16_t id, std::uint16_t schema_id, const std::string& topic,
                     const std::string& message_encoding)>
      on_channel;
  std::function<void(std::uint16_t channel_id, std::uint64_t log_time_ns, const std::uint8_t* data,
                     std::size_t size)>
      on_message;
  std::function<void(std::uint64_t bytes_read)> on_progress;  // after each top-level record
};

// Largest record and largest decompressed chunk accepted (docs/formats.md, "ROS 2 bags").
inline constexpr std::uint64_t kMaxMcapRecordBytes = std::uint64_t{1} << 30;
inline constexpr std::uint64_t kMaxMcapChunkBytes = std::uint64_t{1} << 30;

void read_mcap(std::istream& in, const std::string& source, const McapHandler& handler);

}  // namespace tasc
