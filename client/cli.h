#pragma once
// The CLI's shared pieces: sysexits codes, a small flag parser whose --help
// lists every option with its default, the command registry, and the one
// place that maps core's exceptions to exit codes.
#include <functional>
#include <map>
#include <optional>
#include <stdexcept>
#include <tuple>
#include <string>
#include <vector>

namespace wq::cli {

// sysexits.h
enum Exit : int {
  kOk = 0,
  kUsage = 64,
  kDataErr = 65,
  kNoInput = 66,
  kUnavailable = 69,
  kSoftware = 70,
  kCantCreate = 73,
  kTempFail = 75,
};

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Flags of one command. Declare each with its default; parse() fills them.
class Args {
 public:
  Args(std::string command, std::string synopsis, std::string description);

  // A flag that takes a value: --name VALUE or --name=VALUE.
  void option(const std::string& name, const std::string& default_value, const std::string& help);
  // A flag without a value.
  void flag(const std::string& name, const std::string& help);
  // Positional arguments, in order.
  void positional(const std::string& name, const std::string& help, bool required = true);

  // Returns false after printing help (--help given). Throws UsageError.
  bool parse(int argc, char** argv);

  std::string get(const std::string& name) const;
  bool has(const std::string& name) const;  // given on the command line (or flag set)
  double number(const std::string& name) const;
  long long integer(const std::string& name) const;
  const std::string& pos(size_t i) const { return positionals_.at(i); }
  size_t pos_count() const { return positionals_.size(); }
  std::string help() const;

 private:
  struct Opt {
    std::string default_value, help;
    bool takes_value = true;
    std::optional<std::string> value;
  };
  std::string command_, synopsis_, description_;
  std::map<std::string, Opt> opts_;
  std::vector<std::string> opt_order_;
  std::vector<std::tuple<std::string, std::string, bool>> pos_spec_;
  std::vector<std::string> positionals_;
};

using CommandFn = std::function<int(int argc, char** argv)>;

struct Command {
  std::string name, summary;
  CommandFn run;
};

// Registers a subcommand; use with a static object in the command's file:
//   static const bool registered = wq::cli::register_command({"info", "...", run_info});
bool register_command(Command c);
const std::map<std::string, Command>& commands();

// Runs fn, mapping exceptions to exit codes with a message on stderr.
int run_guarded(const std::function<int()>& fn);

}  // namespace wq::cli
