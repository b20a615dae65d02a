// Fuzzes disc::load_map on map files. The first input byte is a mode: with bit 0 set the last 8
// bytes are replaced by the FNV-1a hash of the rest, so mutations get past the checksum and reach
// the header, record and bank checks. A map that loads must save and load back identically, and
// survive what a caller does with it: mapper::reset, finalize, the voxel index, adjacency,
// queries and PLY export (each may throw disc::error, nothing else).
#include "fuzz_support.hpp"

#include <disc/map.hpp>

#include <cstring>

namespace {

/// The FNV-1a hash load_map checks (docs/api/map.md).
std::uint64_t fnv1a(std::string_view bytes) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

void exercise(const disc::host& policy, disc::loaded_map<disc::host_memory>& loaded) {
  using namespace disc_fuzz;
  auto& map = loaded.map;
  const std::uint32_t cc = map.clip().channels();
  accepts([&] { disc::voxel_index<disc::host_memory> index(policy, map); });
  accepts([&] { (void)disc::adjacency(policy, map); });
  if (cc <= 256) {
    const std::vector<float> text(2 * std::size_t{cc}, 1.0f);
    accepts([&] { (void)disc::rank_instances(policy, map, disc::as_view(text), 3); });
    accepts([&] { (void)disc::label_instances(policy, map, disc::as_view(text)); });
  }
  accepts([&] {
    disc::export_map_ply(policy, map, scratch() / "map.ply", disc::map_colouring::observed);
  });
  accepts([&] {
    (void)disc::instances_in_box(policy, map, disc::aabb<float>{{-1, -1, -1}, {1, 1, 1}});
  });
  disc::mapper_config config;
  config.frontend.voxel_size = map.voxel_size();
  config.time_stages = false;
  config.min_observations = 1;
  if (map.dino().channels() > 4096 || cc > 4096) return;
  accepts([&] {
    disc::mapper<disc::host> m(policy, config, map.dino().channels(), cc);
    m.reset(std::move(map), loaded.frames);
    m.finalize();
  });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace disc_fuzz;
  if (size < 1) return 0;
  std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  if ((data[0] & 1) != 0 && bytes.size() >= 16) {
    const std::uint64_t h = fnv1a(std::string_view(bytes).substr(0, bytes.size() - 8));
    std::memcpy(bytes.data() + bytes.size() - 8, &h, 8);
  }
  const auto file = scratch() / "in.discmap";
  write_file(file, bytes);
  const disc::host policy(1, std::pmr::new_delete_resource());  // ASan sees every block
  disc::loaded_map<disc::host_memory> loaded;
  if (!accepts([&] { loaded = disc::load_map(policy, file); })) return 0;
  const auto& map = loaded.map;
  if (map.dino().size() != map.size() || map.clip().size() != map.size()
      || map.colour().size() != map.size()) {
    fuzz_fail("a loaded map's banks do not hold one row per id");
  }
  // save(load(f)) is a fixed point: saving the reloaded map gives the same bytes.
  const auto a = scratch() / "a.discmap", b = scratch() / "b.discmap";
  if (!accepts([&] { disc::save_map(policy, map, loaded.frames, a); })) {
    fuzz_fail("save_map refused a loaded map");
  }
  disc::loaded_map<disc::host_memory> again;
  if (!accepts([&] { again = disc::load_map(policy, a); })) fuzz_fail("a saved map does not load");
  if (again.frames != loaded.frames || again.map.size() != map.size()
      || again.map.alive_count() != map.alive_count()
      || again.map.voxel_count() != map.voxel_count()) {
    fuzz_fail("a save/load round trip changed the map's counters");
  }
  if (!accepts([&] { disc::save_map(policy, again.map, again.frames, b); })) {
    fuzz_fail("save_map refused a reloaded map");
  }
  if (read_bytes(a) != read_bytes(b)) fuzz_fail("save(load(save(map))) differs from save(map)");
  exercise(policy, loaded);
  return 0;
}
