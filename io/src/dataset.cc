#include "cairn/io/dataset.h"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cairn/core/enum_names.h"
#include "cairn/core/strings.h"
#include "recorded_dataset.h"
#include "text_file.h"

namespace cairn::io {

// Readers (euroc.cc, tum_rgbd.cc, kitti.cc).
namespace internal {
std::unique_ptr<Dataset> OpenEuroc(const std::string& path, const DatasetOptions& options,
                                   bool tum_vi);
std::unique_ptr<Dataset> OpenTumRgbd(const std::string& path, const DatasetOptions& options);
std::unique_ptr<Dataset> OpenKitti(const std::string& path, const DatasetOptions& options);
}  // namespace internal

namespace {

namespace fs = std::filesystem;

[[noreturn]] void FailAt(const internal::Source& source, const std::string& path,
                         const std::string& what) {
  if (source.file.empty()) throw ParseError(path, 0, what);
  throw ParseError(source.file, source.line, what);
}

cv::Mat Decode(const std::string& path, int flags, const internal::Source& source) {
  cv::Mat image;
  try {
    image = cv::imread(path, flags);
  } catch (const cv::Exception& e) {
    FailAt(source, path, "cannot decode image '" + path + "' (" + e.what() + ")");
  }
  if (image.empty()) {
    FailAt(source, path,
           "cannot decode image '" + path + "' (missing, unreadable, truncated or corrupt)");
  }
  return image;
}

// The image size check of LoadFrame: ImageSizeError naming the image, its index row and the
// calibration.
void CheckImageSize(const cv::Mat& image, const std::string& path, const internal::Source& source,
                    const std::string& camera_name, const factors::Camera& camera,
                    const std::string& calibration) {
  if (image.cols == camera.width() && image.rows == camera.height()) return;
  const std::string what = "image '" + path + "' is " + std::to_string(image.cols) + "x" +
                           std::to_string(image.rows) + ", the calibration of camera '" +
                           camera_name + "'" +
                           (calibration.empty() ? "" : " (" + calibration + ")") + " says " +
                           std::to_string(camera.width()) + "x" + std::to_string(camera.height());
  if (source.file.empty()) throw ImageSizeError(path, 0, what);
  throw ImageSizeError(source.file, source.line, what);
}

}  // namespace

const std::vector<std::string>& Dataset::warnings() const {
  static const std::vector<std::string> kNone;
  return kNone;
}

const ImuLogCounts& Dataset::imu_log_counts() const {
  static const ImuLogCounts kNone;
  return kNone;
}

std::int64_t Measurement::timestamp_ns() const {
  if (const CameraFrame* f = frame()) return f->timestamp_ns;
  return std::get<ImuSample>(data).timestamp_ns;
}

namespace {
constexpr core::EnumNames<DatasetKind, 4> kKindNames("dataset kind",
                                                     {{{DatasetKind::kEuroc, "euroc"},
                                                       {DatasetKind::kTumRgbd, "tum_rgbd"},
                                                       {DatasetKind::kTumVi, "tum_vi"},
                                                       {DatasetKind::kKitti, "kitti"}}});
}  // namespace

std::string ToString(DatasetKind kind) { return kKindNames.ToString(kind); }

DatasetKind DatasetKindFromString(const std::string& name) { return kKindNames.FromString(name); }

namespace {
constexpr core::EnumNames<ImageMode, 3> kImageModeNames("image mode",
                                                        {{{ImageMode::kUnchanged, "unchanged"},
                                                          {ImageMode::kGray, "gray"},
                                                          {ImageMode::kColor, "color"}}});
}  // namespace

std::string ToString(ImageMode mode) { return kImageModeNames.ToString(mode); }

ImageMode ImageModeFromString(const std::string& name) { return kImageModeNames.FromString(name); }

namespace {
constexpr core::EnumNames<TumIntrinsics, 5> kTumIntrinsicsNames(
    "TUM intrinsics", {{{TumIntrinsics::kAuto, "auto"},
                        {TumIntrinsics::kFreiburg1, "fr1"},
                        {TumIntrinsics::kFreiburg2, "fr2"},
                        {TumIntrinsics::kFreiburg3, "fr3"},
                        {TumIntrinsics::kRosDefault, "ros_default"}}});
}  // namespace

std::string ToString(TumIntrinsics intrinsics) { return kTumIntrinsicsNames.ToString(intrinsics); }

TumIntrinsics TumIntrinsicsFromString(const std::string& name) {
  return kTumIntrinsicsNames.FromString(name);
}

void DatasetOptions::Check() const {
  if (!(max_association_difference >= 0.0 && std::isfinite(max_association_difference))) {
    throw std::invalid_argument(
        "DatasetOptions::max_association_difference must be finite and >= 0");
  }
  if (!(depth_scale > 0.0 && std::isfinite(depth_scale))) {
    throw std::invalid_argument("DatasetOptions::depth_scale must be finite and positive");
  }
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].empty()) throw std::invalid_argument("DatasetOptions::cameras: empty name");
    for (std::size_t j = 0; j < i; ++j) {
      if (cameras[i] == cameras[j]) {
        throw std::invalid_argument("DatasetOptions::cameras: '" + cameras[i] + "' given twice");
      }
    }
  }
}

