// disc::io::open_dataset and the Replica, ScanNet, TUM RGB-D and 7-Scenes readers: the real
// Replica room0 and 7-Scenes frames, and small generated ScanNet and TUM sequences.
#include "../support/test_support.hpp"

#include <disc/io/dataset.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <tuple>
#include <vector>

namespace io_datasets_test {

namespace fs = std::filesystem;
using disc_test::require_disc_error;

inline fs::path data_dir() {
  return fs::path(DISC_TEST_DATA_DIR);
}

/// A fresh temp directory (named `leaf` inside a unique parent), removed at scope exit.
struct temp_tree {
  fs::path parent, path;
  explicit temp_tree(const std::string& leaf = "seq") {
    static std::mt19937_64 rng{std::random_device{}()};
    parent = fs::temp_directory_path() / ("disc_io_datasets_" + std::to_string(rng()));
    path = parent / leaf;
    fs::create_directories(path);
  }
  ~temp_tree() {
    std::error_code ec;
    fs::remove_all(parent, ec);
  }
  temp_tree(const temp_tree&) = delete;
  temp_tree& operator=(const temp_tree&) = delete;
};

inline void write_text(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << s;
}

/// A w x h 16-bit depth PNG whose pixel i holds seed + i (mod 65536).
inline void write_depth(const fs::path& p, int w, int h, unsigned seed) {
  fs::create_directories(p.parent_path());
  std::vector<std::uint16_t> v(static_cast<std::size_t>(w * h));
  for (std::size_t i = 0; i < v.size(); ++i)
    v[i] = static_cast<std::uint16_t>(seed + i);
  disc::io::write_png16(p, w, h, v);
}

/// A rigid camera-to-world pose: rotation `angle` about z, translation (a, b, c).
inline Eigen::Matrix4f pose_of(double angle, double a, double b, double c) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  m.topRightCorner<3, 1>() = Eigen::Vector3d(a, b, c);
  return m.cast<float>();
}

/// `m` as four text rows of four numbers (ScanNet, 7-Scenes).
inline std::string matrix_text(const Eigen::Matrix4f& m) {
  std::string s;
  char buf[64];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      std::snprintf(buf, sizeof buf, "%.9g%s", double(m(r, c)), c == 3 ? "\n" : " ");
      s += buf;
    }
  }
  return s;
}

inline Eigen::Matrix4f to_eigen(const disc::io::pose_matrix& p) {
  Eigen::Matrix4f m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      m(r, c) = p[static_cast<std::size_t>(4 * r + c)];
  return m;
}

TEST_CASE("dataset format names parse and print", "[io][dataset]") {
  using disc::io::dataset_format;
  using disc::io::parse_dataset_format;
  REQUIRE(parse_dataset_format("replica") == dataset_format::replica);
  REQUIRE(parse_dataset_format("ScanNet") == dataset_format::scannet);
  REQUIRE(parse_dataset_format("TUM") == dataset_format::tum);
  REQUIRE(parse_dataset_format("7scenes") == dataset_format::seven_scenes);
  REQUIRE(parse_dataset_format("7-Scenes") == dataset_format::seven_scenes);
  for (auto f : {dataset_format::replica, dataset_format::scannet, dataset_format::tum,
                 dataset_format::seven_scenes})
    REQUIRE(parse_dataset_format(disc::io::to_string(f)) == f);
  require_disc_error([] { (void)parse_dataset_format("kitti"); }, "unknown dataset format 'kitti'");
  require_disc_error([] { (void)parse_dataset_format(""); }, "expected replica, scannet");
}

