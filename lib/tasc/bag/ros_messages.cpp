// Typed views of decoded ROS 2 messages and image conversions (CompressedImage: PNG or JPEG,
// decoded by image_codec.hpp).
#include "tasc/bag/ros_messages.hpp"

#include <cmath>
#include <cstring>

#include "tasc/core/error.hpp"
#include "tasc/scene/image_codec.hpp"
#include "tasc/scene/png_io.hpp"
#include "tasc/scene/scene_io.hpp"

namespace tasc {

MsgValue decode_bag_message(const BagMessage& m) {
  const std::string src = m.file ? m.file->string() : "<bag>";
  if (m.topic->serialization_format != "cdr")
    throw InputError(src, message_field(m),
                     "unsupported encoding '" + m.topic->serialization_format + "' (cdr only)");
  if (!has_message_definition(m.topic->type))
    throw InputError(src, message_field(m),
                     "type '" + m.topic->type + "' is not one the decoder knows");
  try {
    return decode_cdr(m.topic->type, m.data, m.size);
  } catch (const CdrError& e) {
    throw InputError(src, message_field(m) + (e.field.empty() ? "" : ", field " + e.field),
                     e.problem);
  }
}

namespace {

RosHeader header_of(const MsgValue& h) {
  RosHeader out;
  out.stamp_ns =
      h["stamp"]["sec"].i * 1000000000LL + static_cast<std::int64_t>(h["stamp"]["nanosec"].u);
  out.frame_id = h["frame_id"].s;
  return out;
}
std::vector<double> doubles(const MsgValue& a) {
  std::vector<double> out;
  out.reserve(a.items.size());
  for (const MsgValue& x : a.items) out.push_back(x.f);
  return out;
}
Eigen::Vector3d vec3(const MsgValue& v) { return {v["x"].f, v["y"].f, v["z"].f}; }
Eigen::Quaterniond quat(const MsgValue& v) {
  return Eigen::Quaterniond(v["w"].f, v["x"].f, v["y"].f, v["z"].f);
}

}  // namespace

ImageMsg to_image(const MsgValue& v) {
  ImageMsg m;
  m.header = header_of(v["header"]);
  m.height = static_cast<std::uint32_t>(v["height"].u);
  m.width = static_cast<std::uint32_t>(v["width"].u);
  m.encoding = v["encoding"].s;
  m.big_endian = v["is_bigendian"].u != 0;
  m.step = static_cast<std::uint32_t>(v["step"].u);
  m.data = v["data"].bytes;
  return m;
}

CompressedImageMsg to_compressed_image(const MsgValue& v) {
  return {header_of(v["header"]), v["format"].s, v["data"].bytes};
}

CameraInfoMsg to_camera_info(const MsgValue& v) {
  CameraInfoMsg m;
  m.header = header_of(v["header"]);
  m.height = static_cast<std::uint32_t>(v["height"].u);
  m.width = static_cast<std::uint32_t>(v["width"].u);
  m.distortion_model = v["distortion_model"].s;
  m.d = doubles(v["d"]);
  const std::vector<double> k = doubles(v["k"]);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m.K(r, c) = k[static_cast<std::size_t>(3 * r + c)];
  return m;
}

JointStateMsg to_joint_state(const MsgValue& v) {
  JointStateMsg m;
  m.header = header_of(v["header"]);
  for (const MsgValue& n : v["name"].items) m.name.push_back(n.s);
  m.position = doubles(v["position"]);
  m.velocity = doubles(v["velocity"]);
  m.effort = doubles(v["effort"]);
  return m;
}

JoyMsg to_joy(const MsgValue& v) {
  JoyMsg m;
  m.header = header_of(v["header"]);
  for (const MsgValue& a : v["axes"].items) m.axes.push_back(static_cast<float>(a.f));
  for (const MsgValue& b : v["buttons"].items) m.buttons.push_back(static_cast<std::int32_t>(b.i));
  return m;
}

TwistStampedMsg to_twist_stamped(const MsgValue& v) {
  return {header_of(v["header"]), vec3(v["twist"]["linear"]), vec3(v["twist"]["angular"])};
}

PoseStampedMsg to_pose_stamped(const MsgValue& v) {
  return {header_of(v["header"]), vec3(v["pose"]["position"]), quat(v["pose"]["orientation"])};
}

std::vector<TransformStampedMsg> to_tf_message(const MsgValue& v) {
  std::vector<TransformStampedMsg> out;
  for (const MsgValue& t : v["transforms"].items)
    out.push_back({header_of(t["header"]), t["child_frame_id"].s,
                   vec3(t["transform"]["translation"]), quat(t["transform"]["rotation"])});
  return out;
}

// ---- Images ---------------------------------------------------------------------------------

namespace {

void check_image_size(const ImageMsg& m, std::size_t bytes_per_px, const std::string& source,
                      const std::string& field) {
  if (m.width == 0 || m.height == 0 || m.width > static_cast<std::uint32_t>(kMaxImageSidePx) ||
      m.height > static_cast<std::uint32_t>(kMaxImageSidePx))
    throw InputError(source, field + ", width/height",
                     std::to_string(m.width) + " x " + std::to_string(m.height) + " (1.." +
                         std::to_string(kMaxImageSidePx) + " each)");
  if (static_cast<std::size_t>(m.step) < m.width * bytes_per_px)
    throw InputError(source, field + ", step",
                     std::to_string(m.step) + " bytes is less than a row of " + m.encoding);
  if (m.data.size() != static_cast<std::size_t>(m.step) * m.height)
    throw InputError(source, field + ", data",
                     std::to_string(m.data.size()) + " bytes, step x height = " +
                         std::to_string(static_cast<std::size_t>(m.step) * m.height));
}

}  // namespace

RgbImage to_rgb_image(const ImageMsg& m, const std::string& source, const std::string& field) {
  std::size_t channels = 0;
  bool bgr = false;
  if (m.encoding == "rgb8")
    channels = 3;
  else if (m.encoding == "bgr8")
    channels = 3, bgr = true;
  else if (m.encoding == "rgba8")
    channels = 4;
  else if (m.encoding == "bgra8")
    channels = 4, bgr = true;
  else
    throw InputError(source, field + ", encoding",
                     "colour image encoding '" + m.encoding + "' (rgb8, bgr8, rgba8, bgra8)");
  check_image_size(m, channels, source, field);
  RgbImage out;
  out.width_px = static_cast<int>(m.width);
  out.height_px = static_cast<int>(m.height);
  out.rgb.resize(static_cast<std::size_t>(m.width) * m.height * 3);
  for (std::size_t v = 0; v < m.height; ++v) {
    const std::uint8_t* row = m.data.data() + v * m.step;
    for (std::size_t u = 0; u < m.width; ++u) {
      const std::uint8_t* px = row + u * channels;
      std::uint8_t* o = out.rgb.data() + (v * m.width + u) * 3;
      o[0] = bgr ? px[2] : px[0];
      o[1] = px[1];
      o[2] = bgr ? px[0] : px[2];
    }
  }
  return out;
}

DepthImage to_depth_image(const ImageMsg& m, double depth_scale_16u, double depth_scale_32f,
                          const std::string& source, const std::string& field) {
  DepthImage out;
  const bool u16 = m.encoding == "16UC1" || m.encoding == "mono16";
  const bool f32 = m.encoding == "32FC1";
  if (!u16 && !f32)
    throw InputError(source, field + ", encoding",
                     "depth image encoding '" + m.encoding + "' (16UC1, mono16, 32FC1)");
  if (m.big_endian)
    throw InputError(source, field + ", is_bigendian", "big-endian depth images are not supported");
  check_image_size(m, u16 ? 2 : 4, source, field);
  out.width_px = static_cast<int>(m.width);
  out.height_px = static_cast<int>(m.height);
  out.depth_scale = u16 ? depth_scale_16u : depth_scale_32f;
  out.raw.resize(static_cast<std::size_t>(m.width) * m.height);
  for (std::size_t v = 0; v < m.height; ++v) {
    const std::uint8_t* row = m.data.data() + v * m.step;
    for (std::size_t u = 0; u < m.width; ++u) {
      std::uint16_t& o = out.raw[v * m.width + u];
      if (u16) {
        std::memcpy(&o, row + u * 2, 2);
      } else {
        float d;
        std::memcpy(&d, row + u * 4, 4);
        const double raw = std::isfinite(d) && d > 0.0f
                               ? std::round(static_cast<double>(d) * depth_scale_32f)
                               : 0.0;
        o = raw >= 65535.0
                ? 0
                : static_cast<std::uint16_t>(raw);  // beyond the 16-bit range: no reading
      }
    }
  }
  return out;
}

namespace {
// The message's PNG or JPEG (told apart by their signatures, as cv::imdecode did), colour as
// R, G, B.
DecodedImage decode_compressed(const CompressedImageMsg& m, const std::string& source,
                               const std::string& field) {
  const std::uint8_t* bytes = m.data.data();
  const std::size_t n = m.data.size();
  const bool png = is_png(bytes, n);
  if (png) check_png_structure(m.data, source + " (" + field + ")");
  DecodedImage img;
  std::string why = "neither a PNG nor a JPEG";
  try {
    if (png)
      img = decode_png(bytes, n, ChannelOrder::rgb);
    else if (is_jpeg(bytes, n))
      img = decode_jpeg(bytes, n, ChannelOrder::rgb);
  } catch (const CodecError& e) {
    img = DecodedImage{};
    why = e.what();
  }
  // Both decoders refuse an image over kMaxImageSidePx a side before decoding it (the reason is
  // in `why`).
  if (img.data.empty())
    throw InputError(
        source, field + ", data",
        "CompressedImage (format '" + m.format + "') does not decode as PNG/JPEG: " + why);
  return img;
}
}  // namespace

RgbImage to_rgb_image(const CompressedImageMsg& m, const std::string& source,
                      const std::string& field) {
  const DecodedImage img = decode_compressed(m, source, field);
  if (img.bit_depth != 8 || (img.channels != 3 && img.channels != 4))
    throw InputError(source, field + ", data", "compressed colour image is not 8-bit RGB/RGBA");
  RgbImage out;
  out.width_px = img.width_px;
  out.height_px = img.height_px;
  const std::size_t n_px = static_cast<std::size_t>(img.width_px) * img.height_px;
  out.rgb.resize(n_px * 3);
  const std::size_t ch = static_cast<std::size_t>(img.channels);
  for (std::size_t i = 0; i < n_px; ++i)
    std::memcpy(out.rgb.data() + 3 * i, img.data.data() + ch * i, 3);  // alpha dropped
  return out;
}

DepthImage to_depth_image(const CompressedImageMsg& m, double depth_scale_16u,
                          const std::string& source, const std::string& field) {
  const DecodedImage img = decode_compressed(m, source, field);
  if (img.bit_depth != 16 || img.channels != 1)
    throw InputError(source, field + ", data",
                     "compressed depth image is not a 16-bit single-channel PNG");
  DepthImage out;
  out.width_px = img.width_px;
  out.height_px = img.height_px;
  out.depth_scale = depth_scale_16u;
  out.raw = samples16(img);
  return out;
}

}  // namespace tasc
