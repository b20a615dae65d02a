// Adversarial inputs: empty mask sets, masks covering nothing, NaN, C = 0, mismatched sizes,
// and the half conversions.
#include "../support/test_support.hpp"

#include <disc/features.hpp>

#include <cmath>
#include <limits>
#include <vector>

namespace features_errors_test {
using disc_test::make_policy;
using disc_test::require_disc_error;
}  // namespace features_errors_test

using namespace features_errors_test;

TEMPLATE_TEST_CASE("features reject bad inputs with named errors", "[features]",
                   DISC_TEST_POLICIES) {
  auto policy = make_policy<TestType>();
  std::vector<float> f(2 * 2 * 3, 1.0f), g(3, 1.0f);
  f[1] = 0.5f;
  auto fb = disc::to_buffer(policy, f);
  auto gb = disc::to_buffer(policy, g);
  disc::patch_grid<float> grid{fb.view(), gb.view(), 2, 2, 3, 8, 8};
  disc::buffer<float, disc::memory_space_t<TestType>> d(policy, 4);

  auto zero_c = grid;
  zero_c.channels = 0;
  require_disc_error([&] { disc::distinctiveness(policy, zero_c, d); },
                     "disc::distinctiveness: the grid has C = 0");
  auto wrong = grid;
  wrong.rows = 3;
  require_disc_error([&] { disc::distinctiveness(policy, wrong, d); }, "were expected");
  f[4] = std::numeric_limits<float>::quiet_NaN();
  auto nan_b = disc::to_buffer(policy, f);
  auto nan_grid = grid;
  nan_grid.features = nan_b.view();
  require_disc_error([&] { disc::distinctiveness(policy, nan_grid, d); },
                     "features holds 1 non-finite");

  std::vector<std::int32_t> lab(64, 0);
  lab[3] = 5;
  auto lb = disc::to_buffer(policy, lab);
  require_disc_error(
      [&] {
        disc::pool_masks(policy, grid, disc::mask_set{lb.view(), {}, 2, 8, 8});
      },
      "disc::mask_coverage: 1 labels lie outside");
  require_disc_error(
      [&] {
        disc::pool_masks(policy, grid, disc::mask_set{lb.view(), {}, 5, 8, 7});
      },
      "disc::mask_coverage: masks are 8 x 7");

  // An empty mask set pools to nothing; a mask covering nothing reports no_pixels, not NaN.
  auto none = disc::pool_masks(policy, grid, disc::mask_set{{}, {}, 0, 8, 8});
  REQUIRE(none.count == 0);
  std::vector<std::int32_t> two(64, 1);
  auto tb = disc::to_buffer(policy, two);
  auto p = disc::pool_masks(policy, grid, disc::mask_set{tb.view(), {}, 2, 8, 8});
  auto st = disc::to_host(policy, p.status);
  REQUIRE(st[1] == disc::pool_status::no_pixels);
  REQUIRE(disc::to_host(policy, p.features)[3] == 0.0f);
  auto q = disc::to_host(policy, disc::view_quality(policy, grid, p));
  REQUIRE(q[1].quality == 0.0f);
  REQUIRE(std::isfinite(q[0].quality));
  // A zero global embedding has no direction to compare with (both forms check it).
  auto zero_g = disc::to_buffer(policy, std::vector<float>(grid.channels, 0.0f));
  auto zero_global = grid;
  zero_global.global_embedding = zero_g.view();
  require_disc_error([&] { disc::view_quality(policy, zero_global, p); },
                     "disc::view_quality: global_embedding has zero length");
  require_disc_error([&] { disc::view_quality(policy, disc::unchecked, zero_global, p); },
                     "disc::view_quality: global_embedding has zero length");

  // Bank inputs live in the policy's memory: a std::vector given to a disc::cuda bank would be
  // read by a kernel (an illegal address on a GPU without HMM).
  disc::feature_bank<disc::memory_space_t<TestType>> bank(policy, 3);
  auto q4 = disc::to_buffer(policy, std::vector<float>(4));
  auto q2 = disc::to_buffer(policy, std::vector<float>(2));
  auto q_neg = disc::to_buffer(policy, std::vector<float>{-1.0f});
  require_disc_error([&] { bank.append(policy, nan_b, q4); }, "non-finite");
  require_disc_error([&] { bank.append(policy, gb, q2); }, "were expected");
  require_disc_error([&] { bank.append(policy, gb, q_neg); }, "negative");
  REQUIRE(bank.size() == 0);
  require_disc_error([&] { disc::feature_bank<disc::memory_space_t<TestType>> zero(policy, 0); },
                     "channels must be > 0");

  // Coverage of a finer grid names patches this grid does not have.
  auto fine = disc::compute_coverage(policy, disc::patch_layout{4, 4, 8, 8},
                                     disc::mask_set{tb.view(), {}, 2, 8, 8});
  require_disc_error([&] { disc::pool_masks(policy, grid, fine); },
                     "disc::pool_masks: 12 coverage entries name patches outside");

  // Geometry offsets that end past the voxels would make the quality kernel read past them.
  auto off = disc::to_buffer(policy, std::vector<std::uint32_t>{0, 1, 3});
  auto rays = disc::to_buffer(policy, std::vector<float>(6, 1.0f));
  require_disc_error(
      [&] {
        disc::view_quality(policy, grid, p,
                           disc::segment_geometry{off.view(), rays.view(), rays.view()});
      },
      "disc::view_quality: geometry offsets must be nondecreasing");
}

