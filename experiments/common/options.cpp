#include "quadsim/experiments/common/options.hpp"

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
