#include "vmst/core/h5.h"

#include <algorithm>
#include <numeric>

namespace vmst::h5 {
namespace {

// HDF5 prints its error stack by default; vmst reports errors itself.
struct SilenceHdf5 {
  SilenceHdf5() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }
};
const SilenceHdf5 silence_hdf5;

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) throw Error("HDF5: " + what);
  return id;
}

void check_status(herr_t status, const std::string& what) {
  if (status < 0) throw Error("HDF5: " + what);
}

std::string join(const std::string& base, std::string_view name) {
  if (name.empty()) return base;
  if (name.front() == '/') return std::string(name);
  return base == "/" ? "/" + std::string(name) : base + "/" + std::string(name);
}

// Chunks of about 1 MiB along the slowest axis, whole along the others (good for slices).
std::vector<hsize_t> default_chunk(const std::vector<hsize_t>& dims, std::size_t element_size) {
  std::vector<hsize_t> chunk = dims;
  hsize_t row = element_size;
  for (std::size_t i = 1; i < dims.size(); ++i) row *= std::max<hsize_t>(dims[i], 1);
  chunk[0] = std::clamp<hsize_t>((1u << 20) / std::max<hsize_t>(row, 1), 1, std::max<hsize_t>(dims[0], 1));
  for (auto& c : chunk) c = std::max<hsize_t>(c, 1);
  return chunk;
}

Handle string_type(std::size_t length) {
  Handle type(check(H5Tcopy(H5T_C_S1), "copy string type"));
  check_status(H5Tset_size(type.id(), std::max<std::size_t>(length, 1)), "set string size");
  check_status(H5Tset_cset(type.id(), H5T_CSET_UTF8), "set string charset");
  return type;
}

std::string read_string_from(hid_t object, bool is_attribute, const std::string& where) {
  Handle type(check(is_attribute ? H5Aget_type(object) : H5Dget_type(object), "type of " + where));
  if (H5Tget_class(type.id()) != H5T_STRING) throw Error("HDF5: " + where + " is not a string");
  if (H5Tis_variable_str(type.id()) > 0) {
    char* buffer = nullptr;
    Handle memtype = Handle(check(H5Tcopy(H5T_C_S1), "copy type"));
    H5Tset_size(memtype.id(), H5T_VARIABLE);
    herr_t status = is_attribute ? H5Aread(object, memtype.id(), &buffer)
                                 : H5Dread(object, memtype.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, &buffer);
    check_status(status, "read " + where);
    std::string value = buffer ? buffer : "";
    H5free_memory(buffer);
    return value;
  }
  std::size_t size = H5Tget_size(type.id());
  std::string value(size, '\0');
  herr_t status = is_attribute ? H5Aread(object, type.id(), value.data())
                               : H5Dread(object, type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, value.data());
  check_status(status, "read " + where);
  value.resize(std::find(value.begin(), value.end(), '\0') - value.begin());
  return value;
}

void write_attribute(hid_t object, std::string_view name, hid_t type, hid_t space, const void* data,
                     const std::string& where) {
  std::string attribute(name);
  if (H5Aexists(object, attribute.c_str()) > 0) H5Adelete(object, attribute.c_str());
  Handle handle(check(H5Acreate2(object, attribute.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT),
                      "create attribute " + where));
  check_status(H5Awrite(handle.id(), type, data), "write attribute " + where);
}

}  // namespace

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    reset();
    id_ = other.id_;
    other.id_ = H5I_INVALID_HID;
  }
  return *this;
}

void Handle::reset() {
  if (id_ < 0) return;
  switch (H5Iget_type(id_)) {
    case H5I_FILE: H5Fclose(id_); break;
    case H5I_GROUP: H5Gclose(id_); break;
    case H5I_DATASET: H5Dclose(id_); break;
    case H5I_DATASPACE: H5Sclose(id_); break;
    case H5I_DATATYPE: H5Tclose(id_); break;
    case H5I_ATTR: H5Aclose(id_); break;
    case H5I_GENPROP_LST: H5Pclose(id_); break;
    default: break;
  }
  id_ = H5I_INVALID_HID;
}

