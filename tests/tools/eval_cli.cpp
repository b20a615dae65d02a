// disc_eval on small hand-made inputs: every figure checked against hand-computed values, bad
// inputs rejected with exit status 2 and a message naming the file or flag, and a saved map
// evaluated the same as the equivalent PRED files.
#include "tools_support.hpp"

#include <disc/map/serialize.hpp>

#include <string>
#include <vector>

namespace tools_eval_test {

using namespace tools_test;
using disc::vec3f;

/// GT: chair chair table wall at x = 0, 1, 2, 3; PRED: chair table table wall at the same x.
/// ConceptGraphs (wall excluded): C(chair, chair) = C(chair, table) = C(table, table) = 1, so
/// IoU chair = 1 / (2 + 1 - 1), IoU table = 1 / (1 + 2 - 1), recall 1/2 and 1, fmIoU = (0.5 * 2
/// + 0.5 * 1) / 3. HOV-SG: every GT point's 5 nearest are all 4 predictions, majority table.
struct semseg_files {
  temp_dir dir;
  std::string gt = dir / "gt.ply", pred = dir / "pred.ply", classes = dir / "classes.txt";
  semseg_files() {
    const std::vector<vec3f> x{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}};
    write_cloud(gt, x, {{"label", {0, 0, 1, 2}}});
    write_cloud(pred, x, {{"label", {0, 1, 1, 2}}});
    write_text(classes, "chair\ntable\r\nwall\n");
  }
  [[nodiscard]] std::vector<std::string> args(std::vector<std::string> extra) const {
    std::vector<std::string> a{"semseg", "--pred", pred, "--gt", gt, "--classes", classes};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
};

inline void require_rejected(const run_result& r, const std::string& fragment) {
  INFO("stderr: " << r.err);
  REQUIRE(r.status == 2);
  REQUIRE(r.out.empty());
  REQUIRE(r.err.find(fragment) != std::string::npos);
}

}  // namespace tools_eval_test

TEST_CASE("disc_eval semseg: hand-computed figures under both protocols", "[tools][eval]") {
  using namespace tools_eval_test;
  const semseg_files f;
  const auto r = run_tool(DISC_EVAL_EXE, f.args({"--json", f.dir / "report.json"}), f.dir);
  REQUIRE(r.status == 0);
  REQUIRE(slurp(f.dir / "report.json") == r.out);
  const json cg = parse_json(r.out);
  REQUIRE(cg["protocol"].text == "conceptgraphs");
  REQUIRE(cg["excluded"][0].text == "wall");
  REQUIRE(cg["mAcc"].num() == (0.5 + 1.0) / 2);
  REQUIRE(cg["mIoU"].num() == 0.5);
  REQUIRE(cg["fmIoU"].num() == (0.5 * 2 + 0.5 * 1) / 3);
  REQUIRE(cg["iou"]["chair"].num() == 0.5);
  REQUIRE(cg["iou"]["table"].num() == 0.5);
  REQUIRE(cg["iou"]["wall"].is_null());
  REQUIRE(cg["recall"]["chair"].num() == 0.5);
  REQUIRE(cg["recall"]["table"].num() == 1.0);
  REQUIRE(cg["points"].num() == 3);

  const auto h = run_tool(DISC_EVAL_EXE, f.args({"--protocol", "hovsg", "--exclude", ""}), f.dir);
  REQUIRE(h.status == 0);
  const json hv = parse_json(h.out);
  // Confusion: (chair, table) = 2, (table, table) = 1, (wall, table) = 1.
  REQUIRE(hv["iou"]["chair"].num() == 0.0);
  REQUIRE(hv["iou"]["table"].num() == 1.0 / 4);
  REQUIRE(hv["iou"]["wall"].num() == 0.0);
  REQUIRE(hv["mIoU"].num() == 1.0 / 12);
  REQUIRE(hv["mAcc"].num() == 1.0 / 3);
  REQUIRE(hv["fmIoU"].num() == 1.0 / 16);
}

