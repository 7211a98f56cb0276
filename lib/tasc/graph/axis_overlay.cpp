#include "tasc/graph/axis_overlay.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "tasc/core/error.hpp"
#include "tasc/scene/image_codec.hpp"

namespace tasc {

namespace {

// Orthographic view: picks two world coordinates for the image's right and up directions.
struct View {
  int right, up;  // world coordinate indices
  double right_sign, up_sign;
  const char* title;
};

const cv::Scalar kAxisColour[3] = {cv::Scalar(40, 40, 230), cv::Scalar(40, 180, 40),
                                   cv::Scalar(230, 90, 30)};  // BGR: red, green, blue
const cv::Scalar kObjectColour[2] = {cv::Scalar(120, 120, 120), cv::Scalar(70, 160, 200)};

void draw_panel(cv::Mat& panel, const View& view, const OverlayObject* objs[2],
                const AxisOverlayOptions& o) {
  panel.setTo(cv::Scalar(255, 255, 255));
  // Bounds over points, centres and arrow tips.
  double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
  auto extend = [&](const Eigen::Vector3d& p) {
    const double x = view.right_sign * p(view.right), y = view.up_sign * p(view.up);
    lo[0] = std::min(lo[0], x);
    hi[0] = std::max(hi[0], x);
    lo[1] = std::min(lo[1], y);
    hi[1] = std::max(hi[1], y);
  };
  std::vector<double> arrow_len(2);
  for (int k = 0; k < 2; ++k) {
    const OverlayObject& ob = *objs[k];
    arrow_len[static_cast<std::size_t>(k)] = std::max(0.03, 0.6 * ob.extents_m.maxCoeff());
    extend(ob.centre_world);
    for (int a = 0; a < 3; ++a)
      extend(ob.centre_world + arrow_len[static_cast<std::size_t>(k)] * ob.axes_world.col(a));
    const Eigen::Index n = ob.points_world.cols();
    const Eigen::Index stride = std::max<Eigen::Index>(1, n / o.max_points);
    for (Eigen::Index i = 0; i < n; i += stride)
      if (ob.points_world.col(i).allFinite()) extend(ob.points_world.col(i));
  }
  const double span = std::max({hi[0] - lo[0], hi[1] - lo[1], 0.05});
  const double scale = (1.0 - 2.0 * o.margin) * o.panel_px / span;
  const double cx = 0.5 * (lo[0] + hi[0]), cy = 0.5 * (lo[1] + hi[1]);
  auto px = [&](const Eigen::Vector3d& p) {
    const double x = view.right_sign * p(view.right), y = view.up_sign * p(view.up);
    return cv::Point(static_cast<int>(std::lround(0.5 * o.panel_px + (x - cx) * scale)),
                     static_cast<int>(std::lround(0.5 * o.panel_px - (y - cy) * scale)));
  };
  for (int k = 0; k < 2; ++k) {
    const OverlayObject& ob = *objs[k];
    const Eigen::Index n = ob.points_world.cols();
    const Eigen::Index stride = std::max<Eigen::Index>(1, n / o.max_points);
    for (Eigen::Index i = 0; i < n; i += stride) {
      if (!ob.points_world.col(i).allFinite()) continue;
      cv::circle(panel, px(ob.points_world.col(i)), 1, kObjectColour[k], cv::FILLED, cv::LINE_8);
    }
  }
  for (int k = 0; k < 2; ++k) {
    const OverlayObject& ob = *objs[k];
    const cv::Point c = px(ob.centre_world);
    for (int a = 0; a < 3; ++a) {
      const cv::Point tip =
          px(ob.centre_world + arrow_len[static_cast<std::size_t>(k)] * ob.axes_world.col(a));
      cv::arrowedLine(panel, c, tip, kAxisColour[a], 3, cv::LINE_AA, 0, 0.15);
      cv::putText(panel, std::to_string(a), tip + cv::Point(4, -4), cv::FONT_HERSHEY_SIMPLEX, 0.7,
                  kAxisColour[a], 2, cv::LINE_AA);
    }
    cv::putText(panel, ob.name, c + cv::Point(-20, 28), cv::FONT_HERSHEY_SIMPLEX, 0.6,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  }
  cv::putText(panel, view.title, cv::Point(10, 24), cv::FONT_HERSHEY_SIMPLEX, 0.7,
              cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
}

}  // namespace

std::string render_axis_overlay_png(const OverlayObject& actor, const OverlayObject& target,
                                    const AxisOverlayOptions& o) {
  if (o.panel_px < 64 || o.panel_px > 4096)
    throw Error("internal: overlay panel size out of range");
  const OverlayObject* objs[2] = {&actor, &target};
  cv::Mat image(o.panel_px, 2 * o.panel_px, CV_8UC3);
  cv::Mat top = image(cv::Rect(0, 0, o.panel_px, o.panel_px));
  cv::Mat front = image(cv::Rect(o.panel_px, 0, o.panel_px, o.panel_px));
  // Top: looking down, world x to the right, y up in the image. Front: looking along +y
  // (from the robot's side of the table toward it is -y; we use +y so x stays to the right).
  draw_panel(top, View{0, 1, 1.0, 1.0, "top (x right, y up)"}, objs, o);
  draw_panel(front, View{0, 2, 1.0, 1.0, "front (x right, z up)"}, objs, o);
  cv::line(image, cv::Point(o.panel_px, 0), cv::Point(o.panel_px, o.panel_px - 1),
           cv::Scalar(0, 0, 0), 1);
  const std::vector<std::uint8_t> png = encode_png(
      ImageView{image.data, image.cols, image.rows, 3, 8, image.step[0], ChannelOrder::bgr});
  return std::string(png.begin(), png.end());
}

}  // namespace tasc
