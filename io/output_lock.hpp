#pragma once
// One writer per output path (docs/results_format.md §1): an exclusive advisory lock
// (flock(2)) on a hidden lock file beside the output, ".NAME.lock", taken by every writer
// of that path (the binaries, the sweep from its first check to its final file, Python's
// save and sweep) and held until the file is committed. A second process that wants the
// same path is refused at once with the holder's process id; inside one process the
// lock is shared (the sweep's final file is written under the lock its partial file
// took).

#include <filesystem>
#include <memory>

namespace quadsim {

class OutputLock {
 public:
  // Locks final_path for this process. Throws ResultsFileError "FILE is being written by
  // process PID" when another process holds it (PID read from the lock file), or naming
  // the lock file and the operating system's reason when it cannot be made. The folder
  // of final_path must exist.
  static OutputLock acquire(const std::filesystem::path& final_path);

  OutputLock() = default;
  bool held() const { return static_cast<bool>(held_); }
  // Gives up this holder's share; the lock file is removed with the last share.
  void release() { held_.reset(); }

  struct Held;

 private:
  explicit OutputLock(std::shared_ptr<Held> held) : held_(std::move(held)) {}
  std::shared_ptr<Held> held_;
};

}  // namespace quadsim
