#include "quadsim/io/output_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include <fmt/format.h>

#include "quadsim/io/hdf5_file.hpp"
#include "quadsim/io/output_path.hpp"

namespace quadsim {

namespace fs = std::filesystem;

struct OutputLock::Held {
  fs::path path;
  int fd = -1;  // -1: the file system has no locks (the path is written unlocked)
  Held(fs::path p, int f) : path(std::move(p)), fd(f) {}
  Held(const Held&) = delete;
  Held& operator=(const Held&) = delete;
  ~Held() {
    if (fd < 0) return;
    // The lock file goes with the lock, unless another writer has made a new one there
    // (then it is theirs): a process that opened this one meanwhile finds, once it holds
    // the lock, that the path no longer names the file it locked, and starts again.
    struct stat mine {}, there {};
    if (::fstat(fd, &mine) == 0 && ::stat(path.c_str(), &there) == 0 && mine.st_dev == there.st_dev &&
        mine.st_ino == there.st_ino)
      ::unlink(path.c_str());
    unregister_temporary(path);
    ::close(fd);
  }
};

namespace {

// The holder's pid, as it wrote it into the lock file. It writes it just after taking the
// lock: a writer that finds the lock held in between reads an empty file, and waits for the
// pid up to 0.1 s (two sweeps started together named the holder "?" about one time in three).
std::string holder_of(int fd) {
  std::string pid;
  for (int attempt = 0; attempt < 100; ++attempt) {
    char buffer[32] = {};
    const ssize_t n = ::pread(fd, buffer, sizeof buffer - 1, 0);
    pid = n > 0 ? std::string(buffer, static_cast<std::size_t>(n)) : std::string();
    if (!pid.empty() && pid.back() == '\n') break;  // written whole
    ::usleep(1000);
  }
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  return pid;
}

}  // namespace

OutputLock OutputLock::acquire(const fs::path& final_path) {
  const fs::path lock_path = folder_of(final_path) / fmt::format(".{}.lock", final_path.filename().string());
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0)
      throw ResultsFileError(fmt::format("cannot lock '{}' for writing: lock file '{}': {}", final_path.string(),
                                         lock_path.string(), std::strerror(errno)));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int error = errno;
      if (error == EWOULDBLOCK) {
        const std::string pid = holder_of(fd);
        ::close(fd);
        const bool self = pid == std::to_string(::getpid());
        throw ResultsFileError(fmt::format(
            "'{}' is being written by {}{}: wait for it to finish or write another file", final_path.string(),
            self ? "this process (another of its writers)" : "process ", self ? "" : (pid.empty() ? "?" : pid)));
      }
      ::close(fd);
      // A file system without locks (some network mounts): written unlocked, as before.
      if (error == ENOLCK || error == ENOTSUP || error == EINVAL) return OutputLock(std::make_shared<Held>(lock_path, -1));
      throw ResultsFileError(fmt::format("cannot lock '{}' for writing: lock file '{}': {}", final_path.string(),
                                         lock_path.string(), std::strerror(error)));
    }
    struct stat mine {}, there {};
    if (::fstat(fd, &mine) != 0 || ::stat(lock_path.c_str(), &there) != 0 || mine.st_dev != there.st_dev ||
        mine.st_ino != there.st_ino) {
      ::close(fd);  // its holder removed it meanwhile: lock the one there now
      continue;
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
      // The lock is held all the same; only the holder's name for a second writer's
      // message is missing.
    }
    // SIGINT, SIGTERM and SIGHUP end a writer through the handler that removes its
    // temporaries (io/output_path.hpp): the lock file goes with them. (After SIGKILL it
    // stays, unlocked, and the next writer takes it.)
    register_temporary(lock_path);
    return OutputLock(std::make_shared<Held>(lock_path, fd));
  }
  throw ResultsFileError(
      fmt::format("cannot lock '{}' for writing: its lock file '{}' keeps being replaced", final_path.string(),
                  lock_path.string()));
}

}  // namespace quadsim
