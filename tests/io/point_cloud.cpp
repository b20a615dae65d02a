// disc::io point files: binary PLY round trips, hand-written ascii and binary PLY, text files,
// and a disc::error naming the file for every malformed case.
#include "../support/test_support.hpp"

#include <disc/io.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace io_point_cloud_test {

/// A file under the temp directory with a unique name, removed (with its .tmp) on destruction.
class temp_file {
 public:
  explicit temp_file(const std::string& extension) {
    static std::mt19937_64 rng{std::random_device{}()};
    path_ = std::filesystem::temp_directory_path()
            / ("disc_io_test_" + std::to_string(rng()) + extension);
  }
  temp_file(const temp_file&) = delete;
  temp_file& operator=(const temp_file&) = delete;
  ~temp_file() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
    std::filesystem::remove(std::filesystem::path(path_.string() + ".tmp"), ec);
  }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  /// Replaces the file's content with `bytes`.
  void write(const std::string& bytes) const {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    REQUIRE(out.good());
  }

 private:
  std::filesystem::path path_;
};

/// `n` points uniform in [-100, 100]^3 from `seed`.
inline std::vector<disc::vec3f> random_points(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> dist(-100.0f, 100.0f);
  std::vector<disc::vec3f> points(n);
  for (auto& p : points)
    p = {dist(rng), dist(rng), dist(rng)};
  return points;
}

/// Appends the little-endian bytes of `value` to `out`.
template <class T>
void put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  out.append(bytes, sizeof(T));
}

/// Bitwise equality, so NaNs compare equal to themselves.
inline bool same_bits(float a, float b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// Writes `content` to a fresh file with `extension` and expects read_point_cloud to fail with
/// a message naming the file and containing `fragment`.
inline void require_read_error(const std::string& extension, const std::string& content,
                               const std::string& fragment) {
  temp_file f(extension);
  f.write(content);
  disc_test::require_disc_error([&] { (void)disc::io::read_point_cloud(f.path()); },
                                f.path().string() + ": " + fragment);
}

}  // namespace io_point_cloud_test

using namespace io_point_cloud_test;

TEST_CASE("write_ply then read_point_cloud round-trips points and columns", "[io]") {
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{1000}, std::size_t{40000}}) {
    INFO("n = " << n);
    std::vector<disc::vec3f> points = random_points(n, 7 + n);
    if (n > 2) points[1].y = std::numeric_limits<float>::quiet_NaN();  // kept as read
    if (n > 2) points[2].z = std::numeric_limits<float>::infinity();
    std::vector<std::uint32_t> counts(n);
    std::vector<std::int32_t> labels(n);
    std::vector<float> weights(n);
    for (std::size_t i = 0; i < n; ++i) {
      counts[i] = static_cast<std::uint32_t>(i * 3 + 1);
      labels[i] = static_cast<std::int32_t>(i % 7) - 3;
      weights[i] = 0.5f * static_cast<float>(i);
    }
    temp_file f(".ply");
    disc::io::write_ply(f.path(), points,
                        {{"count", counts}, {"label", labels}, {"weight", weights}});
    REQUIRE_FALSE(std::filesystem::exists(f.path().string() + ".tmp"));
    const disc::io::point_cloud cloud = disc::io::read_point_cloud(f.path());
    REQUIRE(cloud.points.size() == n);
    std::size_t mismatches = 0;
    for (std::size_t i = 0; i < n; ++i) {
      mismatches += same_bits(cloud.points[i].x, points[i].x)
                            && same_bits(cloud.points[i].y, points[i].y)
                            && same_bits(cloud.points[i].z, points[i].z)
                        ? 0
                        : 1;
    }
    REQUIRE(mismatches == 0);
    REQUIRE(cloud.properties.size() == 3);
    REQUIRE(cloud.properties[0].name == "count");
    const auto* c = cloud.property("count");
    const auto* l = cloud.property("label");
    const auto* w = cloud.property("weight");
    REQUIRE((c && l && w && cloud.property("nothing") == nullptr));
    for (std::size_t i = 0; i < n; ++i) {
      const bool same = (*c)[i] == static_cast<float>(counts[i])
                        && (*l)[i] == static_cast<float>(labels[i]) && (*w)[i] == weights[i];
      mismatches += same ? 0 : 1;
    }
    REQUIRE(mismatches == 0);
  }
}

