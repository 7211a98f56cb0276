// CDR decoder (decode_cdr, lib/tasc/bag). Input: a message type name, a newline, then the payload
// (encapsulation header included). Unknown types and payloads that do not fit are rejected; a
// decoded message must also convert to its typed view and, for images, to our image types.
#include <cstring>

#include "fuzz_support.hpp"
#include "tasc/bag/cdr.hpp"
#include "tasc/bag/ros_messages.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::uint8_t* nl = static_cast<const std::uint8_t*>(std::memchr(data, '\n', size));
  if (!nl) return 0;
  const std::string type(reinterpret_cast<const char*>(data), static_cast<std::size_t>(nl - data));
  if (!tasc::has_message_definition(type)) return 0;
  const std::uint8_t* payload = nl + 1;
  const std::size_t n = size - static_cast<std::size_t>(payload - data);
  tasc::MsgValue v;
  try {
    v = tasc::decode_cdr(type, payload, n);
  } catch (const tasc::CdrError&) {
    return 0;  // rejected: the documented outcome for a payload that does not fit
  }
  (void)tasc::to_text(v);
  tasc::fuzz::expect_clean([&] {
    const std::string t = tasc::normalise_type_name(type);
    if (t == "sensor_msgs/msg/Image") {
      const tasc::ImageMsg img = tasc::to_image(v);
      try {
        (void)tasc::to_rgb_image(img, "fuzz", "image");
      } catch (const tasc::InputError&) {
      }
      (void)tasc::to_depth_image(img, 1000.0, 1000.0, "fuzz", "image");
    } else if (t == "sensor_msgs/msg/CompressedImage") {
      (void)tasc::to_rgb_image(tasc::to_compressed_image(v), "fuzz", "image");
    } else if (t == "sensor_msgs/msg/CameraInfo") {
      (void)tasc::to_camera_info(v);
    } else if (t == "sensor_msgs/msg/JointState") {
      (void)tasc::to_joint_state(v);
    } else if (t == "sensor_msgs/msg/Joy") {
      (void)tasc::to_joy(v);
    } else if (t == "geometry_msgs/msg/TwistStamped") {
      (void)tasc::to_twist_stamped(v);
    } else if (t == "geometry_msgs/msg/PoseStamped") {
      (void)tasc::to_pose_stamped(v);
    } else if (t == "tf2_msgs/msg/TFMessage") {
      (void)tasc::to_tf_message(v);
    }
  });
  return 0;
}
