#pragma once
// Internal to io/'s .cpp files (the only code that includes HDF5): an HDF5 identifier
// owned by a handle and closed by `Close` when the handle goes out of scope.

#include <hdf5.h>

#include <filesystem>
#include <string>
#include <utility>

namespace quadsim::hdf5 {

// The root cause on HDF5's error stack, as ": REASON" for a message (empty when there is
// none), and the stack cleared: the operating system's message when a system call failed
// (a full disk, a file size limit), else the innermost description.
std::string error_detail();

// Opens a file that is still marked as written in SWMR mode (a sweep's partial file whose
// writer runs or was killed) for SWMR reading, with kSwmrMetadataReadAttempts attempts at
// each metadata read: enough for a reader racing a live writer (HDF5 retries a checksum
// that does not match with doubling sleeps from 1 ms, half a second in all), where
// HDF5's default of 100 retries a damaged file for minutes. Returns the identifier, < 0 on
// failure.
constexpr unsigned kSwmrMetadataReadAttempts = 10;
hid_t open_swmr_read(const std::filesystem::path& file);

template <herr_t (*Close)(hid_t)>
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  Handle(Handle&& other) noexcept : id_(std::exchange(other.id_, H5I_INVALID_HID)) {}
  Handle& operator=(Handle&& other) noexcept {
    if (this != &other) {
      reset();
      id_ = std::exchange(other.id_, H5I_INVALID_HID);
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  hid_t release() { return std::exchange(id_, H5I_INVALID_HID); }
  void reset() {
    if (id_ >= 0) Close(id_);
    id_ = H5I_INVALID_HID;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

using FileHandle = Handle<H5Fclose>;
using GroupHandle = Handle<H5Gclose>;
using ObjectHandle = Handle<H5Oclose>;
using DataspaceHandle = Handle<H5Sclose>;
using DatasetHandle = Handle<H5Dclose>;
using AttributeHandle = Handle<H5Aclose>;
using PropListHandle = Handle<H5Pclose>;
using TypeHandle = Handle<H5Tclose>;

}  // namespace quadsim::hdf5
