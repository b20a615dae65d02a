// disc::io NPY files: round trips of every dtype at ranks 0 to 3, hand-written headers of both
// versions, and a disc::error naming the file for every malformed case.
#include "../support/test_support.hpp"

#include <disc/io/npy.hpp>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace io_npy_test {

/// A unique path under the temp directory, removed (with its .tmp) on destruction.
class temp_npy {
 public:
  temp_npy() {
    static std::mt19937_64 rng{std::random_device{}()};
    path_ = std::filesystem::temp_directory_path()
            / ("disc_npy_test_" + std::to_string(rng()) + ".npy");
  }
  temp_npy(const temp_npy&) = delete;
  temp_npy& operator=(const temp_npy&) = delete;
  ~temp_npy() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
    std::filesystem::remove(std::filesystem::path(path_.string() + ".tmp"), ec);
  }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  void write(const std::string& bytes) const {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    REQUIRE(out.good());
  }
  [[nodiscard]] std::string read() const {
    std::ifstream in(path_, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }

 private:
  std::filesystem::path path_;
};

/// A whole NPY file: magic, version, little-endian header length, the dictionary, the data.
inline std::string npy_file(const std::string& dict, const std::string& data, int major = 1,
                            int minor = 0) {
  std::string out = "\x93NUMPY";
  out += static_cast<char>(major);
  out += static_cast<char>(minor);
  const std::size_t len = dict.size();
  const int len_bytes = major == 1 ? 2 : 4;
  for (int b = 0; b < len_bytes; ++b)
    out += static_cast<char>((len >> (8 * b)) & 0xFF);
  return out + dict + data;
}

template <class T>
std::string raw(const std::vector<T>& v) {
  std::string s(v.size() * sizeof(T), '\0');
  if (!v.empty()) std::memcpy(s.data(), v.data(), s.size());
  return s;
}

template <class T>
std::vector<T> random_values(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<T> out(n);
  for (auto& x : out) {
    if constexpr (std::is_same_v<T, float>) {
      x = std::uniform_real_distribution<float>(-1e6f, 1e6f)(rng);
    } else if constexpr (std::is_same_v<T, disc::half>) {
      x = disc::from_float<disc::half>(std::uniform_real_distribution<float>(-6e4f, 6e4f)(rng));
    } else {
      x = static_cast<T>(rng());
    }
  }
  return out;
}

template <class T>
std::vector<std::uint16_t> bits_of(std::span<const T> v) {
  std::vector<std::uint16_t> out(v.size());
  std::memcpy(out.data(), v.data(), v.size_bytes());
  return out;
}

/// Writes random values of T at `shape`, reads them back (untyped and typed) and compares bytes.
template <class T>
void round_trip(const std::vector<std::size_t>& shape, std::uint64_t seed) {
  std::size_t n = 1;
  for (auto d : shape)
    n *= d;
  const auto values = random_values<T>(n, seed);
  temp_npy f;
  disc::io::write_npy<T>(f.path(), std::span<const T>(values), shape);
  const std::string file = f.read();
  REQUIRE(file.size() >= 64);
  const std::size_t data_start = file.size() - n * sizeof(T);
  CHECK(data_start % 64 == 0);  // numpy's alignment of the data
  CHECK(file[data_start - 1] == '\n');
  const auto a = disc::io::read_npy(f.path());
  CHECK(a.dtype == disc::io::npy_dtype_of<T>());
  CHECK(a.shape == shape);
  CHECK(a.size() == n);
  REQUIRE(a.bytes.size() == n * sizeof(T));
  // (memcmp of an empty array's null data() is undefined even for 0 bytes: UBSan reports it.)
  CHECK((n == 0 || std::memcmp(a.bytes.data(), values.data(), a.bytes.size()) == 0));
  const auto typed = disc::io::read_npy<T>(f.path());
  CHECK(typed.shape == shape);
  REQUIRE(typed.values.size() == n);
  CHECK((n == 0 || std::memcmp(typed.values.data(), values.data(), n * sizeof(T)) == 0));
  CHECK(a.values<T>().size() == n);
}

}  // namespace io_npy_test