TEST_CASE("Replica room0 opens with its cam_params.json and traj.txt", "[io][dataset]") {
  const fs::path root = data_dir() / "replica_room0";
  const auto ds = disc::io::open_dataset(root, "replica");
  REQUIRE(ds.format() == disc::io::dataset_format::replica);
  REQUIRE(ds.frame_count() == 20);
  const auto& cam = ds.camera();
  REQUIRE(cam.fx == 600.0f);
  REQUIRE(cam.fy == 600.0f);
  REQUIRE(cam.cx == 599.5f);
  REQUIRE(cam.cy == 339.5f);
  REQUIRE(cam.width == 1200);
  REQUIRE(cam.height == 680);
  REQUIRE(ds.depth_scale() == 6553.5f);
  REQUIRE(ds.invalid_depth() == 0);
  REQUIRE(ds.notes().empty());
  REQUIRE(ds.valid_pose_count() == 20);
  const auto traj = disc::io::read_poses(root / "traj.txt");
  for (std::size_t i = 0; i < 20; ++i) {
    const auto& f = ds.info(i);
    REQUIRE(f.position == i);
    REQUIRE(f.id == static_cast<std::int64_t>(i));
    char name[32];
    std::snprintf(name, sizeof name, "depth%06zu", i);
    REQUIRE(f.name == name);
    REQUIRE(f.depth_file.filename() == std::string(name) + ".png");
    REQUIRE(f.color_file.filename().string() == "frame" + std::string(name + 5) + ".jpg");
    REQUIRE(!f.timestamp);
    REQUIRE(f.pose_valid);
    REQUIRE(f.pose == to_eigen(traj[i]));
  }
  const auto fr = ds.frame(3, {.metres = true, .raw = true, .color = true});
  const auto direct = disc::io::read_depth_png(root / "results/depth000003.png", 6553.5f);
  REQUIRE(fr.depth.metres == direct.metres);
  REQUIRE(fr.raw_depth.values.size() == direct.metres.size());
  for (std::size_t i = 0; i < direct.metres.size(); i += 997)
    REQUIRE(direct.metres[i]
            == (fr.raw_depth.values[i] == 0
                    ? 0.0f
                    : static_cast<float>(fr.raw_depth.values[i]) / 6553.5f));
  REQUIRE(fr.color);
  REQUIRE(fr.color->width == 1200);
  const auto lazy = ds.frame(3);
  REQUIRE(!lazy.color);
  REQUIRE(lazy.raw_depth.values.empty());
  require_disc_error([&] { (void)ds.info(20); }, "frame 20 of a dataset of 20 frames");
}

TEST_CASE("Replica layouts with some frames, wrong sizes and short trajectories", "[io][dataset]") {
  temp_tree t;
  const fs::path r = t.path;
  write_text(r / "cam_params.json",
             "{\"camera\": {\"w\": 4, \"h\": 3, \"fx\": 2.5, \"fy\": 3.5, \"cx\": 1.5, \"cy\": 1,"
             " \"scale\": 1000}}");
  write_depth(r / "results/depth000002.png", 4, 3, 1);
  write_depth(r / "results/depth000010.png", 4, 3, 2);
  write_depth(r / "results/depth000009.png", 4, 3, 3);
  std::string traj;
  for (int i = 0; i < 11; ++i) {
    const Eigen::Matrix4f m = pose_of(0.1 * i, i, 0, 0);
    for (int k = 0; k < 16; ++k)
      traj += std::to_string(m(k / 4, k % 4)) + (k == 15 ? "\n" : " ");
  }
  write_text(r / "traj.txt", traj);
  auto ds = disc::io::open_replica(r);
  REQUIRE(ds.frame_count() == 3);
  REQUIRE(ds.info(0).id == 2);
  REQUIRE(ds.info(1).id == 9);
  REQUIRE(ds.info(2).id == 10);
  REQUIRE(ds.info(2).color_file.empty());
  REQUIRE(ds.camera().fx == 2.5f);
  REQUIRE(ds.camera().fy == 3.5f);
  REQUIRE(ds.depth_scale() == 1000.0f);
  const auto traj_poses = disc::io::read_poses(r / "traj.txt");
  REQUIRE(ds.info(2).pose == to_eigen(traj_poses[10]));
  REQUIRE(ds.read_raw_depth(2).values[0] == 2);
  require_disc_error([&] { (void)ds.read_color(2); }, "has no colour image");
  // A colour frame without its depth image.
  write_depth(r / "results/frame000011.png", 4, 3, 0);
  require_disc_error([&] { (void)disc::io::open_replica(r); }, "frame000011.png: has no depth");
  fs::remove(r / "results/frame000011.png");
  // Frame 11 needs line 12 of traj.txt.
  write_depth(r / "results/depth000011.png", 4, 3, 4);
  require_disc_error([&] { (void)disc::io::open_replica(r); },
                     "traj.txt: holds 11 poses but frame 11 needs line 12");
  fs::remove(r / "results/depth000011.png");
  // Without cam_params.json NICE-SLAM's 1200 x 680 camera does not fit the 4 x 3 images.
  fs::remove(r / "cam_params.json");
  require_disc_error([&] { (void)disc::io::open_replica(r); },
                     "is 4 x 3 but the camera is 1200 x 680");
  disc::io::dataset_options o;
  o.camera = disc::pinhole_camera{1, 1, 2, 1, 4, 3};
  ds = disc::io::open_replica(r, o);
  REQUIRE(ds.notes().size() == 1);
  REQUIRE(ds.depth_scale() == 6553.5f);
  write_text(r / "cam_params.json", "{\"camera\": {\"w\": 4, \"h\": 3, \"fx\": \"x\"}}");
  require_disc_error([&] { (void)disc::io::open_replica(r); }, "cam_params.json: \"fx\" is not");
  write_text(r / "cam_params.json",
             "{\"camera\": {\"w\": 4.5, \"h\": 3, \"fx\": 1, \"fy\": 1, \"cx\": 1, \"cy\": 1}}");
  require_disc_error([&] { (void)disc::io::open_replica(r); },
                     "\"w\" must be a positive whole number");
  write_text(r / "cam_params.json", "{\"camera\": {\"w\": 4}}");
  require_disc_error([&] { (void)disc::io::open_replica(r); }, "cam_params.json: has no \"fx\"");
  fs::remove(r / "traj.txt");
  require_disc_error([&] { (void)disc::io::open_replica(r); }, "traj.txt: no such file");
  require_disc_error([&] { (void)disc::io::open_replica(r / "nothing"); }, "no such directory");
}

