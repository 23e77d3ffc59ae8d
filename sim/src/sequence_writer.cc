#include "cairn/sim/sequence_writer.h"

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>

#include <opencv2/imgcodecs.hpp>

namespace cairn::sim {
namespace {

namespace fs = std::filesystem;
using factors::SE3d;

// The shortest of %.15g, %.16g, %.17g that reads back as exactly x.
std::string Num(double x) {
  char buffer[40];
  for (int precision = 15; precision <= 17; ++precision) {
    std::snprintf(buffer, sizeof(buffer), "%.*g", precision, x);
    if (std::strtod(buffer, nullptr) == x) break;
  }
  return buffer;
}

// Buffered text output to one file; throws std::runtime_error naming the file.
class TextFile {
 public:
  explicit TextFile(std::string path) : path_(std::move(path)) {}
  TextFile& operator<<(const std::string& s) {
    text_ += s;
    return *this;
  }
  void Write() const {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out << text_;
    out.close();
    if (!out) throw std::runtime_error(path_ + ": cannot write");
  }

 private:
  std::string path_;
  std::string text_;
};

void MakeDirectories(const fs::path& path) {
  std::error_code error;
  fs::create_directories(path, error);
  if (error) {
    throw std::runtime_error(path.string() + ": cannot create folder (" + error.message() + ")");
  }
}

void WritePng(const fs::path& path, const cv::Mat& image) {
  bool ok = false;
  try {
    ok = cv::imwrite(path.string(), image, {cv::IMWRITE_PNG_COMPRESSION, 3});
  } catch (const cv::Exception& e) {
    throw std::runtime_error(path.string() + ": cannot write image (" + e.what() + ")");
  }
  if (!ok) throw std::runtime_error(path.string() + ": cannot write image");
}

// Row-major 4x4 of a transform, EuRoC T_BS layout (4 numbers per line).
std::string EurocMatrix(const SE3d& T, const std::string& indent) {
  const Eigen::Matrix4d m = T.Matrix();
  std::string s = "[";
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      s += Num(m(r, c));
      if (r == 3 && c == 3) break;
      s += c == 3 ? ",\n" + indent : ", ";
    }
  }
  return s + "]";
}

std::string FlatMatrix(const SE3d& T) {
  const Eigen::Matrix4d m = T.Matrix();
  std::string s = "[";
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) s += Num(m(r, c)) + (r == 3 && c == 3 ? "" : ", ");
  }
  return s + "]";
}

std::string List(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + Num(v[k]);
  return s + "]";
}

void WriteEurocCameraYaml(const fs::path& path, const std::string& name,
                          const factors::Camera& camera, const SE3d& body_from_cam,
                          double rate_hz) {
  const std::vector<double>& p = camera.params();
  std::string distortion_model = "radial-tangential";
  std::vector<double> coefficients(4, 0.0);
  // OpenCV's order after fx, fy, cx, cy: 4 or 5 radial-tangential coefficients, 8 rational, or 4
  // equidistant (io::ReadEurocCameraYaml reads them back into the same model).
  if (camera.model_type() != factors::CameraModelType::kPinhole) {
    coefficients.assign(p.begin() + 4, p.end());
  }
  if (camera.model_type() == factors::CameraModelType::kEquidistant) {
    distortion_model = "equidistant";
  } else if (camera.model_type() == factors::CameraModelType::kRational) {
    distortion_model = "rational_polynomial";
  }
  TextFile f(path.string());
  f << "%YAML:1.0\n"
    << "# General sensor definitions.\n"
    << "sensor_type: camera\n"
    << "comment: Cairn simulated camera " << name << "\n\n"
    << "# Sensor extrinsics wrt. the body-frame.\n"
    << "T_BS:\n  cols: 4\n  rows: 4\n  data: " << EurocMatrix(body_from_cam, "         ") << "\n\n"
    << "# Camera specific definitions.\n"
    << "rate_hz: " << Num(rate_hz) << "\n"
    << "resolution: [" << std::to_string(camera.width()) << ", " << std::to_string(camera.height())
    << "]\n"
    << "camera_model: pinhole\n"
    << "intrinsics: " << List({p[0], p[1], p[2], p[3]}) << " #fu, fv, cu, cv\n"
    << "distortion_model: " << distortion_model << "\n"
    << "distortion_coefficients: " << List(coefficients) << "\n";
  f.Write();
}

