// disc_replay on the real frames in ../shared/data: the summary line, the per-frame lines and
// the saved map agree; bad command lines and data fail with the documented status.
#include "tools_support.hpp"

#include <disc/map/serialize.hpp>

#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace tools_replay_test {

using namespace tools_test;

/// The key=value pairs of the output's last line, which must start with "summary: ".
inline std::map<std::string, std::string> summary_of(const std::string& out) {
  REQUIRE(!out.empty());
  const auto start = out.rfind('\n', out.size() - 2);
  const std::string last = out.substr(start == std::string::npos ? 0 : start + 1);
  REQUIRE(last.rfind("summary: ", 0) == 0);
  std::istringstream in(last.substr(9));
  std::map<std::string, std::string> kv;
  std::vector<std::string> order;
  for (std::string item; in >> item;) {
    const auto eq = item.find('=');
    REQUIRE(eq != std::string::npos);
    kv[item.substr(0, eq)] = item.substr(eq + 1);
    order.push_back(item.substr(0, eq));
  }
  REQUIRE(order
          == std::vector<std::string>{"frames", "instances", "voxels", "ms_per_frame", "backend"});
  return kv;
}

/// The ids of the "frame n/N id=..." lines, in order.
inline std::vector<std::string> frame_ids(const std::string& out) {
  std::istringstream in(out);
  std::vector<std::string> ids;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("frame ", 0) != 0) continue;
    const auto at = line.find(" id=");
    ids.push_back(line.substr(at + 4, line.find(':', at) - at - 4));
  }
  return ids;
}

/// Replays `args` into MAP and checks the summary against the saved map.
inline std::map<std::string, std::string> replay_and_check(std::vector<std::string> args,
                                                           const temp_dir& dir,
                                                           const std::string& frames) {
  const std::string map = dir / "out.discmap";
  args.insert(args.end(), {"--backend", "host", "--output", map});
  const auto r = run_tool(DISC_REPLAY_EXE, args, dir);
  REQUIRE(r.status == 0);
  auto s = summary_of(r.out);
  REQUIRE(s["frames"] == frames);
  REQUIRE(s["backend"] == "host");
  REQUIRE(std::stod(s["ms_per_frame"]) > 0);
  const auto loaded = disc::load_map(disc::host{}, map);
  REQUIRE(loaded.frames == std::stoul(frames));
  REQUIRE(std::to_string(loaded.map.alive_count()) == s["instances"]);
  REQUIRE(std::to_string(loaded.map.voxel_count()) == s["voxels"]);
  REQUIRE(loaded.map.alive_count() > 0);
  s["stdout"] = r.out;
  return s;
}

}  // namespace tools_replay_test

TEST_CASE("disc_replay maps Replica room0 with the geometric segmenter", "[tools][replay]") {
  using namespace tools_replay_test;
  const temp_dir dir;
  const auto s = replay_and_check({std::string(DISC_TEST_DATA_DIR) + "/replica_room0", "--format",
                                   "replica", "--stride", "3", "--max-frames", "3"},
                                  dir, "3");
  REQUIRE(frame_ids(s.at("stdout")) == std::vector<std::string>{"0", "3", "6"});
  // finalize keeps the surfaces seen in all three views (3 observations): the room's large
  // surfaces, more than ten thousand 2.5 cm voxels.
  REQUIRE(std::stoul(s.at("voxels")) > 10000);
}

TEST_CASE("disc_replay maps the 7-Scenes subset", "[tools][replay]") {
  using namespace tools_replay_test;
  const temp_dir dir;
  const auto s =
      replay_and_check({std::string(DISC_TEST_DATA_DIR) + "/7scenes_subset", "--format", "7scenes",
                        "--stride", "10", "--max-frames", "3", "--no-finalize"},
                       dir, "3");
  // Every 10th of the subset's frames (numbered 0, 10, 20, ...).
  REQUIRE(frame_ids(s.at("stdout")) == std::vector<std::string>{"0", "100", "200"});
}

TEST_CASE("disc_replay: bad command lines exit 2, bad data 1", "[tools][replay]") {
  using namespace tools_replay_test;
  const temp_dir dir;
  const std::string room = std::string(DISC_TEST_DATA_DIR) + "/replica_room0";
  auto r = run_tool(DISC_REPLAY_EXE, {room}, dir);
  REQUIRE(r.status == 2);
  REQUIRE(r.err.find("--format is required") != std::string::npos);
  r = run_tool(DISC_REPLAY_EXE, {room, "--format", "replica", "--stride", "0"}, dir);
  REQUIRE(r.status == 2);
  r = run_tool(DISC_REPLAY_EXE, {room, "--format", "kitti"}, dir);
  REQUIRE(r.status == 1);
  REQUIRE(r.err.find("unknown dataset format 'kitti'") != std::string::npos);
  r = run_tool(DISC_REPLAY_EXE, {dir / "nowhere", "--format", "replica"}, dir);
  REQUIRE(r.status == 1);
  REQUIRE(r.err.find("nowhere") != std::string::npos);
  // Model outputs missing for the first frame: the error names the file.
  r = run_tool(DISC_REPLAY_EXE,
               {room, "--format", "replica", "--max-frames", "1", "--inference", dir / "none"},
               dir);
  REQUIRE(r.status == 1);
  REQUIRE(r.err.find("frame_000000/masks.png") != std::string::npos);
}
