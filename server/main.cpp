// wavequad-server: the Remesher gRPC service (see --help).
#include <pthread.h>
#include <signal.h>

#include <iostream>

#include "server/logging.h"
#include "server/server.h"

int main(int argc, char** argv) {
  using namespace wq::server;
  ServerOptions options;
  try {
    if (!parse_server_options(argc, argv, &options)) return 0;
  } catch (const std::exception& e) {
    std::cerr << "wavequad-server: " << e.what() << "\n";
    return 64;
  }
  setup_logging(options.log_format == "json" ? LogFormat::Json : LogFormat::Text, options.log_level);

  // Block the signals in every thread (gRPC's and ours inherit the mask) and
  // take them synchronously here, so the shutdown runs on a normal thread.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGTERM);
  sigaddset(&signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  try {
    RemesherServer server(options);
    server.start();
    // Scripts and tests read the port from this line.
    std::cout << "listening on port " << server.port() << std::endl;
    int sig = 0;
    sigwait(&signals, &sig);
    server_logger()->info("received {}", sig == SIGTERM ? "SIGTERM" : "SIGINT");
    server.shutdown();
  } catch (const std::exception& e) {
    server_logger()->error("{}", e.what());
    return 69;
  }
  return 0;
}
