#pragma once
// Where results may be written (docs/results_format.md §1): the rules every binary
// applies to its output paths before any work, the hidden temporary and probe names,
// the clean-up of temporaries left by processes that died, and the list of
// temporaries a signal handler removes.

#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>

#include "quadsim/io/hdf5_file.hpp"

namespace quadsim {

// Only a regular file is ever replaced, and only with overwrite: a symbolic link
// (dangling or not), a directory, a FIFO, a device or a socket at final_path is
// refused. The folder must exist and be writable, or (create_folders) be missing
// with its nearest existing ancestor a writable directory, so that
// create_output_folders can make it. Throws ResultsFileError naming the path and the
// reason; touches nothing but a probe file it removes at once.
void check_output_file(const std::filesystem::path& final_path, bool overwrite, bool create_folders);

// The output rule's last clause (docs/results_format.md §1): an output of a command is
// never one of its inputs (its configuration, its specification) nor another of its
// outputs. Compared by device and inode where both files exist (a hard link, a symbolic
// link or another spelling of the same file is the same file), by the absolute normal
// paths otherwise. Throws ResultsFileError "'OUT' is also the ROLE of this command ...".
struct PathRole {
  std::string_view role;  // "configuration", "specification", "results file", "--csv file"
  std::filesystem::path path;
};
void check_not_the_same(const PathRole& output, std::initializer_list<PathRole> others);

// A folder that will receive files (figures): an existing writable directory, or a
// missing one whose nearest existing ancestor is a writable directory.
void check_output_folder(const std::filesystem::path& folder);

// Creates the missing folders of final_path (ResultsFileError naming the folder).
void create_output_folders(const std::filesystem::path& final_path);

// ".NAME.KIND.PID.N" in the folder of final_path (KIND "tmp" or "probe").
std::string hidden_sibling_name(const std::filesystem::path& final_path, std::string_view kind, long pid,
                                unsigned counter);
std::filesystem::path folder_of(const std::filesystem::path& final_path);

// Removes the temporaries and probes of final_path (".NAME.tmp.PID.N",
// ".NAME.probe.PID.N", a summary table's ".NAME.sweep.PID.tmp") whose process PID no
// longer exists (a run killed by SIGKILL or
// a power cut). Files of live processes, and any other name, are left alone. Returns
// the number removed.
int remove_stale_temporaries(const std::filesystem::path& final_path);

// ---- temporaries to remove when a signal ends the process ----------------------

// Records path (the file need not exist yet) so that remove_registered_temporaries
// unlinks it. At most 32 paths of up to 4095 bytes at a time; beyond that the path is
// not recorded (remove_stale_temporaries removes it on a later run).
void register_temporary(const std::filesystem::path& path);
void unregister_temporary(const std::filesystem::path& path);
// Unlinks every recorded path. Async-signal-safe: only unlink(2) on static buffers.
void remove_registered_temporaries() noexcept;

}  // namespace quadsim
