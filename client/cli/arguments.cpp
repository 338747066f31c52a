#include "client/cli/arguments.h"

#include <algorithm>
#include <cmath>
#include <iostream>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"

namespace geodesic::cli {

absl::StatusOr<double> ParseDouble(absl::string_view text) {
  double value = 0;
  // SimpleAtod accepts surrounding whitespace; a value with spaces is a quoting mistake.
  if (text.empty() || text.front() == ' ' || text.back() == ' ' ||
      !absl::SimpleAtod(text, &value) || std::isnan(value)) {
    return absl::InvalidArgumentError(absl::StrCat("'", text, "' is not a number"));
  }
  return value;
}

absl::StatusOr<std::uint64_t> ParseUint64(absl::string_view text) {
  std::uint64_t value = 0;
  if (text.empty() || text.front() == ' ' || text.back() == ' ' || text.front() == '+' ||
      !absl::SimpleAtoi(text, &value)) {
    return absl::InvalidArgumentError(absl::StrCat("'", text, "' is not a non-negative integer"));
  }
  return value;
}

ArgumentParser::ArgumentParser(std::string command, std::string synopsis, std::string description)
    : command_(std::move(command)),
      synopsis_(std::move(synopsis)),
      description_(std::move(description)) {}

void ArgumentParser::AddPositional(std::string name, std::string help, std::string* value) {
  positionals_.push_back({std::move(name), std::move(help), value});
}

void ArgumentParser::AddFlag(std::string flag, std::string value_name, std::string help,
                             ValueParser parse, bool required, bool repeatable) {
  flags_.push_back({.name = std::move(flag),
                    .value_name = std::move(value_name),
                    .help = std::move(help),
                    .parse = std::move(parse),
                    .required = required,
                    .repeatable = repeatable});
}

void ArgumentParser::AddSwitch(std::string flag, std::string help, bool* value) {
  flags_.push_back({.name = std::move(flag),
                    .value_name = "",
                    .help = std::move(help),
                    .parse = nullptr,
                    .switch_value = value});
}

void ArgumentParser::AddString(std::string flag, std::string value_name, std::string help,
                               std::string* value, bool required) {
  AddFlag(
      std::move(flag), std::move(value_name), std::move(help),
      [value](absl::string_view text) {
        if (text.empty()) return absl::InvalidArgumentError("the value is empty");
        *value = std::string(text);
        return absl::OkStatus();
      },
      required);
}

void ArgumentParser::AddDouble(std::string flag, std::string value_name, std::string help,
                               double* value, bool required) {
  AddFlag(
      std::move(flag), std::move(value_name), std::move(help),
      [value](absl::string_view text) {
        absl::StatusOr<double> parsed = ParseDouble(text);
        if (!parsed.ok()) return parsed.status();
        *value = *parsed;
        return absl::OkStatus();
      },
      required);
}

void ArgumentParser::AddInt(std::string flag, std::string value_name, std::string help, int* value,
                            bool required) {
  AddFlag(
      std::move(flag), std::move(value_name), std::move(help),
      [value](absl::string_view text) {
        int parsed = 0;
        if (text.empty() || text.front() == ' ' || text.back() == ' ' ||
            !absl::SimpleAtoi(text, &parsed)) {
          return absl::InvalidArgumentError(absl::StrCat("'", text, "' is not an integer"));
        }
        *value = parsed;
        return absl::OkStatus();
      },
      required);
}

void ArgumentParser::AddUint64(std::string flag, std::string value_name, std::string help,
                               std::uint64_t* value, bool required) {
  AddFlag(
      std::move(flag), std::move(value_name), std::move(help),
      [value](absl::string_view text) {
        absl::StatusOr<std::uint64_t> parsed = ParseUint64(text);
        if (!parsed.ok()) return parsed.status();
        *value = *parsed;
        return absl::OkStatus();
      },
      required);
}

ArgumentParser::Flag* ArgumentParser::FindFlag(absl::string_view name) {
  for (Flag& flag : flags_) {
    if (flag.name == name) return &flag;
  }
  return nullptr;
}

bool ArgumentParser::WasGiven(absl::string_view flag) const {
  for (const Flag& f : flags_) {
    if (f.name == flag) return f.times_given > 0;
  }
  return false;
}

absl::StatusOr<ArgumentParser::Outcome> ArgumentParser::Parse(std::span<const std::string> args) {
  // --help wins over every other problem, so a user can always ask for it.
  for (const std::string& arg : args) {
    if (arg == "--") break;
    if (arg == "--help" || arg == "-h") {
      std::cout << Help();
      return Outcome::kHelpRequested;
    }
  }

  std::size_t next_positional = 0;
  bool flags_ended = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    const bool looks_like_flag = !flags_ended && arg.size() > 1 && arg[0] == '-';
    if (!looks_like_flag) {
      if (next_positional >= positionals_.size()) {
        return absl::InvalidArgumentError(absl::StrCat("unexpected argument '", arg, "'"));
      }
      *positionals_[next_positional++].value = arg;
      continue;
    }
    if (arg == "--") {
      flags_ended = true;
      continue;
    }
    const std::size_t equals = arg.find('=');
    const absl::string_view name = absl::string_view(arg).substr(0, equals);
    Flag* flag = FindFlag(name);
    if (flag == nullptr) {
      return absl::InvalidArgumentError(absl::StrCat("unknown flag ", name));
    }
    if (flag->times_given > 0 && !flag->repeatable) {
      return absl::InvalidArgumentError(absl::StrCat("flag ", name, " given more than once"));
    }
    ++flag->times_given;
    if (flag->switch_value != nullptr) {
      if (equals != std::string::npos) {
        return absl::InvalidArgumentError(absl::StrCat("flag ", name, " takes no value"));
      }
      *flag->switch_value = true;
      continue;
    }
    absl::string_view value;
    if (equals != std::string::npos) {
      value = absl::string_view(arg).substr(equals + 1);
    } else {
      if (i + 1 >= args.size()) {
        return absl::InvalidArgumentError(
            absl::StrCat("flag ", name, " needs a value (", flag->value_name, ")"));
      }
      value = args[++i];
    }
    if (absl::Status status = flag->parse(value); !status.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("bad value for ", name, ": ", status.message()));
    }
  }

  if (next_positional < positionals_.size()) {
    return absl::InvalidArgumentError(
        absl::StrCat("missing argument ", positionals_[next_positional].name));
  }
  for (const Flag& flag : flags_) {
    if (flag.required && flag.times_given == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat("missing required flag ", flag.name, " ", flag.value_name));
    }
  }
  return Outcome::kParsed;
}

