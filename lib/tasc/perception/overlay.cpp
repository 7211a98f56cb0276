// write_grounding_overlay: the RGB with each object tinted, its 3-D box drawn and labelled
// (OpenCV).
#include <algorithm>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/perception/box_projection.hpp"
#include "tasc/perception/grounding.hpp"
#include "tasc/scene/image_codec.hpp"
#include "tasc/scene/point_cloud.hpp"

namespace tasc {

namespace perception_detail {

BoxCorners box_corners_px(const GroundedObject& g, const Pose& world_from_cam,
                          const CameraModel& camera) {
  const Pose cam_from_world = world_from_cam.inverse();
  BoxCorners out;
  for (int k = 0; k < 8; ++k) {
    Eigen::Vector3d p = g.centre_world;
    for (int i = 0; i < 3; ++i)
      p += ((k >> i) & 1 ? 0.5 : -0.5) * g.extents_m(i) * g.axes_world.col(i);
    const Eigen::Vector3d p_cam = cam_from_world * p;
    if (p_cam.z() >= kMinProjectedDepthM)
      out[static_cast<std::size_t>(k)] = project_to_pixel(camera, p_cam);
  }
  return out;
}

const std::array<std::pair<int, int>, 12>& box_edges() {
  static const std::array<std::pair<int, int>, 12> edges = [] {
    std::array<std::pair<int, int>, 12> e{};
    std::size_t n = 0;
    for (int i = 0; i < 8; ++i)
      for (int bit = 1; bit < 8; bit <<= 1)
        if (!(i & bit)) e[n++] = {i, i | bit};
    return e;
  }();
  return edges;
}

}  // namespace perception_detail

void write_grounding_overlay(const Scene& scene, const GroundingResult& result,
                             const std::filesystem::path& png_path) {
  const int W = scene.rgb.width_px, H = scene.rgb.height_px;
  if (W <= 0 || H <= 0 || scene.rgb.rgb.size() != static_cast<std::size_t>(W) * H * 3)
    throw InputError(scene.id, "rgb", "an RGB image is needed for the overlay");
  cv::Mat img(H, W, CV_8UC3);
  for (int i = 0; i < W * H; ++i) {  // RGB in memory -> BGR for OpenCV
    img.data[3 * i + 0] = scene.rgb.rgb[3 * static_cast<std::size_t>(i) + 2];
    img.data[3 * i + 1] = scene.rgb.rgb[3 * static_cast<std::size_t>(i) + 1];
    img.data[3 * i + 2] = scene.rgb.rgb[3 * static_cast<std::size_t>(i) + 0];
  }
  static const cv::Scalar kPalette[] = {{0, 0, 255},   {0, 200, 0},   {255, 0, 0},   {0, 220, 220},
                                        {220, 0, 220}, {220, 220, 0}, {0, 128, 255}, {255, 0, 128},
                                        {128, 255, 0}, {128, 0, 255}, {0, 255, 128}, {255, 128, 0}};
  constexpr std::size_t kColours = sizeof(kPalette) / sizeof(kPalette[0]);
  for (std::size_t k = 0; k < result.objects.size(); ++k) {
    const GroundedObject& g = result.objects[k];
    const cv::Scalar& c = kPalette[k % kColours];
    for (std::uint32_t px : g.pixels) {
      if (px >= static_cast<std::uint32_t>(W * H)) continue;
      cv::Vec3b& p = img.at<cv::Vec3b>(static_cast<int>(px) / W, static_cast<int>(px) % W);
      for (int ch = 0; ch < 3; ++ch) p[ch] = static_cast<std::uint8_t>(0.45 * p[ch] + 0.55 * c[ch]);
    }
    const cv::Point p0(static_cast<int>(g.box_px(0)), static_cast<int>(g.box_px(1)));
    // The 3-D box (centre, axes, extents), so a box longer than its object shows.
    const perception_detail::BoxCorners corner =
        perception_detail::box_corners_px(g, result.world_from_cam, scene.camera);
    const auto at = [](const Eigen::Vector2d& q) {
      // cv::line clips to the image; a corner near the camera plane projects far out.
      constexpr double kFarPx = 1e6;
      return cv::Point(cvRound(std::clamp(q.x(), -kFarPx, kFarPx)),
                       cvRound(std::clamp(q.y(), -kFarPx, kFarPx)));
    };
    for (const auto& [i, j] : perception_detail::box_edges()) {
      const auto& a = corner[static_cast<std::size_t>(i)];
      const auto& b = corner[static_cast<std::size_t>(j)];
      if (a && b) cv::line(img, at(*a), at(*b), c, 1, cv::LINE_8);
    }
    cv::putText(img, g.label, cv::Point(p0.x, std::max(10, p0.y - 3)), cv::FONT_HERSHEY_SIMPLEX,
                0.4, c, 1, cv::LINE_AA);
  }
  std::vector<std::uint8_t> png;
  try {
    png = encode_png(ImageView{img.data, img.cols, img.rows, 3, 8, img.step[0], ChannelOrder::bgr});
  } catch (const CodecError& e) {
    throw OutputError(png_path.string(), std::string("PNG encoding failed: ") + e.what());
  }
  write_file_atomically(
      png_path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()), true);
}

}  // namespace tasc
