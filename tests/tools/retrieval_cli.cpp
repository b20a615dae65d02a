// disc_eval retrieval on hand-made objects: overlaps, matches, ranks, Acc@k and AUC_top-k
// checked against hand-computed values; bad inputs exit 2 naming the file.
#include "tools_support.hpp"

#include <string>
#include <vector>

namespace tools_retrieval_test {

using namespace tools_test;
using disc::vec3f;

/// 25 classes c0..c24 with one-hot text features. GT object 10 (class 0): 4 points at
/// x = 0, 0.1, 0.2, 0.3; GT object 20 (class 1): 4 points at x = 5, 5.1, 5.2, 5.3. Predicted
/// object 0 holds object 10's points (overlap 1) with feature 0.5 e0 + e1 (class 0 ranks 2nd);
/// predicted object 1 holds x = 5, 5.1, 9, 9.1 (2 of 4 points either way: overlap 0.5) with
/// feature e1 + 0.2 e2 (class 1 ranks 1st). Predicted points sit 1 mm further along x.
struct retrieval_files {
  temp_dir dir;
  std::string gt = dir / "gt.ply", pred = dir / "pred.ply", pf = dir / "pf.npy",
              tf = dir / "tf.npy", classes = dir / "classes.txt";
  static constexpr std::size_t k = 25;
  retrieval_files() {
    std::vector<vec3f> g, p;
    for (float x : {0.0f, 0.1f, 0.2f, 0.3f, 5.0f, 5.1f, 5.2f, 5.3f})
      g.push_back({x, 0, 0});
    for (float x : {0.001f, 0.101f, 0.201f, 0.301f, 5.001f, 5.101f, 9.001f, 9.101f})
      p.push_back({x, 0, 0});
    write_cloud(
        gt, g,
        {{"instance", {10, 10, 10, 10, 20, 20, 20, 20}}, {"label", {0, 0, 0, 0, 1, 1, 1, 1}}});
    write_cloud(pred, p, {{"instance", {0, 0, 0, 0, 1, 1, 1, 1}}});
    std::vector<float> text(k * k, 0.0f), feats(2 * k, 0.0f);
    std::string names;
    for (std::size_t c = 0; c < k; ++c) {
      text[c * k + c] = 1;
      names += 'c';  // appended piecewise: g++ 12 -Wrestrict misfires on "c" + to_string
      names += std::to_string(c);
      names += '\n';
    }
    feats[0] = 0.5f, feats[1] = 1;
    feats[k + 1] = 1, feats[k + 2] = 0.2f;
    write_rows(tf, text, k);
    write_rows(pf, feats, 2);
    write_text(classes, names);
  }
  [[nodiscard]] std::vector<std::string> args(std::vector<std::string> extra) const {
    std::vector<std::string> a{"retrieval", "--pred",    pred,   "--pred-features",
                               pf,          "--gt",      gt,     "--text-features",
                               tf,          "--classes", classes};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
};

}  // namespace tools_retrieval_test

TEST_CASE("disc_eval retrieval: hand-computed matches, Acc@k and AUC", "[tools][eval]") {
  using namespace tools_retrieval_test;
  const retrieval_files f;
  const auto r = run_tool(DISC_EVAL_EXE, f.args({"--k", "1,2,5"}), f.dir);
  REQUIRE(r.status == 0);
  const json j = parse_json(r.out);
  REQUIRE(j["pairs"].num() == 2);
  REQUIRE(j["classes"].num() == 25);
  REQUIRE(j["radius"].num() == 0.02);
  const json& m = j["matches"];
  REQUIRE(m[0]["pred"].num() == 0);
  REQUIRE(m[0]["gt"].num() == 10);
  REQUIRE(m[0]["overlap"].num() == 1.0);
  REQUIRE(m[0]["rank"].num() == 2);
  REQUIRE(m[1]["pred"].num() == 1);
  REQUIRE(m[1]["gt"].num() == 20);
  REQUIRE(m[1]["gt_class"].num() == 1);
  REQUIRE(m[1]["overlap"].num() == 0.5);
  REQUIRE(m[1]["rank"].num() == 1);
  REQUIRE(j["acc_at_k"]["1"].num() == 0.5);
  REQUIRE(j["acc_at_k"]["2"].num() == 1.0);
  REQUIRE(j["acc_at_k"]["5"].num() == 1.0);
  // Trapezoids over k = 0, 10, 20 (< 25): (0 + 1) / 2 * 10 + (1 + 1) / 2 * 10 = 15; / 25.
  REQUIRE(j["auc_top_k"].num() == 15.0 / 25);
  // The default ks are HOV-SG's.
  const json d = parse_json(run_tool(DISC_EVAL_EXE, f.args({}), f.dir).out);
  REQUIRE(d["acc_at_k"].members.size() == 6);
  REQUIRE(d["acc_at_k"]["500"].num() == 1.0);
  // A radius below the 1 mm offset between the clouds: no point reaches the other object.
  const json z = parse_json(run_tool(DISC_EVAL_EXE, f.args({"--radius", "0.0005"}), f.dir).out);
  REQUIRE(z["matches"][0]["overlap"].num() == 0.0);
}

TEST_CASE("disc_eval retrieval: bad input exits 2 naming the file", "[tools][eval]") {
  using namespace tools_retrieval_test;
  const retrieval_files f;
  const auto rejected = [&](std::vector<std::string> extra, const std::string& fragment) {
    const auto r = run_tool(DISC_EVAL_EXE, f.args(std::move(extra)), f.dir);
    INFO("stderr: " << r.err);
    REQUIRE(r.status == 2);
    REQUIRE(r.err.find(fragment) != std::string::npos);
  };
  write_rows(f.dir / "one.npy", std::vector<float>(25, 1.0f), 1);
  rejected({"--pred-features", f.dir / "one.npy"},
           "pred.ply: instance 1 of point 4 is not an integer in [-1, 1)");
  disc::io::write_npy<float>(f.dir / "flat.npy", std::span<const float>(std::vector<float>(4)),
                             {4});
  rejected({"--pred-features", f.dir / "flat.npy"}, "flat.npy: has shape [4]");
  write_rows(f.dir / "tf3.npy", std::vector<float>(75, 1.0f), 3);
  rejected({"--text-features", f.dir / "tf3.npy"}, "tf3.npy: holds 3 rows but");
  write_rows(f.dir / "tf_dims.npy", std::vector<float>(25 * 4, 1.0f), 25);
  rejected({"--text-features", f.dir / "tf_dims.npy"}, "has 4 channels but the predicted");
  write_text(f.dir / "junk.npy", "not an array");
  rejected({"--pred-features", f.dir / "junk.npy"}, "junk.npy: bad magic");
  write_cloud(f.dir / "mixed.ply", {{0, 0, 0}, {1, 0, 0}},
              {{"instance", {3, 3}}, {"label", {0, 1}}});
  rejected({"--gt", f.dir / "mixed.ply"}, "mixed.ply: instance 3 has labels 0 and 1");
  rejected({"--k", "0"}, "--k values must be at least 1");
  rejected({"--k", "5,x"}, "--k: 'x' is not a valid number");
  rejected({"--exclude", "c1"}, "--exclude is not a flag of retrieval");
}
