#include "tasc/synth/depth_noise.hpp"

#include <cmath>

#include "tasc/core/parallel.hpp"
#include "tasc/core/rng.hpp"

namespace tasc {

double depth_sigma_m(const DepthNoiseOptions& options, double z_m) {
  return options.sigma_base_m + options.sigma_quadratic_per_m * z_m * z_m;
}

void apply_depth_noise(std::vector<double>& depth_m, int width_px, int height_px,
                       const DepthNoiseOptions& options, std::uint64_t seed, unsigned threads) {
  if (!options.enabled) return;
  const int W = width_px, H = height_px;
  const std::vector<double> clean = depth_m;
  const Rng base(seed);
  auto at = [&](int u, int v) { return clean[static_cast<std::size_t>(v) * W + u]; };
  parallel_for(static_cast<std::size_t>(H), threads, [&](std::size_t row) {
    const int v = static_cast<int>(row);
    Rng rng = base.fork(row);
    for (int u = 0; u < W; ++u) {
      const double z = at(u, v);
      if (z <= 0.0) continue;
      bool edge = false;
      const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int un = u + du[k], vn = v + dv[k];
        if (un < 0 || vn < 0 || un >= W || vn >= H) continue;
        const double zn = at(un, vn);
        if (zn <= 0.0 || std::abs(zn - z) > options.edge_jump_m) edge = true;
      }
      double& out = depth_m[static_cast<std::size_t>(v) * W + u];
      out = z + depth_sigma_m(options, z) * rng.normal();
      if (edge && rng.bernoulli(options.edge_dropout_probability)) out = 0.0;
    }
  });
  Rng holes = base.fork(static_cast<std::uint64_t>(H) + 1000003ULL);
  const long count =
      std::lround(options.hole_count_per_megapixel * W * static_cast<double>(H) * 1e-6);
  for (long i = 0; i < count; ++i) {
    const int cu = static_cast<int>(holes.uniform_int(0, W - 1));
    const int cv = static_cast<int>(holes.uniform_int(0, H - 1));
    const int r = static_cast<int>(holes.uniform_int(1, std::max(1, options.hole_radius_max_px)));
    for (int v = std::max(0, cv - r); v <= std::min(H - 1, cv + r); ++v)
      for (int u = std::max(0, cu - r); u <= std::min(W - 1, cu + r); ++u)
        if ((u - cu) * (u - cu) + (v - cv) * (v - cv) <= r * r)
          depth_m[static_cast<std::size_t>(v) * W + u] = 0.0;
  }
}

DepthImage quantize_depth(const std::vector<double>& depth_m, int width_px, int height_px,
                          double depth_scale, double max_range_m) {
  DepthImage d;
  d.width_px = width_px;
  d.height_px = height_px;
  d.depth_scale = depth_scale;
  d.raw.assign(depth_m.size(), 0);
  for (std::size_t i = 0; i < depth_m.size(); ++i) {
    const double z = depth_m[i];
    if (!(z > 0.0) || z > max_range_m) continue;
    const double raw = std::round(z * depth_scale);
    if (raw >= 1.0 && raw <= 65535.0) d.raw[i] = static_cast<std::uint16_t>(raw);
  }
  return d;
}

}  // namespace tasc