TEST_CASE("npy round trips of every dtype at ranks 0 to 3", "[io][npy]") {
  using namespace io_npy_test;
  const std::vector<std::vector<std::size_t>> shapes = {
      {}, {0}, {1}, {7}, {3, 4}, {0, 5}, {5, 0}, {2, 3, 4}, {1, 1, 1}, {4, 0, 2}, {1000, 3}};
  std::uint64_t seed = 1;
  for (const auto& shape : shapes) {
    INFO("rank " << shape.size());
    round_trip<float>(shape, seed++);
    round_trip<disc::half>(shape, seed++);
    round_trip<std::int32_t>(shape, seed++);
    round_trip<std::uint8_t>(shape, seed++);
  }
}

TEST_CASE("npy float values keep NaN, infinities and signed zero", "[io][npy]") {
  using namespace io_npy_test;
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<float> v = {std::nanf(""), inf, -inf, -0.0f, 1e-45f, 3.4e38f};
  temp_npy f;
  disc::io::write_npy<float>(f.path(), std::span<const float>(v), {2, 3});
  const auto r = disc::io::read_npy<float>(f.path());
  REQUIRE(r.values.size() == 6);
  CHECK(std::isnan(r.values[0]));
  CHECK(r.values[1] == inf);
  CHECK(r.values[2] == -inf);
  CHECK(std::signbit(r.values[3]));
  CHECK(r.values[4] == 1e-45f);
  CHECK(r.values[5] == 3.4e38f);
}

TEST_CASE("npy hand-written headers of numpy's spellings", "[io][npy]") {
  using namespace io_npy_test;
  temp_npy f;
  SECTION("version 1.0, numpy's own layout") {
    f.write(npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 2), }          \n",
                     raw(std::vector<float>{1, 2, 3, 4})));
    const auto r = disc::io::read_npy<float>(f.path());
    CHECK(r.shape == std::vector<std::size_t>{2, 2});
    CHECK(r.values == std::vector<float>{1, 2, 3, 4});
  }
  SECTION("version 2.0, keys reordered, double quotes, no trailing comma") {
    f.write(npy_file("{\"shape\":(3,),\"fortran_order\":False,\"descr\":\"<i4\"}\n",
                     raw(std::vector<std::int32_t>{-1, 0, 7}), 2));
    const auto r = disc::io::read_npy<std::int32_t>(f.path());
    CHECK(r.shape == std::vector<std::size_t>{3});
    CHECK(r.values == std::vector<std::int32_t>{-1, 0, 7});
  }
  SECTION("uint8 as |u1 and <u1, a rank-0 scalar") {
    f.write(npy_file("{'descr': '|u1', 'fortran_order': False, 'shape': (), }\n", "\x2a"));
    auto r = disc::io::read_npy<std::uint8_t>(f.path());
    CHECK(r.shape.empty());
    CHECK(r.values == std::vector<std::uint8_t>{42});
    f.write(npy_file("{'descr': '<u1', 'fortran_order': False, 'shape': (2,), }\n", "\x01\x02"));
    r = disc::io::read_npy<std::uint8_t>(f.path());
    CHECK(r.values == std::vector<std::uint8_t>{1, 2});
  }
  SECTION("float16 widened by read_npy<float>") {
    // 1.0, -2.0, 65504 (the largest half), the smallest subnormal, +inf
    const std::vector<std::uint16_t> bits = {0x3C00, 0xC000, 0x7BFF, 0x0001, 0x7C00};
    f.write(npy_file("{'descr': '<f2', 'fortran_order': False, 'shape': (5,), }\n", raw(bits)));
    const auto r = disc::io::read_npy<float>(f.path());
    REQUIRE(r.values.size() == 5);
    CHECK(r.values[0] == 1.0f);
    CHECK(r.values[1] == -2.0f);
    CHECK(r.values[2] == 65504.0f);
    CHECK(r.values[3] == std::ldexp(1.0f, -24));
    CHECK(std::isinf(r.values[4]));
    const auto h = disc::io::read_npy<disc::half>(f.path());
    CHECK(bits_of<disc::half>(h.values) == bits);
  }
}

