// Grasp CSV, with and without header (read_grasps_csv, lib/tasc/grasp); both width policies.
#include "fuzz_support.hpp"
#include "tasc/grasp/grasp.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto p = tasc::fuzz::write_input("grasps.csv", data, size);
  tasc::fuzz::expect_clean([&] { (void)tasc::read_grasps_csv(p); });
  tasc::GraspReadOptions o;
  o.drop_too_wide = true;
  o.match_fingertip_depth = true;
  tasc::fuzz::expect_clean([&] { (void)tasc::read_grasps_csv(p, o); });
  return 0;
}
