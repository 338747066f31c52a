// The remote command table of a CLI built without the service client: empty, so
// `geodesic --server ADDR ...` reports that this build cannot talk to a server.
#include "client/cli/commands.h"

namespace geodesic::cli {

std::span<const Command> RemoteCommands() { return {}; }

}  // namespace geodesic::cli
