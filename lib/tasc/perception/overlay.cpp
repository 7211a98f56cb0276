// write_grounding_overlay: the RGB with each object tinted, boxed and labelled (OpenCV).
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/perception/grounding.hpp"

namespace tasc {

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
    const cv::Point p1(static_cast<int>(g.box_px(2)), static_cast<int>(g.box_px(3)));
    cv::rectangle(img, p0, p1, c, 1);
    cv::putText(img, g.label, cv::Point(p0.x, std::max(10, p0.y - 3)), cv::FONT_HERSHEY_SIMPLEX,
                0.4, c, 1, cv::LINE_AA);
  }
  std::vector<std::uint8_t> png;
  if (!cv::imencode(".png", img, png)) throw OutputError(png_path.string(), "PNG encoding failed");
  write_file_atomically(
      png_path, std::string_view(reinterpret_cast<const char*>(png.data()), png.size()), true);
}

}  // namespace tasc
