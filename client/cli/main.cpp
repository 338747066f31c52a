// geodesic: geodesic distance on triangle meshes from the command line.
//
//   geodesic [--server ADDR] COMMAND [ARGS...]
//
// Global options come before the command; everything after it belongs to the command.
#include <algorithm>
#include <iostream>
#include <span>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "client/cli/commands.h"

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
  std::cout << "usage: geodesic [--server ADDR] COMMAND [ARGS...]\n"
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
               "  --server ADDR  run the command on the geodesic server at ADDR (host:port);\n"
               "                 without it, commands run locally\n"
               "  --help         show this help and exit\n"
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

int UsageError(const std::string& message) {
  std::cerr << "usage: geodesic [--server ADDR] COMMAND [ARGS...]\n"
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
    if (arg == "--server" || arg.starts_with("--server=")) {
      if (global.server) return UsageError("--server given more than once");
      std::string address;
      if (arg == "--server") {
        if (i + 1 >= args.size()) return UsageError("flag --server needs a value (ADDR)");
        address = args[++i];
      } else {
        address = arg.substr(absl::string_view("--server=").size());
      }
      if (address.empty()) return UsageError("flag --server needs a non-empty address");
      global.server = std::move(address);
      continue;
    }
    if (arg.starts_with("-")) return UsageError(absl::StrCat("unknown global option ", arg));
    break;  // the command name
  }
  if (i == args.size()) return UsageError("no command given");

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
  std::vector<std::string> args(argv + 1, argv + argc);
  return geodesic::cli::Run(args);
}