TEST_CASE("7-Scenes subset opens ordered by frame number with invalid 65535", "[io][dataset]") {
  const fs::path root = data_dir() / "7scenes_subset";
  const auto ds = disc::io::open_dataset(root, disc::io::dataset_format::seven_scenes);
  REQUIRE(ds.frame_count() == 100);
  REQUIRE(ds.camera().fx == 585.0f);
  REQUIRE(ds.camera().fy == 585.0f);
  REQUIRE(ds.camera().cx == 320.0f);
  REQUIRE(ds.camera().cy == 240.0f);
  REQUIRE(ds.camera().width == 640);
  REQUIRE(ds.camera().height == 480);
  REQUIRE(ds.depth_scale() == 1000.0f);
  REQUIRE(ds.invalid_depth() == 65535);
  REQUIRE(ds.notes().empty());
  for (std::size_t i = 0; i < 100; ++i) {
    const auto& f = ds.info(i);
    REQUIRE(f.id == static_cast<std::int64_t>(10 * i));
    char name[32];
    std::snprintf(name, sizeof name, "frame-%06zu", 10 * i);
    REQUIRE(f.name == name);
    REQUIRE(f.color_file.filename() == std::string(name) + ".color.jpg");
    const auto p = disc::io::read_poses(root / (std::string(name) + ".pose.txt"));
    REQUIRE(p.size() == 1);
    REQUIRE(f.pose == to_eigen(p[0]));
  }
  // Real poses are rigid to well within the tolerance.
  REQUIRE(ds.valid_pose_count() == 100);
  const auto fr = ds.frame(0, {.metres = true, .raw = true});
  std::size_t invalid = 0;
  for (std::size_t i = 0; i < fr.raw_depth.values.size(); ++i) {
    const std::uint16_t v = fr.raw_depth.values[i];
    invalid += v == 65535 ? 1 : 0;
    REQUIRE(fr.depth.metres[i] == (v == 0 || v == 65535 ? 0.0f : static_cast<float>(v) / 1000.0f));
  }
  INFO("65535 pixels in frame 0: " << invalid);
  REQUIRE(ds.read_color(99).height == 480);
}

