// Bag reading throughput (MB/s of payload): CDR decoding of a RealSense-sized colour Image and the
// MCAP record parser over an in-memory bag of such frames (uncompressed chunks). The 2 GB streaming
// run (peak RSS) is measured by hand with a generated bag: docs/formats.md, "ROS 2 bags".
#include <benchmark/benchmark.h>

#include <cstring>
#include <sstream>

#include "tasc/bag/cdr.hpp"
#include "tasc/bag/mcap_reader.hpp"
#include "tasc/bag/ros_messages.hpp"

namespace {

constexpr std::uint32_t kWidth = 640, kHeight = 480;

void put_u32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) b.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
}
void put_u64(std::vector<std::uint8_t>& b, std::uint64_t v) {
  for (int k = 0; k < 8; ++k) b.push_back(static_cast<std::uint8_t>(v >> (8 * k)));
}
void put_string(std::vector<std::uint8_t>& b, const std::string& s) {
  put_u32(b, static_cast<std::uint32_t>(s.size() + 1));
  b.insert(b.end(), s.begin(), s.end());
  b.push_back(0);
}
void align(std::vector<std::uint8_t>& b, std::size_t n) {
  while ((b.size() - 4) % n) b.push_back(0);
}

// sensor_msgs/Image rgb8 in CDR, laid out by the XCDR1 rules.
std::vector<std::uint8_t> image_payload() {
  std::vector<std::uint8_t> b = {0, 1, 0, 0};
  put_u32(b, 1);  // stamp.sec
  put_u32(b, 2);  // stamp.nanosec
  put_string(b, "camera_color_optical_frame");
  align(b, 4);
  put_u32(b, kHeight);
  put_u32(b, kWidth);
  put_string(b, "rgb8");
  b.push_back(0);  // is_bigendian
  align(b, 4);
  put_u32(b, kWidth * 3);
  put_u32(b, kWidth * kHeight * 3);
  for (std::uint32_t i = 0; i < kWidth * kHeight * 3; ++i)
    b.push_back(static_cast<std::uint8_t>(i * 31));
  return b;
}

void BM_DecodeImage(benchmark::State& state) {
  const std::vector<std::uint8_t> p = image_payload();
  for (auto _ : state) {
    const tasc::MsgValue v = tasc::decode_cdr("sensor_msgs/msg/Image", p.data(), p.size());
    benchmark::DoNotOptimize(tasc::to_image(v).data.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * p.size()));
}
BENCHMARK(BM_DecodeImage)->Unit(benchmark::kMillisecond);

// An MCAP file of `frames` Image messages, one uncompressed chunk each.
std::string mcap_bag(int frames) {
  const std::vector<std::uint8_t> payload = image_payload();
  std::vector<std::uint8_t> f = {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'};
  auto record = [](std::vector<std::uint8_t>& out, std::uint8_t op,
                   const std::vector<std::uint8_t>& body) {
    out.push_back(op);
    put_u64(out, body.size());
    out.insert(out.end(), body.begin(), body.end());
  };
  std::vector<std::uint8_t> header;
  put_u32(header, 4), header.insert(header.end(), {'r', 'o', 's', '2'}), put_u32(header, 0);
  record(f, 0x01, header);
  std::vector<std::uint8_t> schema = {1, 0};
  const std::string name = "sensor_msgs/msg/Image", enc = "ros2msg";
  put_u32(schema, static_cast<std::uint32_t>(name.size())),
      schema.insert(schema.end(), name.begin(), name.end());
  put_u32(schema, static_cast<std::uint32_t>(enc.size())),
      schema.insert(schema.end(), enc.begin(), enc.end());
  put_u32(schema, 0);
  record(f, 0x03, schema);
  std::vector<std::uint8_t> channel = {1, 0, 1, 0};
  const std::string topic = "/camera/color/image_raw", cdr = "cdr";
  put_u32(channel, static_cast<std::uint32_t>(topic.size())),
      channel.insert(channel.end(), topic.begin(), topic.end());
  put_u32(channel, static_cast<std::uint32_t>(cdr.size())),
      channel.insert(channel.end(), cdr.begin(), cdr.end());
  put_u32(channel, 0);
  record(f, 0x04, channel);
  for (int k = 0; k < frames; ++k) {
    std::vector<std::uint8_t> msg = {1, 0};
    put_u32(msg, static_cast<std::uint32_t>(k));
    put_u64(msg, static_cast<std::uint64_t>(k)), put_u64(msg, static_cast<std::uint64_t>(k));
    msg.insert(msg.end(), payload.begin(), payload.end());
    std::vector<std::uint8_t> records;
    record(records, 0x05, msg);
    std::vector<std::uint8_t> chunk;
    put_u64(chunk, k), put_u64(chunk, k), put_u64(chunk, records.size()), put_u32(chunk, 0),
        put_u32(chunk, 0);
    put_u64(chunk, records.size());
    chunk.insert(chunk.end(), records.begin(), records.end());
    record(f, 0x06, chunk);
  }
  record(f, 0x0F, {0, 0, 0, 0});
  std::vector<std::uint8_t> footer(20, 0);
  record(f, 0x02, footer);
  f.insert(f.end(), {0x89, 'M', 'C', 'A', 'P', '0', '\r', '\n'});
  return std::string(f.begin(), f.end());
}

void BM_ReadMcapAndDecode(benchmark::State& state) {
  const std::string bag = mcap_bag(64);
  for (auto _ : state) {
    std::istringstream in(bag);
    std::size_t pixels = 0;
    tasc::McapHandler h;
    h.on_message = [&](std::uint16_t, std::uint64_t, const std::uint8_t* p, std::size_t n) {
      pixels += tasc::to_image(tasc::decode_cdr("sensor_msgs/msg/Image", p, n)).data.size();
    };
    tasc::read_mcap(in, "bench", h);
    benchmark::DoNotOptimize(pixels);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bag.size()));
}
BENCHMARK(BM_ReadMcapAndDecode)->Unit(benchmark::kMillisecond);

}  // namespace
