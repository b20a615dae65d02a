// Regression tests of what the fuzz targets (tests/fuzz, docs/reliability.md) found in the io
// readers: each input, reduced by hand, and the behaviour it must have now.
#include "../support/test_support.hpp"

#include <disc/io/dataset.hpp>
#include <disc/io/point_cloud.hpp>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace io_fuzz_regressions_test {

/// Writes `bytes` to `name` in `dir` and returns the path.
inline std::filesystem::path put(const disc_test::temp_dir& dir, const std::string& name,
                                 const std::string& bytes) {
  const std::filesystem::path p = dir.path / name;
  std::ofstream(p, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  return p;
}

}  // namespace io_fuzz_regressions_test

using namespace io_fuzz_regressions_test;

TEST_CASE("fuzz: an ascii PLY declaring x twice is an error, not a write past the columns",
          "[io][fuzz]") {
  // disc_fuzz_ply, crash-1db9a33c: the first 'x' was neither a coordinate (the second one won)
  // nor an extra column, and read_ascii_vertex wrote its value into a column that did not exist
  // (std::vector::operator[] past the end, reported by UBSan and ASan).
  const disc_test::temp_dir dir("disc_fuzz_regression_");
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 1\n";
  for (const std::string props : {"property float x\nproperty float y\nproperty float z\n"
                                  "property float x\n",
                                  "property float x\nproperty float y\nproperty float y\n"
                                  "property float z\n",
                                  "property float z\nproperty uchar red\nproperty float x\n"
                                  "property float y\nproperty double z\n"}) {
    const auto ascii = put(dir, "twice.ply", head + props + "end_header\n1 2 3 4 5\n");
    disc_test::require_disc_error([&] { (void)disc::io::read_ply(ascii); }, "twice");
    // The binary reader took the last one silently; it reports the same error now.
    const auto binary = put(dir, "twice_binary.ply",
                            "ply\nformat binary_little_endian 1.0\nelement vertex 1\n" + props
                                + "end_header\n" + std::string(64, '\0'));
    disc_test::require_disc_error([&] { (void)disc::io::read_point_cloud(binary); }, "twice");
  }
  // Repeated extra properties are still read (a cloud may carry two columns of one name).
  const auto extra = put(dir, "extra.ply",
                         head + "property float x\nproperty float y\nproperty float z\n"
                                "property float s\nproperty float s\nend_header\n1 2 3 4 5\n");
  const auto cloud = disc::io::read_ply(extra);
  REQUIRE(cloud.points.size() == 1);
  REQUIRE(cloud.properties.size() == 2);
  REQUIRE(cloud.properties[1].values[0] == 5.0f);
}

TEST_CASE("fuzz: a Replica frame number of 2^63 - 1 is an error, not a signed overflow",
          "[io][fuzz]") {
  // disc_fuzz_dataset, tests/fuzz/corpus/dataset/regression-replica-frame-int64-max.txt: the
  // "traj.txt holds N poses but frame F needs line F + 1" message computed F + 1 in int64_t,
  // which overflows for the largest frame number a file name can spell (UBSan).
  const disc_test::temp_dir dir("disc_fuzz_regression_");
  const std::filesystem::path results = dir.path / "results";
  std::filesystem::create_directories(results);
  const std::vector<std::uint16_t> depth(4, 1000);
  disc::io::write_png16(results / "depth9223372036854775807.png", 2, 2, depth);
  put(dir, "traj.txt", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
  disc_test::require_disc_error([&] { (void)disc::io::open_replica(dir.path); },
                                "frame 9223372036854775807 needs line 9223372036854775808");
  // One more digit is a number too large for a frame id.
  disc::io::write_png16(results / "depth92233720368547758070.png", 2, 2, depth);
  disc_test::require_disc_error([&] { (void)disc::io::open_replica(dir.path); }, "too large");
}