void WriteEurocImuYaml(const fs::path& path, const factors::ImuNoise& noise, double rate_hz) {
  TextFile f(path.string());
  f << "%YAML:1.0\n"
    << "#Default imu sensor yaml file\n"
    << "sensor_type: imu\n"
    << "comment: Cairn simulated IMU\n\n"
    << "# Sensor extrinsics wrt. the body-frame.\n"
    << "T_BS:\n  cols: 4\n  rows: 4\n  data: " << EurocMatrix(SE3d(), "         ") << "\n"
    << "rate_hz: " << Num(rate_hz) << "\n\n"
    << "# inertial sensor noise model parameters (static)\n"
    << "gyroscope_noise_density: " << Num(noise.gyro_noise_density)
    << "     # [ rad / s / sqrt(Hz) ]   ( gyro \"white noise\" )\n"
    << "gyroscope_random_walk: " << Num(noise.gyro_random_walk)
    << "       # [ rad / s^2 / sqrt(Hz) ] ( gyro bias diffusion )\n"
    << "accelerometer_noise_density: " << Num(noise.accel_noise_density)
    << "  # [ m / s^2 / sqrt(Hz) ]   ( accel \"white noise\" )\n"
    << "accelerometer_random_walk: " << Num(noise.accel_random_walk)
    << "    # [ m / s^3 / sqrt(Hz) ].  ( accel bias diffusion )\n";
  f.Write();
}

// Cairn rig YAML (io/calibration.h).
void WriteRigYaml(const fs::path& path, const factors::CameraRig& rig,
                  const std::vector<int>& cameras, bool identity_extrinsics, double camera_rate_hz,
                  const factors::ImuNoise* noise, double imu_rate_hz) {
  TextFile f(path.string());
  f << "# Cairn rig YAML, written by the simulator (cairn sim).\ncameras:\n";
  for (const int i : cameras) {
    const factors::Camera& camera = rig.camera(i);
    f << "  - name: " << rig.name(i) << "\n"
      << "    model: " << factors::CameraModelTypeToString(camera.model_type()) << "\n"
      << "    resolution: [" << std::to_string(camera.width()) << ", "
      << std::to_string(camera.height()) << "]\n"
      << "    params: " << List(camera.params()) << "\n"
      << "    body_from_cam: " << FlatMatrix(identity_extrinsics ? SE3d() : rig.body_from_cam(i))
      << "\n"
      << "    rate_hz: " << Num(camera_rate_hz) << "\n";
  }
  if (noise != nullptr) {
    f << "imu:\n"
      << "  rate_hz: " << Num(imu_rate_hz) << "\n"
      << "  body_from_imu: " << FlatMatrix(SE3d()) << "\n"
      << "  gyroscope_noise_density: " << Num(noise->gyro_noise_density) << "\n"
      << "  gyroscope_random_walk: " << Num(noise->gyro_random_walk) << "\n"
      << "  accelerometer_noise_density: " << Num(noise->accel_noise_density) << "\n"
      << "  accelerometer_random_walk: " << Num(noise->accel_random_walk) << "\n";
  }
  f.Write();
}

std::string TumLine(const std::string& time, const SE3d& pose) {
  const Eigen::Vector3d& t = pose.translation();
  const Eigen::Quaterniond& q = pose.rotation().quaternion();
  return time + " " + Num(t.x()) + " " + Num(t.y()) + " " + Num(t.z()) + " " + Num(q.x()) + " " +
         Num(q.y()) + " " + Num(q.z()) + " " + Num(q.w()) + "\n";
}

// Timestamps start_ns + round(k * period) while <= end_ns.
std::vector<std::int64_t> Clock(std::int64_t start_ns, std::int64_t end_ns, double rate_hz) {
  std::vector<std::int64_t> times;
  const double period_ns = 1e9 / rate_hz;
  for (std::int64_t k = 0;; ++k) {
    const std::int64_t ns = start_ns + std::llround(k * period_ns);
    if (ns > end_ns) break;
    times.push_back(ns);
  }
  return times;
}

bool IsNonEmptyDirectory(const fs::path& path) {
  std::error_code error;
  if (!fs::exists(path, error)) return false;
  if (!fs::is_directory(path, error)) return true;  // A file is in the way: also refused.
  return fs::directory_iterator(path, error) != fs::directory_iterator();
}

}  // namespace

