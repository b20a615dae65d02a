// Fuzzes disc::io::read_xyz and read_point_cloud on text point files (.xyz, .pts); both must
// agree, and the points must survive write_ply / read_ply bit for bit.
#include "fuzz_support.hpp"

#include <disc/io/point_cloud.hpp>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace disc_fuzz;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const auto xyz = scratch() / "in.xyz";
  const auto pts = scratch() / "in.pts";
  write_file(xyz, bytes);
  write_file(pts, bytes);
  disc::io::point_cloud cloud, via_dispatch;
  const bool ok = accepts([&] { cloud = disc::io::read_xyz(xyz); });
  // read_point_cloud reads a file with the PLY magic as PLY whatever its extension.
  const bool ply = bytes.starts_with("ply\n") || bytes.starts_with("ply\r\n");
  const bool ok_dispatch = accepts([&] { via_dispatch = disc::io::read_point_cloud(pts); });
  if (!ply && ok != ok_dispatch) fuzz_fail("read_xyz and read_point_cloud disagree");
  if (!ok) return 0;
  if (!ply && !same_bytes(cloud.points, via_dispatch.points)) {
    fuzz_fail("read_xyz and read_point_cloud read different points");
  }
  if (!cloud.properties.empty()) fuzz_fail("a text file produced PLY properties");
  const auto out = scratch() / "out.ply";
  if (!accepts([&] { disc::io::write_ply(out, cloud.points); })) fuzz_fail("write_ply failed");
  disc::io::point_cloud back;
  if (!accepts([&] { back = disc::io::read_ply(out); }))
    fuzz_fail("write_ply's file does not read");
  if (!same_bytes(back.points, cloud.points)) fuzz_fail("points changed in a PLY round trip");
  return 0;
}
