// geodesic: geodesic distance on triangle meshes from the command line.
//
//   geodesic [--server ADDR] COMMAND [ARGS...]
//
// Global options come before the command; everything after it belongs to the command.
#include <algorithm>
#include <iostream>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "client/cli/commands.h"
#include "core/huge_pages.h"

namespace geodesic::cli {
namespace {

constexpr absl::string_view kProgram = "geodesic";

void PrintCommandRows(std::span<const Command> commands, std::size_t width) {
  for (const Command& command : commands) {
    std::cout << "  " << command.name << std::string(width - command.name.size() + 2, ' ')
              << command.summary << "\n";
  }
}

void PrintTopLevelHelp() {
  std::size_t width = 0;
  for (const Command& c : LocalCommands()) width = std::max(width, c.name.size());
  for (const Command& c : RemoteCommands()) width = std::max(width, c.name.size());
  std::cout << "usage: geodesic [--server ADDR [--tls-ca FILE] [--auth-token-file FILE]] COMMAND "
               "[ARGS...]\n"
               "\n"
               "Geodesic distance on triangle meshes, including distance that propagates across\n"
               "holes (open-boundary fast marching).\n"
               "\n"
               "commands:\n";
  PrintCommandRows(LocalCommands(), width);
  if (!RemoteCommands().empty()) {
    std::cout << "\ncommands with --server ADDR (run on a geodesic server):\n";
    PrintCommandRows(RemoteCommands(), width);
  }
  std::cout << "\n"
               "global options:\n"
               "  --server ADDR             run the command on the geodesic server at ADDR\n"
               "                            (host:port); without it, commands run locally\n"
               "  --tls-ca FILE             with --server: connect with TLS, trusting the PEM CA\n"
               "                            certificate(s) in FILE\n"
               "  --auth-token-file FILE    with --server: send the token in FILE (its contents\n"
               "                            without surrounding whitespace) as a bearer token\n"
               "  --help                    show this help and exit\n"
               "\n"
               "Run 'geodesic COMMAND --help' for a command's arguments.\n"
               "Exit status: 0 on success, 1 when the work failed (unreadable mesh, source not on\n"
               "the mesh, ...), 2 on usage errors (unknown flag, missing flag, bad number).\n";
}

const Command* FindCommand(std::span<const Command> commands, absl::string_view name) {
  for (const Command& command : commands) {
    if (command.name == name) return &command;
  }
  return nullptr;
}

// The options given before the command, each taking one value.
struct GlobalFlag {
  absl::string_view name;
  absl::string_view value_name;
  std::optional<std::string> GlobalOptions::*field;
};
constexpr GlobalFlag kGlobalFlags[] = {
    {"--server", "ADDR", &GlobalOptions::server},
    {"--tls-ca", "FILE", &GlobalOptions::tls_ca_file},
    {"--auth-token-file", "FILE", &GlobalOptions::auth_token_file},
};

int UsageError(const std::string& message) {
  std::cerr << "usage: geodesic [--server ADDR [--tls-ca FILE] [--auth-token-file FILE]] COMMAND "
               "[ARGS...]\n"
            << kProgram << ": " << message << " (see 'geodesic --help')\n";
  return kExitUsage;
}

int Run(const std::vector<std::string>& args) {
  GlobalOptions global;
  std::size_t i = 0;
  for (; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      PrintTopLevelHelp();
      return kExitSuccess;
    }
    bool matched = false;
    for (const GlobalFlag& flag : kGlobalFlags) {
      const std::string name(flag.name);
      if (arg != name && !arg.starts_with(name + "=")) continue;
      matched = true;
      std::optional<std::string>& field = global.*flag.field;
      if (field) return UsageError(absl::StrCat(name, " given more than once"));
      std::string value;
      if (arg == name) {
        if (i + 1 >= args.size()) {
          return UsageError(absl::StrCat("flag ", name, " needs a value (", flag.value_name, ")"));
        }
        value = args[++i];
      } else {
        value = arg.substr(name.size() + 1);
      }
      if (value.empty()) return UsageError(absl::StrCat("flag ", name, " needs a non-empty value"));
      field = std::move(value);
      break;
    }
    if (matched) continue;
    if (arg.starts_with("-")) return UsageError(absl::StrCat("unknown global option ", arg));
    break;  // the command name
  }
  if (i == args.size()) return UsageError("no command given");
  if (!global.server && (global.tls_ca_file || global.auth_token_file)) {
    return UsageError("--tls-ca and --auth-token-file need --server ADDR");
  }

  const std::string& name = args[i];
  const std::span<const std::string> command_args(args.data() + i + 1, args.size() - i - 1);
  if (global.server) {
    if (const Command* command = FindCommand(RemoteCommands(), name)) {
      return command->run(global, command_args);
    }
    if (RemoteCommands().empty()) {
      return UsageError("this build of geodesic has no remote commands; drop --server");
    }
    if (FindCommand(LocalCommands(), name)) {
      return UsageError(absl::StrCat("command '", name, "' runs locally only; drop --server"));
    }
    return UsageError(absl::StrCat("unknown command '", name, "'"));
  }
  if (const Command* command = FindCommand(LocalCommands(), name)) {
    return command->run(global, command_args);
  }
  if (FindCommand(RemoteCommands(), name)) {
    return UsageError(absl::StrCat("command '", name, "' needs --server ADDR"));
  }
  return UsageError(absl::StrCat("unknown command '", name, "'"));
}

}  // namespace
}  // namespace geodesic::cli

int main(int argc, char** argv) {
  geodesic::ReexecWithMallocHugePages(argv);
  std::vector<std::string> args(argv + 1, argv + argc);
  return geodesic::cli::Run(args);
}