void BindDatasetOptions(const ConfigNode& node, DatasetOptions* o) {
  node.Get("load_images", &o->load_images);
  node.GetEnum("image_mode", &o->image_mode, &ImageModeFromString);
  node.Get("cameras", &o->cameras);
  node.Get("ground_truth_path", &o->ground_truth_path);
  TrajectoryFormat format = TrajectoryFormat::kTum;
  if (node.GetEnum("ground_truth_format", &format, &TrajectoryFormatFromString)) {
    o->ground_truth_format = format;
  }
  node.Get("calibration_path", &o->calibration_path);
  node.Get("imu_calibration_path", &o->imu_calibration_path);
  node.Get("trim_unmatched_camera_ends", &o->trim_unmatched_camera_ends);
  node.Get("use_imu", &o->use_imu);
  node.Get("max_association_difference", &o->max_association_difference);
  node.Get("depth_scale", &o->depth_scale);
  node.Get("keep_frames_without_depth", &o->keep_frames_without_depth);
  node.GetEnum("tum_intrinsics", &o->tum_intrinsics, &TumIntrinsicsFromString);
  node.Get("times_path", &o->times_path);
  node.Get("load_masks", &o->load_masks);
}

std::string MaskPathOf(const std::string& image_path) {
  const fs::path image(image_path);
  return (image.parent_path().parent_path() / "mask" / image.filename()).string();
}

std::unique_ptr<Dataset> OpenDataset(DatasetKind kind, const std::string& path,
                                     const DatasetOptions& options) {
  options.Check();
  switch (kind) {
    case DatasetKind::kEuroc:
      return internal::OpenEuroc(path, options, /*tum_vi=*/false);
    case DatasetKind::kTumVi:
      return internal::OpenEuroc(path, options, /*tum_vi=*/true);
    case DatasetKind::kTumRgbd:
      return internal::OpenTumRgbd(path, options);
    case DatasetKind::kKitti:
      return internal::OpenKitti(path, options);
  }
  throw std::invalid_argument("OpenDataset: unknown DatasetKind value");
}

