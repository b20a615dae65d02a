// disc_eval's inputs: the class list, point clouds with int label and instance columns, feature
// matrices from NPY, and the predicted objects of a saved disc map. Every check names the file
// (or flag), so a bad input is a one-line message.
#pragma once

#include <disc/core.hpp>
#include <disc/io/npy.hpp>
#include <disc/io/point_cloud.hpp>
#include <disc/map/serialize.hpp>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

namespace disc_eval {

using disc::vec3f;

/// A bad input: disc::error naming the file (or flag) and the problem.
[[noreturn]] inline void bad_input(const std::string& file, const std::string& what) {
  throw disc::error("disc_eval", file + ": " + what);
}

/// CLASSES.txt: one class name a line (surrounding blanks and a '\r' dropped), no empty or
/// repeated names; a final newline is fine.
inline std::vector<std::string> read_classes(const std::string& file) {
  std::ifstream in(file);
  if (!in) bad_input(file, "cannot be opened");
  std::vector<std::string> names;
  std::set<std::string> seen;
  std::string line;
  for (std::size_t n = 1; std::getline(in, line); ++n) {
    const auto b = line.find_first_not_of(" \t\r"), e = line.find_last_not_of(" \t\r");
    if (b == std::string::npos) bad_input(file, "line " + std::to_string(n) + " is empty");
    names.push_back(line.substr(b, e - b + 1));
    if (!seen.insert(names.back()).second)
      bad_input(file, "line " + std::to_string(n) + ": class '" + names.back() + "' repeats");
  }
  if (names.empty()) bad_input(file, "holds no class names");
  return names;
}

/// The int property `name` of a cloud read from `file`: every value integral and in [lo, hi).
inline std::vector<std::int32_t> int_column(const disc::io::point_cloud& cloud,
                                            const std::string& file, const std::string& name,
                                            std::int32_t lo, std::int32_t hi,
                                            const std::string& range_note) {
  const std::vector<float>* v = cloud.property(name);
  if (v == nullptr) bad_input(file, "has no '" + name + "' property");
  std::vector<std::int32_t> out(v->size());
  for (std::size_t i = 0; i < v->size(); ++i) {
    const float x = (*v)[i];
    if (!(x >= float(lo) && x < float(hi)) || std::floor(x) != x) {
      std::ostringstream text;
      text << name << " " << x << " of point " << i << " is not an integer in [" << lo << ", " << hi
           << ")" << range_note;
      bad_input(file, text.str());
    }
    out[i] = static_cast<std::int32_t>(x);
  }
  return out;
}

/// The points of a PLY (or text) file, all finite.
inline disc::io::point_cloud read_cloud(const std::string& file) {
  disc::io::point_cloud c = disc::io::read_point_cloud(file);
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    const vec3f p = c.points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      bad_input(file, "point " + std::to_string(i) + " has a NaN or infinite coordinate");
  }
  return c;
}

/// A rows x dims float matrix (an NPY file of rank 2, float32 or float16, finite values).
struct feature_rows {
  std::size_t rows = 0, dims = 0;
  std::vector<float> values;
};

inline feature_rows read_features(const std::string& file) {
  auto a = disc::io::read_npy<float>(file);
  if (a.shape.size() != 2 || a.shape[1] == 0) {
    std::string shape;
    for (std::size_t d : a.shape)
      shape += (shape.empty() ? "" : ", ") + std::to_string(d);
    bad_input(file, "has shape [" + shape + "]; features are [rows, dims] with dims >= 1");
  }
  for (std::size_t i = 0; i < a.values.size(); ++i)
    if (!std::isfinite(a.values[i]))
      bad_input(file, "value " + std::to_string(i) + " is not finite");
  return {a.shape[0], a.shape[1], std::move(a.values)};
}

/// Text features of the K classes of CLASSES.txt, of `dims` channels (0: any).
inline feature_rows read_text_features(const std::string& file, std::size_t classes,
                                       std::size_t dims) {
  feature_rows t = read_features(file);
  if (t.rows != classes)
    bad_input(file, "holds " + std::to_string(t.rows) + " rows but CLASSES.txt lists "
                        + std::to_string(classes) + " classes");
  if (dims != 0 && t.dims != dims)
    bad_input(file, "has " + std::to_string(t.dims) + " channels but the predicted features have "
                        + std::to_string(dims));
  return t;
}

/// Predicted objects as points: point i belongs to object instance[i] (an index into ids and
/// the feature rows; -1: none); ids[o] is object o's id in its source (map instance id).
struct predicted_objects {
  std::vector<vec3f> points;
  std::vector<std::int32_t> instance;
  std::vector<std::uint32_t> ids;
  feature_rows features;
};

/// The alive instances of a saved map, ascending by id: one point per voxel at its centre, and
/// the instance's CLIP feature.
inline predicted_objects map_objects(const std::string& file) {
  const disc::host policy;
  const auto loaded = disc::load_map(policy, file);
  const auto& map = loaded.map;
  const auto rec = disc::to_host(policy, map.records());
  const auto heap = disc::to_host(policy, map.heap());
  const auto clip = disc::to_host(policy, map.clip().features());
  const std::size_t c = map.clip().channels();
  predicted_objects out;
  out.features.dims = c;
  for (std::uint32_t id = 0; id < rec.size(); ++id) {
    if (!rec[id].alive) continue;
    const auto o = static_cast<std::int32_t>(out.ids.size());
    out.ids.push_back(id);
    out.features.values.insert(out.features.values.end(), clip.begin() + id * c,
                               clip.begin() + (id + 1) * c);
    for (std::uint32_t k = 0; k < rec[id].voxel_count; ++k) {
      out.points.push_back(heap[rec[id].voxel_begin + k].centre(map.voxel_size()));
      out.instance.push_back(o);
    }
  }
  out.features.rows = out.ids.size();
  return out;
}

}  // namespace disc_eval
