#pragma once
// The ROS 2 message types the bag export reads, as plain structs decoded from CDR, and their
// conversions to the scene module's images. Units as in ROS: metres, radians, seconds
// (stamp_ns = sec * 1e9 + nanosec).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "tasc/bag/bag_reader.hpp"
#include "tasc/bag/cdr.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc {

// Decodes a message of a known type (cdr serialisation). InputError(file, "topic 't', message
// i[.field]", problem) for an unsupported serialisation, an unknown type or a payload that does not
// fit.
MsgValue decode_bag_message(const BagMessage& m);

struct RosHeader {
  std::int64_t stamp_ns = 0;
  std::string frame_id;
};

struct ImageMsg {
  RosHeader header;
  std::uint32_t width = 0, height = 0, step = 0;
  std::string encoding;
  bool big_endian = false;
  std::vector<std::uint8_t> data;
};
struct CompressedImageMsg {
  RosHeader header;
  std::string format;  // "png", "jpeg", "rgb8; jpeg compressed bgr8", ...
  std::vector<std::uint8_t> data;
};
struct CameraInfoMsg {
  RosHeader header;
  std::uint32_t width = 0, height = 0;
  std::string distortion_model;
  std::vector<double> d;
  Eigen::Matrix3d K = Eigen::Matrix3d::Zero();
};
struct JointStateMsg {
  RosHeader header;
  std::vector<std::string> name;
  std::vector<double> position, velocity, effort;
};
struct JoyMsg {
  RosHeader header;
  std::vector<float> axes;
  std::vector<std::int32_t> buttons;
};
struct TwistStampedMsg {
  RosHeader header;
  Eigen::Vector3d linear = Eigen::Vector3d::Zero(), angular = Eigen::Vector3d::Zero();
};
struct PoseStampedMsg {
  RosHeader header;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
};
struct TransformStampedMsg {
  RosHeader header;  // frame_id = parent
  std::string child_frame_id;
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
};

// From decoded values of the matching type (the decoder guarantees the fields).
ImageMsg to_image(const MsgValue& v);
CompressedImageMsg to_compressed_image(const MsgValue& v);
CameraInfoMsg to_camera_info(const MsgValue& v);
JointStateMsg to_joint_state(const MsgValue& v);
JoyMsg to_joy(const MsgValue& v);
TwistStampedMsg to_twist_stamped(const MsgValue& v);
PoseStampedMsg to_pose_stamped(const MsgValue& v);
std::vector<TransformStampedMsg> to_tf_message(const MsgValue& v);

// Image conversions. Colour: rgb8, bgr8 (and rgba8/bgra8, alpha dropped). Depth: 16UC1 / mono16
// (raw units kept, depth_scale = `depth_scale_16u`, RealSense: 1000 per metre) or 32FC1 metres
// (rounded to 1/`depth_scale_32f` m; NaN, Inf, <= 0 become 0 = no reading). InputError(source,
// field, ...) on an unsupported encoding, a step or data size that does not match, a big-endian
// 16-bit image on this little-endian host.
RgbImage to_rgb_image(const ImageMsg& m, const std::string& source, const std::string& field);
DepthImage to_depth_image(const ImageMsg& m, double depth_scale_16u, double depth_scale_32f,
                          const std::string& source, const std::string& field);
// CompressedImage (PNG or JPEG through OpenCV; colour only, or 16-bit PNG depth).
RgbImage to_rgb_image(const CompressedImageMsg& m, const std::string& source,
                      const std::string& field);
DepthImage to_depth_image(const CompressedImageMsg& m, double depth_scale_16u,
                          const std::string& source, const std::string& field);

}  // namespace tasc
