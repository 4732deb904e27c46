#pragma once
// Thin RAII layer over the HDF5 1.10 C API for the run file (layout in docs/runs.md, "Run file
// layout"): handles that close themselves, typed attributes, whole datasets, and datasets that
// grow along their first dimension (time series, snapshots). Errors throw chute::RunError on
// writing and chute::InputError on reading (a damaged or foreign file is bad input).
#include <hdf5.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace chute::dem::h5 {

/// An owned hid_t, closed by its own function (H5Fclose, H5Gclose, ...).
class Handle {
public:
  Handle() = default;
  Handle(hid_t id, herr_t (*closer)(hid_t)) noexcept : id_(id), closer_(closer) {}
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), closer_(o.closer_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, -1);
      closer_ = o.closer_;
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle() { reset(); }
  void reset() noexcept {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = -1;
  }
  hid_t id() const noexcept { return id_; }
  explicit operator bool() const noexcept { return id_ >= 0; }

private:
  hid_t id_ = -1;
  herr_t (*closer_)(hid_t) = nullptr;
};

/// Silences HDF5's automatic error-stack printing for its scope (we report our own messages).
class Quiet {
public:
  Quiet() noexcept;
  ~Quiet();
  Quiet(const Quiet&) = delete;
  Quiet& operator=(const Quiet&) = delete;

private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

Handle create_file(const std::string& path);                // truncates
Handle open_file(const std::string& path, bool writable);   // throws InputError
Handle create_group(hid_t parent, const std::string& name); // also intermediate groups
Handle open_group(hid_t parent, const std::string& name);   // throws InputError
bool exists(hid_t parent, const std::string& path);         // every link on the path

// Attributes (replaced when present).
void attr(hid_t obj, const char* name, double v);
void attr(hid_t obj, const char* name, long long v);
void attr(hid_t obj, const char* name, const std::string& s);
void attr(hid_t obj, const char* name, const std::vector<double>& v);
void attr(hid_t obj, const char* name, const std::vector<std::string>& v);
inline void attr(hid_t obj, const char* name, const char* s) {
  attr(obj, name, std::string(s));
}
inline void attr(hid_t obj, const char* name, int v) {
  attr(obj, name, static_cast<long long>(v));
}
inline void attr(hid_t obj, const char* name, std::uint64_t v) {
  attr(obj, name, static_cast<long long>(v));
}
inline void attr(hid_t obj, const char* name, bool v) {
  attr(obj, name, static_cast<long long>(v));
}
// Reading an attribute: false when absent; InputError naming the file, the attribute, what it
// holds and what was expected when it is not one value of the kind (a number, an integer or a
// float holding one, a string), or cannot be read.
bool read_attr(hid_t obj, const char* name, double& v);
bool read_attr(hid_t obj, const char* name, long long& v);
bool read_attr(hid_t obj, const char* name, std::string& s);

/// Map from C++ element types to HDF5 native types.
template <class T>
hid_t native_type();

/// Writes a whole dataset of shape `dims` (row-major); zero-sized shapes are allowed.
template <class T>
void write(hid_t parent, const std::string& name, const T* data, const std::vector<hsize_t>& dims);
template <class T>
void write(hid_t parent, const std::string& name, const std::vector<T>& v) {
  write(parent, name, v.data(), {static_cast<hsize_t>(v.size())});
}
/// A scalar string dataset (the scene's TOML text).
void write_text(hid_t parent, const std::string& name, const std::string& text);
std::string read_text(hid_t parent, const std::string& name);

/// Throws InputError ("`what` would take N bytes, more than the file ... can hold") when `count`
/// elements of `element_bytes` cannot be in the file of `obj` (a dataset, attribute or group):
/// the bound on any allocation a damaged shape asks for. Compressed datasets may hold 1024x.
void check_fits_in_file(hid_t obj, hsize_t count, hsize_t element_bytes, const std::string& what);

/// Reads a whole dataset; `dims` receives its shape. Throws InputError naming the file and the
/// dataset when it is absent, not numbers (integers for an integer T), not of rank `rank`
/// (when rank >= 0), or larger than the file can hold.
template <class T>
std::vector<T> read(hid_t parent, const std::string& name, std::vector<hsize_t>* dims = nullptr,
                    int rank = -1);

/// Appends `rows` rows of shape `row_dims` to a dataset growing along its first dimension,
/// creating it (chunked, unlimited) when absent.
template <class T>
void append(hid_t parent, const std::string& name, const T* data, std::size_t rows,
            const std::vector<hsize_t>& row_dims);

} // namespace chute::dem::h5
