// The prepared-scene cache (header comment in prepared_cache.hpp): the key (SHA-256 through
// OpenSSL of a canonical JSON text), the entry (JSON through nlohmann-json in a zstd frame with
// its content checksum) and the verified read.
#include "tasc/sim/prepared_cache.hpp"

#include <openssl/evp.h>
#include <spdlog/spdlog.h>
#include <zstd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <system_error>

#include "tasc/core/atomic_file.hpp"
#include "tasc/core/error.hpp"
#include "tasc/core/json_io.hpp"
#include "tasc/core/text.hpp"
#include "tasc/graph/graph_io.hpp"
#include "tasc/perception/grounding.hpp"
#include "tasc/sim/replay.hpp"
#include "tasc/vlm/provider.hpp"

namespace tasc {
namespace {

namespace fs = std::filesystem;

constexpr const char* kEntryFormat = "tasc-prepared-scene";
constexpr int kEntryFormatVersion = 1;
constexpr const char* kEntrySuffix = ".json.zst";
constexpr int kZstdLevel = 3;
// Larger decompressed entries are refused (a scene's graph and grasps take ~100 kB).
constexpr unsigned long long kMaxEntryBytes = 64ull << 20;
constexpr std::size_t kHashChunkBytes = 1 << 16;

// Every option that changes a grounding result, by name. A new field of GroundingOptions must be
// added here (the size check below fails to compile until it is, on the usual 64-bit libstdc++).
OrderedJson grounding_options_json(const GroundingOptions& o) {
#if defined(__GLIBCXX__) && defined(__x86_64__)
  static_assert(sizeof(GroundingOptions) == 520,
                "GroundingOptions changed: add the new field to grounding_options_json "
                "(the prepared-scene key), then update this size");
#endif
  OrderedJson j;
#define TASC_KEY_FIELD(f) j[#f] = o.f
#define TASC_KEY_NAME(f) j[#f] = to_string(o.f)
  TASC_KEY_NAME(segmentation);
  TASC_KEY_NAME(axes);
  TASC_KEY_FIELD(seed);
  TASC_KEY_FIELD(min_depth_m);
  TASC_KEY_FIELD(max_depth_m);
  TASC_KEY_NAME(outlier_removal);
  TASC_KEY_FIELD(outlier_k);
  TASC_KEY_FIELD(outlier_stddev);
  TASC_KEY_FIELD(plane_distance_m);
  TASC_KEY_FIELD(plane_max_iterations);
  TASC_KEY_FIELD(plane_sample_radius_m);
  TASC_KEY_FIELD(plane_stride_px);
  TASC_KEY_FIELD(plane_candidates);
  TASC_KEY_FIELD(plane_min_fraction);
  TASC_KEY_FIELD(plane_same_surface_deg);
  TASC_KEY_FIELD(plane_same_surface_m);
  TASC_KEY_FIELD(plane_evidence_stride_px);
  TASC_KEY_FIELD(plane_noise_factor);
  TASC_KEY_FIELD(local_table_window_px);
  TASC_KEY_FIELD(plane_refit);
  TASC_KEY_FIELD(plane_max_tilt_deg);
  TASC_KEY_NAME(object_split);
  TASC_KEY_FIELD(canny_low);
  TASC_KEY_FIELD(canny_high);
  TASC_KEY_FIELD(canny_reference_level);
  TASC_KEY_FIELD(seed_edge_gap_px);
  TASC_KEY_FIELD(min_seed_px);
  TASC_KEY_FIELD(min_contact_pairs);
  TASC_KEY_FIELD(concavity_tolerance_deg);
  TASC_KEY_FIELD(crease_angle_deg);
  TASC_KEY_FIELD(thin_min_height_m);
  TASC_KEY_FIELD(thin_flank_noise_factor);
  TASC_KEY_FIELD(thin_flank_px);
  TASC_KEY_FIELD(table_colour_sigmas);
  TASC_KEY_FIELD(flat_bar_min_aspect);
  TASC_KEY_FIELD(flat_bar_min_fill);
  TASC_KEY_FIELD(seed_height_factor);
  TASC_KEY_FIELD(fill_floors);
  TASC_KEY_FIELD(floor_min_height_factor);
  TASC_KEY_FIELD(floor_enclosing_fraction);
  TASC_KEY_FIELD(min_height_m);
  TASC_KEY_FIELD(depth_jump_ratio);
  TASC_KEY_FIELD(depth_jump_min_m);
  TASC_KEY_FIELD(link_radius_px);
  TASC_KEY_FIELD(normal_angle_deg);
  TASC_KEY_FIELD(normal_smoothing_px);
  TASC_KEY_FIELD(colour_distance);
  TASC_KEY_FIELD(min_cluster_px);
  TASC_KEY_FIELD(fragment_link_radius_px);
  TASC_KEY_FIELD(fragment_depth_step_m);
  TASC_KEY_FIELD(min_visible_area_m2);
  TASC_KEY_FIELD(min_object_width_m);
  TASC_KEY_FIELD(min_object_size_m);
  TASC_KEY_FIELD(max_object_size_m);
  TASC_KEY_FIELD(merge_contained);
  TASC_KEY_FIELD(merge_footprint_fraction);
  TASC_KEY_FIELD(merge_gap_m);
  TASC_KEY_FIELD(merge_colour_distance);
  TASC_KEY_FIELD(surface_colour_min_difference);
  TASC_KEY_FIELD(surface_colour_spread_factor);
  TASC_KEY_FIELD(lightness_min_log_ratio);
  TASC_KEY_FIELD(lightness_max_normal_angle_deg);
  TASC_KEY_FIELD(crossed_gap_fraction);
  TASC_KEY_FIELD(hollow_inside_fraction);
  TASC_KEY_FIELD(attached_part_share);
  TASC_KEY_FIELD(colour_mode_split);
  TASC_KEY_FIELD(colour_mode_coherence);
  TASC_KEY_FIELD(colour_mode_min_separation);
  TASC_KEY_FIELD(colour_mode_max_overlap);
  TASC_KEY_FIELD(stacked_top_fraction);
  TASC_KEY_FIELD(min_object_points);
#undef TASC_KEY_FIELD
#undef TASC_KEY_NAME
  return j;
}

OrderedJson hand_json(const FrankaHandModel& h) {
  return {{"max_opening_m", h.max_opening_m},
          {"pad_length_m", h.pad_length_m},
          {"pad_width_m", h.pad_width_m},
          {"finger_length_m", h.finger_length_m},
          {"finger_thickness_m", h.finger_thickness_m},
          {"palm_width_m", h.palm_width_m},
          {"palm_depth_m", h.palm_depth_m},
          {"palm_height_m", h.palm_height_m},
          {"clearance_m", h.clearance_m}};
}

// The sampler's options other than max_attempts and object (set per node from the setup).
OrderedJson antipodal_defaults_json() {
  const AntipodalOptions a;
  return {{"hand", hand_json(a.hand)},
          {"normal_neighbours", a.normal_neighbours},
          {"max_grasps", a.max_grasps},
          {"friction_angle_rad", a.friction_angle_rad},
          {"min_width_m", a.min_width_m},
          {"line_tolerance_m", a.line_tolerance_m},
          {"approach_samples", a.approach_samples},
          {"depth_samples", a.depth_samples},
          {"max_approach_elevation_rad", a.max_approach_elevation_rad},
          {"table_margin_m", a.table_margin_m}};
}

class Sha256 {
 public:
  Sha256() : ctx_(EVP_MD_CTX_new(), &EVP_MD_CTX_free) {
    if (!ctx_ || EVP_DigestInit_ex(ctx_.get(), EVP_sha256(), nullptr) != 1)
      throw std::runtime_error("sha256: OpenSSL EVP_DigestInit_ex failed");
  }
  void update(const void* data, std::size_t size) {
    if (EVP_DigestUpdate(ctx_.get(), data, size) != 1)
      throw std::runtime_error("sha256: OpenSSL EVP_DigestUpdate failed");
  }
  void update(const std::string& s) { update(s.data(), s.size() + 1); }  // with its terminating NUL
  std::string hex_digest() {
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int size = 0;
    if (EVP_DigestFinal_ex(ctx_.get(), digest, &size) != 1)
      throw std::runtime_error("sha256: OpenSSL EVP_DigestFinal_ex failed");
    return hex_lower(digest, size);
  }