TEST_CASE("7-Scenes defaults and errors on a generated folder", "[io][dataset]") {
  temp_tree t;
  const fs::path r = t.path;
  write_depth(r / "frame-000003.depth.png", 5, 4, 0);
  write_depth(r / "frame-000020.depth.png", 5, 4, 0);
  write_text(r / "frame-000003.pose.txt", matrix_text(pose_of(0.3, 1, 2, 3)));
  write_text(r / "frame-000020.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  require_disc_error([&] { (void)disc::io::open_7scenes(r); },
                     "frame-000020.pose.txt: holds 12 numbers");
  write_text(r / "frame-000020.pose.txt", "1 0 0 0\n0 1 0 0\n0 0 1 x0\n0 0 0 1\n");
  require_disc_error([&] { (void)disc::io::open_7scenes(r); },
                     "frame-000020.pose.txt: line 3: 'x0' is not a number");
  // A scaled rotation is reported on the frame, not used and not an error.
  write_text(r / "frame-000020.pose.txt", "2 0 0 0\n0 2 0 0\n0 0 2 0\n0 0 0 1\n");
  auto ds = disc::io::open_7scenes(r);
  REQUIRE(ds.frame_count() == 2);
  REQUIRE(ds.info(0).pose_valid);
  REQUIRE((ds.info(0).pose - pose_of(0.3, 1, 2, 3)).cwiseAbs().maxCoeff() == 0.0f);
  REQUIRE(!ds.info(1).pose_valid);
  REQUIRE(ds.info(1).pose_problem.find("not rigid") != std::string::npos);
  REQUIRE(ds.camera().fx == 585.0f);
  REQUIRE(ds.camera().width == 5);
  REQUIRE(ds.notes().size() == 1);
  write_text(r / "camera-intrinsics.txt", "500 0 2\n0 510 1.5\n0 0 1\n");
  ds = disc::io::open_7scenes(r);
  REQUIRE(ds.camera().fx == 500.0f);
  REQUIRE(ds.camera().fy == 510.0f);
  REQUIRE(ds.camera().cx == 2.0f);
  REQUIRE(ds.camera().cy == 1.5f);
  write_text(r / "camera-intrinsics.txt", "500 0 2\n0 510 1.5\n");
  require_disc_error([&] { (void)disc::io::open_7scenes(r); },
                     "camera-intrinsics.txt: holds 6 numbers");
  fs::remove(r / "camera-intrinsics.txt");
  fs::remove(r / "frame-000003.pose.txt");
  require_disc_error([&] { (void)disc::io::open_7scenes(r); },
                     "frame-000003.pose.txt: no such file");
}

/// A ScanNet export of frames {0, 1, 2, 10, 11} with 6 x 4 depth and 8 x 6 colour; frame 10
/// lost tracking (-inf pose).
inline void make_scannet(const fs::path& r) {
  for (int id : {11, 2, 0, 10, 1}) {
    write_depth(r / "depth" / (std::to_string(id) + ".png"), 6, 4, static_cast<unsigned>(id));
    if (id != 2) {
      disc::io::color_image c{8, 6, 3, std::vector<std::uint8_t>(8 * 6 * 3, 7)};
      fs::create_directories(r / "color");
      disc::io::write_color_jpg(r / "color" / (std::to_string(id) + ".jpg"), c);
    }
    const std::string pose = id == 10 ? "-inf -inf -inf -inf\n-inf -inf -inf -inf\n"
                                        "-inf -inf -inf -inf\n-inf -inf -inf -inf\n"
                                      : matrix_text(pose_of(0.01 * id, id, -id, 0.5));
    write_text(r / "pose" / (std::to_string(id) + ".txt"), pose);
  }
  write_text(r / "intrinsic/intrinsic_depth.txt",
             "577.590698 0.000000 318.905426 0.000000\n0.000000 578.729797 242.683609 0.000000\n"
             "0.000000 0.000000 1.000000 0.000000\n0.000000 0.000000 0.000000 1.000000\n");
  write_text(r / "intrinsic/intrinsic_color.txt",
             "1170.187988 0.000000 647.750000 0.000000\n0.000000 1170.187988 483.750000 0.000000\n"
             "0.000000 0.000000 1.000000 0.000000\n0.000000 0.000000 0.000000 1.000000\n");
}