TEST_CASE("write_ply replaces a previous file and checks its columns", "[io]") {
  temp_file f(".ply");
  disc::io::write_ply(f.path(), random_points(10, 1));
  disc::io::write_ply(f.path(), random_points(5, 2));
  REQUIRE(disc::io::read_ply(f.path()).points.size() == 5);
  const std::vector<std::uint32_t> three(3);
  const auto points = random_points(4, 3);
  const auto fails = [&](std::vector<disc::io::ply_column> columns, const std::string& what) {
    disc_test::require_disc_error([&] { disc::io::write_ply(f.path(), points, columns); },
                                  "disc::io::write_ply: " + f.path().string() + ": " + what);
  };
  fails({{"count", three}}, "column 'count' has 3 values but there are 4 points");
  const std::vector<std::uint32_t> four(4);
  fails({{"a b", four}}, "column 'a b' is not a valid PLY name");
  fails({{"", four}}, "column '' is not a valid PLY name");
  fails({{"x", four}}, "column 'x' clashes with the coordinates");
  fails({{"c", four}, {"c", four}}, "column 'c' appears twice");
  REQUIRE(disc::io::read_ply(f.path()).points.size() == 5);  // failed writes left it alone
  disc_test::require_disc_error([&] { disc::io::write_ply(f.path() / "sub.ply", points); },
                                "cannot be opened for writing");
}

TEST_CASE("ascii PLY: faces before vertices, double coordinates, extra properties, CRLF", "[io]") {
  const std::string ply =
      "ply\r\nformat ascii 1.0\r\ncomment made by hand\r\nobj_info nothing\r\n"
      "element face 2\r\nproperty list uchar int vertex_indices\r\n"
      "element vertex 3\r\nproperty uchar red\r\nproperty double z\r\nproperty float32 nx\r\n"
      "property float64 x\r\nproperty int16 y\r\n"
      "element edge 1\r\nproperty int vertex1\r\nproperty int vertex2\r\n"
      "end_header\r\n"
      "3 0 1 2\r\n4 0 1 2 0\r\n"
      "255 0.125 0.5 1.5 -2\r\n"
      "\r\n"
      "7 -3.25e2 nan 0.0000001 32767\r\n"
      "0 inf 1 -1 0\r\n"
      "0 1\r\n";
  temp_file f(".ply");
  f.write(ply);
  const auto cloud = disc::io::read_point_cloud(f.path());
  REQUIRE(cloud.points.size() == 3);
  REQUIRE(cloud.points[0] == disc::vec3f{1.5f, -2.0f, 0.125f});
  REQUIRE(cloud.points[1] == disc::vec3f{1e-7f, 32767.0f, -325.0f});
  REQUIRE(std::isinf(cloud.points[2].z));
  REQUIRE(cloud.properties.size() == 2);
  REQUIRE(*cloud.property("red") == std::vector<float>{255, 7, 0});
  const auto& nx = *cloud.property("nx");
  REQUIRE((nx[0] == 0.5f && std::isnan(nx[1]) && nx[2] == 1.0f));
}

