// A small command-line parser for one subcommand: positional arguments and --flags.
//
// Accepts `--flag value` and `--flag=value`; `--` ends the flags. Every problem (unknown flag,
// missing value, flag given twice, missing required flag or argument, a value that does not
// parse) is an InvalidArgument status whose message names the offending flag, which the caller
// reports as a usage error (exit status 2). `--help` and `-h` are always understood.
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace geodesic::cli {

// Parses a flag's value; returns InvalidArgument describing what is wrong with it (the parser
// prefixes the flag's name).
using ValueParser = std::function<absl::Status(absl::string_view value)>;

class ArgumentParser {
 public:
  // `command` as typed ("geodesic compute"); `synopsis` the rest of the usage line
  // ("MESH --source V ..."); `description` a paragraph printed by --help.
  ArgumentParser(std::string command, std::string synopsis, std::string description);

  // Positional arguments, all required, in order.
  void AddPositional(std::string name, std::string help, std::string* value);

  // A flag taking a value. `flag` includes the dashes ("--output"). A repeatable flag may be
  // given several times (the parser is called once per occurrence); others at most once.
  void AddFlag(std::string flag, std::string value_name, std::string help, ValueParser parse,
               bool required = false, bool repeatable = false);
  // A flag without a value.
  void AddSwitch(std::string flag, std::string help, bool* value);

  // Typed shortcuts built on AddFlag.
  void AddString(std::string flag, std::string value_name, std::string help, std::string* value,
                 bool required = false);
  // Rejects NaN and anything that is not entirely a number; "inf" is accepted.
  void AddDouble(std::string flag, std::string value_name, std::string help, double* value,
                 bool required = false);
  void AddInt(std::string flag, std::string value_name, std::string help, int* value,
              bool required = false);
  // Rejects negative numbers.
  void AddUint64(std::string flag, std::string value_name, std::string help, std::uint64_t* value,
                 bool required = false);

  enum class Outcome {
    kParsed,         // all values stored; the command should run
    kHelpRequested,  // --help was given and the help text printed to stdout
  };
  absl::StatusOr<Outcome> Parse(std::span<const std::string> args);

  // True when the flag was given on the command line (after Parse).
  bool WasGiven(absl::string_view flag) const;

  std::string UsageLine() const;  // "usage: geodesic compute MESH ..."
  std::string Help() const;       // usage line, description and the table of arguments

 private:
  struct Positional {
    std::string name;
    std::string help;
    std::string* value;
  };
  struct Flag {
    std::string name;
    std::string value_name;  // empty for a switch
    std::string help;
    ValueParser parse;
    bool* switch_value = nullptr;
    bool required = false;
    bool repeatable = false;
    int times_given = 0;
  };
  Flag* FindFlag(absl::string_view name);

  std::string command_;
  std::string synopsis_;
  std::string description_;
  std::vector<Positional> positionals_;
  std::vector<Flag> flags_;
};

// Value parsers shared by commands with their own flag types.
absl::StatusOr<double> ParseDouble(absl::string_view text);
absl::StatusOr<std::uint64_t> ParseUint64(absl::string_view text);

}  // namespace geodesic::cli