std::string NanosecondsToSecondsString(std::int64_t ns) {
  const bool negative = ns < 0;
  // Magnitude in unsigned arithmetic (also for INT64_MIN).
  const std::uint64_t magnitude =
      negative ? ~static_cast<std::uint64_t>(ns) + 1 : static_cast<std::uint64_t>(ns);
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%s%" PRIu64 ".%09" PRIu64, negative ? "-" : "",
                static_cast<std::uint64_t>(magnitude / 1000000000u),
                static_cast<std::uint64_t>(magnitude % 1000000000u));
  return buffer;
}

void SequenceWriterOptions::Check() const {
  if (!(camera_rate_hz > 0.0) || !std::isfinite(camera_rate_hz)) {
    throw std::invalid_argument(
        "SequenceWriterOptions.camera_rate_hz must be finite and > 0 (got " + Num(camera_rate_hz) +
        ")");
  }
  imu.Check();
  render.Check();
  CheckBlackoutIntervals(blackouts);
}

std::string SequenceSummary::ToString() const {
  std::ostringstream s;
  s << output_dir << ": " << num_frames << " frames x " << num_cameras << " cameras, "
    << num_imu_samples << " IMU samples" << (imu_from_log ? " (real log)" : " (synthesised)")
    << ", " << duration << " s";
  if (num_dark_frames > 0) s << ", " << num_dark_frames << " dark frames";
  return s.str();
}

