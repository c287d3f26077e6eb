#include "quadsim/io/output_path.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <memory>
#include <system_error>

#include <fmt/format.h>

namespace quadsim {

namespace fs = std::filesystem;

namespace {

std::string kind_of(const fs::file_status& status) {
  switch (status.type()) {
    case fs::file_type::symlink: return "a symbolic link";
    case fs::file_type::directory: return "a directory";
    case fs::file_type::fifo: return "a FIFO";
    case fs::file_type::block: return "a block device";
    case fs::file_type::character: return "a character device";
    case fs::file_type::socket: return "a socket";
    default: return "not a regular file";
  }
}

// Creates and removes a probe file in folder: access(2) is not enough (read-only
// mounts, ACLs, root).
void probe_writable(const fs::path& folder, const fs::path& final_path, const std::string& what) {
  static std::atomic<unsigned> counter{0};
  const fs::path probe = folder / hidden_sibling_name(final_path, "probe", static_cast<long>(::getpid()),
                                                      counter.fetch_add(1));
  const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
  if (fd < 0) throw ResultsFileError(fmt::format("{} '{}' is not writable: {}", what, folder.string(), std::strerror(errno)));
  ::close(fd);
  ::unlink(probe.c_str());
}

// A missing folder can be made when its nearest existing ancestor is a writable directory.
void check_creatable(const fs::path& folder, const fs::path& final_path, const std::string& what) {
  fs::path ancestor = folder;
  std::error_code ec;
  while (!fs::exists(fs::status(ancestor, ec))) {
    const fs::path parent = ancestor.parent_path();
    if (parent.empty()) {
      ancestor = ".";
      break;
    }
    if (parent == ancestor) break;  // the root
    ancestor = parent;
  }
  const fs::file_status status = fs::status(ancestor, ec);
  if (!fs::is_directory(status))
    throw ResultsFileError(fmt::format("{} '{}' cannot be created: '{}' is {}", what, folder.string(),
                                       ancestor.string(), fs::exists(status) ? "not a directory" : "missing"));
  probe_writable(ancestor, final_path, what + " '" + folder.string() + "' cannot be created: folder");
}

// ---- the signal-time registry ---------------------------------------------------

constexpr std::size_t kSlots = 32;
constexpr std::size_t kPathBytes = 4096;
struct Slot {
  char path[kPathBytes];
  volatile std::sig_atomic_t used;
};
Slot g_slots[kSlots];

}  // namespace

void check_not_the_same(const PathRole& output, std::initializer_list<PathRole> others) {
  std::error_code ec;
  const auto normal = [](const fs::path& p) {
    std::error_code e;
    const fs::path w = fs::weakly_canonical(p, e);
    return e ? fs::absolute(p, e).lexically_normal() : w;
  };
  for (const PathRole& other : others) {
    if (other.path.empty()) continue;
    const bool same = fs::exists(output.path, ec) && fs::exists(other.path, ec)
                          ? fs::equivalent(output.path, other.path, ec)
                          : normal(output.path) == normal(other.path);
    if (same)
      throw ResultsFileError(fmt::format("'{}' is also the {} of this command: the {} must be another file",
                                         output.path.string(), other.role, output.role));
  }
}

std::string hidden_sibling_name(const fs::path& final_path, std::string_view kind, long pid, unsigned counter) {
  return fmt::format(".{}.{}.{}.{}", final_path.filename().string(), kind, pid, counter);
}

fs::path folder_of(const fs::path& final_path) {
  return final_path.parent_path().empty() ? fs::path(".") : final_path.parent_path();
}

void check_output_file(const fs::path& final_path, bool overwrite, bool create_folders) {
  if (!final_path.has_filename())
    throw ResultsFileError(fmt::format("results file path '{}' names no file", final_path.string()));
  // The hidden names beside the file (".NAME.tmp.PID.N", ".NAME.sweep.PID.tmp",
  // ".NAME.lock") add up to kHiddenNameExtra bytes to NAME, within the file system's
  // 255-byte limit on a name.
  constexpr std::size_t kNameMax = 255, kHiddenNameExtra = 32;
  if (const std::size_t n = final_path.filename().string().size(); n > kNameMax - kHiddenNameExtra)
    throw ResultsFileError(fmt::format("results file name '{}...' is {} bytes long: at most {} (the hidden temporary "
                                       "written beside it adds up to {} bytes to a name of at most {})",
                                       final_path.filename().string().substr(0, 40), n, kNameMax - kHiddenNameExtra,
                                       kHiddenNameExtra, kNameMax));
  const fs::path folder = folder_of(final_path);
  std::error_code ec;
  const fs::file_status folder_status = fs::status(folder, ec);  // a linked folder is a folder
  const bool folder_exists = fs::exists(folder_status);
  if (folder_exists && !fs::is_directory(folder_status))
    throw ResultsFileError(fmt::format("results folder '{}' is not a directory", folder.string()));
  if (!folder_exists) {
    if (!create_folders)
      throw ResultsFileError(fmt::format("results folder '{}' does not exist or is not a directory", folder.string()));
    check_creatable(folder, final_path, "results folder");
    return;
  }
  // The file itself: a final symbolic link is not followed, and is never replaced.
  const fs::file_status status = fs::symlink_status(final_path, ec);
  if (fs::exists(status)) {
    if (!fs::is_regular_file(status))
      throw ResultsFileError(fmt::format("results file '{}' is {}: only a regular file is ever replaced",
                                         final_path.string(), kind_of(status)));
    if (!overwrite)
      throw ResultsFileError(fmt::format("results file '{}' exists; pass --overwrite to replace it", final_path.string()));
  }
  probe_writable(folder, final_path, "results folder");
}

void check_output_folder(const fs::path& folder) {
  std::error_code ec;
  const fs::file_status status = fs::status(folder, ec);
  if (!fs::exists(status)) {
    check_creatable(folder, folder / "figure", "folder");
    return;
  }
  if (!fs::is_directory(status)) throw ResultsFileError(fmt::format("folder '{}' is not a directory", folder.string()));
  probe_writable(folder, folder / "figure", "folder");
}

void create_output_folders(const fs::path& final_path) {
  const fs::path folder = folder_of(final_path);
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) throw ResultsFileError(fmt::format("cannot create results folder '{}': {}", folder.string(), ec.message()));
}

