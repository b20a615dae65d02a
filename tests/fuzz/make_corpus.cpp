// Writes the seed corpora of the fuzz targets into DIR/<target>/ (tests/fuzz/corpus in the repo):
// a few small valid inputs per target, made with disc's own writers, plus hand-written variants
// of the formats' options. Run by scripts/fuzz.sh --make-corpus (built with the fuzzers, no
// libFuzzer main). The integrate corpus is not made here: it is a minimised fuzzing corpus.
#include "fuzz_support.hpp"

#include <disc/io/datasets/inference.hpp>
#include <disc/io/npy.hpp>
#include <disc/io/point_cloud.hpp>
#include <disc/map.hpp>

#include <cstdio>
#include <cstring>
#include <iostream>

namespace {

namespace fs = std::filesystem;
using disc_fuzz::part_separator;
using disc_fuzz::read_bytes;
using disc_fuzz::write_file;

fs::path out_dir;

void seed(const std::string& target, const std::string& name, std::string_view bytes) {
  write_file(out_dir / target / name, bytes);
}

std::string joined(std::initializer_list<std::string_view> parts) {
  std::string s;
  bool first = true;
  for (auto p : parts) {
    if (!first) s += part_separator;
    s += p;
    first = false;
  }
  return s;
}

void ply_seeds() {
  const fs::path tmp = disc_fuzz::scratch() / "seed.ply";
  const std::vector<disc::vec3f> pts{{0, 0, 0}, {1, 2, 3}, {-1.5f, 0.25f, 1e3f}};
  const std::vector<float> nx{0, 1, 0.5f};
  const std::vector<std::int32_t> label{3, -1, 7};
  const std::vector<std::uint32_t> red{0, 128, 255};
  disc::io::write_ply(tmp, pts, {{"nx", nx}, {"label", label}, {"red", red}});
  seed("ply", "binary_columns.ply", read_bytes(tmp));
  disc::io::write_ply(tmp, pts);
  seed("ply", "binary_xyz.ply", read_bytes(tmp));
  seed("ply", "ascii_face_first.ply",
       "ply\nformat ascii 1.0\ncomment made by hand\nelement face 1\n"
       "property list uchar int vertex_indices\nelement vertex 3\nproperty double x\n"
       "property float y\nproperty float z\nproperty uchar red\nend_header\n3 0 1 2\n"
       "0 0 0 255\n1 0 0 0\n\n0 1 0.5 12\n");
  seed("ply", "ascii_crlf.ply",
       "ply\r\nformat ascii 1.0\r\nobj_info x\r\nelement vertex 2\r\nproperty float x\r\n"
       "property float y\r\nproperty float z\r\nend_header\r\n1 2 3\r\nnan inf -inf\r\n");
  std::string bin =
      "ply\nformat binary_little_endian 1.0\nelement edge 1\nproperty int a\nproperty list "
      "ushort short b\nelement vertex 1\nproperty short z\nproperty int8 y\nproperty float64 x\n"
      "end_header\n";
  const std::int32_t a = 5;
  const std::uint16_t count = 2;
  const std::int16_t b[2] = {1, -1}, z = -7;
  const std::int8_t y = 3;
  const double x = 0.125;
  bin.append(reinterpret_cast<const char*>(&a), 4);
  bin.append(reinterpret_cast<const char*>(&count), 2);
  bin.append(reinterpret_cast<const char*>(b), 4);
  bin.append(reinterpret_cast<const char*>(&z), 2);
  bin.append(reinterpret_cast<const char*>(&y), 1);
  bin.append(reinterpret_cast<const char*>(&x), 8);
  seed("ply", "binary_mixed_types.ply", bin);
}

void xyz_seeds() {
  seed("xyz", "plain.xyz", "0 0 0\n1 2 3\n-1.5 2e-3 +4\n");
  seed("xyz", "normals_commas.xyz", "# x,y,z,nx,ny,nz\n1,2,3,0,0,1\n\n4,5,6,1,0,0 # end\n");
  seed("xyz", "pts_count.pts", "2\n1 2 3 255 0 0\n4\t5\t6 0 255 0\r\n");
  seed("xyz", "specials.xyz", "nan inf -inf\n1e38 -1e-38 0\n");
}

void npy_seeds() {
  const fs::path tmp = disc_fuzz::scratch() / "seed.npy";
  const std::vector<float> f{1.5f, -2, 0, 3};
  disc::io::write_npy<float>(tmp, std::span<const float>(f), {2, 2});
  seed("npy", "f32_2x2.npy", read_bytes(tmp));
  const std::vector<disc::half> h{disc::from_float<disc::half>(1.0f),
                                  disc::from_float<disc::half>(-0.5f)};
  disc::io::write_npy<disc::half>(tmp, std::span<const disc::half>(h), {2});
  seed("npy", "f16_2.npy", read_bytes(tmp));
  const std::vector<std::int32_t> i{7};
  disc::io::write_npy<std::int32_t>(tmp, std::span<const std::int32_t>(i), {});
  seed("npy", "i32_scalar.npy", read_bytes(tmp));
  const std::vector<std::uint8_t> u{1, 2, 3, 4, 5, 6};
  disc::io::write_npy<std::uint8_t>(tmp, std::span<const std::uint8_t>(u), {1, 2, 3});
  seed("npy", "u1_1x2x3.npy", read_bytes(tmp));
  disc::io::write_npy<float>(tmp, std::span<const float>(), {0, 4});
  seed("npy", "f32_empty.npy", read_bytes(tmp));
  // Version 2.0, double quotes, no trailing comma, '=' byte order.
  std::string dict = "{\"descr\": \"=i4\", \"shape\": (2,), \"fortran_order\": False}";
  dict += std::string((12 + dict.size() + 1 + 63) / 64 * 64 - 12 - dict.size() - 1, ' ') + "\n";
  std::string v2 = "\x93NUMPY";
  v2 += '\x02';
  v2 += '\0';
  const std::uint32_t len = static_cast<std::uint32_t>(dict.size());
  v2.append(reinterpret_cast<const char*>(&len), 4);
  v2 += dict;
  const std::int32_t vals[2] = {-1, 2};
  v2.append(reinterpret_cast<const char*>(vals), 8);
  seed("npy", "v2_i4.npy", v2);
}

/// A small map made by the mapper: a tilted plane seen by a few frames with two masks.
void map_seeds() {
  const disc::host policy(1);
  disc::mapper_config c;
  c.frontend.voxel_size = 0.1f;
  c.frontend.filter.min_area = 1;
  c.frontend.filter.min_depth_points = 1;
  c.frontend.denoise = false;
  c.min_observations = 1;
  c.min_voxels = 1;
  c.time_stages = false;
  constexpr int w = 12, h = 8;
  disc::mapper<disc::host> m(policy, c, 2, 3);
  for (int k = 0; k < 3; ++k) {
    std::vector<float> depth(w * h);
    std::vector<std::int32_t> labels(w * h);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        depth[v * w + u] = 1.0f + 0.02f * u + 0.01f * k;
        labels[v * w + u] = u < w / 2 ? 1 : 2;
      }
    std::vector<float> dino(2 * 3 * 2), clip(2 * 3 * 3), global(3, 0.5f);
    for (std::size_t i = 0; i < dino.size(); ++i)
      dino[i] = (i % 2 == 0) ? 1.0f : 0.1f * k;
    for (std::size_t i = 0; i < clip.size(); ++i)
      clip[i] = 0.1f * static_cast<float>(i % 5);
    std::vector<std::uint8_t> colour(w * h * 3, 100);
    disc::frame_input<float> f;
    f.camera = {12.0f, 12.0f, 5.5f, 3.5f, w, h};
    f.depth = disc::depth_view::metres(depth, w, h);
    f.masks = disc::frame_masks::from_labels(labels, 2, w, h);
    f.dino = {disc::as_view(dino), {}, 2, 3, 2, h, w};
    f.clip = {disc::as_view(clip), disc::as_view(global), 2, 3, 3, h, w};
    if (k == 1) f.colour = disc::as_view(colour);
    m.integrate(f);
  }
  const fs::path tmp = disc_fuzz::scratch() / "seed.discmap";
  disc::save_map(policy, m.map(), m.frames(), tmp);
  const std::string bytes = read_bytes(tmp);
  seed("map_file", "plane_fixhash.bin", std::string("\x01", 1) + bytes);
  seed("map_file", "plane.bin", std::string("\x00", 1) + bytes);
  // Finding 4 (docs/reliability.md): record 0's box 2^32 voxels below its voxels.
  std::string far = bytes;
  const float far_x = -4294967296.0f * c.frontend.voxel_size;
  std::memcpy(far.data() + 52 + 8, &far_x, sizeof far_x);  // header, then the record's box
  seed("map_file", "regression-far-box_fixhash.bin", std::string("\x01", 1) + far);
  m.finalize();
  disc::save_map(policy, m.map(), m.frames(), tmp);
  seed("map_file", "plane_finalized_fixhash.bin", std::string("\x01", 1) + read_bytes(tmp));
  const disc::instance_map<disc::host_memory> empty(policy, 0.05f, 4, 4);
  disc::save_map(policy, empty, 0, tmp);
  seed("map_file", "empty_fixhash.bin", std::string("\x01", 1) + read_bytes(tmp));
}

