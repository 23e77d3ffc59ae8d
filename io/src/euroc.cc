// EuRoC/ASL and TUM-VI readers (the same mav0/ layout).
#include <algorithm>
#include <filesystem>
#include <memory>
#include <optional>

#include "cairn/core/imu_log_screen.h"

#include "cairn/io/calibration.h"
#include "cairn/io/dataset.h"
#include "recorded_dataset.h"
#include "text_file.h"

namespace cairn::io::internal {
namespace {

namespace fs = std::filesystem;

struct CsvRow {
  std::int64_t timestamp_ns;
  std::string image_path;
  std::size_t line;
};

struct CameraStream {
  std::string name;    // Folder name, e.g. "cam0".
  std::string folder;  // mav0/cam0
  std::string index;   // mav0/cam0/data.csv
  std::vector<CsvRow> rows;
};

// mav0/camN/data.csv: "timestamp [ns],filename", images in mav0/camN/data/.
std::vector<CsvRow> ReadImageIndex(const std::string& index, const std::string& data_folder) {
  std::vector<CsvRow> rows;
  ForEachDataLine(index, [&](std::size_t line_number, std::string_view line) {
    const std::vector<std::string_view> f = SplitExactly(line, true, 2, index, line_number);
    const std::int64_t t = ParseNanoseconds(f[0], "column 1", index, line_number);
    CheckIncreasing(rows.empty() ? 0 : rows.back().timestamp_ns, t, !rows.empty(), index,
                    line_number);
    if (f[1].empty()) throw ParseError(index, line_number, "column 2: empty file name");
    rows.push_back({t, (fs::path(data_folder) / std::string(f[1])).string(), line_number});
  });
  return rows;
}

// mav0/imu0/data.csv: "timestamp [ns], w_x, w_y, w_z [rad/s], a_x, a_y, a_z [m/s^2]". Malformed
// rows throw; non-finite values and duplicate or decreasing timestamps are dropped by `screen`.
std::vector<ImuSample> ReadImuCsv(const std::string& path, core::ImuLogScreen* screen) {
  std::vector<ImuSample> samples;
  ForEachDataLine(path, [&](std::size_t line_number, std::string_view line) {
    std::vector<std::string_view> f = SplitExactly(line, true, 7, path, line_number);
    ImuSample s;
    s.timestamp_ns = ParseNanoseconds(f[0], "column 1", path, line_number);
    f[0] = "0";  // Keeps the column numbers of ParseNumbers' messages.
    const std::vector<double> v = ParseNumbers(f, path, line_number, /*allow_non_finite=*/true);
    if (screen->Screen(line_number, s.timestamp_ns, {v[1], v[2], v[3], v[4], v[5], v[6]}) !=
        core::ImuLogScreen::Verdict::kKeep) {
      return;
    }
    s.gyro = Eigen::Vector3d(v[1], v[2], v[3]);
    s.accel = Eigen::Vector3d(v[4], v[5], v[6]);
    samples.push_back(s);
  });
  screen->Finish();
  return samples;
}

bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

// The camera streams named in options.cameras (default cam0, and cam1 when present).
std::vector<CameraStream> ReadCameraStreams(const fs::path& mav0, const DatasetOptions& options) {
  std::vector<std::string> names = options.cameras;
  if (names.empty()) {
    names.emplace_back("cam0");
    if (Exists(mav0 / "cam1")) names.emplace_back("cam1");
  }
  std::vector<CameraStream> streams;
  for (const std::string& cam : names) {
    CameraStream s;
    s.name = cam;
    s.folder = (mav0 / cam).string();
    RequireFolder(s.folder, "camera '" + cam + "'");
    s.index = (mav0 / cam / "data.csv").string();
    s.rows = ReadImageIndex(s.index, (mav0 / cam / "data").string());
    if (s.rows.empty()) throw ParseError(s.index, 0, "no images listed");
    streams.push_back(std::move(s));
  }
  return streams;
}

// Trims every stream to the time common to all (when asked, with more than one camera). More
// than kFewDroppedRows rows dropped from one stream is reported in `warnings` with the count.
void TrimToCommonInterval(const DatasetOptions& options, std::vector<CameraStream>* streams,
                          std::vector<std::string>* warnings) {
  std::int64_t first = (*streams)[0].rows.front().timestamp_ns;
  std::int64_t last = (*streams)[0].rows.back().timestamp_ns;
  for (const CameraStream& s : *streams) {
    first = std::max(first, s.rows.front().timestamp_ns);
    last = std::min(last, s.rows.back().timestamp_ns);
  }
  if (!options.trim_unmatched_camera_ends || streams->size() < 2) return;
  for (CameraStream& s : *streams) {
    if (first > last) {
      throw ParseError(s.index, 0, "no time common to all cameras (mismatched stereo streams)");
    }
    const auto outside = [&](const CsvRow& r) {
      return r.timestamp_ns < first || r.timestamp_ns > last;
    };
    const std::size_t listed = s.rows.size();
    const auto first_outside = std::find_if(s.rows.begin(), s.rows.end(), outside);
    const std::size_t first_dropped_line = first_outside == s.rows.end() ? 0 : first_outside->line;
    s.rows.erase(std::remove_if(s.rows.begin(), s.rows.end(), outside), s.rows.end());
    const std::size_t dropped = listed - s.rows.size();
    if (dropped > kFewDroppedRows) {
      warnings->push_back(s.index + ":" + std::to_string(first_dropped_line) + ": " +
                          std::to_string(dropped) + " of " + std::to_string(listed) +
                          " rows dropped: outside the time common to all cameras (" +
                          std::to_string(first) + " to " + std::to_string(last) +
                          " ns; is another camera's data.csv cut short?)");
    }
  }
}

// Every camera must list the same timestamps as the first; the error names the first row that
// has no partner.
void CheckStreamsMatch(const std::vector<CameraStream>& streams) {
  const CameraStream& reference = streams[0];
  for (std::size_t c = 1; c < streams.size(); ++c) {
    const CameraStream& other = streams[c];
    const std::string counts = " (" + std::to_string(reference.rows.size()) + " rows in " +
                               reference.index + " vs " + std::to_string(other.rows.size()) +
                               " in " + other.index + ": mismatched stereo streams)";
    std::size_t i = 0, j = 0;
    while (i < reference.rows.size() || j < other.rows.size()) {
      if (j == other.rows.size() || (i < reference.rows.size() &&
                                     reference.rows[i].timestamp_ns < other.rows[j].timestamp_ns)) {
        throw ParseError(reference.index, reference.rows[i].line,
                         "timestamp " + std::to_string(reference.rows[i].timestamp_ns) +
                             " has no frame in " + other.index + counts);
      }
      if (i == reference.rows.size() ||
          other.rows[j].timestamp_ns < reference.rows[i].timestamp_ns) {
        throw ParseError(other.index, other.rows[j].line,
                         "timestamp " + std::to_string(other.rows[j].timestamp_ns) +
                             " has no frame in " + reference.index + counts);
      }
      ++i;
      ++j;
    }
  }
}

std::vector<FrameRecord> MakeFrames(const std::vector<CameraStream>& streams) {
  std::vector<FrameRecord> frames(streams[0].rows.size());
  for (std::size_t k = 0; k < frames.size(); ++k) {
    frames[k].timestamp_ns = streams[0].rows[k].timestamp_ns;
    for (const CameraStream& s : streams) {
      const Source source{s.index, s.rows[k].line};
      RequireFile(s.rows[k].image_path, source, "image");
      frames[k].image_paths.push_back(s.rows[k].image_path);
      frames[k].sources.push_back(source);
    }
  }
  return frames;
}

// The rig: options.calibration_path (TUM-VI: dso/camchain.yaml by default) or each camera's
// sensor.yaml; `sources` gets the file of each camera.
factors::CameraRig ReadRig(const fs::path& root, const std::vector<CameraStream>& streams,
                           const DatasetOptions& options, bool tum_vi,
                           std::vector<std::string>* sources) {
  factors::CameraRig rig;
  std::string camchain = options.calibration_path;
  if (tum_vi && camchain.empty() && Exists(root / "dso" / "camchain.yaml")) {
    camchain = (root / "dso" / "camchain.yaml").string();
  }
  if (camchain.empty()) {
    for (const CameraStream& s : streams) {
      const std::string yaml = (fs::path(s.folder) / "sensor.yaml").string();
      const CameraCalibration c = ReadEurocCameraYaml(yaml, s.name);
      rig.AddCamera(s.name, c.camera, c.body_from_cam);
      sources->push_back(yaml);
    }
    return rig;
  }
  sources->assign(streams.size(), camchain);
  const RigCalibration calibration = tum_vi ? ReadKalibrCamchain(camchain) : ReadRigYaml(camchain);
  for (std::size_t c = 0; c < streams.size(); ++c) {
    int index = calibration.rig.FindCamera(streams[c].name);
    if (index < 0 && static_cast<int>(c) < calibration.rig.num_cameras()) {
      index = static_cast<int>(c);
    }
    if (index < 0) {
      throw ParseError(camchain, 0, "no calibration for camera '" + streams[c].name + "'");
    }
    rig.AddCamera(streams[c].name, calibration.rig.camera(index),
                  calibration.rig.body_from_cam(index));
  }
  return rig;
}

// mav0/imu0/data.csv and its calibration (imu0/sensor.yaml, TUM-VI dso/imu_config.yaml, or
// options.imu_calibration_path), when options.use_imu and the IMU exists.
std::optional<ImuCalibration> ReadImu(const fs::path& root, const fs::path& mav0,
                                      const DatasetOptions& options,
                                      std::vector<ImuSample>* samples,
                                      std::optional<core::ImuLogScreen>* screen) {
  if (!options.use_imu || !Exists(mav0 / "imu0")) return std::nullopt;
  const std::string log = (mav0 / "imu0" / "data.csv").string();
  *samples = ReadImuCsv(log, &screen->emplace(log));
  std::string imu_yaml = options.imu_calibration_path;
  if (imu_yaml.empty()) {
    for (const fs::path& p : {mav0 / "imu0" / "sensor.yaml", root / "dso" / "imu_config.yaml"}) {
      if (Exists(p)) {
        imu_yaml = p.string();
        break;
      }
    }
  }
  return imu_yaml.empty() ? ImuCalibration() : ReadImuYaml(imu_yaml);
}

Trajectory ReadSequenceGroundTruth(const fs::path& mav0, const DatasetOptions& options,
                                   bool tum_vi) {
  if (!options.ground_truth_path.empty()) {
    return ReadGroundTruth(options.ground_truth_path, options, TrajectoryFormat::kEuroc, true);
  }
  const fs::path gt =
      tum_vi ? mav0 / "mocap0" / "data.csv" : mav0 / "state_groundtruth_estimate0" / "data.csv";
  return Exists(gt) ? ReadEurocTrajectory(gt.string()) : Trajectory();
}

}  // namespace

std::unique_ptr<Dataset> OpenEuroc(const std::string& path, const DatasetOptions& options,
                                   bool tum_vi) {
  RequireFolder(path, "dataset folder");
  fs::path root(path);
  fs::path mav0 = root / "mav0";
  std::string name = BaseName(path);
  if (!Exists(mav0) && name == "mav0") {
    mav0 = root;
    name = BaseName(fs::absolute(root).lexically_normal().parent_path().string());
  }
  RequireFolder(mav0.string(), "the EuRoC/ASL layout <sequence>/mav0/{cam0,cam1,imu0}");

  // Cameras synchronised: identical timestamps in every camera, ends trimmed to the common
  // interval.
  std::vector<CameraStream> streams = ReadCameraStreams(mav0, options);
  std::vector<std::string> warnings;
  TrimToCommonInterval(options, &streams, &warnings);
  CheckStreamsMatch(streams);
  std::vector<FrameRecord> frames = MakeFrames(streams);
  std::vector<std::string> calibration_sources;
  factors::CameraRig rig = ReadRig(root, streams, options, tum_vi, &calibration_sources);
  std::vector<ImuSample> samples;
  std::optional<core::ImuLogScreen> screen;
  std::optional<ImuCalibration> imu = ReadImu(root, mav0, options, &samples, &screen);
  Trajectory ground_truth = ReadSequenceGroundTruth(mav0, options, tum_vi);
  auto dataset = std::make_unique<RecordedDataset>(
      tum_vi ? DatasetKind::kTumVi : DatasetKind::kEuroc, name, std::move(rig), std::move(imu),
      std::move(ground_truth), std::move(frames), std::move(samples), options);
  dataset->SetCalibrationSources(std::move(calibration_sources));
  for (std::string& w : warnings) dataset->AddWarning(std::move(w));
  if (screen) dataset->SetImuLogReport(screen->warnings(), screen->counts());
  return dataset;
}

}  // namespace cairn::io::internal
