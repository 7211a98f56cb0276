#pragma once
// Depth-sensor model applied to a clean (ray-cast) depth map, RealSense-like (docs/synth.md):
//   axial noise   z' = z + N(0, sigma(z)^2), sigma(z) = sigma_base_m + sigma_quadratic_per_m * z^2
//   edge dropouts pixels at a depth discontinuity (a 4-neighbour differs by more than
//                 edge_jump_m, or has no reading) lose their reading with edge_dropout_probability
//   holes         hole_count_per_megapixel small discs (radius 1..hole_radius_max_px) without
//   reading range         readings beyond max_range_m become 0 (no reading) quantisation  raw =
//   round(z * depth_scale) into 16 bits; 0 = no reading
// Depth maps are row-major, metres along the camera's optical axis (z), 0 = no reading.
#include <cstdint>
#include <vector>

#include "tasc/scene/scene.hpp"

namespace tasc {

struct DepthNoiseOptions {
  bool enabled = true;
  double sigma_base_m = 0.0005;           // a: 0.5 mm
  double sigma_quadratic_per_m = 0.0015;  // b: sigma(1 m) = 2.0 mm
  double edge_jump_m = 0.01;
  double edge_dropout_probability = 0.5;
  double hole_count_per_megapixel = 50.0;  // 15 holes at 640 x 480
  int hole_radius_max_px = 3;
  double max_range_m = 4.0;
};

double depth_sigma_m(const DepthNoiseOptions& options, double z_m);

// Noise in place (no-op when !options.enabled). Row v draws from Rng(seed).fork(v), holes from a
// separate stream, so the result is the same for any thread count.
void apply_depth_noise(std::vector<double>& depth_m, int width_px, int height_px,
                       const DepthNoiseOptions& options, std::uint64_t seed, unsigned threads);

// Quantises to raw units (round to nearest); values <= 0, beyond max_range_m or beyond 16 bits
// become 0.
DepthImage quantize_depth(const std::vector<double>& depth_m, int width_px, int height_px,
                          double depth_scale, double max_range_m);

}  // namespace tasc