TEST_CASE("ScanNet export orders frames numerically and flags -inf poses", "[io][dataset]") {
  temp_tree t;
  const fs::path r = t.path;
  make_scannet(r);
  const auto ds = disc::io::open_dataset(r, "scannet");
  REQUIRE(ds.frame_count() == 5);
  const std::vector<std::int64_t> order{0, 1, 2, 10, 11};
  for (std::size_t i = 0; i < 5; ++i) {
    const auto& f = ds.info(i);
    REQUIRE(f.id == order[i]);
    REQUIRE(f.name == std::to_string(order[i]));
    REQUIRE(f.color_file.empty() == (order[i] == 2));
    REQUIRE(f.pose_valid == (order[i] != 10));
    if (f.pose_valid) {
      const double id = static_cast<double>(order[i]);
      REQUIRE((f.pose - pose_of(0.01 * id, id, -id, 0.5)).cwiseAbs().maxCoeff() <= 1e-6f);
    }
    REQUIRE(ds.read_raw_depth(i).values[0] == order[i]);
  }
  REQUIRE(ds.info(3).pose_problem.find("NaN or infinite") != std::string::npos);
  REQUIRE(std::isinf(ds.info(3).pose(0, 0)));
  REQUIRE(ds.valid_pose_count() == 4);
  REQUIRE(ds.camera().fx == 577.590698f);
  REQUIRE(ds.camera().fy == 578.729797f);
  REQUIRE(ds.camera().cx == 318.905426f);
  REQUIRE(ds.camera().cy == 242.683609f);
  REQUIRE(ds.camera().width == 6);
  REQUIRE(ds.camera().height == 4);
  REQUIRE(ds.depth_scale() == 1000.0f);
  REQUIRE(ds.color_camera());
  REQUIRE(ds.color_camera()->fx == 1170.187988f);
  REQUIRE(ds.color_camera()->width == 8);
  const auto fr = ds.frame(1, {.metres = true, .raw = false, .color = true});
  REQUIRE(fr.color);
  REQUIRE(fr.color->width == 8);
  REQUIRE(fr.depth.metres[5] == static_cast<float>(1 + 5) / 1000.0f);
}

TEST_CASE("ScanNet export errors name the file and line", "[io][dataset]") {
  temp_tree t;
  const fs::path r = t.path;
  make_scannet(r);
  write_text(r / "pose/1.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 one\n");
  require_disc_error([&] { (void)disc::io::open_scannet(r); }, "1.txt: line 4: 'one' is not");
  fs::remove(r / "pose/1.txt");
  require_disc_error([&] { (void)disc::io::open_scannet(r); }, "pose/1.txt: no such file");
  write_text(r / "pose/1.txt", matrix_text(pose_of(0, 0, 0, 0)));
  write_depth(r / "depth/01.png", 6, 4, 0);
  require_disc_error([&] { (void)disc::io::open_scannet(r); }, "are frame 1");
  fs::remove(r / "depth/01.png");
  // A depth image of another size than the first is found when it is read.
  write_depth(r / "depth/11.png", 3, 3, 0);
  const auto ds = disc::io::open_scannet(r);
  require_disc_error([&] { (void)ds.read_depth(4); }, "11.png: is 3 x 3 but the camera is 6 x 4");
  fs::remove(r / "depth/11.png");
  write_text(r / "color/11.jpg", "garbage");
  require_disc_error([&] { (void)disc::io::open_scannet(r); }, "has no depth image");
  fs::remove(r / "color/11.jpg");
  fs::remove(r / "intrinsic/intrinsic_depth.txt");
  require_disc_error([&] { (void)disc::io::open_scannet(r); }, "intrinsic_depth.txt: no such file");
  write_text(r / "intrinsic/intrinsic_depth.txt", "0 0 3 0\n0 5 2 0\n0 0 1 0\n0 0 0 1\n");
  require_disc_error([&] { (void)disc::io::open_scannet(r); }, "is not a camera");
  fs::remove_all(r / "depth");
  require_disc_error([&] { (void)disc::io::open_scannet(r); }, "depth: no such directory");
}

