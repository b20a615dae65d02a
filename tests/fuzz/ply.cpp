// Fuzzes disc::io::read_ply / read_point_cloud on a PLY file. Whatever is read must survive
// write_ply and read back bit for bit (points and every extra column).
#include "fuzz_support.hpp"

#include <disc/io/point_cloud.hpp>

#include <algorithm>
#include <cstring>
#include <span>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace disc_fuzz;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const auto file = scratch() / "in.ply";
  write_file(file, bytes);
  disc::io::point_cloud cloud;
  const bool ok = accepts([&] { cloud = disc::io::read_ply(file); });
  disc::io::point_cloud again;
  const bool ok_again = accepts([&] { again = disc::io::read_point_cloud(file); });
  if (ok != ok_again) fuzz_fail("read_ply and read_point_cloud disagree on a .ply file");
  if (!ok) return 0;
  for (const auto& p : cloud.properties)
    if (p.values.size() != cloud.points.size()) fuzz_fail("a column's size is not the point count");
  // Round trip, unless the names cannot be written (write_ply rejects repeats).
  std::vector<disc::io::ply_column> columns;
  for (std::size_t i = 0; i < cloud.properties.size(); ++i) {
    const auto& p = cloud.properties[i];
    for (std::size_t j = 0; j < i; ++j)
      if (cloud.properties[j].name == p.name) return 0;
    columns.emplace_back(p.name, std::span<const float>(p.values));
  }
  const auto out = scratch() / "out.ply";
  if (!accepts([&] { disc::io::write_ply(out, cloud.points, columns); })) {
    fuzz_fail("write_ply rejected a cloud read_ply returned");
  }
  disc::io::point_cloud back;
  if (!accepts([&] { back = disc::io::read_ply(out); }))
    fuzz_fail("write_ply's file does not read");
  if (!same_bytes(back.points, cloud.points))
    fuzz_fail("points changed in a write/read round trip");
  if (back.properties.size() != cloud.properties.size()) fuzz_fail("columns lost in a round trip");
  for (std::size_t i = 0; i < back.properties.size(); ++i) {
    if (back.properties[i].name != cloud.properties[i].name
        || !same_bytes(back.properties[i].values, cloud.properties[i].values)) {
      fuzz_fail("column '" + cloud.properties[i].name + "' changed in a round trip");
    }
  }
  return 0;
}
