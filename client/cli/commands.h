// The `geodesic` command table.
//
// main.cpp parses the global options (`--server ADDR`, `--tls-ca`, `--auth-token-file`, `--help`),
// then looks the command name up in LocalCommands() or, when --server was given, in
// RemoteCommands(), and runs it with the remaining arguments. A new command is a function with the
// CommandFunction signature plus one row in a table; each table lives in its own file
// (local_commands.cpp, remote_commands.cpp).
#pragma once

#include <optional>
#include <span>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace geodesic::cli {

// Exit statuses every command uses.
inline constexpr int kExitSuccess = 0;
inline constexpr int kExitFailure = 1;  // unreadable input, out-of-range source, failed write...
inline constexpr int kExitUsage = 2;    // unknown flag, missing required flag, bad number...

// Options given before the command name.
struct GlobalOptions {
  // `--server ADDR`: run the command against a geodesic server; absent: run locally.
  std::optional<std::string> server;
  // `--tls-ca FILE`: connect with TLS, trusting the PEM CA certificate(s) in FILE.
  std::optional<std::string> tls_ca_file;
  // `--auth-token-file FILE`: send the token in FILE as "authorization: Bearer <token>".
  std::optional<std::string> auth_token_file;
};

// `args` are the arguments after the command name. Returns the process exit status; the
// function prints its own results to stdout and its errors to stderr.
using CommandFunction = int (*)(const GlobalOptions& global, std::span<const std::string> args);

struct Command {
  absl::string_view name;
  absl::string_view summary;  // one line for the top-level help
  CommandFunction run;
};

// Commands that work on local files (info, compute, punch); local_commands.cpp.
std::span<const Command> LocalCommands();

// Commands that talk to a server given with --server. The CLI built without the service client
// links no_remote_commands.cpp, whose table is empty; remote_commands.cpp provides the real one.
std::span<const Command> RemoteCommands();

// Shared reporting helpers: print "geodesic COMMAND: message" to stderr (after the usage line,
// for usage errors, so the reason is always the last line) and return the exit status.
int ReportUsageError(absl::string_view command, const absl::Status& status,
                     absl::string_view usage_line);
int ReportFailure(absl::string_view command, const absl::Status& status);

}  // namespace geodesic::cli
