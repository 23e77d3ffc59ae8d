// Datasets as streams of time-ordered measurements: camera frames (one image per camera of the
// rig, optionally a depth image) and IMU samples.
//
//   auto dataset = io::OpenDataset(io::DatasetKind::kEuroc, "/data/V1_01_easy");
//   while (std::optional<io::Measurement> m = dataset->Next()) {
//     if (const io::CameraFrame* frame = m->frame()) { ... frame->images[0] ... }
//     if (const io::ImuSample* imu = m->imu()) { ... }
//   }
//
// Streaming. Opening a dataset reads and validates its index files (csv / txt lists of
// timestamps and file names, the IMU log, calibration, ground truth) and checks that every image
// file it names exists; image pixels are read only by Next(), one frame at a time, so memory does
// not grow with the sequence length. Measurements come in non-decreasing timestamp order; an IMU
// sample with the same timestamp as a frame comes first (so IMU integration up to the frame time is
// available when the frame arrives).
//
// Time: int64 nanoseconds, as in the EuRoC/ASL files; TUM times (decimal seconds) are converted
// exactly (ParseSecondsAsNanoseconds in io/src/text_file.h), KITTI times (seconds in exponent
// notation) are rounded to the nearest nanosecond. Ground truth is an io::Trajectory (double
// seconds, world_from_body).
//
// Frames (DESIGN.md): rig().body_from_cam(i) maps camera i to the body frame. EuRoC/TUM-VI: the
// body is the IMU (T_BS of sensor.yaml); TUM RGB-D: the body is the colour camera (its ground truth
// is the camera pose); KITTI: the body is the left gray camera cam0 (its poses are cam0 poses).
//
// Images: cv::Mat as OpenCV decodes them (ImageMode::kUnchanged: 8-bit gray stays CV_8UC1, colour
// PNGs are CV_8UC3 in BGR order). Depth (TUM RGB-D): CV_32FC1 in metres, depth_png / depth_scale
// (5000 for TUM), 0 where the sensor has no measurement.
//
// Errors: every problem with the data is a ParseError naming the file and, where there is one, the
// line: a missing folder or index file "<path>: cannot open ..." / "<path>: missing ...", a
// malformed line "<file>:<line>: expected 2 columns, found 3", a duplicate or decreasing timestamp
// in an image list "<file>:<line>: duplicate timestamp ..." / "non-monotonic timestamp ..." (IMU
// logs: see below), an image file that does
// not exist "<index file>:<line>: image '<path>' does not exist", an image that cannot be decoded
// (truncated, corrupt) "<index file>:<line>: cannot decode image '<path>'" (thrown by Next()), an
// image whose size differs from the calibration, an unknown camera model in a calibration file, and
// stereo streams that do not match ("<cam0 index>:<line>: timestamp T has no frame in <cam1
// index> (5 rows in <cam0 index> vs 4 in <cam1 index>: mismatched stereo streams)"; KITTI:
// "<image_1/000001.png>: missing stereo partner of '<image_0/000001.png>' (image_0 has 26 images,
// image_1 has 1: mismatched stereo counts)"). The readers never crash on bad data. An image whose
// size differs from its camera's calibration throws ImageSizeError (a ParseError) from Next() /
// LoadFrame(), naming the image, its index file and line, and the calibration file.
//
// IMU logs (EuRoC/TUM-VI mav0/imu0/data.csv; the rules of core/imu_log_screen.h):
//  - a malformed row (not 7 columns, a field that is not a number or not an integer timestamp)
//    is a ParseError "<file>:<line>: ...", as above;
//  - a row with a NaN or infinite value, a row repeating the last kept timestamp and a row whose
//    timestamp goes back are DROPPED (the log keeps the first of equal rows, and skips rows until
//    it passes the last kept time again), each with a warning "<file>:<line>: ... sample
//    dropped" in warnings() (the first 10 of each kind listed, the rest summed up in one line)
//    and counted in imu_log_counts();
//  - a gap longer than 10 sample periods (the median interval of the kept rows) is kept as it is
//    and reported as a warning "<file>:<line>: gap of 0.25 s before this sample ..." (the
//    pipeline decides what to do with gaps; frontend::ImuBuffer flags them).
// An IMU log that starts after the first image (or ends before the last) is legal: the stream
// then opens with frames only, and the pipeline waits for IMU data before it uses any.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "cairn/core/imu_log_screen.h"
#include "cairn/factors/camera_rig.h"
#include "cairn/io/calibration.h"
#include "cairn/io/config.h"
#include "cairn/io/trajectory_io.h"

