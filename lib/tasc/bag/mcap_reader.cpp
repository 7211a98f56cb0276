// MCAP record parser (header comment in mcap_reader.hpp). zstd and lz4 through their libraries,
// CRC-32 through zlib (the same polynomial MCAP uses).
#include "tasc/bag/mcap_reader.hpp"

#include <lz4frame.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <memory>
#include <vector>

#include "tasc/core/error.hpp"

namespace tasc {
namespace {

constexpr std::uint8_t kMagic[8] = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};

enum class Op : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kDataEnd = 0x0F,
};

const char* op_name(std::uint8_t op) {
  switch (op) {
    case 0x01:
      return "Header";
    case 0x02:
      return "Footer";
    case 0x03:
      return "Schema";
    case 0x04:
      return "Channel";
    case 0x05:
      return "Message";
    case 0x06:
      return "Chunk";
    case 0x07:
      return "MessageIndex";
    case 0x08:
      return "ChunkIndex";
    case 0x09:
      return "Attachment";
    case 0x0A:
      return "AttachmentIndex";
    case 0x0B:
      return "Statistics";
    case 0x0C:
      return "Metadata";
    case 0x0D:
      return "MetadataIndex";
    case 0x0E:
      return "SummaryOffset";
    case 0x0F:
      return "DataEnd";
    default:
      return "unknown";
  }
}

// Bounds-checked little-endian reads from one record body.
class Cursor {
 public:
  Cursor(const std::uint8_t* p, std::size_t n, const std::string& source, std::string field)
      : p_(p), n_(n), source_(source), field_(std::move(field)) {}
  std::size_t remaining() const { return n_ - pos_; }
  const std::uint8_t* here() const { return p_ + pos_; }
  const std::uint8_t* take(std::uint64_t k, const char* what) {
    if (k > remaining())
      throw InputError(source_, field_,
                       std::string("truncated ") + what + ": needs " + std::to_string(k) +
                           " bytes, " + std::to_string(remaining()) + " left");
    const std::uint8_t* q = p_ + pos_;
    pos_ += static_cast<std::size_t>(k);
    return q;
  }
  template <typename T>
  T num(const char* what) {
    const std::uint8_t* q = take(sizeof(T), what);
    T v = 0;
    for (std::size_t k = 0; k < sizeof(T); ++k)
      v |= static_cast<T>(static_cast<T>(q[k]) << (8 * k));
    return v;
  }
  std::string str(const char* what) {
    const auto n = num<std::uint32_t>(what);
    const std::uint8_t* q = take(n, what);
    return std::string(reinterpret_cast<const char*>(q), n);
  }

 private:
  const std::uint8_t* p_;
  std::size_t n_, pos_ = 0;
  const std::string& source_;
  std::string field_;
};

class McapStream {
 public:
  McapStream(std::istream& in, const std::string& source, const McapHandler& h)
      : in_(in), source_(source), h_(h) {}

  void run() {
    std::uint8_t magic[8];
    read_exact(magic, 8, "file", "magic");
    if (std::memcmp(magic, kMagic, 8) != 0) throw InputError(source_, "magic", "not an MCAP file");
    for (std::uint64_t record = 0;; ++record) {
      std::uint8_t head[9];
      const std::string where =
          "record " + std::to_string(record) + " at byte " + std::to_string(offset_);
      read_exact(head, 9, where, "record header (the file ends before its Footer)");
      const std::uint8_t op = head[0];
      std::uint64_t length = 0;
      for (int k = 0; k < 8; ++k) length |= static_cast<std::uint64_t>(head[1 + k]) << (8 * k);
      const std::string field = where + " (" + op_name(op) + ")";
      // The summary section after DataEnd repeats Schemas and Channels: only the Footer is read.
      const bool data_op = op == static_cast<std::uint8_t>(Op::kChunk) ||
                           op == static_cast<std::uint8_t>(Op::kSchema) ||
                           op == static_cast<std::uint8_t>(Op::kChannel) ||
                           op == static_cast<std::uint8_t>(Op::kMessage);
      if (op == static_cast<std::uint8_t>(Op::kDataEnd)) data_ended_ = true;
      if ((data_op && !data_ended_) || op == static_cast<std::uint8_t>(Op::kFooter)) {
        read_body(length, field);
        Cursor c(body_.data(), body_.size(), source_, field);
        if (op == static_cast<std::uint8_t>(Op::kChunk))
          chunk(c, field);
        else if (op == static_cast<std::uint8_t>(Op::kFooter)) {
          footer();
          return;
        } else
          data_record(op, c);
      } else {
        skip(length, field);
      }
      if (h_.on_progress) h_.on_progress(offset_);
    }
  }