 private:
  std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx_;
};

// A pose's 16 numbers, row-major, as they are (graph.json's reader re-orthonormalises rotations,
// which could change the last bit: the cache must give back exactly what it was given).
OrderedJson exact_pose_json(const Pose& pose) {
  OrderedJson m = OrderedJson::array();
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) m.push_back(pose.matrix()(r, k));
  return m;
}

Pose exact_pose_from_json(const Json& m, const std::string& source, const std::string& where) {
  if (!m.is_array() || m.size() != 16) throw InputError(source, where, "expected 16 numbers");
  Pose pose = Pose::Identity();
  for (int r = 0; r < 4; ++r)
    for (int k = 0; k < 4; ++k) {
      const Json& v = m[static_cast<std::size_t>(4 * r + k)];
      if (!v.is_number() || !std::isfinite(v.get<double>()))
        throw InputError(source, where, "expected 16 finite numbers");
      pose.matrix()(r, k) = v.get<double>();
    }
  return pose;
}

OrderedJson grasp_json(const GraspCandidate& c) {
  return {{"world_from_grasp", exact_pose_json(c.world_from_grasp)},
          {"width_m", c.width_m},
          {"score", c.score},
          {"object", c.object},
          {"contact_depth_m", c.contact_depth_m},
          {"flipped", c.flipped}};
}

double finite_number(const Json& j, const std::string& key, const std::string& source,
                     const std::string& where) {
  const double v = require_number(j, key, source, where);
  if (!std::isfinite(v)) throw InputError(source, where + "/" + key, "expected a finite number");
  return v;
}

GraspCandidate grasp_from_json(const Json& j, const std::string& source, const std::string& where) {
  GraspCandidate c;
  c.world_from_grasp = exact_pose_from_json(require(j, "world_from_grasp", source, where), source,
                                            where + "/world_from_grasp");
  c.width_m = finite_number(j, "width_m", source, where);
  c.score = finite_number(j, "score", source, where);
  c.object = require_string(j, "object", source, where);
  c.contact_depth_m = finite_number(j, "contact_depth_m", source, where);
  const Json& f = require(j, "flipped", source, where);
  if (!f.is_boolean()) throw InputError(source, where + "/flipped", "expected true or false");
  c.flipped = f.get<bool>();
  return c;
}

std::string decompress(const std::string& bytes, const std::string& source) {
  const unsigned long long size = ZSTD_getFrameContentSize(bytes.data(), bytes.size());
  if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN)
    throw InputError(source, "zstd frame", "not a zstd frame with its content size");
  if (size > kMaxEntryBytes)
    throw InputError(source, "zstd frame", "content larger than the entry limit");
  std::string out(static_cast<std::size_t>(size), '\0');
  const std::size_t r = ZSTD_decompress(out.data(), out.size(), bytes.data(), bytes.size());
  if (ZSTD_isError(r))
    throw InputError(source, "zstd frame",
                     std::string("does not decompress: ") + ZSTD_getErrorName(r));
  if (r != out.size())
    throw InputError(source, "zstd frame", "decompresses to fewer bytes than it states");
  return out;
}

