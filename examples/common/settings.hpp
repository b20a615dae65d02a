// `--set NAME=VALUE`: overrides one mapper_config threshold from the command line, so that a
// sweep over the mapper's settings needs no rebuild. The names are the members' (front-end
// members without the `frontend.` prefix); disc::validate checks the values afterwards.
#pragma once

#include "common/cli.hpp"

#include <disc/map/mapper_config.hpp>

#include <cstdint>
#include <string>
#include <string_view>
#include <type_traits>
#include <variant>

namespace disc_examples {

/// Sets the mapper_config member named by `assignment` ("name=value"), or throws usage_error
/// naming the known settings.
inline void apply_setting(disc::mapper_config& c, std::string_view assignment) {
  using member = std::variant<float*, int*, std::uint32_t*, std::uint16_t*, bool*>;
  const struct {
    std::string_view name;
    member target;
  } table[] = {
      {"assoc_overlap", &c.assoc_overlap},
      {"assoc_dino", &c.assoc_dino},
      {"merge_overlap", &c.merge_overlap},
      {"merge_dino", &c.merge_dino},
      {"final_overlap", &c.final_overlap},
      {"final_dino", &c.final_dino},
      {"candidate_margin", &c.candidate_margin},
      {"min_segment_voxels", &c.min_segment_voxels},
      {"min_voxels", &c.min_voxels},
      {"min_observations", &c.min_observations},
      {"min_voxel_hits", &c.min_voxel_hits},
      {"dbscan_eps", &c.frontend.dbscan_eps},
      {"dbscan_min_points", &c.frontend.dbscan_min_points},
      {"denoise", &c.frontend.denoise},
      {"time_stages", &c.time_stages},
  };
  const std::size_t eq = assignment.find('=');
  const std::string_view name = assignment.substr(0, eq);
  if (eq == std::string_view::npos) throw usage_error{"--set needs NAME=VALUE"};
  const std::string_view text = assignment.substr(eq + 1);
  for (const auto& entry : table) {
    if (entry.name != name) continue;
    std::visit(
        [&](auto* p) {
          using T = std::remove_pointer_t<decltype(p)>;
          if constexpr (std::is_same_v<T, bool>)
            *p = parse<int>(text, name) != 0;
          else
            *p = parse<T>(text, name);
        },
        entry.target);
    return;
  }
  std::string known;
  for (const auto& entry : table)
    known += (known.empty() ? "" : ", ") + std::string(entry.name);
  throw usage_error{"--set: unknown setting '" + std::string(name) + "' (known: " + known + ")"};
}

}  // namespace disc_examples