namespace {

// The IMU stream of the sequence: a real log aligned to the trajectory, or synthesised.
std::vector<ImuSample> SequenceImu(const SE3Spline& trajectory,
                                   const SequenceWriterOptions& options,
                                   const std::vector<ImuSample>* imu_log,
                                   ImuLogAlignment imu_log_alignment, SequenceSummary* summary) {
  if (imu_log != nullptr) {
    ImuLogAlignmentResult aligned = AlignImuLog(*imu_log, trajectory, imu_log_alignment);
    summary->imu_from_log = true;
    summary->imu_log_offset_ns = aligned.offset_ns;
    return std::move(aligned.samples);
  }
  ImuSynthesisOptions imu_options = options.imu;
  imu_options.seed = options.seed * 0x9E3779B97F4A7C15ull + 0x494D55ull;
  return SynthesizeImu(trajectory, imu_options);
}

// A non-empty output folder is refused without force; with force, only the entries the writer
// makes are removed (nothing else the user keeps there).
void ClearOutputFolder(const fs::path& root, bool force) {
  if (!IsNonEmptyDirectory(root)) return;
  if (!force) {
    throw std::runtime_error(root.string() +
                             ": the output folder exists and is not empty (force overwriting "
                             "with --force / SequenceWriterOptions::force)");
  }
  std::error_code error;
  if (!fs::is_directory(root, error)) {
    throw std::runtime_error(root.string() + ": exists and is not a folder");
  }
  for (const char* entry : {"mav0", "rgbd", "groundtruth.txt", "rig.yaml", "blackouts.csv"}) {
    fs::remove_all(root / entry, error);
    if (error) {
      throw std::runtime_error((root / entry).string() + ": cannot remove (" + error.message() +
                               ")");
    }
  }
}

// mav0/camN/{data,mask}, their sensor.yaml and the data.csv files (written at the end).
struct CameraFolders {
  std::vector<fs::path> dirs;
  std::vector<TextFile> csv;
};

CameraFolders MakeCameraFolders(const fs::path& mav0, const factors::CameraRig& rig,
                                const SequenceWriterOptions& options) {
  CameraFolders folders;
  for (int i = 0; i < rig.num_cameras(); ++i) {
    const fs::path dir = mav0 / ("cam" + std::to_string(i));
    MakeDirectories(dir / "data");
    if (options.write_masks) MakeDirectories(dir / "mask");
    WriteEurocCameraYaml(dir / "sensor.yaml", rig.name(i), rig.camera(i), rig.body_from_cam(i),
                         options.camera_rate_hz);
    folders.dirs.push_back(dir);
    folders.csv.emplace_back((dir / "data.csv").string());
    folders.csv.back() << "#timestamp [ns],filename\n";
  }
  return folders;
}

void WriteGroundTruthYaml(const fs::path& path) {
  TextFile gt_yaml(path.string());
  gt_yaml << "%YAML:1.0\n"
          << "# General sensor definitions.\n"
          << "sensor_type: visual-inertial\n"
          << "comment: Exact ground truth of the Cairn simulator (the trajectory spline).\n\n"
          << "# Sensor extrinsics wrt. the body-frame.\n"
          << "T_BS:\n  cols: 4\n  rows: 4\n  data: " << EurocMatrix(SE3d(), "         ") << "\n";
  gt_yaml.Write();
}

// mav0/imu0 and mav0/state_groundtruth_estimate0 (EuRoC) and groundtruth.txt (TUM), at the IMU
// times.
void WriteImuAndGroundTruth(const fs::path& root, const SE3Spline& trajectory,
                            const std::vector<ImuSample>& imu, const SequenceWriterOptions& options,
                            double imu_rate_hz) {
  const fs::path imu_dir = root / "mav0" / "imu0";
  const fs::path gt_dir = root / "mav0" / "state_groundtruth_estimate0";
  MakeDirectories(imu_dir);
  MakeDirectories(gt_dir);
  WriteEurocImuYaml(imu_dir / "sensor.yaml", options.imu.noise, imu_rate_hz);
  WriteGroundTruthYaml(gt_dir / "sensor.yaml");
  TextFile imu_csv((imu_dir / "data.csv").string());
  imu_csv << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
             "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  TextFile gt_csv((gt_dir / "data.csv").string());
  gt_csv << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
            "q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], "
            "b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], "
            "b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
  TextFile tum((root / "groundtruth.txt").string());
  tum << "# timestamp tx ty tz qx qy qz qw (world_from_body, body = IMU; Cairn simulator)\n";
  for (const ImuSample& s : imu) {
    const std::string ns = std::to_string(s.timestamp_ns);
    imu_csv << ns << "," << Num(s.gyro.x()) << "," << Num(s.gyro.y()) << "," << Num(s.gyro.z())
            << "," << Num(s.accel.x()) << "," << Num(s.accel.y()) << "," << Num(s.accel.z())
            << "\n";
    const SplineState state = trajectory.Evaluate(trajectory.TimeFromNs(s.timestamp_ns));
    const Eigen::Vector3d& p = state.world_from_body.translation();
    const Eigen::Quaterniond& q = state.world_from_body.rotation().quaternion();
    const Eigen::Vector3d& v = state.velocity;
    gt_csv << ns << "," << Num(p.x()) << "," << Num(p.y()) << "," << Num(p.z()) << "," << Num(q.w())
           << "," << Num(q.x()) << "," << Num(q.y()) << "," << Num(q.z()) << "," << Num(v.x())
           << "," << Num(v.y()) << "," << Num(v.z()) << "," << Num(s.bias.gyro.x()) << ","
           << Num(s.bias.gyro.y()) << "," << Num(s.bias.gyro.z()) << "," << Num(s.bias.accel.x())
           << "," << Num(s.bias.accel.y()) << "," << Num(s.bias.accel.z()) << "\n";
    tum << TumLine(NanosecondsToSecondsString(s.timestamp_ns), state.world_from_body);
  }
  imu_csv.Write();
  gt_csv.Write();
  tum.Write();
}

// Depth in metres (CV_32FC1) as TUM's 16-bit PNG values (metres * 5000, 0 = none).
cv::Mat TumDepth(const cv::Mat& depth) {
  cv::Mat depth16(depth.size(), CV_16UC1);
  for (int r = 0; r < depth.rows; ++r) {
    const float* in = depth.ptr<float>(r);
    std::uint16_t* out = depth16.ptr<std::uint16_t>(r);
    for (int c = 0; c < depth.cols; ++c) {
      const double value = std::round(static_cast<double>(in[c]) * 5000.0);
      out[c] = value > 0.0 ? static_cast<std::uint16_t>(std::min(value, 65535.0)) : 0;
    }
  }
  return depth16;
}

// The TUM RGB-D layout of camera 0 (rgbd/): rgb, depth, masks, lists and ground truth.
class RgbdWriter {
 public:
  RgbdWriter(const fs::path& rgbd, const factors::CameraRig& rig,
             const SequenceWriterOptions& options)
      : rgbd_(rgbd),
        write_masks_(options.write_masks),
        rgb_txt_((rgbd / "rgb.txt").string()),
        depth_txt_((rgbd / "depth.txt").string()),
        gt_((rgbd / "groundtruth.txt").string()) {
    MakeDirectories(rgbd / "rgb");
    MakeDirectories(rgbd / "depth");
    if (write_masks_) MakeDirectories(rgbd / "mask");
    WriteRigYaml(rgbd / "rig.yaml", rig, {0}, true, options.camera_rate_hz, nullptr, 0.0);
    rgb_txt_ << "# color images (8-bit grey), Cairn simulator\n# timestamp filename\n";
    depth_txt_ << "# depth maps (16-bit, metres * 5000), Cairn simulator\n# timestamp filename\n";
    gt_ << "# ground truth trajectory of " << rig.name(0)
        << " (world_from_cam), Cairn simulator\n# timestamp tx ty tz qx qy qz qw\n";
  }