std::string compress(const std::string& text) {
  std::unique_ptr<ZSTD_CCtx, decltype(&ZSTD_freeCCtx)> ctx(ZSTD_createCCtx(), &ZSTD_freeCCtx);
  if (!ctx) throw std::runtime_error("zstd: cannot create a compression context");
  ZSTD_CCtx_setParameter(ctx.get(), ZSTD_c_compressionLevel, kZstdLevel);
  ZSTD_CCtx_setParameter(ctx.get(), ZSTD_c_checksumFlag, 1);  // changed content fails the read
  std::string out(ZSTD_compressBound(text.size()), '\0');
  const std::size_t n = ZSTD_compress2(ctx.get(), out.data(), out.size(), text.data(), text.size());
  if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
  out.resize(n);
  return out;
}

}  // namespace

fs::path default_prepared_cache_folder(const fs::path& dataset) {
  fs::path d = dataset.lexically_normal();
  if (!d.empty() && d.filename().empty()) d = d.parent_path();  // "datasets/sim/" -> "datasets/sim"
  if (d.empty() || d == ".") d = fs::current_path();
  return d.parent_path() / kPreparedCacheFolderName;
}

std::string scene_folder_sha256(const fs::path& folder) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(folder, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    // A cache kept inside the scene folder would change the scene's hash with every entry.
    if (it->is_directory() && it->path().filename() == kPreparedCacheFolderName)
      it.disable_recursion_pending();
    else if (it->is_regular_file())
      files.push_back(fs::relative(it->path(), folder));
  }
  if (ec) throw InputError(folder.string(), "", "cannot list the scene folder: " + ec.message());
  std::sort(files.begin(), files.end());
  Sha256 h;
  std::vector<char> chunk(kHashChunkBytes);
  for (const fs::path& rel : files) {
    const fs::path file = folder / rel;
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(file.string(), "", "cannot read");
    h.update(rel.generic_string());
    h.update(std::to_string(fs::file_size(file, ec)));
    while (in) {
      in.read(chunk.data(), static_cast<std::streamsize>(chunk.size()));
      h.update(chunk.data(), static_cast<std::size_t>(in.gcount()));
    }
  }
  return h.hex_digest();
}