template <> hid_t native_type<float>() { return H5T_NATIVE_FLOAT; }
template <> hid_t native_type<double>() { return H5T_NATIVE_DOUBLE; }
template <> hid_t native_type<std::int8_t>() { return H5T_NATIVE_INT8; }
template <> hid_t native_type<std::uint8_t>() { return H5T_NATIVE_UINT8; }
template <> hid_t native_type<std::int16_t>() { return H5T_NATIVE_INT16; }
template <> hid_t native_type<std::uint16_t>() { return H5T_NATIVE_UINT16; }
template <> hid_t native_type<std::int32_t>() { return H5T_NATIVE_INT32; }
template <> hid_t native_type<std::uint32_t>() { return H5T_NATIVE_UINT32; }
template <> hid_t native_type<std::int64_t>() { return H5T_NATIVE_INT64; }
template <> hid_t native_type<std::uint64_t>() { return H5T_NATIVE_UINT64; }

std::string Object::where(std::string_view name) const { return file_ + ":" + join(path_, name); }

bool Object::exists(std::string_view relative_path) const {
  // H5Lexists needs every parent to exist, so walk the path one link at a time.
  std::string path(relative_path);
  std::size_t pos = 0;
  while (pos <= path.size()) {
    std::size_t next = path.find('/', pos);
    if (next == std::string::npos) next = path.size();
    if (next > pos) {
      std::string prefix = path.substr(0, next);
      if (H5Lexists(id(), prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    }
    pos = next + 1;
  }
  return true;
}

Object Object::group(std::string_view relative_path) const {
  std::string path(relative_path);
  Handle handle(check(H5Gopen2(id(), path.c_str(), H5P_DEFAULT), "no group " + where(relative_path)));
  return Object(std::move(handle), file_, join(path_, relative_path));
}

Object Object::create_group(std::string_view relative_path) const {
  if (exists(relative_path)) return group(relative_path);
  std::string path(relative_path);
  Handle links(check(H5Pcreate(H5P_LINK_CREATE), "link property list"));
  H5Pset_create_intermediate_group(links.id(), 1);
  Handle handle(check(H5Gcreate2(id(), path.c_str(), links.id(), H5P_DEFAULT, H5P_DEFAULT),
                      "create group " + where(relative_path)));
  return Object(std::move(handle), file_, join(path_, relative_path));
}

void Object::link(std::string_view name, std::string_view target) const {
  Handle links(check(H5Pcreate(H5P_LINK_CREATE), "link property list"));
  H5Pset_create_intermediate_group(links.id(), 1);
  check_status(H5Lcreate_hard(id(), std::string(target).c_str(), id(), std::string(name).c_str(), links.id(),
                              H5P_DEFAULT),
               "link " + where(name) + " -> " + std::string(target));
}

Object Object::dataset(std::string_view relative_path) const {
  std::string path(relative_path);
  Handle handle(check(H5Dopen2(id(), path.c_str(), H5P_DEFAULT), "no dataset " + where(relative_path)));
  return Object(std::move(handle), file_, join(path_, relative_path));
}

std::vector<std::string> Object::children() const {
  std::vector<std::string> names;
  auto collect = [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
    static_cast<std::vector<std::string>*>(data)->emplace_back(name);
    return 0;
  };
  check_status(H5Literate(id(), H5_INDEX_NAME, H5_ITER_INC, nullptr, collect, &names),
               "list members of " + where());
  return names;
}

void Object::link_external(std::string_view name, std::string_view target_file,
                           std::string_view target_path) const {
  const std::string link(name), file(target_file), path(target_path);
  if (exists(name)) check_status(H5Ldelete(id(), link.c_str(), H5P_DEFAULT), "replace " + where(name));
  Handle links(check(H5Pcreate(H5P_LINK_CREATE), "link property list"));
  H5Pset_create_intermediate_group(links.id(), 1);
  check_status(H5Lcreate_external(file.c_str(), path.c_str(), id(), link.c_str(), links.id(), H5P_DEFAULT),
               "create external link " + where(name) + " -> " + file + ":" + path);
}

template <typename T>
Object Object::create_dataset(std::string_view name, std::vector<hsize_t> dims, const WriteOptions& options) const {
  const hsize_t count = std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<>());
  std::string path(name);
  if (exists(name)) check_status(H5Ldelete(id(), path.c_str(), H5P_DEFAULT), "replace " + where(name));

  Handle space(check(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), "dataspace"));
  Handle properties(check(H5Pcreate(H5P_DATASET_CREATE), "dataset property list"));
  std::vector<hsize_t> chunk = options.chunk;
  if (chunk.empty() && count * sizeof(T) >= (64u << 10)) chunk = default_chunk(dims, sizeof(T));
  if (!chunk.empty() && count > 0) {
    if (chunk.size() != dims.size()) throw Error("HDF5: " + where(name) + ": chunk rank differs from data rank");
    for (std::size_t i = 0; i < dims.size(); ++i) chunk[i] = std::clamp<hsize_t>(chunk[i], 1, std::max<hsize_t>(dims[i], 1));
    check_status(H5Pset_chunk(properties.id(), static_cast<int>(chunk.size()), chunk.data()), "set chunk");
    if (options.deflate_level > 0) {
      H5Pset_shuffle(properties.id());
      H5Pset_deflate(properties.id(), static_cast<unsigned>(options.deflate_level));
    }
  }
  Handle links(check(H5Pcreate(H5P_LINK_CREATE), "link property list"));
  H5Pset_create_intermediate_group(links.id(), 1);
  Handle dataset(check(H5Dcreate2(id(), path.c_str(), native_type<T>(), space.id(), links.id(), properties.id(),
                                  H5P_DEFAULT),
                       "create dataset " + where(name)));
  Object result(std::move(dataset), file_, join(path_, name));
  if (!options.units.empty()) result.set_attribute("units", options.units);
  return result;
}

