// YAML binding of SystemOptions (io/config.h mechanism). The key names are the field names.
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

#include <ceres/types.h>

#include "cairn/core/enum_names.h"
#include "cairn/frontend/mask_provider.h"
#include "cairn/frontend/place_recognizer.h"
#include "cairn/frontend/registry.h"
#include "cairn/system/system.h"

namespace cairn::system {

namespace {

constexpr core::EnumNames<ceres::LinearSolverType, 2> kLinearSolverNames(
    "linear solver",
    {{{ceres::DENSE_SCHUR, "dense_schur"}, {ceres::SPARSE_SCHUR, "sparse_schur"}}});

ceres::LinearSolverType LinearSolverFromString(const std::string& name) {
  return kLinearSolverNames.FromString(name);
}

// Reads one typed value of a declared plugin option into `options`, with its file:line.
void BindPluginOption(const io::ConfigNode& map, const frontend::OptionDoc& doc,
                      frontend::PluginOptions* options) {
  const std::optional<io::ConfigNode> value = map.Child(doc.key);
  if (!value) return;
  const frontend::OptionOrigin origin{value->file(), value->line(), value->path()};
  switch (doc.type) {
    case frontend::OptionType::kBool: {
      bool v = false;
      map.Get(doc.key, &v);
      options->Set(doc.key, frontend::PluginValue(v), origin);
      return;
    }
    case frontend::OptionType::kInt: {
      int v = 0;
      map.Get(doc.key, &v);
      options->Set(doc.key, frontend::PluginValue(v), origin);
      return;
    }
    case frontend::OptionType::kNumber: {
      double v = 0.0;
      map.Get(doc.key, &v);
      options->Set(doc.key, frontend::PluginValue(v), origin);
      return;
    }
    case frontend::OptionType::kString: {
      std::string v;
      map.Get(doc.key, &v);
      options->Set(doc.key, frontend::PluginValue(v), origin);
      return;
    }
  }
}

// The options of the `Interface` plugin named `plugin` under `key`, checked when the file loads:
// declared options are read with their types (ParseError "<file>:<line>: <path>: expected ...");
// a key the plugin does not declare is a ParseError at its line ("unknown key ..."); then the
// values go through the plugin's own checks. A plugin that declares no options gets every value
// as text and checks it when it is built. An unknown plugin name is a ParseError listing the
// known ones.
template <typename Interface>
void BindPluginOptions(const io::ConfigNode& node, const std::string& key,
                       const std::string& plugin, frontend::PluginOptions* options,
                       const std::string& name_key = "features") {
  const frontend::PluginRegistry& registry = frontend::BuiltinPlugins();
  const frontend::PluginOptionsInfo* info = nullptr;
  try {
    info = &registry.OptionsOf<Interface>(plugin);
  } catch (const std::invalid_argument& e) {
    node.Child(name_key).value_or(node).Fail(e.what());
  }
  const std::optional<io::ConfigNode> child = node.Child(key);
  if (child) {
    if (!child->IsMap()) child->Fail("expected a mapping of plugin options");
    options->set_origin({child->file(), child->line(), child->path()});
    if (info->declared()) {
      for (const frontend::OptionDoc& doc : info->options) BindPluginOption(*child, doc, options);
      child->CheckAllKeysUsed();
    } else {
      for (const std::string& k : child->Keys()) {
        std::string value;
        child->Get(k, &value);
        options->Set(k, value);
      }
    }
  }
  try {
    registry.CheckOptions<Interface>(plugin, *options);
  } catch (const std::invalid_argument& e) {  // values set in code (no file origin)
    child.value_or(node).Fail(e.what());
  }
}

void BindFloat(const io::ConfigNode& node, const std::string& key, float* field) {
  double value = *field;
  if (node.Get(key, &value)) *field = static_cast<float>(value);
}

// The shared solver options (factors/solver_options.h), flat in the owner's mapping.
void BindSolver(const io::ConfigNode& node, factors::SolverOptions* o) {
  node.Get("max_iterations", &o->max_iterations);
  node.Get("function_tolerance", &o->function_tolerance);
  node.Get("gradient_tolerance", &o->gradient_tolerance);
  node.Get("parameter_tolerance", &o->parameter_tolerance);
  node.GetEnum("linear_solver", &o->linear_solver, &LinearSolverFromString);
  node.Get("num_threads", &o->num_threads);
  node.GetEnum("loss", &o->loss, &factors::RobustLossFromString);
  node.Get("loss_scale", &o->loss_scale);
}

void BindPose(const io::ConfigNode& node, frontend::PoseOptimizerOptions* o) {
  node.Get("rounds", &o->rounds);
  // The solver options the hand-written LM reads (pose_optimizer.h).
  node.Get("max_iterations", &o->solver.max_iterations);
  node.Get("iterations_per_round", &o->solver.max_iterations);  // its older name
  node.Get("function_tolerance", &o->solver.function_tolerance);
  node.Get("parameter_tolerance", &o->solver.parameter_tolerance);
  node.GetEnum("loss", &o->solver.loss, &factors::RobustLossFromString);
  node.Get("rounds_without_loss", &o->rounds_without_loss);
  node.Get("chi2_mono", &o->chi2_mono);
  node.Get("chi2_stereo", &o->chi2_stereo);
  node.Get("chi2_depth", &o->chi2_depth);
}

void BindStereo(const io::ConfigNode& node, frontend::StereoMatchingOptions* o) {
  BindFloat(node, "row_tolerance", &o->row_tolerance);
  BindFloat(node, "min_disparity", &o->min_disparity);
  BindFloat(node, "max_disparity", &o->max_disparity);
  BindFloat(node, "max_descriptor_distance", &o->max_descriptor_distance);
  node.Get("window_radius", &o->window_radius);
  node.Get("search_range", &o->search_range);
}

void BindInitializer(const io::ConfigNode& node, frontend::MapInitializerOptions* o) {
  node.Get("sigma", &o->sigma);
  node.Get("ransac_iterations", &o->ransac_iterations);
  node.Get("homography_ratio", &o->homography_ratio);
  node.Get("min_triangulated", &o->min_triangulated);
  node.Get("min_parallax_degrees", &o->min_parallax_degrees);
}

void BindTracker(const io::ConfigNode& node, SystemOptions* system) {
  frontend::TrackerOptions* o = &system->tracker;
  std::string mode;
  if (node.Get("mode", &mode)) {
    try {
      SetSensorMode(mode, system);
    } catch (const std::invalid_argument& e) {
      node.Child("mode")->Fail(e.what());
    }
  }
  node.Get("features", &o->features);
  BindPluginOptions<frontend::FeatureExtractor>(node, "extractor", o->features,
                                                &o->extractor_options);
  BindPluginOptions<frontend::Matcher>(node, "matcher", o->features, &o->matcher_options);
  node.GetEnum("frame_matching", &o->frame_matching, &frontend::FrameMatchingFromString);
  node.Get("pixel_sigma", &o->pixel_sigma);
  BindFloat(node, "last_frame_radius", &o->last_frame_radius);
  BindFloat(node, "local_map_radius", &o->local_map_radius);
  node.Get("min_last_frame_matches", &o->min_last_frame_matches);
  node.Get("min_inliers", &o->min_inliers);
  if (auto c = node.Child("pose")) BindPose(*c, &o->pose);
  node.Get("min_frames_between_keyframes", &o->min_frames_between_keyframes);
  node.Get("max_frames_between_keyframes", &o->max_frames_between_keyframes);
  node.Get("max_keyframe_interval", &o->max_keyframe_interval);
  node.Get("keyframe_tracked_ratio", &o->keyframe_tracked_ratio);
  node.Get("keyframe_reference_min_observations", &o->keyframe_reference_min_observations);
  node.Get("keyframe_weak_ratio", &o->keyframe_weak_ratio);
  node.Get("keyframe_min_tracked", &o->keyframe_min_tracked);
  node.GetEnum("keyframe_rule", &o->keyframe_rule, &frontend::KeyframeRuleFromString);
  node.Get("forced_keyframe_interval", &o->forced_keyframe_interval);
  node.Get("local_keyframes", &o->local_keyframes);
  node.Get("map_reuse_keyframes", &o->map_reuse_keyframes);
  if (auto c = node.Child("stereo")) BindStereo(*c, &o->stereo);
  node.Get("max_depth_baselines", &o->max_depth_baselines);
  node.Get("min_depth", &o->min_depth);
  node.Get("max_depth", &o->max_depth);
  node.Get("depth_sigma_factor", &o->depth_sigma_factor);
  node.Get("min_init_points", &o->min_init_points);
  node.Get("max_new_landmarks", &o->max_new_landmarks);
  if (auto c = node.Child("initializer")) BindInitializer(*c, &o->initializer);
  node.Get("min_parallax_degrees", &o->min_parallax_degrees);
  node.Get("triangulation_keyframes", &o->triangulation_keyframes);
  node.Get("max_init_frames", &o->max_init_frames);
  node.Get("min_found_ratio", &o->min_found_ratio);
  node.Get("cull_redundant_keyframes", &o->cull_redundant_keyframes);
  node.Get("redundant_keyframe_ratio", &o->redundant_keyframe_ratio);
  node.Get("redundant_keyframe_observers", &o->redundant_keyframe_observers);
  node.Get("max_lost_frames", &o->max_lost_frames);
  node.Get("max_inertial_only_seconds", &o->max_inertial_only_seconds);
  node.Get("stereo_every_frame", &o->stereo_every_frame);
  node.Get("parallel_extraction", &o->parallel_extraction);
}

void BindSmoother(const io::ConfigNode& node, backend::SmootherOptions* o) {
  node.Get("window_size", &o->window_size);
  node.Get("num_covisible_keyframes", &o->num_covisible_keyframes);
  node.Get("max_fixed_keyframes", &o->max_fixed_keyframes);
  node.Get("min_covisibility_weight", &o->min_covisibility_weight);
  node.GetEnum("leave_policy", &o->leave_policy, &backend::LeavePolicyFromString);
  BindSolver(node, &o->solver);
  node.Get("reject_outliers", &o->reject_outliers);
  node.Get("chi2_mono", &o->chi2_mono);
  node.Get("chi2_stereo", &o->chi2_stereo);
  node.Get("chi2_depth", &o->chi2_depth);
  node.Get("max_resolve_iterations", &o->max_resolve_iterations);
  node.Get("gravity_tilt_prior_sigma", &o->gravity_tilt_prior_sigma);
}

// The configuration keys of RelocalizationOptions (its measurement model comes from the tracker).
void BindRelocalization(const io::ConfigNode& node, frontend::RelocalizationOptions* o) {
  node.Get("enabled", &o->enabled);
  node.Get("query_results", &o->query_results);
  node.Get("min_shared_words_fraction", &o->min_shared_words_fraction);
  node.Get("group_keyframes", &o->group_keyframes);
  node.Get("min_group_score_fraction", &o->min_group_score_fraction);
  node.Get("max_candidates", &o->max_candidates);
  node.Get("min_matches", &o->min_matches);
  node.Get("ransac_pixel_error", &o->ransac_pixel_error);
  node.Get("ransac_iterations", &o->ransac_iterations);
  node.Get("min_ransac_inliers", &o->min_ransac_inliers);
  std::int64_t seed = o->ransac_seed;
  if (node.Get("ransac_seed", &seed)) {
    if (seed < 0 || seed > UINT32_MAX)
      node.Child("ransac_seed")->Fail("expected a seed in [0, 2^32)");
    o->ransac_seed = static_cast<std::uint32_t>(seed);
  }
  node.Get("guided_keyframes", &o->guided_keyframes);
  BindFloat(node, "search_radius", &o->search_radius);
  node.Get("min_inliers", &o->min_inliers);
  node.Get("reinitialize_after_seconds", &o->reinitialize_after_seconds);
}

void BindInertial(const io::ConfigNode& node, InertialOptions* o) {
  node.Get("enabled", &o->enabled);
  if (auto n = node.Child("noise")) {
    n->Get("gyroscope_noise_density", &o->noise.gyro_noise_density);
    n->Get("accelerometer_noise_density", &o->noise.accel_noise_density);
    n->Get("gyroscope_random_walk", &o->noise.gyro_random_walk);
    n->Get("accelerometer_random_walk", &o->noise.accel_random_walk);
  }
  node.Get("gravity_magnitude", &o->gravity_magnitude);
  node.Get("max_gap", &o->buffer.max_gap);
  node.Get("max_preintegration_seconds", &o->max_preintegration_seconds);
  node.Get("keyframe_interval", &o->keyframe_interval);
  node.Get("static_initialization", &o->static_initialization);
  node.Get("refine_after", &o->refine_after);
  node.Get("refine_gravity_in_window", &o->refine_gravity_in_window);
  node.Get("static_max_translation", &o->static_max_translation);
  node.Get("static_max_rotation_deg", &o->static_max_rotation_deg);
  if (auto n = node.Child("static_init")) {
    n->Get("window", &o->static_init.window);
    n->Get("max_accel_std", &o->static_init.max_accel_std);
    n->Get("max_gyro_std", &o->static_init.max_gyro_std);
  }
  if (auto n = node.Child("dynamic_init")) {
    n->Get("min_keyframes", &o->dynamic_init.min_keyframes);
    n->Get("min_duration", &o->dynamic_init.min_duration);
    n->Get("gyro_bias_prior_sigma", &o->dynamic_init.gyro_bias_prior_sigma);
    n->Get("accel_bias_prior_sigma", &o->dynamic_init.accel_bias_prior_sigma);
    n->Get("max_scale_relative_std", &o->dynamic_init.max_scale_relative_std);
    n->Get("max_iterations", &o->dynamic_init.max_iterations);
  }
}

}  // namespace

void SetSensorMode(const std::string& name, SystemOptions* options) {
  static const std::string kInertial = "-inertial";
  const bool inertial =
      name.size() > kInertial.size() &&
      name.compare(name.size() - kInertial.size(), kInertial.size(), kInertial) == 0;
  const std::string visual = inertial ? name.substr(0, name.size() - kInertial.size()) : name;
  try {
    options->tracker.mode = frontend::SensorModeFromString(visual);
  } catch (const std::invalid_argument&) {
    throw std::invalid_argument("unknown sensor mode '" + name +
                                "' (known: mono, stereo, rgbd, mono-inertial, stereo-inertial, "
                                "rgbd-inertial)");
  }
  options->inertial.enabled = inertial;
}

std::string SensorModeName(const SystemOptions& options) {
  return std::string(frontend::ToString(options.tracker.mode)) +
         (options.inertial.enabled ? "-inertial" : "");
}

void BindPlaceRecognition(const io::ConfigNode& node, PlaceRecognitionOptions* o) {
  node.Get("plugin", &o->plugin);
  if (o->plugin.empty()) {
    if (node.Child("options")) node.Fail("options given without a plugin");
    return;
  }
  BindPluginOptions<frontend::PlaceRecognizer>(node, "options", o->plugin, &o->options, "plugin");
}

void BindLoopClosing(const io::ConfigNode& node, frontend::LoopClosingOptions* o) {
  node.Get("enabled", &o->enabled);
  node.Get("min_keyframe_gap", &o->min_keyframe_gap);
  node.Get("min_map_keyframes", &o->min_map_keyframes);
  node.Get("covisibility_weight", &o->covisibility_weight);
  node.Get("min_shared_words_fraction", &o->min_shared_words_fraction);
  node.Get("group_size", &o->group_size);
  node.Get("group_score_ratio", &o->group_score_ratio);
  node.Get("consistent_keyframes", &o->consistent_keyframes);
  node.Get("max_candidates", &o->max_candidates);
  node.Get("min_matches", &o->min_matches);
  BindFloat(node, "projection_radius", &o->projection_radius);
  node.Get("projection_keyframes", &o->projection_keyframes);
  node.Get("min_loop_matches", &o->min_loop_matches);
  node.Get("pixel_sigma", &o->pixel_sigma);
  node.Get("max_drift_ratio", &o->max_drift_ratio);
  node.Get("max_drift_offset", &o->max_drift_offset);
  node.Get("max_drift_degrees_per_unit", &o->max_drift_degrees_per_unit);
  node.Get("max_drift_degrees", &o->max_drift_degrees);
  if (auto r = node.Child("ransac")) {
    r->Get("chi2_threshold", &o->ransac.chi2_threshold);
    r->Get("max_iterations", &o->ransac.ransac.max_iterations);
    r->Get("probability", &o->ransac.ransac.probability);
    r->Get("min_inliers", &o->ransac.ransac.min_inliers);
  }
  if (auto r = node.Child("refinement")) {
    r->Get("chi2_threshold", &o->refinement.chi2_threshold);
    r->Get("first_iterations", &o->refinement.first_iterations);
    r->Get("second_iterations", &o->refinement.second_iterations);
    r->Get("min_inliers", &o->refinement.min_inliers);
  }
}

void BindLoopCorrection(const io::ConfigNode& node, backend::LoopCorrectionOptions* o) {
  node.Get("min_covisibility_weight", &o->min_covisibility_weight);
  node.Get("min_loop_link_weight", &o->min_loop_link_weight);
  node.Get("max_iterations", &o->solver.max_iterations);
}

void BindGlobalBA(const io::ConfigNode& node, SystemOptions* o) {
  node.Get("global_ba", &o->global_ba_after_loop);
  node.Get("global_ba_iterations", &o->global_ba.solver.max_iterations);
}

void BindDynamicFilter(const io::ConfigNode& node, frontend::DynamicFilterOptions* o) {
  node.Get("lk_window", &o->lk_window);
  node.Get("lk_levels", &o->lk_levels);
  node.Get("lk_iterations", &o->lk_iterations);
  node.Get("lk_min_eigen", &o->lk_min_eigen);
  node.Get("flow_factor", &o->flow_factor);
  node.Get("flow_margin", &o->flow_margin);
  node.Get("ransac_flow_factor", &o->ransac_flow_factor);
  node.Get("stationary_flow", &o->stationary_flow);
  node.Get("stationary_dynamic_flow", &o->stationary_dynamic_flow);
  node.Get("epipolar_threshold", &o->epipolar_threshold);
  node.Get("ransac_confidence", &o->ransac_confidence);
  node.Get("min_tracks", &o->min_tracks);
  node.Get("depth_test", &o->depth_test);
  node.Get("depth_ratio_threshold", &o->depth_ratio_threshold);
  node.Get("max_depth_spread", &o->max_depth_spread);
  node.Get("propagation_frames", &o->propagation_frames);
  node.Get("propagation_radius", &o->propagation_radius);
  node.Get("region_radius", &o->region_radius);
  node.Get("region_ratio", &o->region_ratio);
  node.Get("min_region_neighbours", &o->min_region_neighbours);
}

// `dynamic: {enabled, geometric, mask_provider, mask: {...}, <filter keys>, debug_every,
// ground_truth_counts}` (docs/dynamic.md).
void BindDynamic(const io::ConfigNode& node, frontend::DynamicSceneOptions* o) {
  node.Get("enabled", &o->enabled);
  node.Get("geometric", &o->geometric);
  node.Get("mask_provider", &o->mask_provider);
  if (o->mask_provider.empty()) {
    if (node.Child("mask")) node.Child("mask")->Fail("mask options given without a mask_provider");
  } else {
    BindPluginOptions<frontend::MaskProvider>(node, "mask", o->mask_provider, &o->mask_options,
                                              "mask_provider");
  }
  BindDynamicFilter(node, &o->filter);
  node.Get("debug_every", &o->debug_every);
  node.Get("ground_truth_counts", &o->ground_truth_counts);
  try {
    o->Check();
  } catch (const std::invalid_argument& e) {
    node.Fail(e.what());
  }
}

// A section's own Check() at its node, so that a bad value is reported at its key's line with
// its key path ("run.yaml:3: smoother.window_size: must be >= 2"), not at the file's first
// line with the C++ field name (SystemOptions::Check runs again after the whole file).
template <typename Options>
void CheckSection(const io::ConfigNode& node, const Options& options) {
  try {
    options.Check();
  } catch (const std::invalid_argument& e) {
    node.FailCheck(e.what());
  }
}

void BindSystemOptions(const io::ConfigNode& node, SystemOptions* options) {
  node.Get("deterministic", &options->deterministic);
  node.Get("queue_capacity", &options->queue_capacity);
  node.Get("loop_queue_capacity", &options->loop_queue_capacity);
  if (auto c = node.Child("tracker")) BindTracker(*c, options);
  if (auto c = node.Child("inertial")) BindInertial(*c, &options->inertial);
  if (auto c = node.Child("smoother")) {
    BindSmoother(*c, &options->smoother);
    CheckSection(*c, options->smoother);
  }
  if (auto c = node.Child("place_recognition")) {
    BindPlaceRecognition(*c, &options->place_recognition);
  }
  if (auto c = node.Child("loop_closing")) {
    BindLoopClosing(*c, &options->loop_closing);
    CheckSection(*c, options->loop_closing);
  }
  if (auto c = node.Child("loop_correction")) {
    BindLoopCorrection(*c, &options->loop_correction);
    BindGlobalBA(*c, options);
    CheckSection(*c, options->loop_correction);
  }
  if (auto c = node.Child("relocalization")) {
    BindRelocalization(*c, &options->relocalization);
    CheckSection(*c, options->relocalization);
  }
  if (auto c = node.Child("dynamic")) BindDynamic(*c, &options->tracker.dynamic);
}

SystemOptions LoadSystemOptions(const std::string& path, SystemOptions defaults) {
  const io::ConfigNode root = io::ConfigNode::Load(path);
  return io::LoadOptions<SystemOptions>(root, BindSystemOptions, std::move(defaults));
}

}  // namespace cairn::system