TEST_CASE("binary PLY with mixed property types and a face element first", "[io]") {
  std::string ply =
      "ply\nformat binary_little_endian 1.0\ncomment mixed types\n"
      "element face 2\nproperty list uchar uint vertex_indices\nproperty short flags\n"
      "element vertex 2\nproperty char a\nproperty double x\nproperty ushort b\n"
      "property float y\nproperty int8 c\nproperty float64 z\nproperty uint32 d\n"
      "property list int16 float32 weights\nproperty uint8 e\n"
      "end_header\n";
  // faces: 3 indices + flags, then 0 indices + flags
  put<std::uint8_t>(ply, 3);
  for (std::uint32_t i = 0; i < 3; ++i)
    put(ply, i);
  put<std::int16_t>(ply, -1);
  put<std::uint8_t>(ply, 0);
  put<std::int16_t>(ply, 2);
  for (int v = 0; v < 2; ++v) {
    put<std::int8_t>(ply, static_cast<std::int8_t>(-5 - v));
    put<double>(ply, 1.25 + v);
    put<std::uint16_t>(ply, 65535);
    put<float>(ply, -2.5f * static_cast<float>(v + 1));
    put<std::int8_t>(ply, 100);
    put<double>(ply, 1e3 + v);
    put<std::uint32_t>(ply, 4000000000u);
    put<std::int16_t>(ply, static_cast<std::int16_t>(v));  // list of v weights
    for (int k = 0; k < v; ++k)
      put<float>(ply, 9.0f);
    put<std::uint8_t>(ply, 200);
  }
  temp_file f(".ply");
  f.write(ply);
  const auto cloud = disc::io::read_ply(f.path());
  REQUIRE(cloud.points.size() == 2);
  REQUIRE(cloud.points[0] == disc::vec3f{1.25f, -2.5f, 1000.0f});
  REQUIRE(cloud.points[1] == disc::vec3f{2.25f, -5.0f, 1001.0f});
  REQUIRE(*cloud.property("a") == std::vector<float>{-5, -6});
  REQUIRE(*cloud.property("b") == std::vector<float>{65535, 65535});
  REQUIRE(*cloud.property("d") == std::vector<float>{4e9f, 4e9f});
  REQUIRE(*cloud.property("e") == std::vector<float>{200, 200});
  REQUIRE(cloud.property("weights") == nullptr);  // lists are not kept
  // the same file truncated inside the vertex data, and inside the face data
  f.write(ply.substr(0, ply.size() - 3));
  disc_test::require_disc_error([&] { (void)disc::io::read_ply(f.path()); },
                                "header declares 2 vertices but the file ends after 1");
  f.write(ply.substr(0, ply.find("end_header\n") + 11 + 5));
  disc_test::require_disc_error([&] { (void)disc::io::read_ply(f.path()); },
                                "header declares 2 'face' elements but the file ends after 0");
}

TEST_CASE("malformed PLY files give a disc::error naming the file and problem", "[io]") {
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 2\n";
  const std::string xyz = "property float x\nproperty float y\nproperty float z\n";
  require_read_error(".ply", "", "not a PLY file");
  require_read_error(".ply", "plyx\n", "not a PLY file");
  require_read_error(".ply", "ply\nformat binary_big_endian 1.0\nend_header\n",
                     "binary_big_endian PLY is not supported");
  require_read_error(".ply", "ply\nformat utf8 1.0\nend_header\n", "line 2: unknown PLY format");
  require_read_error(".ply", "ply\nelement vertex 0\nend_header\n",
                     "PLY header has no format line");
  require_read_error(".ply", head + xyz, "PLY header has no end_header line");
  require_read_error(".ply", head + xyz + "bogus\nend_header\n",
                     "line 7: unknown PLY header keyword 'bogus'");
  require_read_error(".ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n",
                     "line 3: property before any element");
  require_read_error(".ply", head + "property float128 x\nend_header\n",
                     "line 4: unknown property type 'float128'");
  require_read_error(".ply", head + "property list float int x\nend_header\n",
                     "line 4: bad list count type 'float'");
  require_read_error(".ply", "ply\nformat ascii 1.0\nelement vertex many\nend_header\n",
                     "line 3: expected 'element <name> <count>'");
  require_read_error(".ply", "ply\nformat ascii 1.0\nelement face 0\nend_header\n",
                     "PLY header declares no vertex element");
  require_read_error(".ply", head + "property float x\nproperty float z\nend_header\n1 2\n3 4\n",
                     "vertex element has no 'y' property");
  require_read_error(".ply", head + xyz + "end_header\n1 2 3\n",
                     "header declares 2 vertices but the file ends after 1");
  require_read_error(".ply", head + xyz + "end_header\n1 2 3\n4 x 6\n",
                     "line 9: 'x' is not a number");
  require_read_error(".ply", head + xyz + "end_header\n1 2 3\n4 5\n",
                     "line 9: too few values for property 'z'");
  require_read_error(".ply", head + xyz + "end_header\n1 2 3\n4 5 6 7\n",
                     "line 9: more values than the header declares");
  require_read_error(".ply", head + xyz + "end_header\n1 2 3\n4 5 1e99\n",
                     "line 9: '1e99' is not a number");
  const std::string bin = "ply\nformat binary_little_endian 1.0\nelement vertex 100\n";
  require_read_error(".ply", bin + xyz + "end_header\n" + std::string(42 * 12 + 5, '\0'),
                     "header declares 100 vertices but the file ends after 42");
}