std::string prepared_scene_key_material(const Scene& scene, const std::string& vlm_provider,
                                        const SceneSetupOptions& options) {
  OrderedJson j;
  j["preparation_version"] = kScenePreparationVersion;
  j["preparation_sources_sha256"] = preparation_sources_sha256();
  j["scene_id"] = scene.id;
  j["scene_files_sha256"] = scene_folder_sha256(scene.folder);
  j["vlm"] = vlm_provider;
  // The templates the graph's queries are filled from (built-in or from the prompt folder).
  j["prompt_scene"] = prompt_template("scene", options.graph.prompt_folder);
  j["prompt_constraints"] = prompt_template("constraints", options.graph.prompt_folder);
  j["query_constraints"] = options.graph.query_constraints;
  j["grounding"] = grounding_options_json(options.graph.grounding);
  j["grasps_per_node"] = options.grasps_per_node;
  j["antipodal_attempts"] = options.antipodal_attempts;
  j["antipodal"] = antipodal_defaults_json();
  j["hand"] = hand_json(FrankaHandModel{});  // slab, side and rim grasps
  j["box_grasps"] = options.box_grasps;
  j["rim_pinches"] = options.rim_pinches;
  j["match_radius_m"] = options.match_radius_m;
  j["seed"] = options.seed;
  return j.dump();
}

std::string prepared_scene_key(const std::string& key_material) {
  Sha256 h;
  h.update(key_material.data(), key_material.size());
  return h.hex_digest();
}