  void Add(std::int64_t ns, const RenderedFrame& frame, const SE3d& world_from_cam) {
    const std::string seconds = NanosecondsToSecondsString(ns);
    WritePng(rgbd_ / "rgb" / (seconds + ".png"), frame.image);
    WritePng(rgbd_ / "depth" / (seconds + ".png"), TumDepth(frame.depth));
    if (write_masks_) WritePng(rgbd_ / "mask" / (seconds + ".png"), frame.dynamic_mask);
    rgb_txt_ << seconds << " rgb/" << seconds << ".png\n";
    depth_txt_ << seconds << " depth/" << seconds << ".png\n";
    gt_ << TumLine(seconds, world_from_cam);
  }

  void Write() {
    rgb_txt_.Write();
    depth_txt_.Write();
    gt_.Write();
  }

 private:
  fs::path rgbd_;
  bool write_masks_;
  TextFile rgb_txt_, depth_txt_, gt_;
};

// Seconds since the sequence start of a frame time (exact in integer nanoseconds).
double SequenceTime(std::int64_t ns, const SE3Spline& trajectory) {
  return static_cast<double>(ns - trajectory.start_ns()) * 1e-9;
}

// An all-black frame of `camera`: grey 0, depth 0 (invalid, when rendered), mask 0.
RenderedFrame DarkFrame(const factors::Camera& camera, bool depth) {
  RenderedFrame frame;
  frame.image = cv::Mat::zeros(camera.height(), camera.width(), CV_8UC1);
  frame.dynamic_mask = cv::Mat::zeros(camera.height(), camera.width(), CV_8UC1);
  if (depth) frame.depth = cv::Mat::zeros(camera.height(), camera.width(), CV_32FC1);
  return frame;
}

// blackouts.csv: per interval its dark frames (the first and last timestamps and the count).
int WriteBlackoutsCsv(const fs::path& path, const std::vector<BlackoutInterval>& blackouts,
                      const std::vector<std::int64_t>& frame_ns, const SE3Spline& trajectory) {
  TextFile csv(path.string());
  csv << "#start [s],duration [s],first dark frame [ns],last dark frame [ns],dark frames\n";
  int total = 0;
  for (const BlackoutInterval& b : blackouts) {
    std::int64_t first = -1, last = -1;
    int count = 0;
    for (const std::int64_t ns : frame_ns) {
      if (!InBlackout({b}, SequenceTime(ns, trajectory))) continue;
      if (count++ == 0) first = ns;
      last = ns;
    }
    csv << Num(b.start) << "," << Num(b.duration) << "," << std::to_string(first) << ","
        << std::to_string(last) << "," << std::to_string(count) << "\n";
    total += count;
  }
  csv.Write();
  return total;
}

// Renders every camera at every frame time into the camera folders (and rgbd/ for camera 0).
void RenderFrames(const World& world, const factors::CameraRig& rig, const SE3Spline& trajectory,
                  const std::vector<std::int64_t>& frame_ns, const SequenceWriterOptions& options,
                  CameraFolders* cameras, RgbdWriter* rgbd,
                  const SequenceProgressCallback& progress) {
  RenderOptions render_options = options.render;
  render_options.seed = options.seed;
  render_options.depth = options.write_depth;
  const Renderer renderer(world, render_options);
  const double t0 = trajectory.start_time();
  const int num_frames = static_cast<int>(frame_ns.size());
  if (progress) progress({0, num_frames});
  for (int k = 0; k < num_frames; ++k) {
    const std::int64_t ns = frame_ns[k];
    const double t = trajectory.TimeFromNs(ns);
    const bool dark = InBlackout(options.blackouts, SequenceTime(ns, trajectory));
    const std::string name = std::to_string(ns) + ".png";
    for (int i = 0; i < rig.num_cameras(); ++i) {
      const SE3d& body_from_cam = rig.body_from_cam(i);
      const auto world_from_cam_at = [&](double tau) {
        const double time = std::clamp(t0 + tau, trajectory.start_time(), trajectory.end_time());
        return trajectory.Pose(time) * body_from_cam;
      };
      const RenderedFrame frame = dark ? DarkFrame(rig.camera(i), render_options.depth)
                                       : renderer.Render(rig.camera(i), world_from_cam_at, t - t0);
      WritePng(cameras->dirs[i] / "data" / name, frame.image);
      if (options.write_masks) WritePng(cameras->dirs[i] / "mask" / name, frame.dynamic_mask);
      cameras->csv[i] << std::to_string(ns) << "," << name << "\n";
      if (i == 0 && rgbd != nullptr) rgbd->Add(ns, frame, trajectory.Pose(t) * body_from_cam);
    }
    if (progress) progress({k + 1, num_frames});
  }
}

}  // namespace

