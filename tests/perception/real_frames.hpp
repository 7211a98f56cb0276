#pragma once
// The five real RealSense frames in ../shared/real-captures and their hand annotations, shared by
// the real-capture test (the frames as captured) and the unseen-frame test (the same frames
// mirrored, cropped, relit, re-noised, resampled): one table of annotations, transformed there,
// not copied. README of the captures: the objects of each frame; no camera pose.
#include <array>
#include <cstddef>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "tasc/perception/grounding.hpp"
#include "tasc/scene/scene.hpp"

namespace tasc::test {

std::filesystem::path captures_dir();  // TASC_REAL_CAPTURES or ../shared/real-captures
bool captures_present();
Scene load_real_frame(const std::string& name);  // <name>-color.png, -depth.png, camera_params

// An image box, inclusive pixel bounds.
struct PixelBox {
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
};

// One listed object, annotated by a person on the colour image (not from this code's output): a
// pixel well inside it, the box of what is visible of it (a few pixels generous), and for a
// stacked or nested object the object it stands on or sits in.
struct Listed {
  const char* name;
  int u, v;
  PixelBox box;
  const char* on = nullptr;  // stacked on / nested in this listed object: may share its node or
                             // be missed (the acceptance)
};

// A listed object that a transformed frame's border cuts: its annotated box's four corners
// carried over into the new frame, in order around it (under a roll a turned box), and the
// frame's size. Its visible remainder is the part of that quadrilateral inside the frame.
struct CutObject {
  const char* name;
  std::array<std::array<int, 2>, 4> corners;  // (u0, v0), (u1, v0), (u1, v1), (u0, v1) carried
  int width_px = 0, height_px = 0;
  bool holds(int u, int v) const;  // the pixel lies on the remainder (borders included)
};

struct Frame {
  std::string name;
  std::vector<Listed> objects;  // every object of the README's list (that the view shows whole)
  // NOT MET yet (docs/perception.md "Real captures"), seen in the overlays and recorded so that
  // the gap cannot grow and a fix shows: objects without a node, and pairs sharing one.
  std::vector<const char*> known_lost;
  std::vector<std::pair<const char*, const char*>> known_merged;
  std::size_t known_extra_spurious = 0;  // nodes holding no listed object beyond the one allowed
  // A node's box longer than the plausible 0.40 m (remnants or noisy points beside an object),
  // seen in the overlay: the longest allowed then; 0 = none.
  double known_oversized_m = 0.0;
  // Listed objects that the new frame's border cuts (not asserted): each may leave one node of
  // its remnant, a node lying on what is left of its box (CutObject).
  std::vector<CutObject> cut = {};
};

// The README's lists, one annotated pixel and box per object (u, v on the 640x480 colour image).
const std::vector<Frame>& real_frames();
const Frame& real_frame(const std::string& name);

// The acceptance per frame: one node per listed object (a stacked or nested one may share its
// support's node or be missed), no node holding two listed objects, at most one node holding
// none (spurious) besides one remnant per cut object (a node at least half on its remainder). Known
// shortfalls must still be shortfalls (else the list is out of date). Prints each object's node.
void check_listed_objects(const Frame& f, int width_px, const std::vector<GroundedObject>& objects);

// Grounds `scene` with build-graph's split for captures and checks it against `f` (the listed
// objects, plausible sizes and heights). TASC_PERCEPTION_OVERLAY_DIR: writes
// perception-<name>.png and segments-<name>.png there ('/' in the name -> '-').
void ground_and_check(const Scene& scene, const Frame& f);

}  // namespace tasc::test
