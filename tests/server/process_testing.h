// Running the real `sparseview serve` process on 127.0.0.1 and talking to it over TCP: a small
// HTTP/1.1 client on POSIX sockets (requests, and raw connections for slow or partial requests),
// curl for requests as a user would send them, and the server process itself.
#pragma once

#include <sys/types.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace sv::testing {

using Headers = std::vector<std::pair<std::string, std::string>>;

struct HttpResult {
  int status = 0;                              // 0: no response (error says why).
  std::map<std::string, std::string> headers;  // Lower-case names.
  std::string body;
  std::string error;
  nlohmann::json Json() const;
  std::string Header(const std::string& lower_name) const;
};

// Parses a complete HTTP/1.1 response (status line, headers, body by Content-Length).
HttpResult ParseHttpResponse(const std::string& raw);

// One request on a fresh connection with "Connection: close"; Content-Length from `body`.
HttpResult HttpRequest(int port, const std::string& method, const std::string& target,
                       const std::string& body = "", const Headers& headers = {},
                       double timeout_s = 10.0);

// A TCP connection to 127.0.0.1:port for hand-written requests.
class RawConnection {
 public:
  explicit RawConnection(int port);  // Throws when the connection is refused.
  ~RawConnection();
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;
  bool Send(std::string_view data);
  // Everything received until the peer closes or `timeout_s` passes; `closed` says which.
  std::string ReadUntilClose(double timeout_s, bool* closed = nullptr);
  // Reads until a complete response (by Content-Length) has arrived.
  HttpResult ReadResponse(double timeout_s);
  int fd() const { return fd_; }

 private:
  int fd_ = -1;
  std::string pending_;
};

// True when a TCP connection to 127.0.0.1:port is accepted by the kernel.
bool CanConnect(int port);

struct CommandResult {
  int exit_code = -1;
  std::string out;
};
// Runs argv (no shell), capturing stdout; stderr goes to the test's stderr.
CommandResult RunCommand(const std::vector<std::string>& argv);

// curl as a user would call it: returns the status, the headers and the body.
HttpResult Curl(const std::vector<std::string>& args);

class ServerProcess {
 public:
  struct Options {
    std::vector<std::string> args;  // After `serve --data DIR --host 127.0.0.1 --port 0`.
    Headers env;                    // Set in the child (SPARSEVIEW_TOKEN is unset unless here).
    int nofile_limit = 0;           // RLIMIT_NOFILE for the child when > 0.
    bool data_flag = true;          // false: no --data (the default data directory).
  };
  ServerProcess(const std::filesystem::path& data_dir, Options options);
  explicit ServerProcess(const std::filesystem::path& data_dir)
      : ServerProcess(data_dir, Options{}) {}
  ~ServerProcess();  // SIGKILL if still running.
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  int port() const { return port_; }
  pid_t pid() const { return pid_; }
  // Polls /healthz until the stored scenes are loaded.
  void WaitLoaded(double timeout_s = 20.0) const;
  void Signal(int sig) const;
  // Waits for the process to end: its exit code, 128 + signal when killed, -1 on timeout.
  int Wait(double timeout_s);
  bool running() const { return pid_ > 0; }
  std::string Log() const;  // Its stderr (the JSON log lines).

  HttpResult Get(const std::string& target, const Headers& headers = {}) const {
    return HttpRequest(port_, "GET", target, "", headers);
  }
  HttpResult Post(const std::string& target, const std::string& json_body) const {
    return HttpRequest(port_, "POST", target, json_body, {{"Content-Type", "application/json"}});
  }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
  std::filesystem::path log_path_;
};

// A GNU tar archive of `dir` (tar -C dir -cf - .), as a user would make it.
std::string GnuTarOf(const std::filesystem::path& dir);

}  // namespace sv::testing
