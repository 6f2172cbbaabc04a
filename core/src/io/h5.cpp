#include "io/h5.h"

#include <numeric>
#include <stdexcept>

#include "hydrosph/case.h"

namespace hydrosph::h5 {

namespace {

[[noreturn]] void input_error(const std::string& where, const std::string& what) {
  throw InputError(where + ": " + what);
}

void check(herr_t e, const std::string& what) {
  if (e < 0) throw std::runtime_error("HDF5: " + what);
}

Handle open_attr(hid_t loc, const std::string& name, const std::string& where) {
  Quiet q;
  if (H5Aexists(loc, name.c_str()) <= 0) input_error(where, "missing (required)");
  return Handle(H5Aopen(loc, name.c_str(), H5P_DEFAULT), H5Aclose);
}

size_t attr_size(hid_t a) {
  Handle sp(H5Aget_space(a), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(sp.id());
  return n < 0 ? 0 : size_t(n);
}

H5T_class_t attr_class(hid_t a) {
  Handle t(H5Aget_type(a), H5Tclose);
  return H5Tget_class(t.id());
}

}  // namespace

Handle open_file_read(const std::string& path) {
  Quiet q;
  const htri_t is = H5Fis_hdf5(path.c_str());
  if (is <= 0) input_error(path, "cannot be opened as an HDF5 file (missing, unreadable or not HDF5)");
  Handle f(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  if (!f) input_error(path, "cannot be opened as an HDF5 file");
  return f;
}

Handle create_file(const std::string& path) {
  Quiet q;
  Handle f(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  if (!f) throw ResourceError("cannot create " + path + " (is the folder writable?)");
  return f;
}

Handle open_file_rw(const std::string& path) {
  Quiet q;
  Handle f(H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  if (!f) throw std::runtime_error("cannot open " + path + " for writing");
  return f;
}

bool exists(hid_t loc, const std::string& path) {
  Quiet q;
  // check each component so that a missing parent is not an error
  size_t pos = 0;
  while (true) {
    pos = path.find('/', pos + 1);
    const std::string part = path.substr(0, pos);
    if (!part.empty() && part != "/" && H5Lexists(loc, part.c_str(), H5P_DEFAULT) <= 0) return false;
    if (pos == std::string::npos) return true;
  }
}

Handle open_group(hid_t loc, const std::string& path) {
  Handle g(H5Gopen2(loc, path.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g) throw std::runtime_error("HDF5: cannot open group " + path);
  return g;
}

Handle create_group(hid_t loc, const std::string& path) {
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.id(), 1);
  Handle g(H5Gcreate2(loc, path.c_str(), lcpl.id(), H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!g) throw std::runtime_error("HDF5: cannot create group " + path);
  return g;
}

bool has_attr(hid_t loc, const std::string& name) {
  Quiet q;
  return H5Aexists(loc, name.c_str()) > 0;
}

std::vector<std::string> attr_names(hid_t loc) {
  std::vector<std::string> out;
  hsize_t idx = 0;
  // H5Aiterate2 exists in every HDF5 from 1.8 on (H5Oget_info3 only from 1.12).
  H5Aiterate2(loc, H5_INDEX_NAME, H5_ITER_INC, &idx,
              [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
                static_cast<std::vector<std::string>*>(data)->emplace_back(name);
                return 0;
              },
              &out);
  return out;
}

std::vector<double> read_attr_doubles(hid_t loc, const std::string& name, size_t n,
                                      const std::string& where) {
  Handle a = open_attr(loc, name, where);
  const H5T_class_t c = attr_class(a.id());
  if (c != H5T_FLOAT && c != H5T_INTEGER) input_error(where, "expected a number");
  const size_t m = attr_size(a.id());
  if (m != n)
    input_error(where, "expected " + std::to_string(n) + " value(s), got " + std::to_string(m));
  std::vector<double> v(n);
  check(H5Aread(a.id(), H5T_NATIVE_DOUBLE, v.data()), "read " + where);
  return v;
}

double read_attr_double(hid_t loc, const std::string& name, const std::string& where) {
  return read_attr_doubles(loc, name, 1, where)[0];
}

std::vector<long long> read_attr_ints(hid_t loc, const std::string& name, size_t n,
                                      const std::string& where) {
  Handle a = open_attr(loc, name, where);
  if (attr_class(a.id()) != H5T_INTEGER) {
    // accept integral floats written by tools that do not distinguish (e.g. 2.0)
    const auto d = read_attr_doubles(loc, name, n, where);
    std::vector<long long> v(n);
    for (size_t i = 0; i < n; ++i) {
      if (d[i] != double((long long)d[i])) input_error(where, "expected an integer");
      v[i] = (long long)d[i];
    }
    return v;
  }
  const size_t m = attr_size(a.id());
  if (m != n)
    input_error(where, "expected " + std::to_string(n) + " value(s), got " + std::to_string(m));
  std::vector<long long> v(n);
  check(H5Aread(a.id(), H5T_NATIVE_LLONG, v.data()), "read " + where);
  return v;
}

long long read_attr_int(hid_t loc, const std::string& name, const std::string& where) {
  return read_attr_ints(loc, name, 1, where)[0];
}

std::string read_attr_string(hid_t loc, const std::string& name, const std::string& where) {
  Handle a = open_attr(loc, name, where);
  Handle t(H5Aget_type(a.id()), H5Tclose);
  if (H5Tget_class(t.id()) != H5T_STRING) input_error(where, "expected a string");
  if (H5Tis_variable_str(t.id()) > 0) {
    Handle mt(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mt.id(), H5T_VARIABLE);
    H5Tset_cset(mt.id(), H5Tget_cset(t.id()));
    char* s = nullptr;
    check(H5Aread(a.id(), mt.id(), &s), "read " + where);
    std::string out = s ? s : "";
    H5free_memory(s);
    return out;
  }
  const size_t sz = H5Tget_size(t.id());
  std::string buf(sz, '\0');
  check(H5Aread(a.id(), t.id(), buf.data()), "read " + where);
  const auto z = buf.find('\0');
  if (z != std::string::npos) buf.resize(z);
  while (!buf.empty() && buf.back() == ' ') buf.pop_back();
  return buf;
}

std::vector<hsize_t> dataset_shape(hid_t loc, const std::string& path, const std::string& where) {
  if (!exists(loc, path)) input_error(where, "missing dataset " + path + " (required)");
  Handle d(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (!d) input_error(where, path + " is not a dataset");
  Handle sp(H5Dget_space(d.id()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(sp.id());
  std::vector<hsize_t> dims(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(sp.id(), dims.data(), nullptr);
  return dims;
}

H5T_class_t dataset_class(hid_t loc, const std::string& path) {
  Handle d(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), H5Dclose);
  Handle t(H5Dget_type(d.id()), H5Tclose);
  return H5Tget_class(t.id());
}

template <class T>
static std::vector<T> read_numeric(hid_t loc, const std::string& path, const std::string& where,
                                   hid_t mem) {
  const auto dims = dataset_shape(loc, path, where);
  const size_t n = std::accumulate(dims.begin(), dims.end(), size_t(1), std::multiplies<size_t>());
  const H5T_class_t c = dataset_class(loc, path);
  if (c != H5T_FLOAT && c != H5T_INTEGER) input_error(where, "expected a numeric dataset");
  std::vector<T> v(n);
  Handle d(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), H5Dclose);
  if (n) check(H5Dread(d.id(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read " + where);
  return v;
}

std::vector<double> read_doubles(hid_t loc, const std::string& path, const std::string& where) {
  return read_numeric<double>(loc, path, where, H5T_NATIVE_DOUBLE);
}

std::vector<long long> read_ints(hid_t loc, const std::string& path, const std::string& where) {
  if (exists(loc, path) && dataset_class(loc, path) != H5T_INTEGER)
    input_error(where, "expected an integer dataset");
  return read_numeric<long long>(loc, path, where, H5T_NATIVE_LLONG);
}

std::vector<std::string> read_strings(hid_t loc, const std::string& path, const std::string& where) {
  const auto dims = dataset_shape(loc, path, where);
  if (dims.size() != 1) input_error(where, "expected a 1-D array of strings");
  Handle d(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), H5Dclose);
  Handle t(H5Dget_type(d.id()), H5Tclose);
  if (H5Tget_class(t.id()) != H5T_STRING) input_error(where, "expected strings");
  const size_t n = dims[0];
  std::vector<std::string> out(n);
  if (!n) return out;
  if (H5Tis_variable_str(t.id()) > 0) {
    Handle mt(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(mt.id(), H5T_VARIABLE);
    H5Tset_cset(mt.id(), H5Tget_cset(t.id()));
    std::vector<char*> p(n, nullptr);
    check(H5Dread(d.id(), mt.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()), "read " + where);
    for (size_t i = 0; i < n; ++i) out[i] = p[i] ? p[i] : "";
    Handle sp(H5Dget_space(d.id()), H5Sclose);
#if H5_VERSION_GE(1, 12, 0)
    H5Treclaim(mt.id(), sp.id(), H5P_DEFAULT, p.data());
#else
    H5Dvlen_reclaim(mt.id(), sp.id(), H5P_DEFAULT, p.data());
#endif
  } else {
    const size_t sz = H5Tget_size(t.id());
    std::vector<char> buf(n * sz);
    check(H5Dread(d.id(), t.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()), "read " + where);
    for (size_t i = 0; i < n; ++i) {
      std::string s(buf.data() + i * sz, sz);
      const auto z = s.find('\0');
      if (z != std::string::npos) s.resize(z);
      while (!s.empty() && s.back() == ' ') s.pop_back();
      out[i] = s;
    }
  }
  return out;
}

void write_attr(hid_t loc, const std::string& name, const double* v, size_t n) {
  const hsize_t dim = n;
  Handle sp(n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &dim, nullptr), H5Sclose);
  if (has_attr(loc, name)) H5Adelete(loc, name.c_str());  // rewritten on restart
  Handle a(H5Acreate2(loc, name.c_str(), H5T_IEEE_F64LE, sp.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  check(H5Awrite(a.id(), H5T_NATIVE_DOUBLE, v), "write attribute " + name);
}
void write_attr(hid_t loc, const std::string& name, const long long* v, size_t n) {
  const hsize_t dim = n;
  Handle sp(n == 1 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &dim, nullptr), H5Sclose);
  if (has_attr(loc, name)) H5Adelete(loc, name.c_str());  // rewritten on restart
  Handle a(H5Acreate2(loc, name.c_str(), H5T_STD_I64LE, sp.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  check(H5Awrite(a.id(), H5T_NATIVE_LLONG, v), "write attribute " + name);
}
void write_attr(hid_t loc, const std::string& name, double v) { write_attr(loc, name, &v, 1); }
void write_attr(hid_t loc, const std::string& name, long long v) { write_attr(loc, name, &v, 1); }
void write_attr(hid_t loc, const std::string& name, const std::string& v) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.id(), H5T_VARIABLE);
  H5Tset_cset(t.id(), H5T_CSET_UTF8);
  Handle sp(H5Screate(H5S_SCALAR), H5Sclose);
  if (has_attr(loc, name)) H5Adelete(loc, name.c_str());
  Handle a(H5Acreate2(loc, name.c_str(), t.id(), sp.id(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const char* s = v.c_str();
  check(H5Awrite(a.id(), t.id(), &s), "write attribute " + name);
}

void write_dataset(hid_t loc, const std::string& path, hid_t dtype, const void* data,
                   const std::vector<hsize_t>& shape, const char* units, const char* long_name) {
  Handle sp(H5Screate_simple(int(shape.size()), shape.data(), nullptr), H5Sclose);
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.id(), 1);
  Handle d(H5Dcreate2(loc, path.c_str(), dtype, sp.id(), lcpl.id(), H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  if (!d) throw std::runtime_error("HDF5: cannot create dataset " + path);
  size_t n = 1;
  for (auto s : shape) n *= s;
  if (n) check(H5Dwrite(d.id(), dtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write " + path);
  if (units) write_attr(d.id(), "units", std::string(units));
  if (long_name) write_attr(d.id(), "long_name", std::string(long_name));
}

void write_strings(hid_t loc, const std::string& path, const std::vector<std::string>& v) {
  Handle t(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(t.id(), H5T_VARIABLE);
  H5Tset_cset(t.id(), H5T_CSET_UTF8);
  const hsize_t n = v.size();
  Handle sp(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.id(), 1);
  Handle d(H5Dcreate2(loc, path.c_str(), t.id(), sp.id(), lcpl.id(), H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  std::vector<const char*> p;
  for (const auto& s : v) p.push_back(s.c_str());
  if (n) check(H5Dwrite(d.id(), t.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, p.data()), "write " + path);
}

void create_series(hid_t loc, const std::string& path, hid_t dtype,
                   const std::vector<hsize_t>& row_shape, const char* units, const char* long_name) {
  std::vector<hsize_t> dims{0}, maxd{H5S_UNLIMITED}, chunk{256};
  size_t row = 1;
  for (auto s : row_shape) {
    dims.push_back(s);
    maxd.push_back(s);
    chunk.push_back(s ? s : 1);
    row *= s ? s : 1;
  }
  // about 64 KiB chunks
  chunk[0] = std::max<hsize_t>(1, std::min<hsize_t>(4096, (65536 / 8) / std::max<size_t>(row, 1)));
  Handle sp(H5Screate_simple(int(dims.size()), dims.data(), maxd.data()), H5Sclose);
  Handle dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  H5Pset_chunk(dcpl.id(), int(chunk.size()), chunk.data());
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.id(), 1);
  Handle d(H5Dcreate2(loc, path.c_str(), dtype, sp.id(), lcpl.id(), dcpl.id(), H5P_DEFAULT), H5Dclose);
  if (!d) throw std::runtime_error("HDF5: cannot create series " + path);
  if (units) write_attr(d.id(), "units", std::string(units));
  if (long_name) write_attr(d.id(), "long_name", std::string(long_name));
}

void append_row(hid_t loc, const std::string& path, hid_t dtype, const void* row) {
  Handle d(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), H5Dclose);
  Handle sp(H5Dget_space(d.id()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(sp.id());
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(sp.id(), dims.data(), nullptr);
  std::vector<hsize_t> start(rank, 0), count(dims);
  start[0] = dims[0];
  count[0] = 1;
  dims[0] += 1;
  check(H5Dset_extent(d.id(), dims.data()), "extend " + path);
  Handle fs(H5Dget_space(d.id()), H5Sclose);
  H5Sselect_hyperslab(fs.id(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr);
  Handle ms(H5Screate_simple(rank, count.data(), nullptr), H5Sclose);
  check(H5Dwrite(d.id(), dtype, ms.id(), fs.id(), H5P_DEFAULT, row), "append " + path);
}

void truncate_rows(hid_t loc, const std::string& path, hsize_t rows) {
  Handle d(H5Dopen2(loc, path.c_str(), H5P_DEFAULT), H5Dclose);
  Handle sp(H5Dget_space(d.id()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(sp.id());
  std::vector<hsize_t> dims(rank);
  H5Sget_simple_extent_dims(sp.id(), dims.data(), nullptr);
  dims[0] = std::min(dims[0], rows);
  check(H5Dset_extent(d.id(), dims.data()), "truncate " + path);
}

}  // namespace hydrosph::h5
