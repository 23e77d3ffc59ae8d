// TUM RGB-D reader: rgb.txt / depth.txt ("timestamp filename"), groundtruth.txt (TUM trajectory).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "cairn/io/calibration.h"
#include "cairn/io/dataset.h"
#include "recorded_dataset.h"
#include "text_file.h"

namespace cairn::io::internal {
namespace {

namespace fs = std::filesystem;

struct ListEntry {
  std::int64_t timestamp_ns;
  std::string path;
  Source source;
};

bool Exists(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec);
}

// "<seconds> <file name relative to the dataset folder>" per line, '#' comments.
std::vector<ListEntry> ReadList(const fs::path& root, const std::string& list) {
  std::vector<ListEntry> entries;
  ForEachDataLine(list, [&](std::size_t line_number, std::string_view line) {
    const std::vector<std::string_view> f = SplitExactly(line, false, 2, list, line_number);
    const std::int64_t t = ParseSecondsAsNanoseconds(f[0], "column 1", list, line_number);
    CheckIncreasing(entries.empty() ? 0 : entries.back().timestamp_ns, t, !entries.empty(), list,
                    line_number);
    const Source source{list, line_number};
    const std::string path = (root / std::string(f[1])).string();
    RequireFile(path, source, "image");
    entries.push_back({t, path, source});
  });
  return entries;
}

// Without a list file: the PNG files of `folder`, each named by its timestamp in seconds.
std::vector<ListEntry> ListFolder(const fs::path& folder) {
  std::vector<ListEntry> entries;
  std::error_code ec;
  for (const fs::directory_entry& e : fs::directory_iterator(folder, ec)) {
    if (!e.is_regular_file() || e.path().extension() != ".png") continue;
    const std::string file = e.path().string();
    entries.push_back(
        {ParseSecondsAsNanoseconds(e.path().stem().string(), "file name", file, 0), file, {}});
  }
  if (ec) throw ParseError(folder.string(), 0, "cannot list the folder (" + ec.message() + ")");
  std::sort(entries.begin(), entries.end(),
            [](const ListEntry& a, const ListEntry& b) { return a.timestamp_ns < b.timestamp_ns; });
  for (std::size_t i = 1; i < entries.size(); ++i) {
    if (entries[i].timestamp_ns == entries[i - 1].timestamp_ns) {
      throw ParseError(entries[i].path, 0,
                       "duplicate timestamp (same time as '" + entries[i - 1].path + "')");
    }
  }
  return entries;
}

std::vector<ListEntry> ReadStream(const fs::path& root, const std::string& stream, bool required) {
  const fs::path list = root / (stream + ".txt");
  if (Exists(list)) return ReadList(root, list.string());
  if (Exists(root / stream)) return ListFolder(root / stream);
  if (required) {
    throw ParseError(list.string(), 0,
                     "cannot open for reading (no such file, and no '" + stream + "/' folder)");
  }
  return {};
}

factors::Camera TumCamera(TumIntrinsics preset, const std::string& path) {
  if (preset == TumIntrinsics::kAuto) {
    std::string name = BaseName(path);
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    preset = TumIntrinsics::kRosDefault;
    if (name.find("freiburg1") != std::string::npos || name.find("fr1") != std::string::npos) {
      preset = TumIntrinsics::kFreiburg1;
    } else if (name.find("freiburg2") != std::string::npos ||
               name.find("fr2") != std::string::npos) {
      preset = TumIntrinsics::kFreiburg2;
    } else if (name.find("freiburg3") != std::string::npos ||
               name.find("fr3") != std::string::npos) {
      preset = TumIntrinsics::kFreiburg3;
    }
  }
  using factors::CameraModelType;
  switch (preset) {
    case TumIntrinsics::kFreiburg1:
      return factors::Camera::Create(
          CameraModelType::kRadialTangentialK3, 640, 480,
          {517.3, 516.5, 318.6, 255.3, 0.2624, -0.9531, -0.0054, 0.0026, 1.1633});
    case TumIntrinsics::kFreiburg2:
      return factors::Camera::Create(
          CameraModelType::kRadialTangentialK3, 640, 480,
          {520.9, 521.0, 325.1, 249.7, 0.2312, -0.7849, -0.0033, -0.0001, 0.9172});
    case TumIntrinsics::kFreiburg3:
      return factors::Camera::Create(CameraModelType::kPinhole, 640, 480,
                                     {535.4, 539.2, 320.1, 247.6});
    default:
      return factors::Camera::Create(CameraModelType::kPinhole, 640, 480,
                                     {525.0, 525.0, 319.5, 239.5});
  }
}

// TUM depth maps are 16-bit grayscale PNGs. Reads the PNG header (IHDR: bit depth at byte 24,
// colour type at byte 25) and throws at the list line when it says otherwise; files that are not
// PNGs, or too short to tell, are left to the decoder (Next(), LoadFrame()).
void CheckDepthPngHeader(const std::string& path, const Source& source) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return;
  unsigned char header[26] = {};
  const std::size_t n = std::fread(header, 1, sizeof(header), f);
  std::fclose(f);
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n < sizeof(header) || !std::equal(kSignature, kSignature + 8, header)) return;
  const int bit_depth = header[24];
  const int colour_type = header[25];
  if (bit_depth == 16 && colour_type == 0) return;
  const std::string what =
      "depth image '" + path + "' is a " + std::to_string(bit_depth) + "-bit " +
      (colour_type == 0 ? "grayscale" : "colour") +
      " PNG; TUM depth images are 16-bit single-channel PNGs (value = depth_scale x metres)";
  if (source.file.empty()) throw ParseError(path, 0, what);
  throw ParseError(source.file, source.line, what);
}

}  // namespace