namespace internal {

RecordedDataset::RecordedDataset(DatasetKind kind, std::string name, factors::CameraRig rig,
                                 std::optional<ImuCalibration> imu, Trajectory ground_truth,
                                 std::vector<FrameRecord> frames,
                                 std::vector<ImuSample> imu_samples, const DatasetOptions& options)
    : kind_(kind),
      name_(std::move(name)),
      rig_(std::move(rig)),
      imu_(std::move(imu)),
      ground_truth_(std::move(ground_truth)),
      frames_(std::move(frames)),
      imu_samples_(std::move(imu_samples)),
      options_(options) {}

std::vector<std::int64_t> RecordedDataset::frame_timestamps_ns() const {
  std::vector<std::int64_t> out;
  out.reserve(frames_.size());
  for (const FrameRecord& f : frames_) out.push_back(f.timestamp_ns);
  return out;
}

std::optional<Measurement> RecordedDataset::Next() {
  const bool have_frame = next_frame_ < frames_.size();
  const bool have_imu = next_imu_ < imu_samples_.size();
  if (!have_frame && !have_imu) return std::nullopt;
  if (have_imu &&
      (!have_frame || imu_samples_[next_imu_].timestamp_ns <= frames_[next_frame_].timestamp_ns)) {
    return Measurement{imu_samples_[next_imu_++]};
  }
  Measurement m{LoadFrame(next_frame_)};  // May throw; the stream then stays at this frame.
  ++next_frame_;
  return m;
}

CameraFrame RecordedDataset::LoadFrame(std::size_t index) const {
  if (index >= frames_.size()) {
    throw std::out_of_range("Dataset::LoadFrame: index " + std::to_string(index) +
                            " >= " + std::to_string(frames_.size()) + " frames");
  }
  const FrameRecord& record = frames_[index];
  CameraFrame frame;
  frame.timestamp_ns = record.timestamp_ns;
  frame.index = index;
  frame.image_paths = record.image_paths;
  frame.images.resize(record.image_paths.size());
  frame.depth_path = record.depth_path;
  frame.depth_timestamp_ns = record.depth_timestamp_ns;
  if (!options_.load_images) return frame;
  const int flags = options_.image_mode == ImageMode::kGray    ? cv::IMREAD_GRAYSCALE
                    : options_.image_mode == ImageMode::kColor ? cv::IMREAD_COLOR
                                                               : cv::IMREAD_UNCHANGED;
  for (std::size_t c = 0; c < record.image_paths.size(); ++c) {
    const std::string& path = record.image_paths[c];
    cv::Mat image = Decode(path, flags, record.sources[c]);
    CheckImageSize(image, path, record.sources[c], rig_.name(static_cast<int>(c)),
                   rig_.camera(static_cast<int>(c)),
                   c < calibration_sources_.size() ? calibration_sources_[c] : "");
    frame.images[c] = std::move(image);
  }
  if (options_.load_masks) LoadMasks(record, &frame);
  if (!record.depth_path.empty()) {
    const cv::Mat raw = Decode(record.depth_path, cv::IMREAD_ANYDEPTH, record.depth_source);
    if (raw.type() != CV_16UC1) {
      FailAt(record.depth_source, record.depth_path,
             "depth image '" + record.depth_path + "' is not a 16-bit single-channel PNG");
    }
    if (raw.size() != frame.images[0].size()) {
      FailAt(record.depth_source, record.depth_path,
             "depth image '" + record.depth_path + "' is " + std::to_string(raw.cols) + "x" +
                 std::to_string(raw.rows) + ", the colour image " +
                 std::to_string(frame.images[0].cols) + "x" + std::to_string(frame.images[0].rows));
    }
    raw.convertTo(frame.depth, CV_32FC1, 1.0 / options_.depth_scale);
  }
  return frame;
}

void RecordedDataset::LoadMasks(const FrameRecord& record, CameraFrame* frame) const {
  const std::string when = "frame " + std::to_string(record.timestamp_ns) + ": ";
  for (std::size_t c = 0; c < record.image_paths.size(); ++c) {
    const std::string path = MaskPathOf(record.image_paths[c]);
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
      FailAt(record.sources[c], path,
             core::StrCat(when, "mask '", path, "' does not exist (load_masks is set)"));
    }
    cv::Mat mask = Decode(path, cv::IMREAD_GRAYSCALE, record.sources[c]);
    if (mask.size() != frame->images[c].size()) {
      FailAt(record.sources[c], path,
             core::StrCat(when, "mask '", path, "' is ", mask.cols, "x", mask.rows,
                          ", the image is ", frame->images[c].cols, "x", frame->images[c].rows));
    }
    frame->mask_paths.push_back(path);
    frame->masks.push_back(std::move(mask));
  }
}

void RequireFile(const std::string& path, const Source& source, const std::string& what) {
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return;
  FailAt(source, path, what + " '" + path + "' does not exist");
}

void RequireFolder(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return;
  throw ParseError(path, 0, "missing folder (" + what + ")");
}

Trajectory ReadGroundTruth(const std::string& path, const DatasetOptions& options,
                           TrajectoryFormat default_format, bool by_extension,
                           const std::string& times_path) {
  TrajectoryFormat format = default_format;
  if (options.ground_truth_format) {
    format = *options.ground_truth_format;
  } else if (by_extension) {
    format =
        fs::path(path).extension() == ".csv" ? TrajectoryFormat::kEuroc : TrajectoryFormat::kTum;
  }
  return ReadTrajectory(path, format, format == TrajectoryFormat::kKitti ? times_path : "");
}

std::string BaseName(const std::string& path) {
  fs::path p(path);
  while (!p.empty() && p.filename().empty()) p = p.parent_path();
  p = fs::absolute(p).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string();
}

}  // namespace internal
}  // namespace cairn::io
