// Depth -> point cloud: exact back-projection on an analytic plane, validity rules, frames, PLY.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "scene/scene_fixture.hpp"
#include "support/test_support.hpp"
#include "tasc/core/cpu_features.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/rng.hpp"
#include "tasc/geometry/so3.hpp"
#include "tasc/scene/point_cloud.hpp"

using tasc::CameraModel;
using tasc::DepthImage;
using tasc::PointCloud;

namespace {

// A 4 x 4 depth image of an exact plane. With raw depth k(u, v) = L / (m + u + v) (an integer,
// L = lcm(10..16) = 240240, m = 10) and S units per metre, 1/z = (S/L) (m + u + v). Substituting
// u = fx x / z + cx, v = fy y / z + cy gives the plane  (S/L) (fx x + fy y + (m + cx + cy) z) = 1.
struct ExactPlane {
  static constexpr int kW = 4, kH = 4, kM = 10;
  static constexpr long kL = 240240;
  static constexpr double kS = 10000.0;
  CameraModel cam;
  DepthImage depth;
  Eigen::Vector3d n;  // plane n . p = 1 in the camera frame
  ExactPlane() {
    cam.width_px = kW;
    cam.height_px = kH;
    cam.K << 5.0, 0.0, 1.7, 0.0, 6.0, 1.3, 0.0, 0.0, 1.0;
    cam.depth_scale = kS;
    depth.width_px = kW;
    depth.height_px = kH;
    depth.depth_scale = kS;
    for (int v = 0; v < kH; ++v)
      for (int u = 0; u < kW; ++u) {
        const long k = kL / (kM + u + v);
        EXPECT_EQ(k * (kM + u + v), kL);  // the construction is exact
        depth.raw.push_back(static_cast<std::uint16_t>(k));
      }
    n = (kS / kL) * Eigen::Vector3d(5.0, 6.0, kM + 1.7 + 1.3);
  }
};

}  // namespace

TEST(PointCloud, BackProjectionOfAnExactPlaneLiesOnItAndReprojectsToItsPixel) {
  const ExactPlane p;
  const PointCloud c = tasc::depth_to_cloud(p.depth, p.cam, nullptr);
  ASSERT_EQ(c.size(), 16u);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Eigen::Vector3d pt = c.points.col(static_cast<Eigen::Index>(i));
    const int u = static_cast<int>(c.pixel_index[i] % 4),
              v = static_cast<int>(c.pixel_index[i] / 4);
    EXPECT_NEAR((p.n.dot(pt) - 1.0) / p.n.norm(), 0.0, 1e-9) << "pixel " << u << "," << v;
    // Reprojection written out by hand: u = fx x / z + cx, v = fy y / z + cy.
    EXPECT_NEAR(5.0 * pt.x() / pt.z() + 1.7, u, 1e-9);
    EXPECT_NEAR(6.0 * pt.y() / pt.z() + 1.3, v, 1e-9);
    EXPECT_DOUBLE_EQ(pt.z(), p.depth.raw[c.pixel_index[i]] / ExactPlane::kS);
    const Eigen::Vector2d uv = tasc::project_to_pixel(p.cam, pt);
    EXPECT_NEAR(uv.x(), u, 1e-9);
    EXPECT_NEAR(uv.y(), v, 1e-9);
  }
}

TEST(PointCloud, PixelCentresAreAtIntegerCoordinates) {
  // The principal-point pixel itself maps onto the optical axis.
  CameraModel cam;
  cam.width_px = 11;
  cam.height_px = 7;
  cam.K << 100.0, 0.0, 5.0, 0.0, 90.0, 3.0, 0.0, 0.0, 1.0;
  const Eigen::Vector3d p = tasc::back_project(cam, 5.0, 3.0, 2.0);
  EXPECT_EQ(p, Eigen::Vector3d(0.0, 0.0, 2.0));
  const Eigen::Vector3d q = tasc::back_project(cam, 10.0, 0.0, 2.0);
  EXPECT_DOUBLE_EQ(q.x(), (10.0 - 5.0) * 2.0 / 100.0);
  EXPECT_DOUBLE_EQ(q.y(), (0.0 - 3.0) * 2.0 / 90.0);
}