void dataset_seeds() {
  const std::string traj = "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n1 0 0 0.1 0 1 0 0 0 0 1 0 0 0 0 1\n";
  const std::string pose = "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  // header: format, w - 1, h - 1, flags (1 colour, 2 camera, 4 scale, 8 Freiburg name, 16/32 TUM
  // options), camera number, time difference, pose gap.
  seed("dataset", "replica.txt",
       joined({std::string("\x00\x03\x02\x00", 4), "0 1", traj,
               "{\"w\": 4, \"h\": 3, \"fx\": 3.0, \"fy\": 3.0, \"cx\": 1.5, \"cy\": 1.0, "
               "\"scale\": 6553.5}"}));
  seed("dataset", "replica_colour_nojson.txt",
       joined({std::string("\x00\x03\x02\x03", 4), "000000 000001", traj}));
  seed("dataset", "scannet.txt",
       joined({std::string("\x01\x03\x02\x01", 4), "2 10", "3 0 1.5 0\n0 3 1 0\n0 0 1 0\n0 0 0 1\n",
               "4 0 2 0\n0 4 1.5 0\n0 0 1 0\n0 0 0 1\n", pose,
               "-inf -inf -inf -inf\n-inf -inf -inf -inf\n-inf -inf -inf -inf\n-inf -inf "
               "-inf -inf\n"}));
  seed("dataset", "7scenes.txt",
       joined({std::string("\x02\x03\x02\x00", 4), "000000 000001", "585 0 320\n0 585 240\n0 0 1\n",
               pose, "1,0,0,0\n0,1,0,0\n0,0,1,0\n0,0,0,1\n"}));
  seed("dataset", "7scenes_default_camera.txt",
       joined({std::string("\x02\x01\x01\x01", 4), "0", "", pose}));
  seed("dataset", "tum.txt",
       joined({std::string("\x03\x03\x02\x08\x00", 5), "",
               "# colour\n1.00 rgb/1.png\n1.10 rgb/2.png\n1.30 rgb/3.png\n",
               "# depth\n1.005 depth/1.png\n1.09 depth/2.png\n2.0 depth/3.png\n",
               "# ground truth\n0.9 0 0 0 0 0 0 1\n1.05 0.1 0 0 0 0 0.0998 0.995\n"
               "1.2 0.2 0 0 0 0 0.198 0.980\n"}));
  seed("dataset", "tum_options.txt",
       joined({std::string("\x03\x03\x02\x3a\x02\x01\x05", 7), "", "1 a.png\n2 b.png\n",
               "1.01 a.png\n2.2 b.png\n", "0 0 0 0 0 0 0 1\n3 1 1 1 0 0 0 1\n"}));
}