/// associate.py, written out literally: all pairs closer than max_difference, sorted by
/// (difference, a, b), taken greedily, then sorted by a.
inline std::vector<std::pair<double, double>> associate_py(const std::vector<double>& first,
                                                           const std::vector<double>& second,
                                                           double max_difference) {
  std::vector<std::tuple<double, double, double>> potential;
  for (double a : first)
    for (double b : second)
      if (std::abs(a - b) < max_difference) potential.emplace_back(std::abs(a - b), a, b);
  std::sort(potential.begin(), potential.end());
  std::vector<double> fa = first, fb = second;
  std::vector<std::pair<double, double>> matches;
  for (const auto& [d, a, b] : potential) {
    const auto ia = std::find(fa.begin(), fa.end(), a);
    const auto ib = std::find(fb.begin(), fb.end(), b);
    if (ia != fa.end() && ib != fb.end()) {
      fa.erase(ia);
      fb.erase(ib);
      matches.emplace_back(a, b);
    }
  }
  std::sort(matches.begin(), matches.end());
  return matches;
}

inline std::string stamp_text(double s) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", s);
  return buf;
}

/// A TUM sequence: rgb.txt and depth.txt from the stamps, 2 x 2 depth PNGs, groundtruth.txt at
/// `gt` times with translation (t, 2t, -t) and rotation 0.5 t about z.
inline void make_tum(const fs::path& r, const std::vector<double>& rgb,
                     const std::vector<double>& depth, const std::vector<double>& gt) {
  std::string rgb_txt = "# color images\n# file: 'fake.bag'\n# timestamp filename\n";
  for (double s : rgb)
    rgb_txt += stamp_text(s) + " rgb/" + stamp_text(s) + ".png\n";
  std::string depth_txt = "# depth maps\n# file: 'fake.bag'\n# timestamp filename\n";
  for (double s : depth) {
    depth_txt += stamp_text(s) + " depth/" + stamp_text(s) + ".png\n";
    write_depth(r / "depth" / (stamp_text(s) + ".png"), 2, 2, 5);
  }
  std::string gt_txt = "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
  for (double s : gt) {
    const Eigen::Quaterniond q(Eigen::AngleAxisd(0.5 * s, Eigen::Vector3d::UnitZ()));
    char buf[256];
    std::snprintf(buf, sizeof buf, "%.6f %.9f %.9f %.9f %.12f %.12f %.12f %.12f\n", s, s, 2 * s, -s,
                  q.x(), q.y(), q.z(), q.w());
    gt_txt += buf;
  }
  write_text(r / "rgb.txt", rgb_txt);
  write_text(r / "depth.txt", depth_txt);
  write_text(r / "groundtruth.txt", gt_txt);
}

TEST_CASE("TUM association matches associate.py exactly", "[io][dataset][tum]") {
  // Hand-made: depth 0.010 is closest to rgb 0.000 (0.010) but rgb 0.015 is closer (0.005), so
  // the greedy order gives it to 0.015; rgb 0.000 then takes nothing (0.021 > 0.02).
  temp_tree t("rgbd_dataset_freiburg1_fake");
  const std::vector<double> rgb{100.000, 100.015, 100.050, 100.100};
  const std::vector<double> depth{100.010, 100.021, 100.0651, 100.3};
  make_tum(t.path, rgb, depth, {99.0, 101.0});
  const auto ds = disc::io::open_dataset(t.path, "tum");
  const auto expect = associate_py(rgb, depth, 0.02);
  REQUIRE(expect.size() == 2);
  REQUIRE(ds.frame_count() == expect.size());
  for (std::size_t i = 0; i < expect.size(); ++i) {
    REQUIRE(*ds.info(i).color_timestamp == expect[i].first);
    REQUIRE(*ds.info(i).timestamp == expect[i].second);
    REQUIRE(ds.info(i).id == static_cast<std::int64_t>(i));
  }
  REQUIRE(*ds.info(0).color_timestamp == 100.015);
  REQUIRE(*ds.info(0).timestamp == 100.010);
  REQUIRE(*ds.info(1).color_timestamp == 100.050);
  REQUIRE(*ds.info(1).timestamp == 100.0651);
  REQUIRE(ds.notes().size() == 1);
  REQUIRE(ds.notes()[0].find("2 of 4 depth images") != std::string::npos);
  REQUIRE(ds.camera().fx == 517.3f);
  REQUIRE(ds.camera().cy == 255.3f);
  REQUIRE(ds.depth_scale() == 5000.0f);
  REQUIRE(ds.info(0).name == "100.010000");
  REQUIRE(ds.info(0).color_file == t.path / "rgb" / "100.015000.png");
  require_disc_error([&] { (void)ds.read_raw_depth(1); }, "is 2 x 2 but the camera is 640 x 480");
  disc::io::dataset_options o;
  o.camera = disc::pinhole_camera{517.3f, 516.5f, 0.5f, 0.5f, 2, 2};
  REQUIRE(disc::io::open_tum(t.path, o).read_raw_depth(1).values[3] == 8);
}

