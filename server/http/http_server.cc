#include "server/http/http_server.h"

// Boost 1.74 asio uses std::exchange without including <utility> (fails with GCC 12 in C++20),
// so <utility> comes first.
// clang-format off
#include <utility>
// clang-format on
#include <algorithm>
#include <array>
#include <atomic>
#include <boost/asio.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <limits>
#include <mutex>
#include <optional>
#include <random>
#include <thread>
#include <unordered_map>
#include <vector>

#include "core/util/strings.h"
#include "server/http/log.h"
#include "server/http/request_head.h"
#include "server/http/scene_store.h"
#include "server/http/service.h"

namespace sv::server {

namespace beast = boost::beast;
namespace http = beast::http;
namespace net = boost::asio;
using tcp = net::ip::tcp;
using Clock = std::chrono::steady_clock;

namespace {

Clock::duration Seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

std::string NewRequestId() {
  thread_local std::mt19937_64 rng{std::random_device{}()};
  static const char* hex = "0123456789abcdef";
  std::string id(16, '0');
  std::uint64_t v = rng();
  for (char& c : id) {
    c = hex[v & 15];
    v >>= 4;
  }
  return id;
}

bool IsPrintableToken(std::string_view s) {
  if (s.empty() || s.size() > 128) return false;
  for (unsigned char c : s)
    if (c < 0x21 || c > 0x7e) return false;
  return true;
}

std::string FormatSeconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", s);
  return buf;
}

constexpr const char* kContinue = "HTTP/1.1 100 Continue\r\n\r\n";

}  // namespace

class Session;

struct HttpServer::Impl {
  HttpServerOptions options;
  Service& service;
  SceneStore& store;
  Logger& log;
  // Declared before the io_context: handlers destroyed with it unregister their sessions here.
  std::mutex sessions_mutex;
  std::unordered_map<Session*, std::weak_ptr<Session>> sessions;
  net::io_context ioc;
  tcp::acceptor acceptor;
  net::steady_timer accept_timer;
  net::signal_set signals;
  net::steady_timer drain_timer;
  std::atomic<bool> draining{false};
  Clock::time_point drain_deadline;
  Clock::time_point last_accept_error_log{};
  int cut_connections = 0;

  Impl(HttpServerOptions o, Service& s, SceneStore& st, Logger& l)
      : options(std::move(o)),
        service(s),
        store(st),
        log(l),
        ioc(std::max(1, options.threads)),
        acceptor(net::make_strand(ioc)),
        accept_timer(acceptor.get_executor()),
        signals(ioc, SIGINT, SIGTERM),
        drain_timer(ioc) {}

  void DoAccept();
  void OnAccept(beast::error_code ec, tcp::socket socket);
  void BeginDrain(const std::string& why);
  void WatchDrain();
  void Register(Session* s, std::weak_ptr<Session> w) {
    std::lock_guard<std::mutex> lock(sessions_mutex);
    sessions[s] = std::move(w);
  }
  void Unregister(Session* s) {
    std::lock_guard<std::mutex> lock(sessions_mutex);
    sessions.erase(s);
  }
  size_t SessionCount() {
    std::lock_guard<std::mutex> lock(sessions_mutex);
    return sessions.size();
  }
};

// One client connection: reads requests one at a time (keep-alive), hands each to the Service and
// writes its response. All of its handlers run on its strand.
class Session : public std::enable_shared_from_this<Session> {
 public:
  Session(tcp::socket&& socket, HttpServer::Impl& server)
      : stream_(std::move(socket)), timer_(stream_.get_executor()), server_(server) {
    beast::error_code ec;
    const auto ep = stream_.socket().remote_endpoint(ec);
    if (!ec) remote_ = ep.address().to_string() + ":" + std::to_string(ep.port());
    server_.service.metrics().connections_active++;
  }
  ~Session() {
    server_.service.metrics().connections_active--;
    server_.Unregister(this);
  }

  void Start() {
    server_.Register(this, weak_from_this());
    net::dispatch(stream_.get_executor(), [self = shared_from_this()] { self->ReadHeader(); });
  }

  // Drain: closes the connection if it is waiting for a request that has not started.
  void CloseIfIdle() {
    net::post(stream_.get_executor(), [self = shared_from_this()] {
      if (self->idle_ && self->reading_ && self->buffer_.size() == 0) {
        self->drained_ = true;
        beast::error_code ec;
        self->stream_.socket().cancel(ec);
      }
    });
  }