 private:
  void read_exact(std::uint8_t* dst, std::size_t n, const std::string& field, const char* what) {
    in_.read(reinterpret_cast<char*>(dst), static_cast<std::streamsize>(n));
    const auto got = static_cast<std::size_t>(in_.gcount());
    offset_ += got;
    if (got != n) throw InputError(source_, field, std::string("truncated file: ") + what);
  }
  // Grows the buffer as bytes arrive, so a hostile length in a short file allocates little.
  void read_body(std::uint64_t length, const std::string& field) {
    if (length > kMaxMcapRecordBytes)
      throw InputError(source_, field,
                       "record of " + std::to_string(length) + " bytes exceeds the limit of " +
                           std::to_string(kMaxMcapRecordBytes));
    constexpr std::size_t kStep = std::size_t{16} << 20;
    body_.clear();
    std::size_t done = 0;
    while (done < length) {
      const std::size_t step =
          static_cast<std::size_t>(std::min<std::uint64_t>(kStep, length - done));
      body_.resize(done + step);
      read_exact(body_.data() + done, step, field, "record body");
      done += step;
    }
  }
  void skip(std::uint64_t length, const std::string& field) {
    while (length > 0) {
      const auto step =
          static_cast<std::streamsize>(std::min<std::uint64_t>(length, std::uint64_t{1} << 30));
      in_.ignore(step);
      const auto got = static_cast<std::uint64_t>(in_.gcount());
      offset_ += got;
      if (got != static_cast<std::uint64_t>(step))
        throw InputError(source_, field, "truncated file: record body");
      length -= got;
    }
  }
  void footer() {
    std::uint8_t magic[8];
    read_exact(magic, 8, "closing magic", "closing magic");
    if (std::memcmp(magic, kMagic, 8) != 0)
      throw InputError(source_, "closing magic", "not the MCAP magic");
  }

  void data_record(std::uint8_t op, Cursor& c) {
    if (op == static_cast<std::uint8_t>(Op::kSchema)) {
      const auto id = c.num<std::uint16_t>("schema id");
      const std::string name = c.str("schema name");
      const std::string encoding = c.str("schema encoding");
      const auto n = c.num<std::uint32_t>("schema data");
      const std::uint8_t* d = c.take(n, "schema data");
      if (h_.on_schema)
        h_.on_schema(id, name, encoding, std::string(reinterpret_cast<const char*>(d), n));
    } else if (op == static_cast<std::uint8_t>(Op::kChannel)) {
      const auto id = c.num<std::uint16_t>("channel id");
      const auto schema = c.num<std::uint16_t>("channel schema id");
      const std::string topic = c.str("channel topic");
      const std::string encoding = c.str("channel message encoding");
      const auto map_bytes = c.num<std::uint32_t>("channel metadata");
      c.take(map_bytes, "channel metadata");
      if (h_.on_channel) h_.on_channel(id, schema, topic, encoding);
    } else if (op == static_cast<std::uint8_t>(Op::kMessage)) {
      const auto channel = c.num<std::uint16_t>("message channel id");
      c.num<std::uint32_t>("message sequence");
      const auto log_time = c.num<std::uint64_t>("message log time");
      c.num<std::uint64_t>("message publish time");
      if (h_.on_message) h_.on_message(channel, log_time, c.here(), c.remaining());
    }
  }

  void chunk(Cursor& c, const std::string& field) {
    c.num<std::uint64_t>("chunk start time");
    c.num<std::uint64_t>("chunk end time");
    const auto size = c.num<std::uint64_t>("chunk uncompressed size");
    const auto crc = c.num<std::uint32_t>("chunk uncompressed crc");
    const std::string compression = c.str("chunk compression");
    const auto n = c.num<std::uint64_t>("chunk records");
    const std::uint8_t* src = c.take(n, "chunk records");
    if (size > kMaxMcapChunkBytes)
      throw InputError(
          source_, field,
          "chunk of " + std::to_string(size) + " bytes uncompressed exceeds the limit");
    const std::uint8_t* records = src;
    if (compression.empty()) {
      if (n != size)
        throw InputError(
            source_, field,
            "uncompressed chunk of " + std::to_string(n) + " bytes states " + std::to_string(size));
    } else {
      if (compression == "zstd")
        unzstd(src, n, size, field);
      else if (compression == "lz4")
        unlz4(src, n, size, field);
      else
        throw InputError(source_, field,
                         "unsupported chunk compression '" + compression + "' (none, zstd, lz4)");
      records = chunk_.data();
    }
    if (crc != 0) {
      const uLong got = crc32_z(crc32_z(0L, Z_NULL, 0), records, static_cast<z_size_t>(size));
      if (got != crc) throw InputError(source_, field, "chunk CRC mismatch (corrupt chunk)");
    }
    Cursor inner(records, static_cast<std::size_t>(size), source_, field);
    while (inner.remaining() > 0) {
      const auto op = inner.num<std::uint8_t>("chunk record opcode");
      const auto len = inner.num<std::uint64_t>("chunk record length");
      Cursor rec(inner.take(len, "chunk record"), static_cast<std::size_t>(len), source_,
                 field + ", inner " + op_name(op));
      data_record(op, rec);
    }
  }

