// Built-in ROS 2 message definitions (Humble; the fields the rosbag2 sqlite3 storage cannot carry).
// Text as in the .msg files (comments dropped); each set starts with its main type and adds the
// nested types in "MSG:" sections, exactly the layout of an MCAP ros2msg schema.
#include "tasc/bag/message_definitions.hpp"

namespace tasc {
namespace {

constexpr const char* kSep =
    "================================================================================\n";

const char* kTime = "int32 sec\nuint32 nanosec\n";
const char* kHeader = "builtin_interfaces/Time stamp\nstring frame_id\n";
const char* kVector3 = "float64 x\nfloat64 y\nfloat64 z\n";
const char* kQuaternion = "float64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";
const char* kTwist = "Vector3 linear\nVector3 angular\n";
const char* kPose = "Point position\nQuaternion orientation\n";
const char* kTransform = "Vector3 translation\nQuaternion rotation\n";
const char* kBasicTypes =
    "bool bool_value\nbyte byte_value\nchar char_value\nfloat32 float32_value\nfloat64 "
    "float64_value\n"
    "int8 int8_value\nuint8 uint8_value\nint16 int16_value\nuint16 uint16_value\nint32 "
    "int32_value\n"
    "uint32 uint32_value\nint64 int64_value\nuint64 uint64_value\n";

std::string section(const char* type, const char* text) {
  return std::string(kSep) + "MSG: " + type + "\n" + text;
}

}  // namespace

const std::vector<BuiltinDefinition>& builtin_message_definitions() {
  static const std::vector<BuiltinDefinition> defs = [] {
    const std::string header =
        section("std_msgs/Header", kHeader) + section("builtin_interfaces/Time", kTime);
    std::vector<BuiltinDefinition> d;
    d.push_back({"builtin_interfaces/msg/Time", kTime});
    d.push_back(
        {"std_msgs/msg/Header", std::string(kHeader) + section("builtin_interfaces/Time", kTime)});
    d.push_back({"std_msgs/msg/String", "string data\n"});
    d.push_back(
        {"rcl_interfaces/msg/Log",
         "byte DEBUG=10\nbyte INFO=20\nbyte WARN=30\nbyte ERROR=40\nbyte FATAL=50\n"
         "builtin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\nstring file\n"
         "string function\nuint32 line\n" +
             section("builtin_interfaces/Time", kTime)});
    d.push_back({"sensor_msgs/msg/Image",
                 "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\nuint8 "
                 "is_bigendian\n"
                 "uint32 step\nuint8[] data\n" +
                     header});
    d.push_back({"sensor_msgs/msg/CompressedImage",
                 "std_msgs/Header header\nstring format\nuint8[] data\n" + header});
    d.push_back({"sensor_msgs/msg/CameraInfo",
                 "std_msgs/Header header\nuint32 height\nuint32 width\nstring "
                 "distortion_model\nfloat64[] d\n"
                 "float64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\nuint32 binning_y\n"
                 "RegionOfInterest roi\n" +
                     header +
                     section("sensor_msgs/RegionOfInterest",
                             "uint32 x_offset\nuint32 y_offset\nuint32 height\nuint32 width\nbool "
                             "do_rectify\n")});
    d.push_back({"sensor_msgs/msg/JointState",
                 "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] "
                 "velocity\nfloat64[] effort\n" +
                     header});
    d.push_back({"sensor_msgs/msg/Joy",
                 "std_msgs/Header header\nfloat32[] axes\nint32[] buttons\n" + header});
    d.push_back({"geometry_msgs/msg/TwistStamped", "std_msgs/Header header\nTwist twist\n" +
                                                       header +
                                                       section("geometry_msgs/Twist", kTwist) +
                                                       section("geometry_msgs/Vector3", kVector3)});
    d.push_back(
        {"geometry_msgs/msg/PoseStamped", "std_msgs/Header header\nPose pose\n" + header +
                                              section("geometry_msgs/Pose", kPose) +
                                              section("geometry_msgs/Point", kVector3) +
                                              section("geometry_msgs/Quaternion", kQuaternion)});
    d.push_back(
        {"tf2_msgs/msg/TFMessage",
         "geometry_msgs/TransformStamped[] transforms\n" +
             section("geometry_msgs/TransformStamped",
                     "std_msgs/Header header\nstring child_frame_id\nTransform transform\n") +
             header + section("geometry_msgs/Transform", kTransform) +
             section("geometry_msgs/Vector3", kVector3) +
             section("geometry_msgs/Quaternion", kQuaternion)});
    d.push_back({"test_msgs/msg/BasicTypes", kBasicTypes});
    {
      std::string arrays;
      const char* prims[] = {"bool",  "byte",   "char",  "float32", "float64", "int8",   "uint8",
                             "int16", "uint16", "int32", "uint32",  "int64",   "uint64", "string"};
      for (const char* p : prims) arrays += std::string(p) + "[3] " + p + "_values\n";
      arrays +=
          "BasicTypes[3] basic_types_values\nConstants[3] constants_values\nDefaults[3] "
          "defaults_values\n";
      for (const char* p : prims) arrays += std::string(p) + "[3] " + p + "_values_default\n";
      arrays += "int32 alignment_check\n";
      d.push_back(
          {"test_msgs/msg/Arrays", arrays + section("test_msgs/BasicTypes", kBasicTypes) +
                                       section("test_msgs/Constants", "bool BOOL_CONST=true\n") +
                                       section("test_msgs/Defaults", kBasicTypes)});
    }
    return d;
  }();
  return defs;
}

}  // namespace tasc
