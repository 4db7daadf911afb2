#include "train/serve/serve_command.h"

#include <csignal>
#include <filesystem>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <pthread.h>
#include <thread>

#include "tensor/error.h"
#include "train/serve/editor_server.h"
#include "train/cli/number_checks.h"

namespace mograd {

void add_serve_command(CLI::App& app, ServeArgs& a) {
  CLI::App* cmd = app.add_subcommand("serve", "The interactive editor in the browser: edit control curves, fill, clean, save");
  cmd->add_option("--model", a.model, "An editing model of `mograd train regressor`")->required()->check(CLI::ExistingFile);
  cmd->add_option("--in", a.in, "The take: a dataset (.h5), or a Live Link Face or plain CSV")->required()->check(CLI::ExistingFile);
  cmd->add_option("--seq", a.seq, "Sequence id, when the dataset holds several");
  cmd->add_option("--gan", a.gans, "Inpainting models of `mograd train inpaint` (one per guidance), for filling spans");
  cmd->add_option("--cleaner", a.cleaner, "A cleaner of `mograd train cleaner`, for cleaning the take or a span")->check(CLI::ExistingFile);
  cmd->add_option("--root", a.root, "The only directory the page may open and save files in (default: the current one)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--host", a.host, "Address to listen on (default 127.0.0.1; another exposes the editor to the network)");
  cmd->add_option("--port", a.port, "Port (default 8080; 0 picks a free one)")->check(integer_in(0, 65535));
}

int run_serve(const ServeArgs& a) {
  // SIGINT and SIGTERM are taken by a thread of their own (blocked here, before any other
  // thread starts, so that they inherit the mask), which stops the server cleanly.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  // The Host check accepts the address the server listens on; a wildcard has no such name.
  if (a.host == "0.0.0.0" || a.host == "::" || a.host.empty())
    fail("[serve] --host must be one address of this machine (its LAN address, say), not '{}': requests are accepted "
         "only under the address the page is opened at",
         a.host);
  const std::filesystem::path root = std::filesystem::canonical(a.root);
  serve::EditorSession session({a.model, a.gans, a.cleaner}, root);
  const std::int64_t take = session.open(a.in, a.seq, /*trusted=*/true);
  const std::vector<std::string>& missing = session.view(take).source.missing_channels;
  if (!missing.empty())
    fmt::print(stderr, "mograd serve: note: {} has no column for {} of the model's channels ({}); they read as 0\n", a.in,
               missing.size(), fmt::join(missing, ", "));
  serve::EditorServer server(session);
  const int port = server.bind(a.host, a.port);
  if (a.host != "127.0.0.1" && a.host != "localhost" && a.host != "::1")
    fmt::print(stderr,
               "mograd serve: warning: listening on {}, not only this machine: anyone who can reach it can read and "
               "write files under {}\n",
               a.host, root.string());
  const std::string shown = a.host.find(':') != std::string::npos ? "[" + a.host + "]" : a.host;
  fmt::print("mograd serve: {} ({} frames) with {}; files under {}\nmograd serve: open http://{}:{}/\n", a.in,
             session.shape().frames[0], a.model, root.string(), shown, port);
  std::fflush(stdout);
  std::thread waiter([&] {
    int sig = 0;
    sigwait(&signals, &sig);
    server.stop();
  });
  server.run();
  // run() also returns when listening fails; wake the waiter either way.
  pthread_kill(waiter.native_handle(), SIGTERM);
  waiter.join();
  fmt::print("mograd serve: stopped\n");
  return 0;
}

}  // namespace mograd
