// Thin RAII layer over the HDF5 C API: files, groups, datasets with a `units` attribute,
// chunked and compressed writes, attributes. Every failure throws h5::Error naming the file
// and the object, so callers never see HDF5's own error stack.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace vmst::h5 {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Owns one HDF5 identifier; closes it with the matching H5*close.
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  Handle(Handle&& other) noexcept : id_(other.id_) { other.id_ = H5I_INVALID_HID; }
  Handle& operator=(Handle&& other) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }

  hid_t id() const { return id_; }
  bool is_valid() const { return id_ >= 0; }
  void reset();  // closes the identifier now
  hid_t release() {  // gives up ownership without closing
    hid_t id = id_;
    id_ = H5I_INVALID_HID;
    return id;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

// Element types that map onto native HDF5 types.
template <typename T>
hid_t native_type();

struct WriteOptions {
  std::string units;               // stored as attribute `units`; empty: none
  std::vector<hsize_t> chunk;      // empty: contiguous (small data) or automatic for >= 64 KiB
  int deflate_level = 4;           // 0: no compression; only applies to chunked data
};

template <typename T>
struct Array {
  std::vector<T> data;
  std::vector<hsize_t> dims;
  std::size_t size() const { return data.size(); }
};

// A group or a file: a place that holds datasets, groups and attributes.
class Object {
 public:
  Object(Handle handle, std::string file, std::string path)
      : handle_(std::move(handle)), file_(std::move(file)), path_(std::move(path)) {}

  const std::string& path() const { return path_; }
  const std::string& file_name() const { return file_; }
  hid_t id() const { return handle_.id(); }

  bool exists(std::string_view relative_path) const;
  Object group(std::string_view relative_path) const;         // opens an existing group
  Object create_group(std::string_view relative_path) const;  // creates missing parents too
  Object dataset(std::string_view relative_path) const;       // opens a dataset (for attributes)
  std::vector<std::string> children() const;                  // names of direct members
  // A link `name` to object `target_path` in another file (a path relative to this file's
  // directory resolves there); readers follow it like a group, h5py and HDFView included.
  void link_external(std::string_view name, std::string_view target_file, std::string_view target_path) const;
  // A hard link `name` here to the existing object at `target` (absolute, or relative to this
  // object), e.g. NeXus NXdata entries that point at the detector's data.
  void link(std::string_view name, std::string_view target) const;

  template <typename T>
  Object write(std::string_view name, std::span<const T> values, std::vector<hsize_t> dims,
               const WriteOptions& options = {}) const;
  template <typename T>
  Object write(std::string_view name, const std::vector<T>& values, const WriteOptions& options = {}) const {
    return write<T>(name, std::span<const T>(values), {values.size()}, options);
  }
  // An empty dataset of shape `dims` (chunked and compressed as `options` say) to be filled
  // block by block with write_block; e.g. frames written as they are acquired.
  template <typename T>
  Object create_dataset(std::string_view name, std::vector<hsize_t> dims, const WriteOptions& options = {}) const;
  // The block of shape `count` at `offset` of an existing dataset, values in row-major order.
  template <typename T>
  void write_block(std::string_view name, const std::vector<hsize_t>& offset, const std::vector<hsize_t>& count,
                   std::span<const T> values) const;
  template <typename T>
  void read_block(std::string_view name, const std::vector<hsize_t>& offset, const std::vector<hsize_t>& count,
                  std::span<T> values) const;
  template <typename T>
  Object write_scalar(std::string_view name, T value, std::string_view units = {}) const;
  Object write_string(std::string_view name, std::string_view value) const;

  template <typename T>
  Array<T> read(std::string_view name) const;
  template <typename T>
  T read_scalar(std::string_view name) const;
  std::string read_string(std::string_view name) const;
  std::vector<hsize_t> dims(std::string_view name) const;

  // Attributes on this object. Overwrites an existing attribute of the same name.
  void set_attribute(std::string_view name, std::string_view value) const;
  void set_attribute(std::string_view name, const char* value) const { set_attribute(name, std::string_view(value)); }
  void set_attribute(std::string_view name, double value) const;
  void set_attribute(std::string_view name, std::int64_t value) const;
  void set_attribute(std::string_view name, std::span<const double> values) const;
  bool has_attribute(std::string_view name) const;
  std::string attribute_string(std::string_view name) const;
  double attribute_double(std::string_view name) const;
  std::int64_t attribute_int(std::string_view name) const;

 protected:
  std::string where(std::string_view name = {}) const;  // "file:/path/name" for messages

  Handle handle_;
  std::string file_;
  std::string path_;
};

enum class Mode { read_only, read_write, create_truncate, create_exclusive };

class File : public Object {
 public:
  File(const std::string& file_name, Mode mode);
  void flush() const;  // pushes everything written so far to disk
  // Closes now and reports a failure (a full disk often shows only here); the destructor
  // closes silently.
  void close();
};

// True if the path is an HDF5 file (by signature), without throwing.
bool is_hdf5(const std::string& file_name);

}  // namespace vmst::h5