template <typename T>
Object Object::write(std::string_view name, std::span<const T> values, std::vector<hsize_t> dims,
                     const WriteOptions& options) const {
  const hsize_t count = std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<>());
  if (count != values.size())
    throw Error("HDF5: " + where(name) + ": " + std::to_string(values.size()) + " values for shape of " +
                std::to_string(count));
  Object result = create_dataset<T>(name, std::move(dims), options);
  if (count > 0)
    check_status(H5Dwrite(result.id(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()),
                 "write " + where(name));
  return result;
}

namespace {

// The file space of `data` with the block (offset, count) selected, and a memory space of its
// size; checks rank, bounds and the number of values.
std::pair<Handle, Handle> block_spaces(hid_t data, const std::vector<hsize_t>& offset,
                                       const std::vector<hsize_t>& count, std::size_t values, const std::string& where) {
  Handle file_space(check(H5Dget_space(data), "dataspace of " + where));
  const int rank = H5Sget_simple_extent_ndims(file_space.id());
  if (rank < 0 || offset.size() != std::size_t(rank) || count.size() != std::size_t(rank))
    throw Error("HDF5: " + where + ": block rank differs from data rank");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(file_space.id(), dims.data(), nullptr);
  hsize_t total = 1;
  for (int i = 0; i < rank; ++i) {
    if (offset[i] + count[i] > dims[i]) throw Error("HDF5: " + where + ": block outside the dataset");
    total *= count[i];
  }
  if (total != values) throw Error("HDF5: " + where + ": " + std::to_string(values) + " values for a block of " +
                                   std::to_string(total));
  check_status(H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, offset.data(), nullptr, count.data(), nullptr),
               "select block of " + where);
  Handle memory_space(check(H5Screate_simple(rank, count.data(), nullptr), "memory dataspace"));
  return {std::move(file_space), std::move(memory_space)};
}

}  // namespace

template <typename T>
void Object::write_block(std::string_view name, const std::vector<hsize_t>& offset, const std::vector<hsize_t>& count,
                         std::span<const T> values) const {
  const Object data = dataset(name);
  const auto [file_space, memory_space] = block_spaces(data.id(), offset, count, values.size(), where(name));
  if (values.empty()) return;
  check_status(H5Dwrite(data.id(), native_type<T>(), memory_space.id(), file_space.id(), H5P_DEFAULT, values.data()),
               "write block of " + where(name));
}

