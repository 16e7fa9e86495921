// Fuzz target: HTTP/1.1 requests as the server reads them (server/http/http_server.cc): a Beast
// request_parser<empty_body> with the server's header limit (HttpServerOptions::header_limit) and
// no body limit until the route is known; the head turned into a Request (lower-case names,
// repeated fields joined) and routed (Request::Path, MatchRoute); then, when a body follows, the
// parser moved into a string_body parser with a JSON-sized body limit, as StartBody does. The
// bytes arrive in chunks whose size the first byte picks, as a slow client sends them.
#include <algorithm>
#include <boost/beast/core/buffers_to_string.hpp>
#include <boost/beast/http.hpp>
#include <cctype>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "fuzz/fuzz_support.h"
#include "server/http/http_server.h"
#include "server/http/message.h"
#include "server/http/request_head.h"
#include "server/http/service.h"

namespace beast = boost::beast;
namespace http = beast::http;

namespace {

// Feeds `data` to `parser` in pieces of at most `chunk` bytes, keeping unconsumed bytes the way
// a flat_buffer does; false on a parse error. `done` says when to stop.
template <class Parser, class Done>
bool Feed(Parser& parser, std::string_view& data, std::string& pending, std::size_t chunk,
          Done done) {
  while (!done()) {
    const std::size_t take = std::min(chunk, data.size());
    pending.append(data.substr(0, take));
    data.remove_prefix(take);
    beast::error_code ec;
    const std::size_t used = parser.put(boost::asio::buffer(pending), ec);
    pending.erase(0, used);
    if (ec && ec != http::error::need_more) return false;
    if (!done() && data.empty() && (used == 0 || pending.empty())) return false;  // Client gone.
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::size_t chunk = data[0] == 0 ? std::numeric_limits<std::size_t>::max() : data[0];
  std::string_view rest = sv::fuzz::AsText(data + 1, size - 1);
  std::string pending;

  http::request_parser<http::empty_body> head;
  head.header_limit(static_cast<std::uint32_t>(sv::server::HttpServerOptions{}.header_limit));
  head.body_limit(std::numeric_limits<std::uint64_t>::max());
  if (!Feed(head, rest, pending, chunk, [&] { return head.is_header_done(); })) return 0;

  sv::server::Request req;
  const auto& h = head.get();
  sv::server::CopyRequestHead(h, &req);
  (void)h.keep_alive();
  try {
    const sv::server::RouteMatch match = sv::server::MatchRoute(req.method, req.Path());
    (void)match;
  } catch (const sv::server::ApiError& e) {
    sv::fuzz::Refused(e);
  }
  if (head.is_done()) return 0;
  // Service::CheckHead answers 413 to a declared length above the route's limit before a byte of
  // the body is read (a string_body parser reserves the declared length).
  if (head.content_length() && *head.content_length() > sv::server::kDefaultJsonBodyLimit) return 0;

  http::request_parser<http::string_body> body(std::move(head));
  body.body_limit(sv::server::kDefaultJsonBodyLimit);
  if (!Feed(body, rest, pending, chunk, [&] { return body.is_done(); })) return 0;
  req.body = std::move(body.get().body());
  return 0;
}