#if DISC_HAS_CUDA
TEST_CASE("features reject memory the policy cannot reach", "[features][cuda]") {
  disc::cuda c;
  disc::host h;
  std::vector<float> f(2 * 2 * 3, 1.0f), g(3, 1.0f), q(4, 0.5f);
  auto fb = disc::to_buffer(c, f);
  auto gb = disc::to_buffer(c, g);
  disc::patch_grid<float> host_grid{f, g, 2, 2, 3, 8, 8};
  disc::patch_grid<float> device_grid{fb.view(), gb.view(), 2, 2, 3, 8, 8};
  disc::buffer<float, disc::device_memory> d(c, 4);
  std::vector<float> host_d(4);
  require_disc_error([&] { disc::distinctiveness(c, host_grid, d); },
                     "disc::distinctiveness: features is in host memory");
  require_disc_error([&] { disc::distinctiveness(c, device_grid, host_d); },
                     "disc::distinctiveness: out is in host memory");
  require_disc_error([&] { disc::distinctiveness(h, device_grid, host_d); },
                     "disc::distinctiveness: features is in device memory");
  std::vector<std::int32_t> lab(64, 1);
  require_disc_error(
      [&] {
        disc::pool_masks(c, device_grid, disc::mask_set{lab, {}, 1, 8, 8});
      },
      "disc::mask_coverage: labels is in host memory");
  disc::feature_bank<disc::device_memory> bank(c, 3);
  require_disc_error([&] { bank.append(c, f, disc::to_buffer(c, q)); },
                     "disc::feature_bank::append: features is in host memory");
  require_disc_error([&] { bank.append(c, fb, q); },
                     "disc::feature_bank::append: qualities is in host memory");
  bank.append(c, fb, disc::to_buffer(c, q));
  std::vector<std::uint32_t> ids{0};
  require_disc_error([&] { bank.erase(c, ids); },
                     "disc::feature_bank::erase: ids is in host memory");
  std::vector<float> text(3, 1.0f);
  require_disc_error(
      [&] { disc::cosine_scores(c, bank, text, disc::buffer<float, disc::device_memory>(c, 4)); },
      "disc::cosine_scores: text is in host memory");
  // Nothing above reached a kernel: the stream is still healthy.
  c.synchronize();
  REQUIRE(bank.size() == 4);
}
#endif

TEST_CASE("half conversions round to nearest even", "[features]") {
  const float cases[] = {0.0f, -0.0f, 1.0f, -2.5f, 65504.0f, 1e-7f, 6.1e-5f, 0.1f, 3.14159f};
  for (float x : cases) {
    const float back = disc::to_float(disc::from_float<disc::half>(x));
    REQUIRE(back == Approx(x).epsilon(1e-3).margin(6e-8));
  }
  REQUIRE(std::isinf(disc::to_float(disc::from_float<disc::half>(65520.0f))));
  REQUIRE(disc::to_float(disc::from_float<disc::half>(1.0f + 1.0f / 2048)) == 1.0f);  // tie: even
  // Every half bit pattern survives half -> float -> half (NaNs excepted).
  for (std::uint32_t bits = 0; bits < 0x10000; ++bits) {
    const float x = disc::detail::half_bits_to_float(static_cast<std::uint16_t>(bits));
    if (std::isnan(x)) continue;
    REQUIRE(disc::detail::float_to_half_bits(x) == bits);
  }
}