template <typename T>
void Object::read_block(std::string_view name, const std::vector<hsize_t>& offset, const std::vector<hsize_t>& count,
                        std::span<T> values) const {
  const Object data = dataset(name);
  const auto [file_space, memory_space] = block_spaces(data.id(), offset, count, values.size(), where(name));
  if (values.empty()) return;
  check_status(H5Dread(data.id(), native_type<T>(), memory_space.id(), file_space.id(), H5P_DEFAULT, values.data()),
               "read block of " + where(name));
}

template <typename T>
Object Object::write_scalar(std::string_view name, T value, std::string_view units) const {
  WriteOptions options;
  options.units = std::string(units);
  return write<T>(name, std::span<const T>(&value, 1), {1}, options);
}

Object Object::write_string(std::string_view name, std::string_view value) const {
  std::string path(name);
  if (exists(name)) check_status(H5Ldelete(id(), path.c_str(), H5P_DEFAULT), "replace " + where(name));
  Handle type = string_type(value.size());
  Handle space(check(H5Screate(H5S_SCALAR), "scalar dataspace"));
  Handle links(check(H5Pcreate(H5P_LINK_CREATE), "link property list"));
  H5Pset_create_intermediate_group(links.id(), 1);
  Handle dataset(check(H5Dcreate2(id(), path.c_str(), type.id(), space.id(), links.id(), H5P_DEFAULT, H5P_DEFAULT),
                       "create dataset " + where(name)));
  std::string padded(value);
  padded.resize(std::max<std::size_t>(value.size(), 1), '\0');
  check_status(H5Dwrite(dataset.id(), type.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, padded.data()),
               "write " + where(name));
  return Object(std::move(dataset), file_, join(path_, name));
}

std::vector<hsize_t> Object::dims(std::string_view name) const {
  Object data = dataset(name);
  Handle space(check(H5Dget_space(data.id()), "dataspace of " + where(name)));
  int rank = H5Sget_simple_extent_ndims(space.id());
  std::vector<hsize_t> result(static_cast<std::size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space.id(), result.data(), nullptr);
  return result;
}

template <typename T>
Array<T> Object::read(std::string_view name) const {
  Array<T> result;
  result.dims = dims(name);
  const hsize_t count =
      std::accumulate(result.dims.begin(), result.dims.end(), hsize_t{1}, std::multiplies<>());
  result.data.resize(count);
  Object data = dataset(name);
  if (count > 0)
    check_status(H5Dread(data.id(), native_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, result.data.data()),
                 "read " + where(name) + " (wrong element type?)");
  return result;
}

template <typename T>
T Object::read_scalar(std::string_view name) const {
  Array<T> values = read<T>(name);
  if (values.size() != 1) throw Error("HDF5: " + where(name) + " is not a single value");
  return values.data[0];
}

std::string Object::read_string(std::string_view name) const {
  Object data = dataset(name);
  return read_string_from(data.id(), false, where(name));
}

void Object::set_attribute(std::string_view name, std::string_view value) const {
  Handle type = string_type(value.size());
  Handle space(check(H5Screate(H5S_SCALAR), "scalar dataspace"));
  std::string padded(value);
  padded.resize(std::max<std::size_t>(value.size(), 1), '\0');
  write_attribute(id(), name, type.id(), space.id(), padded.data(), where() + "@" + std::string(name));
}

void Object::set_attribute(std::string_view name, double value) const {
  Handle space(check(H5Screate(H5S_SCALAR), "scalar dataspace"));
  write_attribute(id(), name, H5T_NATIVE_DOUBLE, space.id(), &value, where() + "@" + std::string(name));
}

void Object::set_attribute(std::string_view name, std::int64_t value) const {
  Handle space(check(H5Screate(H5S_SCALAR), "scalar dataspace"));
  write_attribute(id(), name, H5T_NATIVE_INT64, space.id(), &value, where() + "@" + std::string(name));
}

void Object::set_attribute(std::string_view name, std::span<const double> values) const {
  hsize_t count = values.size();
  Handle space(check(H5Screate_simple(1, &count, nullptr), "dataspace"));
  write_attribute(id(), name, H5T_NATIVE_DOUBLE, space.id(), values.data(), where() + "@" + std::string(name));
}

bool Object::has_attribute(std::string_view name) const {
  return H5Aexists(id(), std::string(name).c_str()) > 0;
}