namespace cairn::io {

// Kept and dropped rows of an IMU log, and its gaps (see the header comment).
using ImuLogCounts = core::ImuLogCounts;

// An image whose size differs from its camera's calibration (the calibration does not belong to
// these images): "<index file>:<line>: image '<path>' is 640x480, the calibration of camera
// 'cam0' (<calibration file>) says 752x480".
class ImageSizeError : public ParseError {
 public:
  using ParseError::ParseError;
};

// One IMU reading (EuRoC imu0/data.csv: w_RS_S, a_RS_S in the IMU frame).
struct ImuSample {
  std::int64_t timestamp_ns = 0;
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();   // Angular rate [rad/s].
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();  // Specific force [m/s^2].
  double timestamp() const { return static_cast<double>(timestamp_ns) * 1e-9; }
};

// The images of all cameras of the rig at one time (rig().camera(i) took images[i]).
struct CameraFrame {
  std::int64_t timestamp_ns = 0;
  std::size_t index = 0;                 // 0, 1, 2, ... in stream order.
  std::vector<cv::Mat> images;           // Empty Mats when DatasetOptions::load_images is false.
  std::vector<std::string> image_paths;  // The files, always set.
  // With DatasetOptions::load_masks: the dynamic mask of each camera (CV_8UC1, non-zero on
  // moving objects; MaskPathOf(image_paths[i])), else empty.
  std::vector<cv::Mat> masks;
  std::vector<std::string> mask_paths;  // Set with load_masks.
  cv::Mat depth;                        // CV_32FC1 metres (TUM RGB-D), else empty.
  std::string depth_path;               // Empty when there is no depth.
  std::int64_t depth_timestamp_ns = 0;  // Time of the associated depth image.
  bool has_depth() const { return !depth_path.empty(); }
  double timestamp() const { return static_cast<double>(timestamp_ns) * 1e-9; }
};

// One element of the stream.
// NOLINTNEXTLINE(bugprone-exception-escape): variant's = never reaches std::get's throw
struct Measurement {
  std::variant<CameraFrame, ImuSample> data;

  std::int64_t timestamp_ns() const;
  // Pointers to the alternative held, or nullptr.
  const CameraFrame* frame() const { return std::get_if<CameraFrame>(&data); }
  const ImuSample* imu() const { return std::get_if<ImuSample>(&data); }
  CameraFrame* mutable_frame() { return std::get_if<CameraFrame>(&data); }
};

enum class DatasetKind { kEuroc, kTumRgbd, kTumVi, kKitti };
// "euroc", "tum_rgbd", "tum_vi", "kitti".
std::string ToString(DatasetKind kind);
// Inverse of ToString; throws std::invalid_argument listing the known names.
DatasetKind DatasetKindFromString(const std::string& name);

enum class ImageMode { kUnchanged, kGray, kColor };
// "unchanged", "gray", "color".
std::string ToString(ImageMode mode);
ImageMode ImageModeFromString(const std::string& name);

// TUM RGB-D colour camera intrinsics (https://cvg.cit.tum.de/data/datasets/rgbd-dataset/
// file_formats): fr1 / fr2 the exact 5-coefficient radial-tangential calibrations ("radtan5":
// k1 k2 p1 p2 k3), fr3 pinhole (its images are undistorted), the ROS default
// 525 / 525 / 319.5 / 239.5. kAuto picks by the folder name ("freiburg1" or "fr1", ...) and falls
// back to the ROS default.
enum class TumIntrinsics { kAuto, kFreiburg1, kFreiburg2, kFreiburg3, kRosDefault };
std::string ToString(TumIntrinsics intrinsics);
TumIntrinsics TumIntrinsicsFromString(const std::string& name);

// How to open a dataset; fields that do not apply to a kind are ignored. Relative override paths
// are taken as given (relative to the working directory).
struct DatasetOptions {
  // Decode the images in Next() (false: only image_paths are set, e.g. to list timestamps).
  bool load_images = true;
  // How images are decoded.
  ImageMode image_mode = ImageMode::kUnchanged;
  // Camera streams. EuRoC/TUM-VI: folders of mav0 (default: cam0, and cam1 when present);
  // KITTI: image folders (default: image_0, and image_1 when present). Ignored for TUM RGB-D.
  std::vector<std::string> cameras;
  // Ground-truth file overriding the dataset's own (EuRoC: mav0/state_groundtruth_estimate0/
  // data.csv, TUM-VI: mav0/mocap0/data.csv, TUM RGB-D: groundtruth.txt, KITTI:
  // <path>/../../poses/<name>.txt). Its format is ground_truth_format, or by the extension
  // (.csv: euroc, else tum; always kitti for KITTI). Missing default files give an empty ground
  // truth; a missing override is an error.
  std::string ground_truth_path;
  std::optional<TrajectoryFormat> ground_truth_format;
  // Calibration override. EuRoC: a Cairn rig YAML replacing the cameras' sensor.yaml files;
  // TUM-VI: a Kalibr camchain.yaml (default: <path>/dso/camchain.yaml when present, else the
  // sensor.yaml files); TUM RGB-D: a Cairn rig YAML (its first camera); KITTI: calib.txt
  // (default <path>/calib.txt).
  std::string calibration_path;
  // IMU calibration override (EuRoC/TUM-VI): an ASL sensor.yaml or a Kalibr imu.yaml. Default:
  // mav0/imu0/sensor.yaml, then <path>/dso/imu_config.yaml; without either, the factors::ImuNoise
  // defaults (the EuRoC ADIS16448 values) with rate_hz 0.
  std::string imu_calibration_path;
  // EuRoC/TUM-VI: rows of one camera before the first or after the last timestamp common to all
  // cameras are dropped (cameras start and stop at slightly different times; the MicroEuroc
  // cam1/data.csv lists 4 extra trailing rows). Rows missing in between are always an error.
  bool trim_unmatched_camera_ends = true;
  // EuRoC/TUM-VI: read the IMU log (mav0/imu0/data.csv).
  bool use_imu = true;
  // TUM RGB-D: largest |t_rgb - t_depth| of an associated pair [s] (associate.py's default).
  double max_association_difference = 0.02;
  // TUM RGB-D: depth PNG value per metre.
  double depth_scale = 5000.0;
  // TUM RGB-D: colour frames without a depth image within max_association_difference are dropped
  // (as associate.py does) unless this is true (they are then streamed without depth). Without any
  // depth list (depth.txt or depth/) every frame is kept.
  bool keep_frames_without_depth = false;
  // TUM RGB-D intrinsics when no calibration_path is given.
  TumIntrinsics tum_intrinsics = TumIntrinsics::kAuto;
  // KITTI: times file (default <path>/times.txt).
  std::string times_path;
  // Read each frame's per-camera dynamic masks (cairn sim's ground truth: mav0/camN/mask/<ns>.png,
  // rgbd/mask/<s>.png; MaskPathOf) into CameraFrame::masks. A frame whose mask file is missing,
  // cannot be decoded or differs in size from its image is a ParseError from Next()/LoadFrame()
  // naming the image's index file and line, the frame's timestamp and the mask.
  bool load_masks = false;