TEST_CASE("disc_eval semseg: --exclude and --reconstruction", "[tools][eval]") {
  using namespace tools_eval_test;
  const semseg_files f;
  // Chair cut out: table and wall are each predicted right once.
  const json ex = parse_json(run_tool(DISC_EVAL_EXE, f.args({"--exclude", "chair"}), f.dir).out);
  REQUIRE(ex["mIoU"].num() == 1.0);
  REQUIRE(ex["iou"]["chair"].is_null());
  REQUIRE(ex["iou"]["wall"].num() == 1.0);
  // Reconstruction points at x = 0.1, 0.2, 3: labels chair, chair, wall from the prediction,
  // ground truth chair, chair, wall; wall excluded, table present in GT but never hit.
  const std::string rec = f.dir / "rec.ply";
  write_cloud(rec, {{0.1f, 0, 0}, {0.2f, 0, 0}, {3, 0, 0}}, {});
  const json rc = parse_json(run_tool(DISC_EVAL_EXE, f.args({"--reconstruction", rec}), f.dir).out);
  REQUIRE(rc["iou"]["chair"].num() == 1.0);
  REQUIRE(rc["iou"]["table"].num() == 0.0);
  REQUIRE(rc["mIoU"].num() == 0.5);
  REQUIRE(rc["mAcc"].num() == 0.5);
  REQUIRE(rc["fmIoU"].num() == 1.0);
  REQUIRE(rc["pred_points"].num() == 4);
}

TEST_CASE("disc_eval semseg: bad input exits 2 naming the file or flag", "[tools][eval]") {
  using namespace tools_eval_test;
  const semseg_files f;
  const auto run = [&](std::vector<std::string> a) {
    return run_tool(DISC_EVAL_EXE, a, f.dir);
  };
  require_rejected(run(f.args({"--protocol", "scannet"})), "--protocol");
  require_rejected(run(f.args({"--exclude", "sofa"})), "--exclude: 'sofa' is not a class");
  require_rejected(
      run({"semseg", "--pred", f.dir / "none.ply", "--gt", f.gt, "--classes", f.classes}),
      "none.ply");
  const std::string bad = f.dir / "bad.ply", out_of_range = f.dir / "range.ply";
  write_text(bad, "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nend_header\n1\n");
  require_rejected(run({"semseg", "--pred", bad, "--gt", f.gt, "--classes", f.classes}), "bad.ply");
  write_cloud(out_of_range, {{0, 0, 0}}, {{"label", {3}}});
  require_rejected(run({"semseg", "--pred", out_of_range, "--gt", f.gt, "--classes", f.classes}),
                   "range.ply: label 3 of point 0 is not an integer in [-1, 3)");
  write_cloud(out_of_range, {{0, 0, 0}}, {{"instance", {0}}});
  require_rejected(run({"semseg", "--pred", out_of_range, "--gt", f.gt, "--classes", f.classes}),
                   "has no 'label' property");
  const std::string dup = f.dir / "dup.txt";
  write_text(dup, "chair\nchair\nwall\n");
  require_rejected(run({"semseg", "--pred", f.pred, "--gt", f.gt, "--classes", dup}),
                   "line 2: class 'chair' repeats");
  require_rejected(run({"semseg", "--pred", f.pred, "--gt", f.gt}), "--classes is required");
  require_rejected(run({"semseg", "--map", f.dir / "m", "--gt", f.gt, "--classes", f.classes}),
                   "--text-features");
  require_rejected(run(f.args({"--bogus", "1"})), "unknown option --bogus");
}

namespace tools_eval_test {

/// A saved map of two alive instances (ids 0 and 2; id 1 merged into 0) and the same
/// prediction as PRED files: voxel centres, instance rows, CLIP features.
struct map_files {
  temp_dir dir;
  std::string map = dir / "map.discmap", pred = dir / "pred.ply", features = dir / "pf.npy";
  std::vector<vec3f> centres;

