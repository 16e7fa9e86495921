// deploy/nginx/sparseview.conf for real: Debian's nginx, with the configuration
// deploy/compose.lb.yaml mounts (deploy/check/nginx_local.sh only points it at loopback ports), in
// front of three real replicas sharing one store. Every request for a scene lands on one replica
// (the X-Sparseview-Replica header names it), the scenes spread over all three, and stopping one
// replica moves its scenes - about a third - and no other.
#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <thread>

#include "tests/server/process_testing.h"
#include "tests/server/server_testing.h"
#include "tests/testing/testing.h"

namespace sv::testing {
namespace {

namespace fs = std::filesystem;

// A free loopback port (bound and released; nginx binds it right after).
int FreePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0)
    throw std::runtime_error("cannot find a free port");
  ::close(fd);
  return ntohs(a.sin_port);
}

std::string NginxBinary() {
  for (const char* p : {"/usr/sbin/nginx", "/usr/bin/nginx"})
    if (::access(p, X_OK) == 0) return p;
  return "";
}

// nginx in the foreground, stopped (SIGQUIT, then SIGKILL) when it goes.
class Nginx {
 public:
  Nginx(const fs::path& prefix, int listen, const std::vector<int>& replicas) : port_(listen) {
    const CommandResult conf =
        RunCommand({"bash", std::string(SV_DEPLOY_DIR) + "/check/nginx_local.sh", prefix.string(),
                    std::to_string(listen), std::to_string(replicas[0]),
                    std::to_string(replicas[1]), std::to_string(replicas[2])});
    if (conf.exit_code != 0) throw std::runtime_error("nginx_local.sh failed: " + conf.out);
    pid_ = ::fork();
    if (pid_ == 0) {
      const std::string p = prefix.string(), c = (prefix / "nginx.conf").string();
      const std::string bin = NginxBinary();
      ::execl(bin.c_str(), bin.c_str(), "-p", p.c_str(), "-c", c.c_str(), "-e", "stderr", "-g",
              "daemon off;", static_cast<char*>(nullptr));
      std::_Exit(127);
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (!CanConnect(listen)) {
      int status = 0;
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        throw std::runtime_error("nginx exited at start: " + ReadBinary(prefix / "logs/error.log"));
      }
      if (std::chrono::steady_clock::now() > deadline)
        throw std::runtime_error("nginx did not listen on " + std::to_string(listen));
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
  ~Nginx() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGQUIT);
    for (int i = 0; i < 200; ++i) {
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
  int port() const { return port_; }

 private:
  pid_t pid_ = -1;
  int port_ = 0;
};

// Which replica answers for each scene name through the balancer.
std::map<std::string, std::string> Route(int port, const std::vector<std::string>& names) {
  std::map<std::string, std::string> out;
  for (const std::string& n : names) {
    const HttpResult r = HttpRequest(port, "GET", "/v1/scenes/" + n);
    out[n] = r.status == 404 || r.status == 200 ? r.Header("x-sparseview-replica")
                                                : "status " + std::to_string(r.status);
  }
  return out;
}

TEST(Balancer, ScenesStickToOneReplicaAndAStoppedReplicaMovesOnlyItsThird) {
  const std::string nginx = NginxBinary();
  ASSERT_FALSE(nginx.empty()) << "nginx is not installed (deploy/install-deps.sh installs it)";
  TempDir home;
  std::vector<std::unique_ptr<ServerProcess>> replicas;
  for (int i = 1; i <= 3; ++i) {
    ServerProcess::Options o;
    o.args = {"--replica-name", "sparseview-" + std::to_string(i), "--no-demo"};
    replicas.push_back(std::make_unique<ServerProcess>(home / "data", o));
  }
  for (auto& r : replicas)
    r->WaitLoaded(60.0);
  Nginx lb(home / "nginx", FreePort(),
           {replicas[0]->port(), replicas[1]->port(), replicas[2]->port()});

  // A scene PUT through the balancer is stored once for all: every replica serves it directly.
  TempDir scene;
  WriteTestScene(scene.path(), {.views = 2, .seed = 3});
  const HttpResult put =
      HttpRequest(lb.port(), "PUT", "/v1/scenes/shared", TarOfDirectory(scene.path()),
                  {{"Content-Type", "application/x-tar"}}, 60.0);
  ASSERT_EQ(put.status, 201) << put.body;
  for (auto& r : replicas)
    EXPECT_EQ(r->Get("/v1/scenes/shared/views/0/image").body,
              ReadBinary(scene.path() / "images/0.png"));

  // 300 scene names (existing or not, the route is the same): each always on one replica.
  std::vector<std::string> names;
  for (int i = 0; i < 300; ++i)
    names.push_back("scene-" + std::to_string(i));
  const auto first = Route(lb.port(), names);
  EXPECT_EQ(Route(lb.port(), names), first);  // Affinity: the same replica every time.
  std::map<std::string, int> share;
  for (const auto& [n, replica] : first)
    ++share[replica];
  ASSERT_EQ(share.size(), 3u) << ::testing::PrintToString(share);
  for (const auto& [replica, count] : share)
    EXPECT_GE(count, 50) << replica << " gets " << count << " of 300 scenes";
  // Every route of one scene (summary, views, renders) goes where its summary goes.
  const std::string owner = Route(lb.port(), {"shared"}).at("shared");
  for (const std::string target :
       {"/v1/scenes/shared/views/0/image", "/v1/scenes/shared/views/1/seeds"})
    EXPECT_EQ(HttpRequest(lb.port(), "GET", target).Header("x-sparseview-replica"), owner)
        << target;

  // sparseview-2 stops (SIGTERM: drains, exits 0): only its scenes move, to the other two.
  replicas[1]->Signal(SIGTERM);
  ASSERT_EQ(replicas[1]->Wait(30.0), 0);
  const auto after = Route(lb.port(), names);
  int moved = 0;
  for (const std::string& n : names) {
    if (first.at(n) == "sparseview-2") {
      ++moved;
      EXPECT_TRUE(after.at(n) == "sparseview-1" || after.at(n) == "sparseview-3")
          << n << " -> " << after.at(n);
    } else {
      EXPECT_EQ(after.at(n), first.at(n)) << n << " moved although its replica still runs";
    }
  }
  const double fraction = moved / 300.0;
  std::printf("scenes per replica: %d / %d / %d; stopping sparseview-2 moved %.1f%% of them\n",
              share["sparseview-1"], share["sparseview-2"], share["sparseview-3"],
              100.0 * fraction);
  EXPECT_GT(fraction, 0.2);
  EXPECT_LT(fraction, 0.47);
  // Its scenes are served by the others from the shared store, the uploaded one included.
  EXPECT_EQ(HttpRequest(lb.port(), "GET", "/v1/scenes/shared").status, 200);
}

}  // namespace
}  // namespace sv::testing