int remove_stale_temporaries(const fs::path& final_path) {
  const std::string prefix = fmt::format(".{}.", final_path.filename().string());
  const fs::path folder = folder_of(final_path);
  // readdir rather than std::filesystem::directory_iterator: a results folder may hold
  // thousands of files, and the iterator builds a path for every entry, which the
  // prefix test below rejects for nearly all of them (docs/performance.md §11).
  const std::unique_ptr<DIR, int (*)(DIR*)> dir(::opendir(folder.c_str()), ::closedir);
  if (dir == nullptr) return 0;
  int removed = 0;
  while (const dirent* entry = ::readdir(dir.get())) {
    const std::string_view name(entry->d_name);
    if (!name.starts_with(prefix)) continue;
    std::string_view rest = name.substr(prefix.size());
    bool summary_table = false;  // a summary table's: ".NAME.sweep.PID.tmp"
    if (rest.starts_with("tmp.")) {
      rest.remove_prefix(4);
    } else if (rest.starts_with("probe.")) {
      rest.remove_prefix(6);
    } else if (rest.starts_with("sweep.") && rest.ends_with(".tmp")) {
      rest.remove_prefix(6);
      summary_table = true;
    } else {
      continue;
    }
    // PID.N (or PID.tmp), PID and N decimal.
    const std::size_t dot = rest.find('.');
    if (dot == std::string_view::npos || dot == 0 || dot > 9 || dot + 1 == rest.size()) continue;
    const std::string_view pid_text = rest.substr(0, dot);
    const std::string_view counter_text = summary_table ? std::string_view("0") : rest.substr(dot + 1);
    if (summary_table && rest.substr(dot + 1) != "tmp") continue;
    const auto digits = [](std::string_view s) { return s.find_first_not_of("0123456789") == std::string_view::npos; };
    if (!digits(pid_text) || !digits(counter_text)) continue;
    const long pid = std::stol(std::string(pid_text));
    if (pid <= 0 || pid == static_cast<long>(::getpid())) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to judge)
    std::error_code ignored;
    if (fs::remove(folder / name, ignored)) ++removed;
  }
  return removed;
}

void register_temporary(const fs::path& path) {
  const std::string& text = path.native();
  if (text.size() + 1 > kPathBytes) return;
  for (Slot& slot : g_slots) {
    if (slot.used) continue;
    std::memcpy(slot.path, text.c_str(), text.size() + 1);
    std::atomic_signal_fence(std::memory_order_seq_cst);  // the path is complete before the slot counts
    slot.used = 1;
    return;
  }
}

void unregister_temporary(const fs::path& path) {
  for (Slot& slot : g_slots)
    if (slot.used && path.native() == slot.path) slot.used = 0;
}

void remove_registered_temporaries() noexcept {
  for (Slot& slot : g_slots)
    if (slot.used) ::unlink(slot.path);
}

}  // namespace quadsim
