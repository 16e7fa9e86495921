#include "server/http/render_cache.h"

#include <elf.h>
#include <link.h>
#include <openssl/evp.h>

#include <cstring>
#include <stdexcept>

namespace sv::server {
namespace {

std::string Hex(const unsigned char* p, std::size_t n) {
  static const char digits[] = "0123456789abcdef";
  std::string s(2 * n, '0');
  for (std::size_t i = 0; i < n; ++i) {
    s[2 * i] = digits[p[i] >> 4];
    s[2 * i + 1] = digits[p[i] & 15];
  }
  return s;
}

// dl_iterate_phdr visits the main program first (empty name): its PT_NOTE segments hold the
// NT_GNU_BUILD_ID note that `ld --build-id` (Debian's default) writes.
int FindBuildId(dl_phdr_info* info, std::size_t, void* data) {
  auto* out = static_cast<std::string*>(data);
  for (int i = 0; i < info->dlpi_phnum; ++i) {
    const ElfW(Phdr)& ph = info->dlpi_phdr[i];
    if (ph.p_type != PT_NOTE) continue;
    const char* p = reinterpret_cast<const char*>(info->dlpi_addr + ph.p_vaddr);
    const char* end = p + ph.p_memsz;
    while (p + sizeof(ElfW(Nhdr)) <= end) {
      const auto* note = reinterpret_cast<const ElfW(Nhdr)*>(p);
      const char* name = p + sizeof(ElfW(Nhdr));
      const char* desc = name + ((note->n_namesz + 3) & ~3u);
      if (desc + note->n_descsz > end) break;
      if (note->n_type == NT_GNU_BUILD_ID && note->n_namesz == 4 &&
          std::memcmp(name, "GNU", 4) == 0) {
        *out = Hex(reinterpret_cast<const unsigned char*>(desc), note->n_descsz);
        return 1;
      }
      p = desc + ((note->n_descsz + 3) & ~3u);
    }
  }
  return 1;  // Only the main program.
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t'))
    s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t'))
    s.remove_suffix(1);
  return s;
}

}  // namespace

std::string ExecutableBuildId() {
  static const std::string id = [] {
    std::string s;
    dl_iterate_phdr(FindBuildId, &s);
    return s;
  }();
  return id;
}

std::string RenderEntityTag(const std::string& scene, const std::string& version_id,
                            const std::string& renderer, const nlohmann::json& request) {
  nlohmann::json normalized = request;
  if (normalized.is_object()) normalized.erase("report");
  // Length-prefixed fields: no two different tuples hash the same text.
  std::string text;
  for (const std::string& part : {scene, version_id, renderer, normalized.dump()})
    text += std::to_string(part.size()) + ":" + part + ";";
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int n = 0;
  if (EVP_Digest(text.data(), text.size(), digest, &n, EVP_sha256(), nullptr) != 1 || n < 16)
    throw std::runtime_error("SHA-256 failed (OpenSSL EVP_Digest)");
  return "\"" + Hex(digest, 16) + "\"";
}

bool IfNoneMatchMatches(std::string_view field, const std::string& etag) {
  while (!field.empty()) {
    const std::size_t comma = field.find(',');
    std::string_view item = Trim(field.substr(0, comma));
    field = comma == std::string_view::npos ? std::string_view() : field.substr(comma + 1);
    if (item == "*") return true;
    if (item.substr(0, 2) == "W/") item.remove_prefix(2);
    if (item == etag) return true;
  }
  return false;
}

std::shared_ptr<const CachedRender> RenderCache::Find(const std::string& etag) {
  std::lock_guard lock(mu_);
  auto it = index_.find(etag);
  if (it == index_.end()) {
    ++stats_.misses;
    return nullptr;
  }
  ++stats_.hits;
  lru_.splice(lru_.begin(), lru_, it->second);
  return it->second->answer;
}

void RenderCache::Insert(const std::string& etag, std::shared_ptr<const CachedRender> answer) {
  if (!answer) return;
  std::size_t bytes = etag.size() + answer->body.size() + answer->content_type.size();
  for (const auto& [k, v] : answer->headers)
    bytes += k.size() + v.size();
  if (max_bytes_ == 0 || bytes > max_bytes_ / 8) return;
  std::lock_guard lock(mu_);
  if (index_.count(etag)) return;  // Two workers rendered the same request: keep the first.
  lru_.push_front({etag, std::move(answer), bytes});
  index_[etag] = lru_.begin();
  stats_.bytes += bytes;
  while (stats_.bytes > max_bytes_ && !lru_.empty()) {
    stats_.bytes -= lru_.back().bytes;
    index_.erase(lru_.back().etag);
    lru_.pop_back();
    ++stats_.evictions;
  }
}

void RenderCache::CountNotModified() {
  std::lock_guard lock(mu_);
  ++stats_.not_modified;
}

RenderCacheStats RenderCache::Stats() const {
  std::lock_guard lock(mu_);
  RenderCacheStats s = stats_;
  s.entries = lru_.size();
  s.max_bytes = max_bytes_;
  return s;
}

}  // namespace sv::server
