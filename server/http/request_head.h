// A parsed Beast request head into the service's Request: method, target and the header fields,
// names lower-cased, repeated fields joined with ", " (RFC 9110 5.3). Used by the server's
// connection and by the http_head fuzz target, which so fuzzes the same code.
#pragma once

#include <algorithm>
#include <boost/beast/http/message.hpp>
#include <cctype>
#include <string>

#include "server/http/message.h"

namespace sv::server {

template <class Fields>
void CopyRequestHead(const boost::beast::http::request_header<Fields>& head, Request* req) {
  req->method = std::string(head.method_string());
  req->target = std::string(head.target());
  for (const auto& f : head) {
    std::string name(f.name_string());
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    auto [it, inserted] = req->headers.emplace(name, std::string(f.value()));
    if (!inserted) it->second += ", " + std::string(f.value());
  }
}

}  // namespace sv::server