TEST(PointCloud, InvalidPixelsAreDroppedOrNaN) {
  ExactPlane p;            // depths 1.5015 .. 2.4024 m
  p.depth.raw[0] = 0;      // no reading
  p.depth.raw[5] = 30000;  // 3.0 m, beyond max
  p.depth.raw[6] = 5000;   // 0.5 m, below min
  tasc::DepthToCloudOptions o;
  o.min_depth_m = 1.0;
  o.max_depth_m = 2.5;
  const PointCloud c = tasc::depth_to_cloud(p.depth, p.cam, nullptr, o);
  ASSERT_EQ(c.size(), 13u);
  for (std::uint32_t idx : c.pixel_index) EXPECT_TRUE(idx != 0 && idx != 5 && idx != 6);
  EXPECT_TRUE(c.points.allFinite());
  o.organized = true;
  const PointCloud g = tasc::depth_to_cloud(p.depth, p.cam, nullptr, o);
  ASSERT_EQ(g.size(), 16u);
  EXPECT_TRUE(g.organized);
  for (std::size_t i = 0; i < 16; ++i) {
    EXPECT_EQ(g.pixel_index[i], i);
    const bool bad = i == 0 || i == 5 || i == 6;
    EXPECT_EQ(std::isnan(g.points(0, static_cast<Eigen::Index>(i))), bad) << i;
  }
  const tasc::DepthStats s = tasc::depth_stats(p.depth, o);
  EXPECT_EQ(s.valid_px, 13u);
  EXPECT_DOUBLE_EQ(s.max_depth_m, (240240.0 / 11) / 10000.0);  // pixel (1,0): m + 1 = 11
  EXPECT_DOUBLE_EQ(s.min_depth_m, (240240.0 / 16) / 10000.0);
}

TEST(PointCloud, OrganizedValidityIsTheRuleOnEveryRawValue) {
  // Every raw value 0 .. 65535 once (a 256 x 256 image), with scales and ranges whose bounds fall
  // between, on and next to raw values: an organized point is NaN exactly when the rule
  // (raw != 0, min_depth_m <= raw / scale <= max_depth_m) fails for its reading, computed here
  // per reading; its colour is its pixel's.
  CameraModel cam;
  cam.width_px = cam.height_px = 256;
  cam.K << 300.0, 0.0, 128.0, 0.0, 300.0, 128.0, 0.0, 0.0, 1.0;
  DepthImage depth;
  depth.width_px = depth.height_px = 256;
  depth.raw.resize(65536);
  for (std::size_t i = 0; i < depth.raw.size(); ++i)
    depth.raw[i] = static_cast<std::uint16_t>((i * 40503u) % 65536u);  // a permutation
  tasc::RgbImage rgb;
  rgb.width_px = rgb.height_px = 256;
  rgb.rgb.resize(3 * 65536);
  for (std::size_t i = 0; i < rgb.rgb.size(); ++i) rgb.rgb[i] = static_cast<std::uint8_t>(i * 7);
  const struct {
    double scale, min_m, max_m;
  } cases[] = {{1000.0, 0.5, 2.5},   {1000.0, 0.0, 10.0},        {4000.0, 0.1, 16.0},
               {999.7, 0.3001, 3.3}, {1.0 / 0.000125, 0.0, 0.0}, {3.0, 0.1, 0.1 + 1.0 / 3.0},
               {1000.0, 70.0, 80.0}, {1000.0, 0.0, 65.535}};
  for (const auto& k : cases) {
    depth.depth_scale = k.scale;
    tasc::DepthToCloudOptions o;
    o.min_depth_m = k.min_m;
    o.max_depth_m = k.max_m;
    o.organized = true;
    std::size_t valid = 0;
    for (const bool avx2 : {true, false}) {  // (the organized rows have an AVX2 copy)
      tasc::cpu::avx2_allowed() = avx2;
      const PointCloud g = tasc::depth_to_cloud(depth, cam, &rgb, o);
      tasc::cpu::avx2_allowed() = true;
      ASSERT_EQ(g.size(), 65536u);
      std::size_t mismatched = 0;
      valid = 0;
      for (std::size_t i = 0; i < 65536; ++i) {
        const double z = depth.raw[i] / k.scale;
        const bool ok = depth.raw[i] != 0 && z >= k.min_m && z <= k.max_m;
        valid += ok ? 1 : 0;
        const double zi = g.points(2, static_cast<Eigen::Index>(i));
        if (ok ? !(zi == z) : !std::isnan(zi)) ++mismatched;
        if (g.pixel_index[i] != i) ++mismatched;
        for (int c = 0; c < 3; ++c)
          if (g.rgb(c, static_cast<Eigen::Index>(i)) !=
              rgb.rgb[3 * i + static_cast<std::size_t>(c)])
            ++mismatched;
      }
      EXPECT_EQ(mismatched, 0u) << k.scale << " " << k.min_m << " " << k.max_m << " avx2 allowed "
                                << avx2;
    }
    o.organized = false;  // the other path counts the same readings
    EXPECT_EQ(tasc::depth_to_cloud(depth, cam, &rgb, o).size(), valid) << k.scale;
  }
}