std::string npy_bytes(const std::vector<float>& v, std::vector<std::size_t> shape, bool half) {
  const fs::path tmp = disc_fuzz::scratch() / "seed_inference.npy";
  if (half) {
    std::vector<disc::half> h(v.size());
    for (std::size_t i = 0; i < v.size(); ++i)
      h[i] = disc::from_float<disc::half>(v[i]);
    disc::io::write_npy<disc::half>(tmp, std::span<const disc::half>(h), std::move(shape));
  } else {
    disc::io::write_npy<float>(tmp, std::span<const float>(v), std::move(shape));
  }
  return read_bytes(tmp);
}

void inference_seeds() {
  constexpr int w = 6, h = 4;
  std::vector<std::uint16_t> labels(w * h);
  for (int i = 0; i < w * h; ++i)
    labels[i] = static_cast<std::uint16_t>(i % 3);
  const fs::path png = disc_fuzz::scratch() / "seed_masks.png";
  disc::io::write_png16(png, w, h, labels);
  const std::string masks = read_bytes(png);
  const std::vector<float> conf{0.9f, 0.5f};
  std::vector<float> dino(2 * 3 * 4), clip(2 * 3 * 5), global(5, 0.25f);
  for (std::size_t i = 0; i < dino.size(); ++i)
    dino[i] = 0.1f * static_cast<float>(i);
  for (std::size_t i = 0; i < clip.size(); ++i)
    clip[i] = -0.05f * static_cast<float>(i);
  for (bool half : {false, true}) {
    const std::string suffix = half ? "_f16" : "_f32";
    seed("inference", "full" + suffix,
         joined({std::string("\x05\x03", 2), masks, npy_bytes(conf, {2}, false),
                 npy_bytes(dino, {2, 3, 4}, half), npy_bytes(clip, {2, 3, 5}, half),
                 npy_bytes(global, {5}, half)}));
  }
  seed("inference", "masks_only",
       joined({std::string("\x00\x00", 2), masks, npy_bytes(conf, {2}, false)}));
  seed("inference", "clip_only",
       joined({std::string("\x01\x02", 2), masks, npy_bytes(conf, {2}, false), "",
               npy_bytes(clip, {2, 3, 5}, false), npy_bytes(global, {5}, false)}));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: disc_fuzz_make_corpus DIR\n";
    return 2;
  }
  out_dir = argv[1];
  ply_seeds();
  xyz_seeds();
  npy_seeds();
  map_seeds();
  dataset_seeds();
  inference_seeds();
  std::cout << "seed corpora written to " << out_dir << "\n";
  return 0;
}
