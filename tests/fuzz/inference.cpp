// Fuzzes disc::io::read_inference_frame on one frame folder. Input: parts split at
// part_separator: a header (byte 0: frame id, byte 1 bits: read dino, read clip), then masks.png,
// confidences.npy, dino.npy, clip.npy, clip_global.npy (a missing part is a missing file). A frame
// that reads must satisfy the documented checks, give valid patch grids and survive
// write_inference_frame / read_inference_frame unchanged.
#include "fuzz_support.hpp"

#include <disc/io/datasets/inference.hpp>

namespace {

using disc_fuzz::fuzz_fail;

void check_grid(const disc::io::feature_grid& g, const disc::io::inference_frame& f) {
  if (g.values.size() != std::size_t{g.rows} * g.cols * g.channels) fuzz_fail("grid size");
  if (g.rows == 0 || g.cols == 0 || g.channels == 0) fuzz_fail("empty grid dimension");
  if (g.rows > static_cast<std::uint32_t>(f.height) || g.cols > static_cast<std::uint32_t>(f.width))
    fuzz_fail("grid finer than the image");
}

bool same(const disc::io::feature_grid& a, const disc::io::feature_grid& b) {
  return a.rows == b.rows && a.cols == b.cols && a.channels == b.channels
         && disc_fuzz::same_bytes(a.values, b.values);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace disc_fuzz;
  const auto parts = split_parts(std::string_view(reinterpret_cast<const char*>(data), size), 6);
  const std::string_view head = parts[0];
  const std::int64_t id = head.empty() ? 0 : static_cast<unsigned char>(head[0]);
  const unsigned flags = head.size() > 1 ? static_cast<unsigned char>(head[1]) : 3u;
  const disc::io::inference_parts what{(flags & 1) != 0, (flags & 2) != 0};
  const std::filesystem::path dir = scratch() / "inference";
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  const auto frame_dir = disc::io::inference_frame_dir(dir, id);
  std::filesystem::create_directories(frame_dir);
  const char* files[] = {"masks.png", "confidences.npy", "dino.npy", "clip.npy", "clip_global.npy"};
  for (std::size_t i = 1; i < parts.size(); ++i)
    write_file(frame_dir / files[i - 1], parts[i]);
  disc::io::inference_frame f;
  if (!accepts([&] { f = disc::io::read_inference_frame(dir, id, what); })) return 0;
  if (f.width <= 0 || f.height <= 0) fuzz_fail("a frame of no pixels");
  if (f.labels.size() != static_cast<std::size_t>(f.width) * static_cast<std::size_t>(f.height))
    fuzz_fail("labels do not cover the image");
  for (const std::int32_t l : f.labels)
    if (l < 0 || static_cast<std::size_t>(l) > f.confidences.size()) fuzz_fail("label range");
  for (const float c : f.confidences)
    if (!std::isfinite(c)) fuzz_fail("a non-finite confidence");
  if (what.dino) check_grid(f.dino, f);
  if (what.clip) {
    check_grid(f.clip, f);
    if (f.clip_global.size() != f.clip.channels) fuzz_fail("clip_global size");
    if (!accepts([&] { disc::validate(disc::host{}, f.clip_grid(), "fuzz", true); }))
      fuzz_fail("a read CLIP grid fails disc::validate");
  }
  if (what.dino && !accepts([&] { disc::validate(disc::host{}, f.dino_grid(), "fuzz"); }))
    fuzz_fail("a read DINO grid fails disc::validate");
  // Round trip through the writer (which refuses more than 65535 masks).
  if (f.confidences.size() > 65535) return 0;
  const std::filesystem::path out = scratch() / "inference_out";
  std::filesystem::remove_all(out, ec);
  if (!accepts([&] { disc::io::write_inference_frame(out, id, f); }))
    fuzz_fail("write_inference_frame refused a frame read_inference_frame returned");
  disc::io::inference_frame g;
  if (!accepts([&] { g = disc::io::read_inference_frame(out, id, what); }))
    fuzz_fail("a written frame does not read back");
  if (g.width != f.width || g.height != f.height || g.labels != f.labels
      || !same_bytes(g.confidences, f.confidences) || !same(g.dino, f.dino) || !same(g.clip, f.clip)
      || !same_bytes(g.clip_global, f.clip_global)) {
    fuzz_fail("a frame changed in a write/read round trip");
  }
  return 0;
}