TEST_CASE("text point files: normals columns, comments, blank lines, commas, .pts count", "[io]") {
  temp_file f(".xyz");
  f.write("# a comment\n\n1 2 3 0 0 1\r\n  -4.5\t5e-1   6 # trailing comment\n\n7,8,9\nnan 0 0\n");
  const auto cloud = disc::io::read_point_cloud(f.path());
  REQUIRE(cloud.points.size() == 4);
  REQUIRE(cloud.points[0] == disc::vec3f{1, 2, 3});
  REQUIRE(cloud.points[1] == disc::vec3f{-4.5f, 0.5f, 6});
  REQUIRE(cloud.points[2] == disc::vec3f{7, 8, 9});
  REQUIRE(std::isnan(cloud.points[3].x));
  REQUIRE(cloud.properties.empty());
  temp_file pts(".PTS");
  pts.write("2\n1 2 3 100 255 0 0\n4 5 6 100 0 255 0\n");
  REQUIRE(disc::io::read_point_cloud(pts.path()).points.size() == 2);
  temp_file empty(".txt");
  empty.write("");
  REQUIRE(disc::io::read_point_cloud(empty.path()).points.empty());
  require_read_error(".xyz", "1 2 3\n\n4 5\n", "line 3: expected 3 numbers (x y z), found 2");
  require_read_error(".txt", "1 2 3\n1 2 three\n", "line 2: 'three' is not a number");
  require_read_error(".pts", "1 2 3\n7\n", "line 2: expected 3 numbers");
  disc_test::require_disc_error([] { (void)disc::io::read_xyz("/nonexistent/cloud.xyz"); },
                                "disc::io::read_xyz: /nonexistent/cloud.xyz: no such file");
}

TEST_CASE("read_point_cloud dispatches on the magic and the extension", "[io]") {
  temp_file ply_named_xyz(".xyz");
  ply_named_xyz.write(
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n1 2 3\n");
  REQUIRE(disc::io::read_point_cloud(ply_named_xyz.path()).points.size() == 1);
  require_read_error(".ply", "1 2 3\n", "not a PLY file (no 'ply' magic line)");
  require_read_error(".obj", "v 1 2 3\n", "unknown point file format '.obj'");
  require_read_error("", "1 2 3\n", "unknown point file format");
  disc_test::require_disc_error([] { (void)disc::io::read_point_cloud("/nonexistent/cloud.ply"); },
                                "disc::io::read_point_cloud: /nonexistent/cloud.ply: no such file");
  disc_test::require_disc_error(
      [] { (void)disc::io::read_point_cloud(std::filesystem::temp_directory_path()); },
      "is a directory");
}