std::string ArgumentParser::UsageLine() const {
  return absl::StrCat("usage: ", command_, " ", synopsis_, "\n");
}

std::string ArgumentParser::Help() const {
  std::string help = UsageLine();
  if (!description_.empty()) absl::StrAppend(&help, "\n", description_, "\n");

  // Two columns: the argument as typed, then its help, aligned on the widest first column.
  std::vector<std::pair<std::string, std::string>> rows;
  for (const Positional& p : positionals_) rows.emplace_back(p.name, p.help);
  std::size_t num_positional_rows = rows.size();
  for (const Flag& f : flags_) {
    std::string left = f.value_name.empty() ? f.name : absl::StrCat(f.name, " ", f.value_name);
    std::string right = f.help;
    if (f.required) absl::StrAppend(&right, " (required)");
    if (f.repeatable) absl::StrAppend(&right, " (repeatable)");
    rows.emplace_back(std::move(left), std::move(right));
  }
  rows.emplace_back("--help", "show this help and exit");
  std::size_t width = 0;
  for (const auto& row : rows) width = std::max(width, row.first.size());

  // The help column is word-wrapped so the table fits kHelpWidth columns.
  constexpr std::size_t kHelpWidth = 100;
  const std::size_t indent = width + 4;
  const std::size_t wrap = std::max<std::size_t>(30, kHelpWidth - indent);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (i == 0 && num_positional_rows > 0) absl::StrAppend(&help, "\narguments:\n");
    if (i == num_positional_rows) absl::StrAppend(&help, "\nflags:\n");
    absl::StrAppend(&help, "  ", rows[i].first, std::string(width - rows[i].first.size() + 2, ' '));
    std::size_t column = 0;
    for (absl::string_view word : absl::StrSplit(rows[i].second, ' ', absl::SkipEmpty())) {
      if (column > 0 && column + 1 + word.size() > wrap) {
        absl::StrAppend(&help, "\n", std::string(indent, ' '));
        column = 0;
      } else if (column > 0) {
        help += ' ';
        ++column;
      }
      absl::StrAppend(&help, word);
      column += word.size();
    }
    help += '\n';
  }
  return help;
}

}  // namespace geodesic::cli
