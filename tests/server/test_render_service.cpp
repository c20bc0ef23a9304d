// The server's renderer cache (issue 10): bounded by bytes, least recently used out first.
#include <gtest/gtest.h>

#include "render_service.hpp"

namespace {

using auvtune::render::SceneSetup;
using Context = auvtune::server::RenderService::Context;
constexpr size_t kPx = Context::kBytesPerPixel;

TEST(RenderCache, BoundedByBytesLeastRecentlyUsedOut) {
  // Room for three 64 x 64 renderers, not four.
  Context ctx(3 * 64 * 64 * kPx + 10);
  const SceneSetup setup;
  auto* a = &ctx.renderer(setup, 64, 64);
  ctx.renderer(setup, 64, 63);
  ctx.renderer(setup, 63, 64);
  EXPECT_EQ(ctx.cached_count(), 3u);
  EXPECT_EQ(&ctx.renderer(setup, 64, 64), a) << "a cached renderer is reused";
  // A fourth size evicts the least recently used (64 x 63), not the one just used.
  ctx.renderer(setup, 62, 64);
  EXPECT_EQ(ctx.cached_count(), 3u);
  EXPECT_LE(ctx.cached_bytes(), 3 * 64 * 64 * kPx + 10);
  EXPECT_EQ(&ctx.renderer(setup, 64, 64), a);
}

TEST(RenderCache, OneOverTheBudgetIsStillMadeAndKeptAlone) {
  Context ctx(1000);  // smaller than any renderer
  const SceneSetup setup;
  ctx.renderer(setup, 32, 32);
  EXPECT_EQ(ctx.cached_count(), 1u);
  ctx.renderer(setup, 48, 32);
  EXPECT_EQ(ctx.cached_count(), 1u) << "the older one went out first";
  EXPECT_EQ(ctx.cached_bytes(), 48u * 32u * kPx);
}

TEST(RenderCache, DefaultBudgetHoldsOneRendererOfTheLargestSize) {
  // A 4096 x 4096 renderer alone fits the default budget; four of them (0.9 GB measured before
  // the bound) cannot be kept.
  EXPECT_GE(auvtune::server::RenderService::kCacheBudgetBytes, 4096u * 4096u * kPx);
  EXPECT_LT(auvtune::server::RenderService::kCacheBudgetBytes, 2 * 4096u * 4096u * kPx);
}

}  // namespace