std::string format_prepared_entry(const std::string& key, const std::string& key_material,
                                  const std::string& scene_id, const PreparedSceneParts& parts) {
  OrderedJson j;
  j["format"] = kEntryFormat;
  j["format_version"] = kEntryFormatVersion;
  j["key"] = key;
  j["key_material"] = OrderedJson::parse(key_material);
  j["scene"] = scene_id;
  j["graph"] = OrderedJson::parse(graph_to_json_text(parts.graph));
  if (parts.graph.world_from_cam)
    j["graph_world_from_cam"] = exact_pose_json(*parts.graph.world_from_cam);
  j["grounded_index"] = parts.grounded_index;
  OrderedJson grasps = OrderedJson::array();
  for (const auto& node : parts.node_grasps) {
    OrderedJson list = OrderedJson::array();
    for (const GraspCandidate& c : node) list.push_back(grasp_json(c));
    grasps.push_back(std::move(list));
  }
  j["node_grasps"] = std::move(grasps);
  return compress(j.dump());
}

PreparedSceneParts parse_prepared_entry(const std::string& bytes, const std::string& key,
                                        const std::string& source) {
  const Json j = parse_json(decompress(bytes, source), source);
  if (!j.is_object()) throw InputError(source, "/", "expected a JSON object");
  if (require_string(j, "format", source, "") != kEntryFormat)
    throw InputError(source, "/format", std::string("expected \"") + kEntryFormat + "\"");
  if (require_number(j, "format_version", source, "") != kEntryFormatVersion)
    throw InputError(source, "/format_version",
                     "this tool reads version " + std::to_string(kEntryFormatVersion));
  if (require_string(j, "key", source, "") != key)
    throw InputError(source, "/key", "the entry is of another key");
  PreparedSceneParts p;
  p.graph = graph_from_json_text(require(j, "graph", source, "").dump(), source + " (graph)");
  if (p.graph.world_from_cam)
    p.graph.world_from_cam = exact_pose_from_json(require(j, "graph_world_from_cam", source, ""),
                                                  source, "/graph_world_from_cam");
  const Json& index = require(j, "grounded_index", source, "");
  const Json& grasps = require(j, "node_grasps", source, "");
  if (!index.is_array() || index.size() != p.graph.nodes.size())
    throw InputError(source, "/grounded_index", "expected one index per graph node");
  if (!grasps.is_array() || grasps.size() != p.graph.nodes.size())
    throw InputError(source, "/node_grasps", "expected one list per graph node");
  for (std::size_t n = 0; n < index.size(); ++n) {
    if (!index[n].is_number_unsigned())
      throw InputError(source, "/grounded_index/" + std::to_string(n), "expected an index");
    p.grounded_index.push_back(index[n].get<std::size_t>());
    const std::string w = "/node_grasps/" + std::to_string(n);
    if (!grasps[n].is_array()) throw InputError(source, w, "expected a list");
    std::vector<GraspCandidate> list;
    for (std::size_t k = 0; k < grasps[n].size(); ++k)
      list.push_back(grasp_from_json(grasps[n][k], source, w + "/" + std::to_string(k)));
    p.node_grasps.push_back(std::move(list));
  }
  return p;
}

fs::path PreparedSceneCache::entry_path(const std::string& key) const {
  return folder_ / (key + kEntrySuffix);
}

std::optional<PreparedSceneParts> PreparedSceneCache::load(const std::string& key,
                                                           const std::string& scene_id) const {
  const fs::path path = entry_path(key);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return std::nullopt;
  try {
    std::ifstream in(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in.good() && !in.eof()) throw InputError(path.string(), "", "cannot read");
    PreparedSceneParts parts = parse_prepared_entry(bytes, key, path.string());
    ++hits_;
    return parts;
  } catch (const Error& e) {
    spdlog::warn("prepared-scene cache: {}: ignored, {} is prepared again", e.what(), scene_id);
    return std::nullopt;
  }
}

void PreparedSceneCache::store(const std::string& key, const std::string& key_material,
                               const std::string& scene_id, const PreparedSceneParts& parts) const {
  try {
    write_file_atomically(entry_path(key),
                          format_prepared_entry(key, key_material, scene_id, parts),
                          /*binary=*/true);
    ++stores_;
  } catch (const Error& e) {
    spdlog::warn("prepared-scene cache: {}: not stored: {}", scene_id, e.what());
  }
}

}  // namespace tasc