  // Output grows with what actually decompresses (from a guess of 16x the input, doubling up to
  // the stated size), so a hostile stated size in a tiny chunk does not allocate a gigabyte.
  void grow(std::size_t done, std::uint64_t size) {
    if (done < chunk_.size()) return;
    const std::size_t want = std::max<std::size_t>(chunk_.size() * 2, std::size_t{1} << 16);
    chunk_.resize(static_cast<std::size_t>(std::min<std::uint64_t>(want, size)));
  }
  void start_output(std::uint64_t n, std::uint64_t size) {
    chunk_.clear();
    chunk_.resize(static_cast<std::size_t>(
        std::min<std::uint64_t>(size, std::max<std::uint64_t>(16 * n, 1 << 16))));
  }

  void unzstd(const std::uint8_t* src, std::uint64_t n, std::uint64_t size,
              const std::string& field) {
    std::unique_ptr<ZSTD_DCtx, decltype(&ZSTD_freeDCtx)> ctx(ZSTD_createDCtx(), &ZSTD_freeDCtx);
    if (!ctx) throw std::bad_alloc();
    start_output(n, size);
    ZSTD_inBuffer in{src, static_cast<std::size_t>(n), 0};
    std::size_t done = 0;
    for (;;) {
      grow(done, size);  // with the stated size reached, zstd may still read the frame's epilogue
      ZSTD_outBuffer out{chunk_.data(), chunk_.size(), done};
      const std::size_t in_before = in.pos;
      const std::size_t r = ZSTD_decompressStream(ctx.get(), &out, &in);
      if (ZSTD_isError(r))
        throw InputError(source_, field,
                         std::string("zstd chunk does not decompress: ") + ZSTD_getErrorName(r));
      const bool progressed = out.pos != done || in.pos != in_before;
      done = out.pos;
      if (r == 0 && in.pos == in.size) break;  // frame complete, input used up
      if (!progressed) break;                  // input ends early, or output beyond the stated size
    }
    if (done != size || in.pos != in.size)
      throw InputError(source_, field,
                       "zstd chunk decompresses to " + std::to_string(done) + " bytes (" +
                           std::to_string(n - in.pos) + " input bytes left), states " +
                           std::to_string(size));
  }
  void unlz4(const std::uint8_t* src, std::uint64_t n, std::uint64_t size,
             const std::string& field) {
    LZ4F_dctx* raw = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&raw, LZ4F_VERSION))) throw std::bad_alloc();
    std::unique_ptr<LZ4F_dctx, decltype(&LZ4F_freeDecompressionContext)> ctx(
        raw, &LZ4F_freeDecompressionContext);
    start_output(n, size);
    std::size_t in_done = 0, out_done = 0;
    for (;;) {
      grow(out_done, size);
      std::size_t in_n = static_cast<std::size_t>(n) - in_done, out_n = chunk_.size() - out_done;
      const std::size_t r = LZ4F_decompress(ctx.get(), chunk_.data() + out_done, &out_n,
                                            src + in_done, &in_n, nullptr);
      if (LZ4F_isError(r))
        throw InputError(source_, field,
                         std::string("lz4 chunk does not decompress: ") + LZ4F_getErrorName(r));
      in_done += in_n;
      out_done += out_n;
      if (r == 0) break;            // frame complete
      if (in_n == 0 && out_n == 0)  // stuck: input ends early, or output beyond the stated size
        throw InputError(source_, field,
                         "lz4 chunk ends early or decompresses beyond its stated " +
                             std::to_string(size) + " bytes");
    }
    if (out_done != size)
      throw InputError(source_, field,
                       "lz4 chunk decompresses to " + std::to_string(out_done) + " bytes, states " +
                           std::to_string(size));
  }

  std::istream& in_;
  const std::string& source_;
  const McapHandler& h_;
  std::uint64_t offset_ = 0;
  bool data_ended_ = false;
  std::vector<std::uint8_t> body_, chunk_;
};

}  // namespace

void read_mcap(std::istream& in, const std::string& source, const McapHandler& handler) {
  McapStream(in, source, handler).run();
}

}  // namespace tasc