 private:
  const HttpServerOptions& opts() const { return server_.options; }

  void ArmTimer(Clock::duration d) {
    timed_out_ = false;
    timer_.expires_after(d);
    timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (ec) return;  // Cancelled: the read finished in time.
      self->timed_out_ = true;
      beast::error_code ignored;
      self->stream_.socket().cancel(ignored);
    });
  }

  // The per-read timeout, shortened to what is left of the request's deadline.
  Clock::duration NextReadTimeout() const {
    return std::min<Clock::duration>(Seconds(opts().read_timeout_s), deadline_ - Clock::now());
  }

  void ReadHeader() {
    head_.emplace();
    head_->header_limit(static_cast<std::uint32_t>(opts().header_limit));
    // Checked per route once the header is known. Not boost::none: Beast 1.74 compares
    // `length > body_limit_` with an optional, and every length is greater than none.
    head_->body_limit(std::numeric_limits<std::uint64_t>::max());
    string_parser_.reset();
    file_parser_.reset();
    req_ = Request{};
    body_unread_ = false;
    idle_ = buffer_.size() == 0;
    if (server_.draining && idle_) return Shutdown();
    deadline_ = Clock::now() + Seconds(opts().request_timeout_s);
    ReadHeaderSome();
  }

  void ReadHeaderSome() {
    if (deadline_ <= Clock::now()) return OnReadError(beast::error::timeout);
    ArmTimer(NextReadTimeout());
    reading_ = true;
    http::async_read_some(stream_, buffer_, *head_,
                          [self = shared_from_this()](beast::error_code ec, std::size_t n) {
                            self->reading_ = false;
                            self->timer_.cancel();
                            if (n > 0) self->idle_ = false;
                            if (ec) return self->OnReadError(ec);
                            if (!self->head_->is_header_done()) return self->ReadHeaderSome();
                            self->OnHeader();
                          });
  }

  void OnHeader() {
    idle_ = false;
    header_done_at_ = Clock::now();
    auto& h = head_->get();
    CopyRequestHead(h, &req_);
    req_.remote = remote_;
    const std::string_view rid = req_.Header("x-request-id");
    req_.request_id = IsPrintableToken(rid) ? std::string(rid) : NewRequestId();
    keep_alive_ = h.keep_alive();

    match_ = MatchRoute(req_.method, req_.Path());
    std::optional<std::uint64_t> length;
    if (head_->content_length()) length = *head_->content_length();
    const bool has_body = !head_->is_done();
    if (auto refused = server_.service.CheckHead(req_, length)) {
      body_unread_ = has_body;
      refused->close = true;
      return Respond(std::move(*refused));
    }
    if (Service::SpoolsToFile(match_))
      deadline_ = header_done_at_ + Seconds(opts().upload_timeout_s);
    if (!has_body) return Dispatch();
    const std::string expect = AsciiLower(std::string(req_.Header("expect")));
    if (expect == "100-continue") {
      stream_.expires_after(Seconds(opts().write_timeout_s));
      net::async_write(stream_, net::buffer(kContinue, std::strlen(kContinue)),
                       [self = shared_from_this()](beast::error_code ec, std::size_t) {
                         self->stream_.expires_never();
                         if (ec) return self->Shutdown();
                         self->StartBody();
                       });
      return;
    }
    StartBody();
  }

  void StartBody() {
    const std::size_t limit = server_.service.BodyLimit(match_, req_);
    // Beast reads at most the buffer's free capacity (at least 512 bytes) per read: after a
    // header the buffer holds a few KB, so a body came in 1.2 KB reads, each with its own timer,
    // epoll and file write (33 MB in 0.3 s: 26,800 reads). 64 KB, Beast's largest read.
    buffer_.reserve(buffer_.size() + kBodyReadBytes);
    if (Service::SpoolsToFile(match_)) {
      file_parser_.emplace(std::move(*head_));
      file_parser_->body_limit(limit);
      spool_path_ = server_.store.NewTempPath("upload");
      beast::error_code ec;
      file_parser_->get().body().open(spool_path_.c_str(), beast::file_mode::write_new, ec);
      if (ec) {
        body_unread_ = true;
        Response r = ErrorResponse(500, "internal", "cannot spool the upload: " + ec.message());
        r.close = true;
        return Respond(std::move(r));
      }
      ReadBodySome(*file_parser_);
    } else {
      string_parser_.emplace(std::move(*head_));
      string_parser_->body_limit(limit);
      ReadBodySome(*string_parser_);
    }
  }

  template <class Parser>
  void ReadBodySome(Parser& parser) {
    if (deadline_ <= Clock::now()) return OnReadError(beast::error::timeout);
    ArmTimer(NextReadTimeout());
    reading_ = true;
    http::async_read_some(
        stream_, buffer_, parser,
        [self = shared_from_this(), &parser](beast::error_code ec, std::size_t n) {
          self->reading_ = false;
          self->timer_.cancel();
          self->bytes_in_ += n;
          if (ec) return self->OnReadError(ec);
          if (!parser.is_done()) return self->ReadBodySome(parser);
          self->Dispatch();
        });
  }

  void Dispatch() {
    if (string_parser_) {
      req_.body = std::move(string_parser_->get().body());
      string_parser_.reset();
    } else if (file_parser_) {
      file_parser_->get().body().close();
      file_parser_.reset();
      req_.body_file = spool_path_;
      spool_path_.clear();  // The Service owns the file now (it removes it).
    }
    bytes_in_ = req_.body_file.empty() ? req_.body.size() : bytes_in_;
    server_.service.Handle(req_copy(), [self = shared_from_this()](Response r) {
      net::post(self->stream_.get_executor(),
                [self, r = std::move(r)]() mutable { self->Respond(std::move(r)); });
    });
  }

  // The request as handed to the service; req_ keeps the head for the log line.
  Request req_copy() {
    Request r = req_;
    req_.body.clear();
    req_.body_file.clear();
    return r;
  }

  void OnReadError(beast::error_code ec) {
    RemoveSpool();
    if (drained_ || ec == net::error::eof || ec == http::error::end_of_stream ||
        ec == net::error::connection_reset) {
      if (!timed_out_) return Shutdown();
    }
    if (timed_out_ || ec == beast::error::timeout) {
      server_.service.metrics().timeouts_total++;
      // No byte of a request (an idle keep-alive connection): close quietly. Bytes of a header
      // that never completed are in buffer_ (the parser consumes a header only once it is whole).
      if (idle_ && buffer_.size() == 0) return Shutdown();
      body_unread_ = true;
      if (!header_done_at_.time_since_epoch().count()) header_done_at_ = Clock::now();
      Response r = ErrorResponse(
          408, "request_timeout",
          "the request did not arrive in time (its header within the read timeout of " +
              FormatSeconds(opts().read_timeout_s) +
              " s, each part of its body within the read timeout, all of it within " +
              FormatSeconds(Service::SpoolsToFile(match_) ? opts().upload_timeout_s
                                                          : opts().request_timeout_s) +
              " s)");
      r.close = true;
      return Respond(std::move(r));
    }
    if (ec == net::error::operation_aborted) return Shutdown();
    if (!header_done_at_.time_since_epoch().count()) header_done_at_ = Clock::now();
    Response r;
    if (ec == http::error::header_limit) {
      r = ErrorResponse(
          431, "header_too_large",
          "the request header exceeds " + std::to_string(opts().header_limit) + " bytes");
    } else if (ec == http::error::body_limit) {
      r = ErrorResponse(413, "payload_too_large",
                        "the body exceeds the " +
                            std::to_string(server_.service.BodyLimit(match_, req_)) +
                            " bytes this route accepts",
                        "body");
    } else {
      r = ErrorResponse(400, "bad_request", "malformed HTTP request: " + ec.message());
    }
    body_unread_ = true;
    r.close = true;
    Respond(std::move(r));
  }

  void Respond(Response r) {
    if (!header_done_at_.time_since_epoch().count()) header_done_at_ = Clock::now();
    const double seconds = std::chrono::duration<double>(Clock::now() - header_done_at_).count();
    auto res = std::make_shared<http::response<http::string_body>>();
    res->version(11);
    res->result(static_cast<unsigned>(r.status));
    res->reason(StatusReason(r.status));
    res->set(http::field::server, "sparseview/0.1");
    // Every response, the server's own refusals (408, 431, ...) included: which replica answered.
    if (!server_.service.options().replica.empty())
      res->set("X-Sparseview-Replica", server_.service.options().replica);
    if (!r.content_type.empty()) res->set(http::field::content_type, r.content_type);
    for (const auto& [k, v] : r.headers)
      res->insert(k, v);
    const bool close = r.close || !keep_alive_ || server_.draining;
    res->keep_alive(!close);
    res->body() = std::move(r.body);
    // 204 and 304 have no content and carry no Content-Length (RFC 9110 8.6: a 304's would
    // have to be the length of the 200 it stands for); the others get their length.
    if (r.status != 204 && r.status != 304) res->prepare_payload();
    const std::uint64_t bytes_out = res->body().size();
    r.body.clear();
    if (req_.method.empty()) req_.method = "-";
    server_.service.Record(req_, r, seconds, bytes_in_, bytes_out);
    stream_.expires_after(Seconds(opts().write_timeout_s));
    http::async_write(stream_, *res,
                      [self = shared_from_this(), res, close](beast::error_code ec, std::size_t) {
                        self->stream_.expires_never();
                        if (ec) return self->Shutdown();
                        if (close)
                          return self->body_unread_ ? self->LingerClose() : self->Shutdown();
                        self->header_done_at_ = {};
                        self->bytes_in_ = 0;
                        self->ReadHeader();
                      });
  }

  // After answering a request whose body was not read: stop sending, then read and discard what
  // the client still sends for a moment, so that closing does not reset the connection before the
  // client has read the response.
  void LingerClose() {
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_send, ec);
    if (ec) return Shutdown();
    linger_until_ = Clock::now() + std::chrono::seconds(2);
    LingerRead();
  }

  void LingerRead() {
    if (Clock::now() >= linger_until_ || lingered_ > (64u << 20)) return Shutdown();
    ArmTimer(linger_until_ - Clock::now());
    stream_.socket().async_read_some(
        net::buffer(discard_), [self = shared_from_this()](beast::error_code ec, std::size_t n) {
          self->timer_.cancel();
          self->lingered_ += n;
          if (ec) return self->Shutdown();
          self->LingerRead();
        });
  }

  void Shutdown() {
    RemoveSpool();
    timer_.cancel();
    beast::error_code ec;
    stream_.socket().shutdown(tcp::socket::shutdown_both, ec);
    stream_.socket().close(ec);
  }

  void RemoveSpool() {
    if (file_parser_) {
      file_parser_->get().body().close();
      file_parser_.reset();
    }
    if (!spool_path_.empty()) {
      std::error_code ec;
      std::filesystem::remove(spool_path_, ec);
      spool_path_.clear();
    }
  }

  beast::tcp_stream stream_;
  static constexpr std::size_t kBodyReadBytes = 64 * 1024;
  beast::flat_buffer buffer_;
  net::steady_timer timer_;
  HttpServer::Impl& server_;
  std::string remote_;
  std::optional<http::request_parser<http::empty_body>> head_;
  std::optional<http::request_parser<http::string_body>> string_parser_;
  std::optional<http::request_parser<http::file_body>> file_parser_;
  std::filesystem::path spool_path_;
  Request req_;
  RouteMatch match_;
  Clock::time_point deadline_{}, header_done_at_{}, linger_until_{};
  std::uint64_t bytes_in_ = 0, lingered_ = 0;
  bool keep_alive_ = true;
  bool idle_ = true;          // No byte of the next request has arrived.
  bool reading_ = false;      // A read is pending.
  bool timed_out_ = false;    // The pending read was cancelled by the timer.
  bool drained_ = false;      // Closed by the drain while idle.
  bool body_unread_ = false;  // Answered before reading the whole body.
  std::array<char, 16 * 1024> discard_;
};