  map_files() {
    constexpr float size = 0.1f;
    const disc::host policy;
    const std::vector<std::vector<vec3f>> voxels{
        {{0.05f, 0.05f, 0.05f}, {0.15f, 0.05f, 0.05f}}, {}, {{2.05f, 0, 0}, {3.05f, 0, 0}}};
    std::vector<disc::instance_record> rec(3);
    std::vector<disc::voxel_key> heap;
    for (std::uint32_t id = 0; id < 3; ++id) {
      rec[id].voxel_begin = static_cast<std::uint32_t>(heap.size());
      rec[id].voxel_count = static_cast<std::uint32_t>(voxels[id].size());
      rec[id].observations = 3;
      rec[id].parent = id == 1 ? 0 : id;
      rec[id].alive = id == 1 ? 0 : 1;
      for (const vec3f& p : voxels[id]) {
        disc::voxel_key k;
        REQUIRE(disc::voxel_of(p, size, k) == disc::voxel_status::ok);
        heap.push_back(k);
        centres.push_back(k.centre(size));
        // An instance's box is the union of its voxels' cubes, which load_map checks.
        const vec3f lo = k.corner(size);
        rec[id].box = disc::expand(disc::expand(rec[id].box, lo), lo + vec3f{size, size, size});
      }
    }
    disc::instance_map<disc::host_memory> m(policy, size, 2, 3);
    m.reserve_more(policy, 3, heap.size());
    disc::copy(policy, disc::to_buffer(policy, rec), m.records_storage().first(3));
    disc::copy(policy, disc::to_buffer(policy, heap), m.heap_storage().first(heap.size()));
    // CLIP: id 0 along chair, id 1 (merged) along wall, id 2 mostly table.
    const std::vector<float> clip{1, 0, 0, 0, 0, 1, 0, 1, 0.1f}, dino{1, 0, 1, 0, 1, 0},
        quality{1, 1, 1};
    m.clip_storage().append(policy, clip, quality);
    m.dino_storage().append(policy, dino, quality);
    m.commit(3, heap.size(), 2, heap.size());
    disc::save_map(policy, m, 5, map);
    write_cloud(pred, centres, {{"label", {0, 0, 1, 1}}, {"instance", {0, 0, 1, 1}}});
    write_rows(features, {1, 0, 0, 0, 1, 0.1f}, 2);
  }
};

/// `text` with its "source" value replaced, for comparing two reports.
inline std::string with_source(std::string text, const std::string& from, const std::string& to) {
  const std::string a = "\"source\": \"" + from + "\"";
  const auto at = text.find(a);
  REQUIRE(at != std::string::npos);
  return text.replace(at, a.size(), "\"source\": \"" + to + "\"");
}

}  // namespace tools_eval_test

TEST_CASE("disc_eval: a saved map gives the figures of the equivalent PRED files",
          "[tools][eval]") {
  using namespace tools_eval_test;
  const map_files f;
  const std::string gt = f.dir / "gt.ply", classes = f.dir / "classes.txt", text = f.dir / "tf.npy";
  // GT: the first instance's voxels are a chair (object 7), the second's a table and a wall
  // (object 9 for both: a one-class object is required only by retrieval, so 9 is the table).
  write_cloud(gt, f.centres, {{"label", {0, 0, 1, 2}}, {"instance", {7, 7, 9, -1}}});
  write_text(classes, "chair\ntable\nwall\n");
  write_rows(text, {1, 0, 0, 0, 1, 0, 0, 0, 1}, 3);
  const std::vector<std::string> common{"--gt", gt, "--classes", classes};
  auto semseg_pred = common, semseg_map = common;
  semseg_pred.insert(semseg_pred.begin(), {"semseg", "--pred", f.pred});
  semseg_map.insert(semseg_map.begin(), {"semseg", "--map", f.map, "--text-features", text});
  const auto a = run_tool(DISC_EVAL_EXE, semseg_pred, f.dir);
  const auto b = run_tool(DISC_EVAL_EXE, semseg_map, f.dir);
  REQUIRE(a.status == 0);
  REQUIRE(b.status == 0);
  REQUIRE(with_source(b.out, "map", "pred") == a.out);
  // Chair 2 of 2; the wall point predicted table leaves with the excluded wall row.
  REQUIRE(parse_json(a.out)["mIoU"].num() == 1.0);
  REQUIRE(parse_json(a.out)["points"].num() == 3);

  write_cloud(gt, f.centres, {{"label", {0, 0, 1, 1}}, {"instance", {7, 7, 9, 9}}});
  auto ret_pred = common, ret_map = common;
  ret_pred.insert(ret_pred.begin(), {"retrieval", "--pred", f.pred, "--pred-features", f.features,
                                     "--text-features", text, "--k", "1,2"});
  ret_map.insert(ret_map.begin(),
                 {"retrieval", "--map", f.map, "--text-features", text, "--k", "1,2"});
  const json p = parse_json(run_tool(DISC_EVAL_EXE, ret_pred, f.dir).out);
  const json m = parse_json(run_tool(DISC_EVAL_EXE, ret_map, f.dir).out);
  for (const json* r : {&p, &m}) {
    REQUIRE((*r)["pairs"].num() == 2);
    REQUIRE((*r)["acc_at_k"]["1"].num() == 1.0);
    REQUIRE((*r)["matches"][0]["gt"].num() == 7);
    REQUIRE((*r)["matches"][0]["overlap"].num() == 1.0);
    REQUIRE((*r)["matches"][1]["gt"].num() == 9);
    REQUIRE((*r)["matches"][1]["rank"].num() == 1);
  }
  REQUIRE(p["matches"][1]["pred"].num() == 1);  // the PLY's instance row
  REQUIRE(m["matches"][1]["pred"].num() == 2);  // the map's instance id
}
