// Geometric grounding on the five real RealSense frames in ../shared/real-captures (README: the
// objects of each frame; no camera pose). Skipped when the folder is absent.
//
// Expected objects come from the README's object lists, annotated by a person on the colour
// images (one pixel inside each object, not from this code's output): each listed object has its
// own node, no node holds two listed objects except a stacked or nested pair (which may share one
// node or lose the child), at most one node holds none (the acceptance). What is not met
// yet is listed per frame (docs/perception.md, "Real captures").
#include <gtest/gtest.h>

#include "real_frames.hpp"

namespace {

void check_capture(const std::string& name) {
  if (!tasc::test::captures_present())
    GTEST_SKIP() << "no real captures at " << tasc::test::captures_dir();
  tasc::test::ground_and_check(tasc::test::load_real_frame(name), tasc::test::real_frame(name));
}

}  // namespace

// The README's lists with one annotated pixel and box per object: real_frames.cpp.
TEST(RealCaptures, TableA) { check_capture("table_a"); }
TEST(RealCaptures, TableB) { check_capture("table_b"); }
TEST(RealCaptures, TableC) { check_capture("table_c"); }
TEST(RealCaptures, TableD) { check_capture("table_d"); }
TEST(RealCaptures, TableE) { check_capture("table_e"); }
