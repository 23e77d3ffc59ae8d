// KITTI odometry reader: sequences/XX/{image_0, image_1, calib.txt, times.txt}, poses/XX.txt.
#include <algorithm>
#include <filesystem>
#include <map>

#include <opencv2/imgcodecs.hpp>

#include "cairn/core/strings.h"
#include "cairn/io/calibration.h"
#include "cairn/io/dataset.h"
#include "recorded_dataset.h"
#include "text_file.h"

namespace cairn::io::internal {
namespace {

namespace fs = std::filesystem;

bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

// The frames of an image folder: index (from the file name "000123.png") -> path.
std::map<std::size_t, std::string> ListFrames(const fs::path& folder) {
  std::map<std::size_t, std::string> frames;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(folder, ec)) {
    if (!e.is_regular_file() || e.path().extension() != ".png") continue;
    const std::string stem = e.path().stem().string();
    const bool digits =
        !stem.empty() && stem.size() <= 9 &&
        std::all_of(stem.begin(), stem.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (!digits) {
      throw ParseError(e.path().string(), 0,
                       "not a KITTI frame name (expected the frame index, e.g. 000042.png)");
    }
    frames.emplace(std::stoul(stem), e.path().string());
  }
  if (ec) throw ParseError(folder.string(), 0, "cannot list the folder (" + ec.message() + ")");
  return frames;
}

}  // namespace

std::unique_ptr<Dataset> OpenKitti(const std::string& path, const DatasetOptions& options) {
  RequireFolder(path, "dataset folder");
  const fs::path root(path);
  std::vector<std::string> names = options.cameras;
  if (names.empty()) {
    names.emplace_back("image_0");
    if (Exists(root / "image_1")) names.emplace_back("image_1");
  }
  std::vector<int> calib_index;
  std::vector<std::map<std::size_t, std::string>> streams;
  for (const std::string& cam : names) {
    if (cam.size() != 7 || cam.rfind("image_", 0) != 0 || cam[6] < '0' || cam[6] > '3') {
      throw std::invalid_argument("DatasetOptions::cameras: KITTI camera '" + cam +
                                  "' is not image_0 .. image_3");
    }
    calib_index.push_back(cam[6] - '0');
    RequireFolder((root / cam).string(), "KITTI camera '" + cam + "'");
    streams.push_back(ListFrames(root / cam));
    if (streams.back().empty()) throw ParseError((root / cam).string(), 0, "no PNG images");
  }
  // Stereo: the same frame indices in every folder.
  for (std::size_t c = 1; c < streams.size(); ++c) {
    const std::string counts = " (" + names[0] + " has " + std::to_string(streams[0].size()) +
                               " images, " + names[c] + " has " +
                               std::to_string(streams[c].size()) + ": mismatched stereo counts)";
    for (const auto& [index, file] : streams[0]) {
      if (streams[c].count(index) == 0) {
        const fs::path expected = root / names[c] / fs::path(file).filename();
        throw ParseError(expected.string(), 0,
                         core::StrCat("missing stereo partner of '", file, "'", counts));
      }
    }
    for (const auto& [index, file] : streams[c]) {
      if (streams[0].count(index) == 0) {
        const fs::path expected = root / names[0] / fs::path(file).filename();
        throw ParseError(expected.string(), 0,
                         core::StrCat("missing stereo partner of '", file, "'", counts));
      }
    }
  }

  // Times: line i of times.txt is the time of frame i.
  const std::string times_path =
      options.times_path.empty() ? (root / "times.txt").string() : options.times_path;
  std::vector<std::int64_t> times;
  ForEachDataLine(times_path, [&](std::size_t line_number, std::string_view line) {
    const std::vector<std::string_view> f = SplitExactly(line, false, 1, times_path, line_number);
    const std::int64_t t = ParseSecondsAsNanoseconds(f[0], "column 1", times_path, line_number);
    CheckIncreasing(times.empty() ? 0 : times.back(), t, !times.empty(), times_path, line_number);
    times.push_back(t);
  });

  std::vector<FrameRecord> frames;
  for (const auto& [index, file] : streams[0]) {
    if (index >= times.size()) {
      throw ParseError(file, 0,
                       "frame " + std::to_string(index) + " has no time in " + times_path + " (" +
                           std::to_string(times.size()) + " lines)");
    }
    FrameRecord f;
    f.timestamp_ns = times[index];
    for (const auto& stream : streams) {
      f.image_paths.push_back(stream.at(index));
      f.sources.emplace_back();
    }
    frames.push_back(std::move(f));
  }

  // Calibration: image size from the first image (calib.txt does not hold it).
  const std::string first = frames.front().image_paths.front();
  const cv::Mat probe = cv::imread(first, cv::IMREAD_UNCHANGED);
  if (probe.empty()) {
    throw ParseError(first, 0,
                     "cannot decode image '" + first + "' (missing, truncated or corrupt)");
  }
  const std::string calib_path =
      options.calibration_path.empty() ? (root / "calib.txt").string() : options.calibration_path;
  const factors::CameraRig all = ReadKittiCalibration(calib_path, probe.cols, probe.rows);
  factors::CameraRig rig;
  for (std::size_t c = 0; c < names.size(); ++c) {
    if (calib_index[c] >= all.num_cameras()) {
      throw ParseError(
          calib_path, 0,
          "no projection matrix P" + std::to_string(calib_index[c]) + " for " + names[c]);
    }
    rig.AddCamera("cam" + std::to_string(calib_index[c]), all.camera(calib_index[c]),
                  all.body_from_cam(calib_index[c]));
  }

  // Ground truth: poses/XX.txt beside sequences/ (cam0 poses, one per line of times.txt).
  const std::string name = BaseName(path);
  Trajectory ground_truth;
  if (!options.ground_truth_path.empty()) {
    ground_truth = ReadGroundTruth(options.ground_truth_path, options, TrajectoryFormat::kKitti,
                                   /*by_extension=*/false, times_path);
  } else {
    fs::path sequence = fs::absolute(root).lexically_normal();
    if (sequence.filename().empty()) sequence = sequence.parent_path();  // "sequences/00/"
    const fs::path poses = sequence.parent_path().parent_path() / "poses" / (name + ".txt");
    if (Exists(poses)) ground_truth = ReadKittiTrajectory(poses.string(), times_path);
  }
  auto dataset = std::make_unique<RecordedDataset>(
      DatasetKind::kKitti, name, std::move(rig), std::nullopt, std::move(ground_truth),
      std::move(frames), std::vector<ImuSample>(), options);
  dataset->SetCalibrationSources(
      std::vector<std::string>(names.size(), calib_path + ", with the size of " + first));
  return dataset;
}

}  // namespace cairn::io::internal
