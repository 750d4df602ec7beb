#include "client/cli.h"

#include <cstdlib>
#include <iostream>
#include <sstream>

#include "core/common/errors.h"

namespace wq::cli {

Args::Args(std::string command, std::string synopsis, std::string description)
    : command_(std::move(command)), synopsis_(std::move(synopsis)), description_(std::move(description)) {
  flag("help", "print this help and exit");
}

void Args::option(const std::string& name, const std::string& default_value, const std::string& help) {
  if (!opts_.count(name)) opt_order_.push_back(name);
  opts_[name] = Opt{default_value, help, true, std::nullopt};
}

void Args::flag(const std::string& name, const std::string& help) {
  if (!opts_.count(name)) opt_order_.push_back(name);
  opts_[name] = Opt{"", help, false, std::nullopt};
}

void Args::positional(const std::string& name, const std::string& help, bool required) {
  pos_spec_.emplace_back(name, help, required);
}

bool Args::parse(int argc, char** argv) {
  for (int i = 0; i < argc; ++i) {
    std::string a = argv[i];
    const bool long_opt = a.size() > 2 && a.rfind("--", 0) == 0;
    const bool short_opt = a.size() == 2 && a[0] == '-' && a[1] != '-';  // -o, -h
    if (long_opt || short_opt) {
      std::string name = a.substr(long_opt ? 2 : 1), value;
      if (name == "h") name = "help";
      bool inline_value = false;
      if (auto eq = name.find('='); eq != std::string::npos) {
        value = name.substr(eq + 1);
        name = name.substr(0, eq);
        inline_value = true;
      }
      auto it = opts_.find(name);
      if (it == opts_.end()) throw UsageError(command_ + ": unknown option --" + name);
      if (it->second.takes_value) {
        if (!inline_value) {
          if (i + 1 >= argc) throw UsageError(command_ + ": option --" + name + " needs a value");
          value = argv[++i];
        }
        it->second.value = value;
      } else {
        if (inline_value) throw UsageError(command_ + ": option --" + name + " takes no value");
        it->second.value = "1";
      }
    } else {
      positionals_.push_back(a);
    }
  }
  if (has("help")) {
    std::cout << help();
    return false;
  }
  size_t required = 0;
  for (auto& [n, h, r] : pos_spec_) required += r ? 1 : 0;
  if (positionals_.size() < required)
    throw UsageError(command_ + ": missing argument(s); usage: " + synopsis_);
  if (positionals_.size() > pos_spec_.size())
    throw UsageError(command_ + ": unexpected argument '" + positionals_[pos_spec_.size()] + "'");
  return true;
}

std::string Args::get(const std::string& name) const {
  auto it = opts_.find(name);
  if (it == opts_.end()) throw std::logic_error("undeclared option --" + name);
  return it->second.value.value_or(it->second.default_value);
}

bool Args::has(const std::string& name) const {
  auto it = opts_.find(name);
  return it != opts_.end() && it->second.value.has_value();
}

double Args::number(const std::string& name) const {
  std::string v = get(name);
  char* end = nullptr;
  double d = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0') throw UsageError(command_ + ": --" + name + " wants a number, got '" + v + "'");
  return d;
}

long long Args::integer(const std::string& name) const {
  std::string v = get(name);
  char* end = nullptr;
  long long d = std::strtoll(v.c_str(), &end, 10);
  if (v.empty() || *end != '\0') throw UsageError(command_ + ": --" + name + " wants an integer, got '" + v + "'");
  return d;
}

std::string Args::help() const {
  std::ostringstream o;
  o << "usage: wavequad " << synopsis_ << "\n\n" << description_ << "\n";
  if (!pos_spec_.empty()) {
    o << "\narguments:\n";
    for (auto& [n, h, r] : pos_spec_) o << "  " << n << (r ? "" : " (optional)") << "\n      " << h << "\n";
  }
  o << "\noptions:\n";
  for (auto& name : opt_order_) {
    const Opt& opt = opts_.at(name);
    o << (name.size() == 1 ? "  -" : "  --") << name << (opt.takes_value ? " VALUE" : "");
    if (opt.takes_value) o << "  (default: " << (opt.default_value.empty() ? "none" : opt.default_value) << ")";
    o << "\n      " << opt.help << "\n";
  }
  return o.str();
}

static std::map<std::string, Command>& registry() {
  static std::map<std::string, Command> r;
  return r;
}

bool register_command(Command c) {
  registry()[c.name] = std::move(c);
  return true;
}

const std::map<std::string, Command>& commands() { return registry(); }

int run_guarded(const std::function<int()>& fn) {
  try {
    return fn();
  } catch (const UsageError& e) {
    std::cerr << "wavequad: " << e.what() << "\n";
    return kUsage;
  } catch (const Cancelled& e) {
    std::cerr << "wavequad: " << e.what() << "\n";
    return kTempFail;
  } catch (const InvalidInput& e) {
    std::cerr << "wavequad: invalid input: " << e.what() << "\n";
    return kDataErr;
  } catch (const Unsupported& e) {
    std::cerr << "wavequad: unsupported: " << e.what() << "\n";
    return kDataErr;
  } catch (const NumericalFailure& e) {
    std::cerr << "wavequad: failed: " << e.what() << "\n";
    return kSoftware;
  } catch (const std::exception& e) {
    std::cerr << "wavequad: internal error: " << e.what() << "\n";
    return kSoftware;
  }
}

}  // namespace wq::cli
