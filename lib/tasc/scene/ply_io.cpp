// PLY output through PCL (the only translation unit of the module that includes PCL).
#include <pcl/io/ply_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <system_error>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/scene/point_cloud.hpp"

namespace fs = std::filesystem;

namespace tasc {

namespace {

template <typename PointT>
void fill_grid(pcl::PointCloud<PointT>& out, const PointCloud& cloud) {
  if (cloud.organized) {
    out.width = static_cast<std::uint32_t>(cloud.width_px);
    out.height = static_cast<std::uint32_t>(cloud.height_px);
  } else {
    out.width = static_cast<std::uint32_t>(cloud.size());
    out.height = 1;
  }
  out.is_dense = !cloud.organized || cloud.points.allFinite();
}

template <typename PointT>
void save(const pcl::PointCloud<PointT>& pc, const fs::path& path) {
  if (path.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    if (ec) throw OutputError(path.parent_path().string(), "cannot create folder: " + ec.message());
  }
  const fs::path tmp = temporary_sibling(path);
  pcl::PLYWriter writer;
  int rc = -1;
  try {
    rc = writer.write(tmp.string(), pc, /*binary=*/true, /*use_camera=*/false);
  } catch (const std::exception& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw OutputError(path.string(), std::string("cannot write PLY: ") + e.what());
  }
  std::error_code ec;
  if (rc != 0) {
    fs::remove(tmp, ec);
    throw OutputError(path.string(), "cannot write PLY");
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw OutputError(path.string(), "cannot rename temporary file into place: " + ec.message());
  }
}

}  // namespace

void write_ply(const PointCloud& cloud, const fs::path& path) {
  if (cloud.size() == 0) throw OutputError(path.string(), "the point cloud is empty");
  if (cloud.has_rgb()) {
    pcl::PointCloud<pcl::PointXYZRGB> pc;
    pc.resize(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const auto c = static_cast<Eigen::Index>(i);
      pcl::PointXYZRGB& p = pc[i];
      p.x = static_cast<float>(cloud.points(0, c));
      p.y = static_cast<float>(cloud.points(1, c));
      p.z = static_cast<float>(cloud.points(2, c));
      p.r = cloud.rgb(0, c);
      p.g = cloud.rgb(1, c);
      p.b = cloud.rgb(2, c);
    }
    fill_grid(pc, cloud);
    save(pc, path);
  } else {
    pcl::PointCloud<pcl::PointXYZ> pc;
    pc.resize(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const auto c = static_cast<Eigen::Index>(i);
      pc[i].x = static_cast<float>(cloud.points(0, c));
      pc[i].y = static_cast<float>(cloud.points(1, c));
      pc[i].z = static_cast<float>(cloud.points(2, c));
    }
    fill_grid(pc, cloud);
    save(pc, path);
  }
}

}  // namespace tasc