TEST(PointCloud, EveryPointIsBackProjectOfItsPixelBitForBit) {
  // depth_to_cloud computes the normalized coordinates per row and column; back_project, per
  // pixel, is the definition. Without skew and with one.
  for (double skew : {0.0, 0.37}) {
    ExactPlane p;
    p.cam.K(0, 1) = skew;
    tasc::DepthToCloudOptions o;
    o.min_depth_m = 0.0;
    o.max_depth_m = 10.0;
    o.organized = true;
    const PointCloud g = tasc::depth_to_cloud(p.depth, p.cam, nullptr, o);
    for (int v = 0; v < ExactPlane::kH; ++v)
      for (int u = 0; u < ExactPlane::kW; ++u) {
        const std::size_t i = static_cast<std::size_t>(v * ExactPlane::kW + u);
        const Eigen::Vector3d q =
            tasc::back_project(p.cam, u, v, p.depth.raw[i] / p.depth.depth_scale);
        for (int c = 0; c < 3; ++c)
          EXPECT_EQ(g.points(c, static_cast<Eigen::Index>(i)), q(c))
              << "skew " << skew << " pixel " << u << "," << v;
      }
  }
}

TEST(PointCloud, OrganizedPointsAreBackProjectOrNaNOnBothPaths) {
  // The organized rows 4 pixels per AVX2 step and the scalar loop against back_project per pixel
  // and the validity rule per reading: widths that are no multiple of 4, readings on and next to
  // the range's bounds, 0 and 65535, skew and none; every coordinate bit for bit (NaN: all
  // three).
  tasc::Rng rng(1218);
  for (int trial = 0; trial < 60; ++trial) {
    CameraModel cam;
    cam.width_px = static_cast<int>(rng.uniform_int(1, 37));
    cam.height_px = static_cast<int>(rng.uniform_int(1, 9));
    const double skew = trial % 3 == 0 ? rng.uniform(-0.5, 0.5) : 0.0;
    cam.K << rng.uniform(200.0, 900.0), skew, rng.uniform(0.0, 40.0), 0.0,
        rng.uniform(200.0, 900.0), rng.uniform(0.0, 10.0), 0.0, 0.0, 1.0;
    DepthImage depth;
    depth.width_px = cam.width_px;
    depth.height_px = cam.height_px;
    depth.depth_scale = trial % 2 == 0 ? 1000.0 : rng.uniform(100.0, 8000.0);
    tasc::DepthToCloudOptions o;
    o.min_depth_m = rng.uniform(0.0, 1.0);
    o.max_depth_m = o.min_depth_m + rng.uniform(0.0, 6.0);
    o.organized = true;
    const auto raw_at = [&](double z_m) {  // a reading near depth z_m, clamped to 16 bits
      return static_cast<std::uint16_t>(
          std::clamp(std::lround(z_m * depth.depth_scale), 0L, 65535L));
    };
    for (int i = 0; i < cam.width_px * cam.height_px; ++i) {
      const int pick = static_cast<int>(rng.uniform_int(0, 7));
      const std::uint16_t raw =
          pick == 0   ? 0
          : pick == 1 ? 65535
          : pick == 2 ? static_cast<std::uint16_t>(raw_at(o.min_depth_m) + rng.uniform_int(-1, 1))
          : pick == 3 ? static_cast<std::uint16_t>(raw_at(o.max_depth_m) + rng.uniform_int(-1, 1))
                      : static_cast<std::uint16_t>(rng.uniform_int(1, 12000));
      depth.raw.push_back(raw);
    }
    for (const bool avx2 : {true, false}) {
      tasc::cpu::avx2_allowed() = avx2;
      const PointCloud g = tasc::depth_to_cloud(depth, cam, nullptr, o);
      tasc::cpu::avx2_allowed() = true;
      ASSERT_EQ(g.size(), depth.raw.size());
      for (int v = 0; v < cam.height_px; ++v)
        for (int u = 0; u < cam.width_px; ++u) {
          const auto i = static_cast<std::size_t>(v * cam.width_px + u);
          const double z = depth.raw[i] / depth.depth_scale;
          const bool ok = depth.raw[i] != 0 && z >= o.min_depth_m && z <= o.max_depth_m;
          const Eigen::Vector3d q = tasc::back_project(cam, u, v, z);
          for (int c = 0; c < 3; ++c) {
            const double got = g.points(c, static_cast<Eigen::Index>(i));
            if (ok)
              ASSERT_EQ(got, q(c)) << "trial " << trial << " pixel " << u << "," << v
                                   << " coordinate " << c << " avx2 allowed " << avx2;
            else
              ASSERT_TRUE(std::isnan(got))
                  << "trial " << trial << " pixel " << u << "," << v << " avx2 allowed " << avx2;
          }
        }
    }
  }
}