  // Throws std::invalid_argument naming the bad field.
  void Check() const;
};

// A stream of measurements from a recorded (or simulated) sequence. Not thread-safe.
class Dataset {
 public:
  virtual ~Dataset() = default;

  virtual DatasetKind kind() const = 0;
  // The sequence name (the dataset folder's name, e.g. "V1_01_easy", "00").
  virtual const std::string& name() const = 0;
  // The cameras, in the order of CameraFrame::images.
  virtual const factors::CameraRig& rig() const = 0;
  // The IMU calibration, or std::nullopt without an IMU.
  virtual const std::optional<ImuCalibration>& imu() const = 0;
  // Ground-truth poses world_from_body (empty when the dataset has none).
  virtual const Trajectory& ground_truth() const = 0;

  virtual std::size_t num_frames() const = 0;
  virtual std::size_t num_imu_samples() const = 0;
  // Every IMU sample, in time order (what Next() streams between the frames), without decoding
  // images; empty without an IMU or with DatasetOptions::use_imu false.
  virtual const std::vector<ImuSample>& imu_samples() const = 0;
  // Timestamps of all frames, in stream order.
  virtual std::vector<std::int64_t> frame_timestamps_ns() const = 0;

  // The next measurement, std::nullopt at the end. Throws ParseError when an image cannot be
  // decoded or has the wrong size (the stream then stays at that frame: calling Next() again
  // throws again).
  virtual std::optional<Measurement> Next() = 0;
  // The frame `index` (0 <= index < num_frames()) on its own, images loaded as for Next(); does
  // not move the stream. Throws std::out_of_range for a bad index.
  virtual CameraFrame LoadFrame(std::size_t index) const = 0;
  // Back to the first measurement.
  virtual void Rewind() = 0;

  // What the reader dropped or only reported instead of failing, "<file>:<line>: <what>" in file
  // order: IMU log rows and gaps (see the header comment). Empty for a clean dataset.
  virtual const std::vector<std::string>& warnings() const;
  // The IMU log's kept and dropped rows and its gaps (all zero without an IMU log).
  virtual const ImuLogCounts& imu_log_counts() const;
};

// The mask file of an image: the folder "mask" beside the image's folder, the same file name
// (mav0/cam0/data/<ns>.png -> mav0/cam0/mask/<ns>.png, rgbd/rgb/<s>.png -> rgbd/mask/<s>.png).
std::string MaskPathOf(const std::string& image_path);

// Binds a YAML map onto DatasetOptions (keys = the field names, enums by their ToString names,
// ground_truth_format by TrajectoryFormat's: tum, kitti, euroc). Use with LoadOptions:
//   DatasetOptions o = LoadOptions<DatasetOptions>(root.RequiredChild("dataset"),
//                                                  BindDatasetOptions);
void BindDatasetOptions(const ConfigNode& node, DatasetOptions* options);

// Opens the dataset at `path`: the sequence folder holding mav0/ (EuRoC, TUM-VI), the folder with
// rgb.txt or rgb/ (TUM RGB-D), the sequence folder sequences/XX with image_0/ (KITTI). Throws
// std::invalid_argument for bad options and ParseError for bad data (see the header comment).
std::unique_ptr<Dataset> OpenDataset(DatasetKind kind, const std::string& path,
                                     const DatasetOptions& options = {});

}  // namespace cairn::io
