// Answers to repeated render requests: a strong entity tag per render answer and a bounded
// in-memory cache of encoded answers (issue 16). A render is a pure function of the scene version,
// the request and the renderer, so the tag is a hash of exactly those: the scene's name and
// version id (a replaced scene gets a new version, hence new tags), the request body normalized
// (object keys sorted, the ignored "report" field dropped) and the renderer identity (the
// binary's GNU build id and the GL renderer and version, so that another build or driver never
// claims byte identity with this one's answers). A client that sends the tag back in
// If-None-Match gets 304 without a render; a client that repeats a request without it gets the
// cached bytes (LRU, bounded by --render-cache).
#pragma once

#include <cstddef>
#include <cstdint>
#include <list>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <unordered_map>

#include "server/http/message.h"

namespace sv::server {

// Cache-Control of render answers: a cache may keep them but must revalidate with the ETag each
// time, since the scene can be replaced under the same name.
inline constexpr const char* kRenderCacheControl = "no-cache";

// The running binary's GNU build id (hex), "" when the linker wrote none.
std::string ExecutableBuildId();

// The strong entity tag of a render answer: "\"" + 32 hex digits (128 bits of SHA-256) + "\"".
std::string RenderEntityTag(const std::string& scene, const std::string& version_id,
                            const std::string& renderer, const nlohmann::json& request);

// Whether an If-None-Match field value matches `etag` (RFC 9110 13.1.2: "*", or a comma-separated
// list of entity tags compared weakly, i.e. a W/ prefix ignored).
bool IfNoneMatchMatches(std::string_view field, const std::string& etag);

struct CachedRender {
  std::string body;
  std::string content_type;
  HeaderList headers;  // X-Sparseview-Triangles, X-Sparseview-Sources.
};

struct RenderCacheStats {
  std::uint64_t hits = 0;
  std::uint64_t misses = 0;
  std::uint64_t not_modified = 0;  // 304 answers (counted by the caller through CountNotModified).
  std::uint64_t evictions = 0;
  std::size_t entries = 0;
  std::size_t bytes = 0;
  std::size_t max_bytes = 0;
};

// Thread-safe LRU keyed by entity tag. Entries above an eighth of the budget are not kept (one
// huge answer would evict every other); max_bytes 0 turns the cache off (tags and 304 still work).
class RenderCache {
 public:
  explicit RenderCache(std::size_t max_bytes) : max_bytes_(max_bytes) {}

  // Counts a hit or a miss.
  std::shared_ptr<const CachedRender> Find(const std::string& etag);
  void Insert(const std::string& etag, std::shared_ptr<const CachedRender> answer);
  void CountNotModified();
  RenderCacheStats Stats() const;

 private:
  struct Entry {
    std::string etag;
    std::shared_ptr<const CachedRender> answer;
    std::size_t bytes = 0;
  };
  const std::size_t max_bytes_;
  mutable std::mutex mu_;
  std::list<Entry> lru_;  // Most recently used first.
  std::unordered_map<std::string, std::list<Entry>::iterator> index_;
  RenderCacheStats stats_;
};

}  // namespace sv::server