TEST(PointCloud, ColoursFollowTheirPixels) {
  const tasc::Scene s = tasc::test::make_valid_scene();
  const PointCloud c = tasc::depth_to_cloud(s);
  ASSERT_TRUE(c.has_rgb());
  EXPECT_EQ(c.size(), 32u * 24u - 6u);  // the fixture's 3 x 2 hole
  for (std::size_t i = 0; i < c.size(); i += 37) {
    const std::uint32_t px = c.pixel_index[i];
    for (int k = 0; k < 3; ++k)
      EXPECT_EQ(c.rgb(k, static_cast<Eigen::Index>(i)), s.rgb.rgb[3 * px + k]);
  }
}

TEST(PointCloud, WorldCloudIsTheCameraCloudMovedByWorldFromCam) {
  const tasc::Scene s = tasc::test::make_valid_scene();
  tasc::DepthToCloudOptions o;
  const PointCloud cam = tasc::depth_to_cloud(s, o);
  o.frame = tasc::CloudFrame::kWorld;
  const PointCloud world = tasc::depth_to_cloud(s, o);
  EXPECT_EQ(world.frame, "world");
  ASSERT_EQ(world.size(), cam.size());
  const Eigen::Matrix4d T = s.camera.world_from_cam->matrix();
  for (Eigen::Index i = 0; i < cam.points.cols(); ++i) {
    const Eigen::Vector4d ph(cam.points(0, i), cam.points(1, i), cam.points(2, i), 1.0);
    EXPECT_LT((world.points.col(i) - (T * ph).head<3>()).norm(), 1e-12);
  }
  // Without a camera pose a world cloud is an input error naming the scene.
  tasc::Scene nopose = s;
  nopose.camera.world_from_cam.reset();
  nopose.folder = "/some/scene";
  try {
    tasc::depth_to_cloud(nopose, o);
    FAIL() << "expected InputError";
  } catch (const tasc::InputError& e) {
    EXPECT_EQ(e.source(), "/some/scene");
    EXPECT_EQ(e.field(), "camera/world_from_cam");
  }
}

TEST(PointCloud, PlyIsBinaryLittleEndianWithAllPoints) {
  tasc::test::TempDir tmp;
  const ExactPlane p;
  const PointCloud c = tasc::depth_to_cloud(p.depth, p.cam, nullptr);
  tasc::write_ply(c, tmp / "out" / "c.ply");
  const std::string bytes = tasc::test::slurp(tmp / "out" / "c.ply");
  const std::size_t end = bytes.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  const std::string header = bytes.substr(0, end);
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("element vertex 16"), std::string::npos);
  // Payload: 16 points of 3 float32 each, in cloud order.
  const std::size_t body = end + std::strlen("end_header\n");
  ASSERT_EQ(bytes.size() - body, 16u * 12u);
  for (int i = 0; i < 16; ++i) {
    float xyz[3];
    std::memcpy(xyz, bytes.data() + body + 12 * i, 12);
    for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(xyz[k], static_cast<float>(c.points(k, i)));
  }
  // Only the final file is left.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(tmp / "out"))
    files += e.is_regular_file();
  EXPECT_EQ(files, 1);
}

TEST(PointCloud, OrganizedPlyKeepsTheGrid) {
  // PCL's organized PLY: the valid points as vertices plus a range_grid element with one entry
  // per pixel (count 1 + vertex index, or count 0 for an invalid pixel).
  tasc::test::TempDir tmp;
  ExactPlane p;
  p.depth.raw[3] = 0;
  tasc::DepthToCloudOptions o;
  o.organized = true;
  const PointCloud c = tasc::depth_to_cloud(p.depth, p.cam, nullptr, o);
  tasc::write_ply(c, tmp / "g.ply");
  const std::string bytes = tasc::test::slurp(tmp / "g.ply");
  const std::size_t end = bytes.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  const std::string header = bytes.substr(0, end);
  EXPECT_NE(header.find("obj_info num_cols 4\n"), std::string::npos);
  EXPECT_NE(header.find("obj_info num_rows 4\n"), std::string::npos);
  EXPECT_NE(header.find("element vertex 15\n"), std::string::npos);
  EXPECT_NE(header.find("element range_grid 16\n"), std::string::npos);
  const std::size_t body = end + std::strlen("end_header\n");
  // 15 vertices of 12 bytes, then 15 grid entries of 1 + 4 bytes and one of 1 byte.
  ASSERT_EQ(bytes.size() - body, 15u * 12u + 15u * 5u + 1u);
  float xyz[3];
  std::memcpy(xyz, bytes.data() + body + 12 * 3, 12);  // vertex 3 = pixel 4 (pixel 3 is invalid)
  EXPECT_FLOAT_EQ(xyz[2], static_cast<float>(c.points(2, 4)));
  EXPECT_EQ(bytes[body + 180 + 3 * 5], 0);  // pixel 3: no vertex
}
