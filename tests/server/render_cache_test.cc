// The render answers' entity tags, If-None-Match matching and the bounded LRU of encoded answers
// (server/http/render_cache.h).
#include "server/http/render_cache.h"

#include <gtest/gtest.h>

namespace sv::server {
namespace {

using nlohmann::json;

TEST(RenderCache, EntityTagsHashSceneVersionRendererAndTheNormalizedRequest) {
  const json a = {{"width", 64}, {"seeds", json::array()}, {"format", "png"}};
  const json a_reordered = json::parse(R"({"format": "png", "seeds": [], "width": 64})");
  json a_report = a;
  a_report["report"] = {{"x", 1}};
  const std::string tag = RenderEntityTag("s", "v1", "r", a);
  EXPECT_EQ(tag.size(), 34u);
  EXPECT_EQ(tag, RenderEntityTag("s", "v1", "r", a_reordered));
  EXPECT_EQ(tag, RenderEntityTag("s", "v1", "r", a_report));
  EXPECT_NE(tag, RenderEntityTag("s", "v2", "r", a));
  EXPECT_NE(tag, RenderEntityTag("t", "v1", "r", a));
  EXPECT_NE(tag, RenderEntityTag("s", "v1", "other GL", a));
  json b = a;
  b["width"] = 65;
  EXPECT_NE(tag, RenderEntityTag("s", "v1", "r", b));
  // Fields are length-prefixed: moving text from one field to the next changes the tag.
  EXPECT_NE(RenderEntityTag("ab", "c", "r", a), RenderEntityTag("a", "bc", "r", a));
}

TEST(RenderCache, IfNoneMatchFollowsRfc9110) {
  const std::string tag = "\"abc\"";
  EXPECT_TRUE(IfNoneMatchMatches("\"abc\"", tag));
  EXPECT_TRUE(IfNoneMatchMatches("W/\"abc\"", tag));  // Weak comparison.
  EXPECT_TRUE(IfNoneMatchMatches("\"x\", \"abc\"", tag));
  EXPECT_TRUE(IfNoneMatchMatches(" \"x\",\t\"abc\" ", tag));
  EXPECT_TRUE(IfNoneMatchMatches("*", tag));
  EXPECT_FALSE(IfNoneMatchMatches("", tag));
  EXPECT_FALSE(IfNoneMatchMatches("abc", tag));  // Unquoted: not this tag.
  EXPECT_FALSE(IfNoneMatchMatches("\"abcd\"", tag));
  EXPECT_FALSE(IfNoneMatchMatches("\"x\", \"y\"", tag));
}

std::shared_ptr<const CachedRender> Answer(std::size_t bytes) {
  auto a = std::make_shared<CachedRender>();
  a->body.assign(bytes, 'x');
  a->content_type = "image/png";
  return a;
}

TEST(RenderCache, KeepsTheMostRecentlyUsedWithinItsBudget) {
  RenderCache cache(8000);
  cache.Insert("a", Answer(900));
  cache.Insert("b", Answer(900));
  EXPECT_EQ(cache.Find("a")->body.size(), 900u);  // a is now the most recent.
  for (const char* k : {"c", "d", "e", "f", "g", "h", "i"})
    cache.Insert(k, Answer(900));
  const RenderCacheStats s = cache.Stats();
  EXPECT_LE(s.bytes, 8000u);
  EXPECT_EQ(s.entries, 8u);
  EXPECT_EQ(s.evictions, 1u);
  EXPECT_EQ(cache.Find("b"), nullptr);  // The least recently used went first.
  EXPECT_NE(cache.Find("a"), nullptr);
  EXPECT_NE(cache.Find("i"), nullptr);
  // Above an eighth of the budget: not kept.
  cache.Insert("huge", Answer(1100));
  EXPECT_EQ(cache.Find("huge"), nullptr);
  const RenderCacheStats t = cache.Stats();
  EXPECT_EQ(t.hits, 3u);
  EXPECT_EQ(t.misses, 2u);
  EXPECT_EQ(t.max_bytes, 8000u);
}

TEST(RenderCache, ABudgetOfZeroKeepsNothing) {
  RenderCache cache(0);
  cache.Insert("a", Answer(10));
  EXPECT_EQ(cache.Find("a"), nullptr);
  EXPECT_EQ(cache.Stats().entries, 0u);
}

TEST(RenderCache, TheBinaryHasABuildId) {
  // Debian's toolchain links with --build-id; the tag's renderer identity relies on it.
  EXPECT_GE(ExecutableBuildId().size(), 16u);
}

}  // namespace
}  // namespace sv::server