TEST_CASE("TUM association agrees with associate.py on random jittered streams",
          "[io][dataset][tum]") {
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.015, 0.015);
    std::bernoulli_distribution drop(0.1);
    std::vector<double> rgb, depth;
    for (int i = 0; i < 60; ++i) {
      const double base = 1000.0 + i / 30.0;
      if (!drop(rng)) rgb.push_back(std::round((base + jitter(rng)) * 1e6) / 1e6);
      if (!drop(rng)) depth.push_back(std::round((base + jitter(rng)) * 1e6) / 1e6);
    }
    std::sort(rgb.begin(), rgb.end());
    rgb.erase(std::unique(rgb.begin(), rgb.end()), rgb.end());
    std::sort(depth.begin(), depth.end());
    depth.erase(std::unique(depth.begin(), depth.end()), depth.end());
    temp_tree t("fr3_random");
    std::vector<double> shuffled = depth;  // list order must not matter
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    make_tum(t.path, rgb, shuffled, {999.0, 1003.0});
    const auto ds = disc::io::open_tum(t.path);
    // The files hold 6 decimals, so the reference works on the same parsed values.
    const auto expect = associate_py(rgb, depth, 0.02);
    REQUIRE(ds.frame_count() == expect.size());
    for (std::size_t i = 0; i < expect.size(); ++i) {
      REQUIRE(*ds.info(i).color_timestamp == expect[i].first);
      REQUIRE(*ds.info(i).timestamp == expect[i].second);
    }
    REQUIRE(ds.camera().fx == 535.4f);
  }
}

TEST_CASE("TUM poses are interpolated at the depth time stamp", "[io][dataset][tum]") {
  temp_tree t("rgbd_dataset_freiburg2_fake");
  // Groundtruth every 0.01 s over [10.00, 10.30] with a 0.2 s gap over (10.30, 10.50].
  std::vector<double> gt;
  for (int i = 0; i <= 30; ++i)
    gt.push_back(10.0 + i * 0.01);
  gt.push_back(10.5);
  const std::vector<double> stamps{9.99, 10.0, 10.0333, 10.2049, 10.4, 10.6};
  make_tum(t.path, stamps, stamps, gt);
  const auto ds = disc::io::open_tum(t.path);
  REQUIRE(ds.frame_count() == 6);
  REQUIRE(!ds.info(0).pose_valid);  // before the groundtruth
  REQUIRE(ds.info(0).pose_problem.find("no groundtruth pose around time") != std::string::npos);
  for (std::size_t i : {1u, 2u, 3u}) {
    INFO("frame " << i);
    REQUIRE(ds.info(i).pose_valid);
    // Translation and the rotation angle are linear in time, so interpolation is exact.
    const double s = stamps[i];
    const Eigen::Matrix4f expect = pose_of(0.5 * s, s, 2 * s, -s);
    REQUIRE((ds.info(i).pose - expect).cwiseAbs().maxCoeff() <= 4e-6f);
  }
  REQUIRE(!ds.info(4).pose_valid);  // inside the 0.2 s gap
  REQUIRE(ds.info(4).pose_problem.find("groundtruth gap") != std::string::npos);
  REQUIRE(!ds.info(5).pose_valid);  // after the groundtruth
  REQUIRE(ds.valid_pose_count() == 3);
  REQUIRE(ds.camera().fx == 520.9f);
  disc::io::dataset_options o;
  o.max_pose_gap = 0.25;
  o.camera = disc::pinhole_camera{100, 100, 1, 1, 2, 2};
  const auto wide = disc::io::open_tum(t.path, o);
  REQUIRE(wide.info(4).pose_valid);
  REQUIRE(wide.camera().fx == 100.0f);
  o.max_time_difference = 0.0;
  require_disc_error([&] { (void)disc::io::open_tum(t.path, o); }, "max_time_difference");
}