std::unique_ptr<Dataset> OpenTumRgbd(const std::string& path, const DatasetOptions& options) {
  RequireFolder(path, "dataset folder");
  const fs::path root(path);
  const std::vector<ListEntry> rgb = ReadStream(root, "rgb", true);
  if (rgb.empty()) throw ParseError((root / "rgb.txt").string(), 0, "no colour images");
  const std::vector<ListEntry> depth = ReadStream(root, "depth", false);

  // Association as TUM's associate.py: all pairs closer than the tolerance, taken greedily by
  // increasing time difference, each image used at most once.
  const std::int64_t tolerance = std::llround(options.max_association_difference * 1e9);
  struct Pair {
    std::int64_t difference;
    std::size_t rgb, depth;
  };
  std::vector<Pair> pairs;
  std::size_t start = 0;
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    while (start < depth.size() && depth[start].timestamp_ns < rgb[i].timestamp_ns - tolerance) {
      ++start;
    }
    for (std::size_t j = start;
         j < depth.size() && depth[j].timestamp_ns <= rgb[i].timestamp_ns + tolerance; ++j) {
      pairs.push_back({std::abs(depth[j].timestamp_ns - rgb[i].timestamp_ns), i, j});
    }
  }
  std::stable_sort(pairs.begin(), pairs.end(),
                   [](const Pair& a, const Pair& b) { return a.difference < b.difference; });
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::vector<std::size_t> depth_of(rgb.size(), kNone);
  std::vector<bool> depth_used(depth.size(), false);
  for (const Pair& p : pairs) {
    if (depth_of[p.rgb] != kNone || depth_used[p.depth]) continue;
    depth_of[p.rgb] = p.depth;
    depth_used[p.depth] = true;
  }

  std::vector<FrameRecord> frames;
  std::size_t dropped = 0, first_dropped = 0;
  for (std::size_t i = 0; i < rgb.size(); ++i) {
    FrameRecord f;
    f.timestamp_ns = rgb[i].timestamp_ns;
    f.image_paths = {rgb[i].path};
    f.sources = {rgb[i].source};
    if (depth_of[i] != kNone) {
      const ListEntry& d = depth[depth_of[i]];
      f.depth_path = d.path;
      f.depth_source = d.source;
      f.depth_timestamp_ns = d.timestamp_ns;
      if (options.load_images) CheckDepthPngHeader(d.path, d.source);
    } else if (!depth.empty() && !options.keep_frames_without_depth) {
      if (dropped++ == 0) first_dropped = i;
      continue;
    }
    frames.push_back(std::move(f));
  }

  // Calibration: the override, else a Cairn rig YAML beside the lists (`cairn sim --depth`
  // writes <seq>/rgbd/rig.yaml), else the built-in intrinsics.
  std::string calibration_path = options.calibration_path;
  if (calibration_path.empty() && Exists(root / "rig.yaml")) {
    calibration_path = (root / "rig.yaml").string();
  }
  factors::CameraRig rig;
  if (!calibration_path.empty()) {
    const RigCalibration calibration = ReadRigYaml(calibration_path);
    rig.AddCamera("rgb", calibration.rig.camera(0), calibration.rig.body_from_cam(0));
  } else {
    rig.AddCamera("rgb", TumCamera(options.tum_intrinsics, path), factors::SE3d());
  }

  Trajectory ground_truth;
  if (!options.ground_truth_path.empty()) {
    ground_truth = ReadGroundTruth(options.ground_truth_path, options, TrajectoryFormat::kTum,
                                   /*by_extension=*/true);
  } else if (Exists(root / "groundtruth.txt")) {
    // Real TUM ground truth has equal consecutive times (fr2/desk line 10863).
    ReadOptions read_options;
    read_options.allow_duplicate_timestamps = true;
    ground_truth = ReadTumTrajectory((root / "groundtruth.txt").string(), read_options);
  }
  auto dataset = std::make_unique<RecordedDataset>(
      DatasetKind::kTumRgbd, BaseName(path), std::move(rig), std::nullopt, std::move(ground_truth),
      std::move(frames), std::vector<ImuSample>(), options);
  if (dropped > kFewDroppedRows) {
    // associate.py drops a few colour frames; more means a short or sparse depth list.
    const Source& at = rgb[first_dropped].source;
    char tolerance_text[32];
    std::snprintf(tolerance_text, sizeof(tolerance_text), "%g", options.max_association_difference);
    dataset->AddWarning(
        (at.file.empty() ? rgb[first_dropped].path : at.file + ":" + std::to_string(at.line)) +
        ": " + std::to_string(dropped) + " of " + std::to_string(rgb.size()) +
        " colour frames dropped: no depth image within " + tolerance_text + " s (" +
        std::to_string(depth.size()) + " depth images listed)");
  }
  dataset->SetCalibrationSources({calibration_path.empty()
                                      ? "the built-in TUM intrinsics; pass a calibration file"
                                      : calibration_path});
  return dataset;
}

}  // namespace cairn::io::internal
