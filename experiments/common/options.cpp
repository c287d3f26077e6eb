#include "quadsim/experiments/common/options.hpp"

#include <fmt/format.h>

#include <string_view>

namespace quadsim::cli {

std::optional<std::filesystem::path> CommonOptions::config_file() const {
  if (config_path.empty()) return std::nullopt;
  return std::filesystem::path(config_path);
}

std::filesystem::path CommonOptions::figures_folder() const {
  return figures.empty() ? std::filesystem::path(out).parent_path() / "figures" : std::filesystem::path(figures);
}

void add_common_options(CLI::App& app, CommonOptions& o, unsigned which, const OptionTexts& texts) {
  if (which & kConfigFile) app.add_option("config", o.config_path, texts.config)->check(CLI::ExistingFile);
  if (which & kSet) app.add_option("--set", o.overrides, texts.set)->take_all()->allow_extra_args(false);
  if (which & (kOut | kOutRequired)) {
    CLI::Option* out = app.add_option("--out", o.out, texts.out);
    if (which & kOutRequired) out->required();
  }
  if (which & kFigures) app.add_option("--figures", o.figures, "folder for the PNG figures (default: <out folder>/figures)");
  if (which & kOverwrite) app.add_flag("--overwrite", o.overwrite, texts.overwrite);
  if (which & kCompression)
    app.add_option("--compression", o.compression,
                   "deflate level of the datasets, 1 (fast) to 9 (small); 0, the default, stores them uncompressed "
                   "(a third larger, written several times faster)")
        ->check(CLI::Range(0, 9));
  if (which & kNoPlots) app.add_flag("--no-plots", o.no_plots, texts.no_plots);
  if (which & kQuiet) app.add_flag("-q,--quiet", o.quiet, texts.quiet);
}

namespace {

// One argument as the shell needs it written: in single quotes when it holds a blank or
// a character the shell would read (quotes, globs, redirections).
std::string shell_word(const std::string& text) {
  if (text.find_first_of(" \t\"'\\$`*?[]{}()<>|&;!#~") == std::string::npos) return text;
  std::string quoted = "'";
  for (const char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// An argument that can be the value part of a split --set: not an option (a negative
// number can be a value) and not the TOML file the program reads.
bool value_like(const char* arg) {
  if (std::string_view(arg).ends_with(".toml")) return false;
  if (arg[0] != '-') return true;
  return arg[1] == '.' || (arg[1] >= '0' && arg[1] <= '9');
}

}  // namespace

std::optional<std::string> set_argument_error(int argc, const char* const* argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--") break;  // the rest is positional
    std::string value, written;
    int j = 0;  // the first argument after the --set's own
    if (arg == "--set" && i + 1 < argc) {
      value = argv[i + 1];
      written = "--set " + value;
      j = i + 2;
    } else if (arg.starts_with("--set=")) {
      value = arg.substr(6);
      written = arg;
      j = i + 1;
    } else {
      continue;
    }
    const std::size_t eq = value.find('=');
    if (eq != std::string::npos && value.find_first_not_of(" \t", eq + 1) != std::string::npos) {
      i = j - 1;  // one KEY=VALUE argument: the configuration layer checks it
      continue;
    }
    // The parts the shell split KEY=VALUE into: "KEY VALUE", "KEY =VALUE", "KEY = VALUE", "KEY= VALUE".
    std::string joined = value;
    const auto take = [&](const char* glue) {
      written += std::string(" ") + argv[j];
      joined += glue + std::string(argv[j++]);
    };
    if (eq == std::string::npos && j < argc && argv[j][0] == '=')
      take("");
    else if (eq == std::string::npos && j < argc && value_like(argv[j]))
      take("=");
    if (joined.back() == '=' && j < argc && value_like(argv[j])) take("");
    const std::size_t joined_eq = joined.find('=');
    if (joined_eq != std::string::npos && joined_eq + 1 < joined.size() &&
        joined.substr(0, joined_eq).find('.') != std::string::npos)
      return fmt::format("--set takes KEY=VALUE as one argument: write --set {}, not {}", shell_word(joined), written);
    if (eq != std::string::npos) continue;  // KEY= alone: the configuration layer judges the empty value
    if (value.find('.') != std::string::npos)
      return fmt::format("--set takes KEY=VALUE: write --set {}=VALUE, not {}", shell_word(value), written);
    return fmt::format("--set takes KEY=VALUE (e.g. --set integrator.name=rk45), not {}", written);
  }
  return std::nullopt;
}

CLI::Validator positive_number() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        double value = 0.0;
        if (!CLI::detail::lexical_cast(text, value)) return "expected a number, got '" + text + "'";
        return value > 0.0 ? std::string() : "expected a number > 0, got " + text;
      },
      "> 0");
}

}  // namespace quadsim::cli
