// Fuzzes disc::io::read_npy (untyped and typed). An array read must hold exactly its shape's
// bytes, survive write_npy / read_npy unchanged, and read typed as its own dtype.
#include "fuzz_support.hpp"

#include <disc/io/npy.hpp>

#include <cstring>

namespace {

template <disc::io::npy_scalar T>
void typed(const std::filesystem::path& file, const disc::io::npy_array& a) {
  using namespace disc_fuzz;
  disc::io::npy_data<T> d;
  const bool ok = disc_fuzz::accepts([&] { d = disc::io::read_npy<T>(file); });
  const bool widen = std::same_as<T, float> && a.dtype == disc::io::npy_dtype::float16;
  const bool expected = a.dtype == disc::io::npy_dtype_of<T>() || widen;
  if (ok != expected) fuzz_fail("typed read_npy accepted or refused the wrong dtype");
  if (!ok) return;
  if (d.shape != a.shape || d.values.size() != a.size()) fuzz_fail("typed read lost the shape");
  if (!widen && !a.bytes.empty()
      && std::memcmp(d.values.data(), a.bytes.data(), a.bytes.size()) != 0) {
    fuzz_fail("typed read changed the values");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace disc_fuzz;
  const auto file = scratch() / "in.npy";
  write_file(file, std::string_view(reinterpret_cast<const char*>(data), size));
  disc::io::npy_array a;
  if (!accepts([&] { a = disc::io::read_npy(file); })) return 0;
  if (a.bytes.size() != a.size() * disc::io::npy_itemsize(a.dtype)) {
    fuzz_fail("read_npy returned a byte count that is not the shape's");
  }
  typed<float>(file, a);
  typed<disc::half>(file, a);
  typed<std::int32_t>(file, a);
  typed<std::uint8_t>(file, a);
  const auto out = scratch() / "out.npy";
  if (!accepts([&] { disc::io::write_npy(out, a); })) fuzz_fail("write_npy refused a read array");
  disc::io::npy_array b;
  if (!accepts([&] { b = disc::io::read_npy(out); })) fuzz_fail("write_npy's file does not read");
  if (b.dtype != a.dtype || b.shape != a.shape || b.bytes != a.bytes) {
    fuzz_fail("an array changed in a write/read round trip");
  }
  return 0;
}