void HttpServer::Impl::DoAccept() {
  acceptor.async_accept(net::make_strand(ioc), [this](beast::error_code ec, tcp::socket socket) {
    OnAccept(ec, std::move(socket));
  });
}

void HttpServer::Impl::OnAccept(beast::error_code ec, tcp::socket socket) {
  if (draining || !acceptor.is_open() || ec == net::error::operation_aborted) return;
  if (ec) {
    const int e = ec.value();
    const bool resources = ec.category() == boost::system::system_category() &&
                           (e == EMFILE || e == ENFILE || e == ENOBUFS || e == ENOMEM);
    service.metrics().CountAcceptError(ec.message());
    const auto now = Clock::now();
    if (now - last_accept_error_log > std::chrono::seconds(1)) {
      last_accept_error_log = now;
      log.Error("accept failed", {{"error", ec.message()}, {"backoff_ms", resources ? 50 : 0}});
    }
    if (resources) {
      // Out of descriptors: the pending connection stays in the backlog; try again shortly
      // instead of spinning (or, worse, giving up on accepting for good).
      accept_timer.expires_after(std::chrono::milliseconds(50));
      accept_timer.async_wait([this](beast::error_code tec) {
        if (!tec && !draining) DoAccept();
      });
      return;
    }
    return DoAccept();
  }
  beast::error_code opt_ec;
  socket.set_option(tcp::no_delay(true), opt_ec);
  service.metrics().connections_total++;
  std::make_shared<Session>(std::move(socket), *this)->Start();
  DoAccept();
}