TEST_CASE("TUM list errors name the file and line", "[io][dataset][tum]") {
  temp_tree t("freiburg1_errors");
  const fs::path r = t.path;
  make_tum(r, {1.0, 2.0}, {1.0, 2.0}, {0.0, 3.0});
  REQUIRE(disc::io::open_tum(r).frame_count() == 2);
  write_text(r / "depth.txt", "# depth\n1.0 depth/1.000000.png\n\n2.0 depth/2.000000.png extra\n");
  require_disc_error([&] { (void)disc::io::open_tum(r); },
                     "depth.txt: line 4: expected 2 fields (timestamp filename), found 3");
  write_text(r / "depth.txt", "1.0 depth/1.000000.png\n2.0 depth/2.000000.png\n1.0 depth/x.png\n");
  require_disc_error([&] { (void)disc::io::open_tum(r); },
                     "depth.txt: line 3: time stamp repeats line 1");
  write_text(r / "depth.txt", "1.0 depth/1.000000.png\nabc depth/2.000000.png\n");
  require_disc_error([&] { (void)disc::io::open_tum(r); }, "depth.txt: line 2: 'abc' is not");
  write_text(r / "depth.txt", "1.0 depth/1.000000.png\n");
  write_text(r / "groundtruth.txt", "# gt\n0.0 0 0 0 0 0 0 1\n3.0 0 0 0 0 0 0\n");
  require_disc_error([&] { (void)disc::io::open_tum(r); },
                     "groundtruth.txt: line 3: expected 8 fields");
  write_text(r / "groundtruth.txt", "0.0 0 0 0 0 0 0 1\n3.0 0 0 0 0 0 0 2\n");
  require_disc_error([&] { (void)disc::io::open_tum(r); },
                     "groundtruth.txt: line 2: quaternion norm 2.000000 is not 1");
  write_text(r / "groundtruth.txt", "0.0 0 0 0 0 0 0 1\n1.0 nan 0 0 0 0 0 1\n");
  const auto nan_pose = disc::io::open_tum(r);
  REQUIRE(!nan_pose.info(0).pose_valid);
  REQUIRE(nan_pose.info(0).pose_problem.find("NaN or infinite") != std::string::npos);
  fs::remove(r / "groundtruth.txt");
  require_disc_error([&] { (void)disc::io::open_tum(r); }, "groundtruth.txt: no such file");
  fs::remove(r / "rgb.txt");
  require_disc_error([&] { (void)disc::io::open_tum(r); }, "rgb.txt: no such file");
  // The camera comes from the folder name or the options.
  temp_tree u("my_sequence");
  make_tum(u.path, {1.0}, {1.0}, {0.0, 3.0});
  require_disc_error([&] { (void)disc::io::open_tum(u.path); }, "names no Freiburg camera");
  disc::io::dataset_options o;
  o.camera = disc::pinhole_camera{525, 525, 319.5f, 239.5f, 2, 2};
  REQUIRE(disc::io::open_tum(u.path, o).camera().fx == 525.0f);
  make_tum(u.path, {1.0}, {1.5}, {0.0, 3.0});
  require_disc_error([&] { (void)disc::io::open_tum(u.path, o); }, "pairs with a colour image");
}

TEST_CASE("TUM camera table keys", "[io][dataset][tum]") {
  REQUIRE(disc::io::tum_camera_for("rgbd_dataset_freiburg1_desk")->fx == 517.3f);
  REQUIRE(disc::io::tum_camera_for("fr2_xyz")->fx == 520.9f);
  REQUIRE(disc::io::tum_camera_for("rgbd_dataset_freiburg3_long_office_household")->fy == 539.2f);
  REQUIRE(!disc::io::tum_camera_for("office"));
}

}  // namespace io_datasets_test
