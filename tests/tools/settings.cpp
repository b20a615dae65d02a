// The examples' `--set NAME=VALUE` (examples/common/settings.hpp): every kind of member is set,
// the others stay at their defaults, and bad assignments are usage errors that name the problem.
#include "common/settings.hpp"

#include <catch2/catch.hpp>

#include <string>

namespace tools_settings_test {

using disc_examples::apply_setting;
using disc_examples::usage_error;

TEST_CASE("apply_setting sets each kind of member and nothing else", "[settings]") {
  disc::mapper_config c;
  apply_setting(c, "assoc_dino=0.75");
  apply_setting(c, "min_observations=7");
  apply_setting(c, "min_voxel_hits=65535");
  apply_setting(c, "dbscan_min_points=-3");  // disc::validate, not the parser, rejects it
  apply_setting(c, "denoise=0");
  apply_setting(c, "time_stages=0");
  const disc::mapper_config d;
  CHECK(c.assoc_dino == 0.75f);
  CHECK(c.min_observations == 7u);
  CHECK(c.min_voxel_hits == 65535);
  CHECK(c.frontend.dbscan_min_points == -3);
  CHECK_FALSE(c.frontend.denoise);
  CHECK_FALSE(c.time_stages);
  CHECK(c.assoc_overlap == d.assoc_overlap);
  CHECK(c.merge_dino == d.merge_dino);
  CHECK(c.frontend.dbscan_eps == d.frontend.dbscan_eps);
  CHECK(c.min_voxels == d.min_voxels);
  apply_setting(c, "denoise=1");  // a later assignment wins
  CHECK(c.frontend.denoise);
}

TEST_CASE("apply_setting rejects bad assignments with the reason", "[settings]") {
  disc::mapper_config c;
  const disc::mapper_config before = c;
  auto message = [&](const std::string& a) -> std::string {
    try {
      apply_setting(c, a);
    } catch (const usage_error& e) {
      return e.what;
    }
    return "no error";
  };
  CHECK(message("assoc_dino") == "--set needs NAME=VALUE");
  CHECK(message("assoc_dino=") == "assoc_dino: '' is not a valid number");
  CHECK(message("assoc_dino=0.5x") == "assoc_dino: '0.5x' is not a valid number");
  CHECK(message("min_voxel_hits=70000") == "min_voxel_hits: '70000' is not a valid number");
  CHECK(message("min_voxels=-1") == "min_voxels: '-1' is not a valid number");
  CHECK(message("nope=1").starts_with("--set: unknown setting 'nope' (known: assoc_overlap,"));
  CHECK(message("=1").starts_with("--set: unknown setting ''"));
  CHECK(c.assoc_dino == before.assoc_dino);  // a failed assignment changes nothing
  CHECK(c.min_voxel_hits == before.min_voxel_hits);
  CHECK(c.min_voxels == before.min_voxels);
}

}  // namespace tools_settings_test