void HttpServer::Impl::BeginDrain(const std::string& why) {
  if (draining.exchange(true)) return;
  service.SetDraining();
  drain_deadline = Clock::now() + Seconds(options.drain_timeout_s);
  log.Info("draining", {{"reason", why}, {"connections", SessionCount()}});
  net::post(acceptor.get_executor(), [this] {
    beast::error_code ec;
    acceptor.close(ec);
    accept_timer.cancel();
  });
  std::vector<std::shared_ptr<Session>> live;
  {
    std::lock_guard<std::mutex> lock(sessions_mutex);
    for (auto& [p, w] : sessions)
      if (auto s = w.lock()) live.push_back(std::move(s));
  }
  for (auto& s : live)
    s->CloseIfIdle();
  WatchDrain();
}

void HttpServer::Impl::WatchDrain() {
  const size_t open = SessionCount();
  if (open == 0 || Clock::now() >= drain_deadline) {
    cut_connections = static_cast<int>(open);
    if (open) log.Warn("drain timed out; cutting connections", {{"connections", open}});
    signals.cancel();
    ioc.stop();
    return;
  }
  drain_timer.expires_after(std::chrono::milliseconds(10));
  drain_timer.async_wait([this](beast::error_code ec) {
    if (!ec) WatchDrain();
  });
}