TEST_CASE("npy malformed files are rejected naming the file and the problem", "[io][npy]") {
  using namespace io_npy_test;
  temp_npy f;
  const std::string name = f.path().filename().string();
  const std::string good = "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }\n";
  const std::string data = raw(std::vector<float>{1, 2});
  auto rejects = [&](const std::string& bytes, const std::string& fragment) {
    f.write(bytes);
    disc_test::require_disc_error([&] { (void)disc::io::read_npy(f.path()); }, fragment);
    disc_test::require_disc_error([&] { (void)disc::io::read_npy(f.path()); }, name);
  };
  f.write(npy_file(good, data));
  CHECK(disc::io::read_npy<float>(f.path()).values == std::vector<float>{1, 2});

  rejects("", "bad magic");
  rejects("PK\x03\x04 not numpy at all", "bad magic");
  rejects("\x93NUMPZ\x01\x00", "bad magic");
  rejects("\x93NUMPY\x01", "truncated header");
  rejects(npy_file(good, data, 3, 0), "unsupported NPY version 3.0");
  rejects(npy_file(good, data, 1, 1), "unsupported NPY version 1.1");
  rejects(npy_file(good, data, 0, 0), "unsupported NPY version 0.0");
  rejects(npy_file(good, data).substr(0, 30), "truncated header");
  rejects(npy_file("{'descr': '<f4', 'fortran_order': True, 'shape': (2,), }\n", data),
          "fortran_order is True");
  rejects(npy_file("{'descr': '<f8', 'fortran_order': False, 'shape': (1,), }\n", data),
          "unsupported dtype '<f8'");
  rejects(npy_file("{'descr': '<i8', 'fortran_order': False, 'shape': (1,), }\n", data),
          "unsupported dtype");
  rejects(npy_file("{'descr': [('x', '<f4')], 'fortran_order': False, 'shape': (2,), }\n", data),
          "malformed header");
  rejects(npy_file("{'descr': '>f4', 'fortran_order': False, 'shape': (2,), }\n", data),
          "big-endian");
  rejects(npy_file("{'descr': '>i4', 'fortran_order': False, 'shape': (2,), }\n", data),
          "big-endian");
  rejects(npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (3,), }\n", data),
          "truncated: shape (3,) of float32 needs 12 data bytes but the file holds 8");
  rejects(npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (1,), }\n", data),
          "size mismatch");
  rejects(npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (), }\n", ""), "truncated");
  rejects(npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (-2,), }\n", data),
          "malformed header");
  rejects(npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (2, x), }\n", data),
          "malformed header");
  rejects(npy_file("{'descr': '<f4', 'fortran_order': False, }\n", data), "lacks");
  rejects(npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (2,), 'x': 1}\n", data),
          "unknown key 'x'");
  rejects(npy_file("{'descr': '<f4', 'fortran_order': False, 'shape': (2,)", data),
          "malformed header");
  rejects(npy_file("{'descr': '<f4', 'fortran_order': False, "
                   "'shape': (4294967296, 4294967296, 4294967296), }\n",
                   data),
          "too large");
  disc_test::require_disc_error(
      [&] { (void)disc::io::read_npy(f.path().parent_path() / "disc_no_such_file.npy"); },
      "no such file");
}

TEST_CASE("npy typed access checks the dtype and writes check the shape", "[io][npy]") {
  using namespace io_npy_test;
  temp_npy f;
  const std::vector<std::int32_t> v = {1, 2, 3};
  disc::io::write_npy<std::int32_t>(f.path(), std::span<const std::int32_t>(v), {3});
  disc_test::require_disc_error([&] { (void)disc::io::read_npy<float>(f.path()); },
                                "holds int32 but float32 was requested");
  const auto a = disc::io::read_npy(f.path());
  disc_test::require_disc_error([&] { (void)a.values<std::uint8_t>(); }, "holds int32, not uint8");
  disc_test::require_disc_error(
      [&] {
        disc::io::write_npy<std::int32_t>(f.path(), std::span<const std::int32_t>(v), {2, 2});
      },
      "3 values for shape (2, 2) of 4 elements");
  disc::io::npy_array bad{disc::io::npy_dtype::float32, {2}, std::vector<std::byte>(7)};
  disc_test::require_disc_error([&] { disc::io::write_npy(f.path(), bad); },
                                "7 bytes for shape (2,) of float32 (8 expected)");
  disc_test::require_disc_error(
      [&] {
        disc::io::write_npy<std::int32_t>(f.path() / "sub" / "x.npy",
                                          std::span<const std::int32_t>(v), {3});
      },
      "cannot be opened");
  const auto of = disc::io::npy_array::of<std::int32_t>(std::span<const std::int32_t>(v), {1, 3});
  disc::io::write_npy(f.path(), of);
  CHECK(disc::io::read_npy<std::int32_t>(f.path()).values == v);
}