std::string Object::attribute_string(std::string_view name) const {
  std::string label = where() + "@" + std::string(name);
  Handle attribute(check(H5Aopen(id(), std::string(name).c_str(), H5P_DEFAULT), "no attribute " + label));
  return read_string_from(attribute.id(), true, label);
}

double Object::attribute_double(std::string_view name) const {
  std::string label = where() + "@" + std::string(name);
  Handle attribute(check(H5Aopen(id(), std::string(name).c_str(), H5P_DEFAULT), "no attribute " + label));
  double value = 0;
  check_status(H5Aread(attribute.id(), H5T_NATIVE_DOUBLE, &value), "read attribute " + label);
  return value;
}

std::int64_t Object::attribute_int(std::string_view name) const {
  std::string label = where() + "@" + std::string(name);
  Handle attribute(check(H5Aopen(id(), std::string(name).c_str(), H5P_DEFAULT), "no attribute " + label));
  std::int64_t value = 0;
  check_status(H5Aread(attribute.id(), H5T_NATIVE_INT64, &value), "read attribute " + label);
  return value;
}

namespace {
hid_t open_file(const std::string& file_name, Mode mode) {
  switch (mode) {
    case Mode::read_only: return H5Fopen(file_name.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    case Mode::read_write: return H5Fopen(file_name.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    case Mode::create_truncate: return H5Fcreate(file_name.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    case Mode::create_exclusive: return H5Fcreate(file_name.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT);
  }
  return H5I_INVALID_HID;
}
}  // namespace

File::File(const std::string& file_name, Mode mode)
    : Object(Handle(check(open_file(file_name, mode),
                          (mode == Mode::read_only || mode == Mode::read_write ? "cannot open " : "cannot create ") +
                              file_name + (mode == Mode::read_only || mode == Mode::read_write
                                               ? " (missing, or not an HDF5 file)"
                                               : ""))),
             file_name, "/") {}

void File::flush() const { check_status(H5Fflush(id(), H5F_SCOPE_GLOBAL), "flush " + file_); }

void File::close() {
  if (!handle_.is_valid()) return;
  // Flush first: with groups or datasets of this file still open, H5Fclose only schedules the
  // close, and its write errors would be lost.
  const herr_t flushed = H5Fflush(handle_.id(), H5F_SCOPE_GLOBAL);
  const herr_t closed = H5Fclose(handle_.release());  // released: never closed twice
  check_status(flushed < 0 ? flushed : closed, "write and close " + file_);
}

bool is_hdf5(const std::string& file_name) { return H5Fis_hdf5(file_name.c_str()) > 0; }

#define VMST_H5_INSTANTIATE(T)                                                                        \
  template Object Object::write<T>(std::string_view, std::span<const T>, std::vector<hsize_t>,         \
                                   const WriteOptions&) const;                                         \
  template Object Object::write_scalar<T>(std::string_view, T, std::string_view) const;               \
  template Object Object::create_dataset<T>(std::string_view, std::vector<hsize_t>, const WriteOptions&) const; \
  template void Object::write_block<T>(std::string_view, const std::vector<hsize_t>&,                  \
                                       const std::vector<hsize_t>&, std::span<const T>) const;          \
  template void Object::read_block<T>(std::string_view, const std::vector<hsize_t>&,                   \
                                      const std::vector<hsize_t>&, std::span<T>) const;                 \
  template Array<T> Object::read<T>(std::string_view) const;                                          \
  template T Object::read_scalar<T>(std::string_view) const;
VMST_H5_INSTANTIATE(float)
VMST_H5_INSTANTIATE(double)
VMST_H5_INSTANTIATE(std::int8_t)
VMST_H5_INSTANTIATE(std::uint8_t)
VMST_H5_INSTANTIATE(std::int16_t)
VMST_H5_INSTANTIATE(std::uint16_t)
VMST_H5_INSTANTIATE(std::int32_t)
VMST_H5_INSTANTIATE(std::uint32_t)
VMST_H5_INSTANTIATE(std::int64_t)
VMST_H5_INSTANTIATE(std::uint64_t)
#undef VMST_H5_INSTANTIATE

}  // namespace vmst::h5
