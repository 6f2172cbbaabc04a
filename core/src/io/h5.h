// Thin RAII layer over the HDF5 C API, with typed reads that name the object on error.
#pragma once

#include <hdf5.h>

#include <string>
#include <vector>

namespace hydrosph::h5 {

class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle& operator=(Handle&& o) noexcept {
    reset();
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
    return *this;
  }
  ~Handle() { reset(); }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }
  hid_t id() const { return id_; }
  explicit operator bool() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

// Silences HDF5's own error stack printing while alive (we report errors ourselves).
struct Quiet {
  H5E_auto2_t func = nullptr;
  void* data = nullptr;
  Quiet() {
    H5Eget_auto2(H5E_DEFAULT, &func, &data);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~Quiet() { H5Eset_auto2(H5E_DEFAULT, func, data); }
};

Handle open_file_read(const std::string& path);
Handle create_file(const std::string& path);
Handle open_file_rw(const std::string& path);
bool exists(hid_t loc, const std::string& path);
Handle open_group(hid_t loc, const std::string& path);
Handle create_group(hid_t loc, const std::string& path);
bool has_attr(hid_t loc, const std::string& name);
std::vector<std::string> attr_names(hid_t loc);

// Reads; `where` names the object for messages ("case.h5: /config attribute 'c0'").
double read_attr_double(hid_t loc, const std::string& name, const std::string& where);
long long read_attr_int(hid_t loc, const std::string& name, const std::string& where);
std::string read_attr_string(hid_t loc, const std::string& name, const std::string& where);
std::vector<double> read_attr_doubles(hid_t loc, const std::string& name, size_t n,
                                      const std::string& where);
std::vector<long long> read_attr_ints(hid_t loc, const std::string& name, size_t n,
                                      const std::string& where);

// Dataset shape; throws naming `where` if absent.
std::vector<hsize_t> dataset_shape(hid_t loc, const std::string& path, const std::string& where);
std::vector<double> read_doubles(hid_t loc, const std::string& path, const std::string& where);
std::vector<long long> read_ints(hid_t loc, const std::string& path, const std::string& where);
std::vector<std::string> read_strings(hid_t loc, const std::string& path, const std::string& where);
// Class of a dataset's element type (H5T_FLOAT, H5T_INTEGER, H5T_STRING).
H5T_class_t dataset_class(hid_t loc, const std::string& path);

// Writes.
void write_attr(hid_t loc, const std::string& name, double v);
void write_attr(hid_t loc, const std::string& name, long long v);
void write_attr(hid_t loc, const std::string& name, const std::string& v);
void write_attr(hid_t loc, const std::string& name, const double* v, size_t n);
void write_attr(hid_t loc, const std::string& name, const long long* v, size_t n);

// A fixed-shape dataset from a contiguous buffer. dtype: H5T_NATIVE_*.
void write_dataset(hid_t loc, const std::string& path, hid_t dtype, const void* data,
                   const std::vector<hsize_t>& shape, const char* units = nullptr,
                   const char* long_name = nullptr);
void write_strings(hid_t loc, const std::string& path, const std::vector<std::string>& v);

// Dataset extendable along its first axis (time series), chunked.
void create_series(hid_t loc, const std::string& path, hid_t dtype,
                   const std::vector<hsize_t>& row_shape, const char* units, const char* long_name);
void append_row(hid_t loc, const std::string& path, hid_t dtype, const void* row);
void truncate_rows(hid_t loc, const std::string& path, hsize_t rows);

}  // namespace hydrosph::h5