SequenceSummary WriteSequence(const std::string& output_dir, const World& world,
                              const factors::CameraRig& rig, const SE3Spline& trajectory,
                              const SequenceWriterOptions& options,
                              const std::vector<ImuSample>* imu_log,
                              ImuLogAlignment imu_log_alignment,
                              const SequenceProgressCallback& progress) {
  options.Check();
  if (output_dir.empty()) throw std::invalid_argument("WriteSequence: output_dir is empty");
  if (rig.num_cameras() == 0) throw std::invalid_argument("WriteSequence: the rig has no camera");
  const std::vector<std::int64_t> frame_ns =
      Clock(trajectory.start_ns(), trajectory.end_ns(), options.camera_rate_hz);
  if (frame_ns.size() < 2) {
    throw std::invalid_argument("WriteSequence: the trajectory (" + Num(trajectory.duration()) +
                                " s) is shorter than one camera period");
  }
  CheckBlackoutIntervals(options.blackouts, trajectory.duration());
  // The IMU before anything is written (a bad log leaves the folder untouched).
  SequenceSummary summary;
  const std::vector<ImuSample> imu =
      SequenceImu(trajectory, options, imu_log, imu_log_alignment, &summary);

  const fs::path root(output_dir);
  ClearOutputFolder(root, options.force);
  const fs::path mav0 = root / "mav0";
  MakeDirectories(mav0);
  {
    TextFile body((mav0 / "body.yaml").string());
    body << "%YAML:1.0\ncomment: Cairn simulated sensor head\n";
    body.Write();
  }
  CameraFolders cameras = MakeCameraFolders(mav0, rig, options);
  std::vector<int> all_cameras;
  all_cameras.reserve(static_cast<std::size_t>(rig.num_cameras()));
  for (int i = 0; i < rig.num_cameras(); ++i) all_cameras.push_back(i);
  const double imu_rate_hz =
      summary.imu_from_log && imu.size() > 1
          ? 1e9 * (imu.size() - 1) /
                static_cast<double>(imu.back().timestamp_ns - imu.front().timestamp_ns)
          : options.imu.rate_hz;
  WriteRigYaml(root / "rig.yaml", rig, all_cameras, false, options.camera_rate_hz,
               &options.imu.noise, imu_rate_hz);
  WriteImuAndGroundTruth(root, trajectory, imu, options, imu_rate_hz);

  std::optional<RgbdWriter> rgbd;
  if (options.write_depth) rgbd.emplace(root / "rgbd", rig, options);
  RenderFrames(world, rig, trajectory, frame_ns, options, &cameras, rgbd ? &*rgbd : nullptr,
               progress);
  for (const TextFile& csv : cameras.csv) csv.Write();
  if (rgbd) rgbd->Write();
  if (!options.blackouts.empty()) {
    summary.num_dark_frames =
        WriteBlackoutsCsv(root / "blackouts.csv", options.blackouts, frame_ns, trajectory);
  }

  summary.output_dir = output_dir;
  summary.num_cameras = rig.num_cameras();
  summary.num_frames = static_cast<int>(frame_ns.size());
  summary.num_imu_samples = static_cast<int>(imu.size());
  summary.duration = trajectory.duration();
  return summary;
}

}  // namespace cairn::sim
