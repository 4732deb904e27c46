#pragma once
// Small HDF5 helpers of the diagnostics (datasets of doubles, attributes, groups). Errors at
// I/O throw chute::RunError / InputError naming the object.
#include <hdf5.h>

#include <string>
#include <vector>

namespace chute::dem::diag::h5 {

/// Owns an HDF5 id and closes it with the matching H5?close.
class Handle {
public:
  Handle(hid_t id, herr_t (*closer)(hid_t)) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), closer_(o.closer_) { o.id_ = -1; }
  Handle& operator=(Handle&&) = delete;
  ~Handle() {
    if (id_ >= 0) closer_(id_);
  }
  hid_t get() const noexcept { return id_; }
  explicit operator bool() const noexcept { return id_ >= 0; }

private:
  hid_t id_;
  herr_t (*closer_)(hid_t);
};

bool exists(hid_t parent, const std::string& name);
/// Creates `name` under `parent`, replacing an existing link of that name.
Handle fresh_group(hid_t parent, const std::string& name);
Handle open_group(hid_t parent, const std::string& name); // throws InputError when absent

/// 1-D (rows = 0) or 2-D (rows x cols, row-major) dataset of doubles; 2-D ones are chunked
/// and deflated when the filter is available.
void write(hid_t parent, const std::string& name, const std::vector<double>& v,
           std::size_t rows = 0, std::size_t cols = 0);
/// A 1-D dataset of doubles stored as float32 when every value is a float32 (lossless; read()
/// gives the same doubles back), shuffled and deflated at `deflate` (0: contiguous); otherwise
/// as write() does.
void write_compact(hid_t parent, const std::string& name, const std::vector<double>& v,
                   int deflate);
std::vector<double> read(hid_t parent, const std::string& name);
/// Names of the links in a group.
std::vector<std::string> list(hid_t group);

void attr(hid_t obj, const std::string& name, double v);
void attr(hid_t obj, const std::string& name, long long v);
void attr(hid_t obj, const std::string& name, const std::string& v);
double attr_double(hid_t obj, const std::string& name);
long long attr_ll(hid_t obj, const std::string& name);

} // namespace chute::dem::diag::h5