HttpServer::HttpServer(HttpServerOptions options, Service& service, SceneStore& store, Logger& log)
    : impl_(std::make_unique<Impl>(std::move(options), service, store, log)) {}

HttpServer::~HttpServer() = default;

std::uint16_t HttpServer::Listen() {
  Impl& s = *impl_;
  const std::string where = s.options.host + ":" + std::to_string(s.options.port);
  beast::error_code ec;
  tcp::resolver resolver(s.ioc);
  auto results = resolver.resolve(s.options.host, std::to_string(s.options.port),
                                  tcp::resolver::numeric_service, ec);
  if (ec || results.empty())
    throw std::runtime_error("cannot resolve " + where + ": " + ec.message());
  const tcp::endpoint ep = results.begin()->endpoint();
  s.acceptor.open(ep.protocol(), ec);
  if (!ec) s.acceptor.set_option(net::socket_base::reuse_address(true), ec);
  if (!ec) s.acceptor.bind(ep, ec);
  if (!ec) s.acceptor.listen(net::socket_base::max_listen_connections, ec);
  if (ec) throw std::runtime_error("cannot listen on " + where + ": " + ec.message());
  return s.acceptor.local_endpoint().port();
}

void HttpServer::Stop() {
  net::post(impl_->ioc, [impl = impl_.get()] { impl->BeginDrain("stop"); });
}

int HttpServer::Run() {
  Impl& s = *impl_;
  s.signals.async_wait([&s](beast::error_code ec, int sig) {
    if (!ec) s.BeginDrain(sig == SIGTERM ? "SIGTERM" : "SIGINT");
  });
  net::post(s.acceptor.get_executor(), [&s] { s.DoAccept(); });
  std::vector<std::thread> threads;
  for (int i = 1; i < std::max(1, s.options.threads); ++i)
    threads.emplace_back([&s] { s.ioc.run(); });
  s.ioc.run();
  for (auto& t : threads)
    t.join();
  return s.cut_connections;
}

}  // namespace sv::server
