// The entry points of io/ and backend/ readers (cairn_fuzz_readers: no system/ or plugins/).
#include "fuzz_entry_points.h"

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cairn/backend/bal_problem.h"
#include "cairn/backend/g2o_io.h"
#include "cairn/backend/pose_graph_2d.h"
#include "cairn/io/calibration.h"
#include "cairn/io/dataset.h"
#include "cairn/io/trajectory_io.h"

namespace cairn::fuzz {
namespace {

namespace fs = std::filesystem;

void WriteBytes(const fs::path& path, std::string_view bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("fuzz fixture: cannot write " + path.string());
}

std::string ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Two image times of the fixtures' image folders (EuRoC nanoseconds, TUM seconds).
constexpr const char* kImage0 = "1403715273262142976";
constexpr const char* kImage1 = "1403715273312143104";
constexpr const char* kTum0 = "1305031102.175304";
constexpr const char* kTum1 = "1305031102.211214";

factors::Camera SmallCamera() {
  return factors::Camera::Create(factors::CameraModelType::kRadialTangential, 16, 12,
                                 {20.0, 20.0, 7.5, 5.5, -0.1, 0.01, 0.0, 0.0});
}

io::DatasetOptions Listing() {
  io::DatasetOptions options;
  options.load_images = false;
  options.use_imu = true;
  return options;
}

void OpenEurocFixture(const std::string& f) {
  io::OpenDataset(io::DatasetKind::kEuroc, f + "/euroc", Listing());
}
void OpenEurocImuFixture(const std::string& f) {
  io::OpenDataset(io::DatasetKind::kEuroc, f + "/euroc_imu", Listing());
}
void OpenTumViFixture(const std::string& f) {
  io::OpenDataset(io::DatasetKind::kTumVi, f + "/tumvi", Listing());
}
void OpenTumFixture(const std::string& f) {
  io::OpenDataset(io::DatasetKind::kTumRgbd, f + "/tum", Listing());
}
void OpenKittiFixture(const std::string& f) {
  io::OpenDataset(io::DatasetKind::kKitti, f + "/kitti/sequences/00", Listing());
}
void ReadSensorYaml(const std::string& f) { io::ReadEurocCameraYaml(f + "/sensor.yaml"); }
void ReadImuYamlFile(const std::string& f) { io::ReadImuYaml(f + "/imu.yaml"); }
void ReadKalibr(const std::string& f) { io::ReadKalibrCamchain(f + "/camchain.yaml"); }
void ReadRig(const std::string& f) { io::ReadRigYaml(f + "/rig.yaml"); }
void ReadKittiCalib(const std::string& f) { io::ReadKittiCalibration(f + "/calib.txt", 1241, 376); }
void ReadTum(const std::string& f) { io::ReadTumTrajectory(f + "/trajectory_tum.txt"); }
void ReadKitti(const std::string& f) { io::ReadKittiTrajectory(f + "/trajectory_kitti.txt"); }
void ReadEuroc(const std::string& f) { io::ReadEurocTrajectory(f + "/trajectory_euroc.csv"); }
void ReadG2o(const std::string& f) { backend::ReadG2oGraph(f + "/graph.g2o"); }
void ReadBalFile(const std::string& f) { backend::ReadBal(f + "/problem.txt"); }

std::string ReaderValidSeed(const std::string& name, const std::string& scratch);

const std::vector<EntryPoint> kReaderEntryPoints = {
    {"euroc_index", "euroc/mav0/cam0/data.csv", OpenEurocFixture, ReaderValidSeed},
    {"euroc_imu", "euroc_imu/mav0/imu0/data.csv", OpenEurocImuFixture, ReaderValidSeed},
    {"tumvi_index", "tumvi/mav0/cam0/data.csv", OpenTumViFixture, ReaderValidSeed},
    {"tum_index", "tum/rgb.txt", OpenTumFixture, ReaderValidSeed},
    {"kitti_times", "kitti/sequences/00/times.txt", OpenKittiFixture, ReaderValidSeed},
    {"sensor_yaml", "sensor.yaml", ReadSensorYaml, ReaderValidSeed},
    {"imu_yaml", "imu.yaml", ReadImuYamlFile, ReaderValidSeed},
    {"kalibr_camchain", "camchain.yaml", ReadKalibr, ReaderValidSeed},
    {"rig_yaml", "rig.yaml", ReadRig, ReaderValidSeed},
    {"kitti_calib", "calib.txt", ReadKittiCalib, ReaderValidSeed},
    {"trajectory_tum", "trajectory_tum.txt", ReadTum, ReaderValidSeed},
    {"trajectory_kitti", "trajectory_kitti.txt", ReadKitti, ReaderValidSeed},
    {"trajectory_euroc", "trajectory_euroc.csv", ReadEuroc, ReaderValidSeed},
    {"g2o", "graph.g2o", ReadG2o, ReaderValidSeed},
    {"bal", "problem.txt", ReadBalFile, ReaderValidSeed},
};

std::string EurocIndex() {
  return std::string("#timestamp [ns],filename\n") + kImage0 + "," + kImage0 + ".png\n" + kImage1 +
         "," + kImage1 + ".png\n";
}

// An ASL camera folder with sensor.yaml, two images and data.csv listing them.
void WriteAslCamera(const fs::path& mav0) {
  fs::create_directories(mav0 / "cam0" / "data");
  io::CameraCalibration c;
  c.name = "cam0";
  c.camera = SmallCamera();
  c.rate_hz = 20.0;
  io::WriteEurocCameraYaml((mav0 / "cam0" / "sensor.yaml").string(), c, "fuzz fixture");
  const cv::Mat image(12, 16, CV_8UC1, cv::Scalar(128));
  for (const char* t : {kImage0, kImage1}) {
    cv::imwrite((mav0 / "cam0" / "data" / (std::string(t) + ".png")).string(), image);
  }
  WriteBytes(mav0 / "cam0" / "data.csv", EurocIndex());
}

io::Trajectory SmallTrajectory() {
  io::Trajectory t;
  for (int i = 0; i < 4; ++i) {
    io::StampedPose p;
    p.timestamp = 1403715273.26 + 0.05 * i;
    p.world_from_body = factors::SE3d(factors::SO3d::Exp(Eigen::Vector3d(0.0, 0.0, 0.1 * i)),
                                      Eigen::Vector3d(0.1 * i, 0.2, -0.3 * i));
    t.push_back(p);
  }
  return t;
}

// A valid file written by the project's writer into `scratch`, read back as bytes.
template <typename Writer>
std::string Written(const std::string& scratch, const std::string& name, Writer&& write) {
  const std::string path = (fs::path(scratch) / name).string();
  fs::create_directories(scratch);
  write(path);
  return ReadBytes(path);
}

// The valid seed of each entry point.
std::string ReaderValidSeed(const std::string& name, const std::string& scratch) {
  if (name == "euroc_index" || name == "tumvi_index") return EurocIndex();
  if (name == "euroc_imu") {
    std::string s = "#timestamp [ns],w_RS_S_x,w_RS_S_y,w_RS_S_z,a_RS_S_x,a_RS_S_y,a_RS_S_z\n";
    for (int i = 0; i < 12; ++i) {
      s += std::to_string(1403715273262142976LL + 5000000LL * (i - 2)) +
           ",-0.0991,0.1424,0.0264,8.1,-0.05,-4.9\n";
    }
    return s;
  }
  if (name == "tum_index") {
    return std::string("# color images\n") + kTum0 + " rgb/" + kTum0 + ".png\n" + kTum1 + " rgb/" +
           kTum1 + ".png\n";
  }
  if (name == "kitti_times") return "0.000000e+00\n1.037359e-01\n";
  if (name == "sensor_yaml") {
    return Written(scratch, "sensor.yaml", [](const std::string& p) {
      io::CameraCalibration c;
      c.camera = SmallCamera();
      io::WriteEurocCameraYaml(p, c, "seed");
    });
  }
  if (name == "imu_yaml") {
    return Written(scratch, "imu.yaml", [](const std::string& p) {
      io::WriteEurocImuYaml(p, io::ImuCalibration(), "s");
    });
  }
  if (name == "kalibr_camchain") {
    return "cam0:\n  T_cam_imu:\n  - [1, 0, 0, 0.1]\n  - [0, 1, 0, 0]\n  - [0, 0, 1, 0]\n"
           "  - [0, 0, 0, 1]\n  camera_model: pinhole\n  distortion_coeffs: [0.01, 0.001, 0.0, "
           "0.0]\n  distortion_model: equidistant\n  intrinsics: [190.9, 190.9, 254.9, 256.8]\n"
           "  resolution: [512, 512]\n";
  }
  if (name == "rig_yaml") {
    return Written(scratch, "rig.yaml", [](const std::string& p) {
      io::RigCalibration rig;
      rig.rig.AddCamera("cam0", SmallCamera(), factors::SE3d());
      rig.rig.AddCamera("cam1", SmallCamera(),
                        factors::SE3d(factors::SO3d(), Eigen::Vector3d(0.1, 0.0, 0.0)));
      rig.imu = io::ImuCalibration();
      io::WriteRigYaml(p, rig);
    });
  }
  if (name == "kitti_calib") {
    return "P0: 718.856 0 607.1928 0 0 718.856 185.2157 0 0 0 1 0\n"
           "P1: 718.856 0 607.1928 -386.1448 0 718.856 185.2157 0 0 0 1 0\n";
  }
  if (name == "trajectory_tum" || name == "trajectory_kitti" || name == "trajectory_euroc") {
    const io::TrajectoryFormat format = name == "trajectory_tum"     ? io::TrajectoryFormat::kTum
                                        : name == "trajectory_kitti" ? io::TrajectoryFormat::kKitti
                                                                     : io::TrajectoryFormat::kEuroc;
    return Written(scratch, name, [&](const std::string& p) {
      io::WriteTrajectory(p, SmallTrajectory(), format);
    });
  }
  if (name == "g2o") {
    return Written(scratch, "graph.g2o", [](const std::string& p) {
      backend::PoseGraph g;
      const io::Trajectory t = SmallTrajectory();
      for (std::size_t i = 0; i < t.size(); ++i)
        g.poses[static_cast<int>(i)] = t[i].world_from_body;
      for (int i = 0; i + 1 < static_cast<int>(t.size()); ++i) {
        g.edges.push_back({i, i + 1, t[i].world_from_body.Inverse() * t[i + 1].world_from_body,
                           backend::Matrix6d::Identity()});
      }
      backend::WriteG2o(p, g);
    });
  }
  if (name == "bal") {
    return Written(scratch, "problem.txt", [](const std::string& p) {
      backend::BalProblem b;
      b.cameras = {0.01, -0.02, 0.03, 0.1, 0.2, -1.0, 500.0, -1e-7, 1e-13};
      b.points = {0.1, 0.2, -3.0, -0.2, 0.1, -4.0};
      b.observations = {{0, 0, Eigen::Vector2d(10.0, 20.0)}, {0, 1, Eigen::Vector2d(-5.0, 3.0)}};
      backend::WriteBal(p, b);
    });
  }
  throw std::invalid_argument("fuzz: no seed for entry point '" + name + "'");
}

}  // namespace

const std::vector<EntryPoint>& ReaderEntryPoints() { return kReaderEntryPoints; }

const EntryPoint& FindEntryPoint(const std::vector<EntryPoint>& entries, const std::string& name) {
  std::string known;
  for (const EntryPoint& e : entries) {
    if (name == e.name) return e;
    known += (known.empty() ? "" : ", ") + std::string(e.name);
  }
  throw std::invalid_argument("unknown fuzz entry point '" + name + "' (known: " + known + ")");
}

void CreateFixture(const std::string& root) {
  const fs::path r(root);
  WriteAslCamera(r / "euroc" / "mav0");
  WriteAslCamera(r / "euroc_imu" / "mav0");
  WriteBytes(r / "euroc_imu" / "mav0" / "imu0" / "data.csv", ReaderValidSeed("euroc_imu", root));
  WriteAslCamera(r / "tumvi" / "mav0");
  const cv::Mat colour(12, 16, CV_8UC3, cv::Scalar(10, 20, 30));
  fs::create_directories(r / "tum" / "rgb");
  for (const char* t : {kTum0, kTum1}) {
    cv::imwrite((r / "tum" / "rgb" / (std::string(t) + ".png")).string(), colour);
  }
  const fs::path kitti = r / "kitti" / "sequences" / "00";
  fs::create_directories(kitti / "image_0");
  const cv::Mat gray(12, 16, CV_8UC1, cv::Scalar(100));
  for (const char* f : {"000000.png", "000001.png"}) {
    cv::imwrite((kitti / "image_0" / f).string(), gray);
  }
  WriteBytes(kitti / "calib.txt", "P0: 20 0 7.5 0 0 20 5.5 0 0 0 1 0\n");
  WriteBytes(kitti / "times.txt", ReaderValidSeed("kitti_times", root));
}

Outcome RunOne(const EntryPoint& entry, std::string_view input, const std::string& root) {
  WriteBytes(fs::path(root) / entry.input_file, input);
  Outcome outcome;
  try {
    entry.run(root);
    outcome.accepted = true;
  } catch (const std::exception& e) {
    outcome.error = e.what();
    if (outcome.error.empty()) outcome.error = "(an exception with an empty message)";
  }
  return outcome;
}

std::vector<std::pair<std::string, std::string>> Seeds(const EntryPoint& entry,
                                                       const std::string& scratch) {
  const std::string valid = entry.valid_seed(entry.name, scratch);
  std::vector<std::pair<std::string, std::string>> seeds = {{"valid_0", valid}};
  // Malformed variants: cut in half, one byte flipped in the middle, a line doubled, empty.
  seeds.emplace_back("half", valid.substr(0, valid.size() / 2));
  std::string flipped = valid;
  if (!flipped.empty()) flipped[flipped.size() / 2] ^= 0x5a;
  seeds.emplace_back("flipped", flipped);
  const std::size_t newline = valid.find('\n');
  if (newline != std::string::npos) {
    seeds.emplace_back("doubled_line", valid.substr(0, newline + 1) + valid);
  }
  seeds.emplace_back("empty", "");
  return seeds;
}

}  // namespace cairn::fuzz
