// The 7.3 file's writer: a dataset per variable, appended a recorder chunk at a time
// (H5Dwrite_chunk), and what is left to close after a failed write.
#include <fcntl.h>
#include <fmt/format.h>
#include <hdf5.h>
#include <matio.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "mat_impl.hpp"

namespace suspftc {

using namespace mat_io;  // the HDF5 lock

[[noreturn]] void MatRecorder::Impl::broke(std::string_view what) {
  broken = true;
  rows = written;
  failure = fmt::format("write to record file {} failed: {}", path, what);
  void* handle = nullptr;
  if (hdf5_file >= 0 && H5Fget_vfd_handle(hdf5_file, H5P_DEFAULT, &handle) >= 0 && handle) {
    const int fd = *static_cast<int*>(handle);
    const int sink = ::memfd_create("suspftc-record-failed", MFD_CLOEXEC);
    if (sink >= 0) {
      ::dup3(sink, fd, O_CLOEXEC);
      ::close(sink);
    }
  }
  throw std::runtime_error(*failure);
}

template <typename T>
void MatRecorder::Impl::create(Column<T>& c) {
  const hsize_t cols = static_cast<hsize_t>(c.cols);
  const hsize_t dims[2] = {cols, 0}, max_dims[2] = {cols, H5S_UNLIMITED};
  const hsize_t chunk[2] = {cols, chunk_rows};
  const hid_t space = H5Screate_simple(2, dims, max_dims);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 2, chunk);
  c.dataset = H5Dcreate2(hdf5_file, c.name, h5_type(c), space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Pclose(dcpl);
  H5Sclose(space);
  if (c.dataset < 0) broke(fmt::format("variable {}: cannot create its dataset", c.name));
  const char* cls = matlab_class(c);
  const hid_t text = H5Tcopy(H5T_C_S1);
  H5Tset_size(text, std::strlen(cls));
  const hid_t scalar = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(c.dataset, "MATLAB_class", text, scalar, H5P_DEFAULT, H5P_DEFAULT);
  const herr_t wrote = attr < 0 ? -1 : H5Awrite(attr, text, cls);
  if (attr >= 0) H5Aclose(attr);
  H5Sclose(scalar);
  H5Tclose(text);
  if (wrote < 0) broke(fmt::format("variable {}: cannot write its MATLAB_class", c.name));
}

template <typename T>
void MatRecorder::Impl::append(Column<T>& c, std::size_t n) {
  if (c.dataset < 0) create(c);
  const hsize_t cols = static_cast<hsize_t>(c.cols);
  const hsize_t size[2] = {cols, written + n};
  if (H5Dset_extent(c.dataset, size) < 0)
    broke(fmt::format("variable {}: growing it to {} rows{}", c.name, written + n,
                      errno != 0 ? fmt::format(" ({})", std::strerror(errno)) : ""));
  herr_t wrote = 0;
  if (n == chunk_rows && written % chunk_rows == 0) {
    // The buffer is the chunk: element (row i, column j) at j * chunk_rows + i.
    const hsize_t offset[2] = {0, written};
    wrote = H5Dwrite_chunk(c.dataset, H5P_DEFAULT, 0, offset, n * cols * sizeof(T), c.data.data());
  } else {
    // A short chunk (flush, close) or the rest of the HDF5 chunk one began: the first n
    // rows of the buffer to rows written.. of the file.
    const hsize_t buffer[2] = {cols, chunk_rows}, zero[2] = {0, 0}, count[2] = {cols, n};
    const hsize_t start[2] = {0, written};
    const hid_t memory = H5Screate_simple(2, buffer, nullptr);
    H5Sselect_hyperslab(memory, H5S_SELECT_SET, zero, nullptr, count, nullptr);
    const hid_t file = H5Dget_space(c.dataset);
    H5Sselect_hyperslab(file, H5S_SELECT_SET, start, nullptr, count, nullptr);
    wrote = H5Dwrite(c.dataset, h5_type(c), memory, file, H5P_DEFAULT, c.data.data());
    H5Sclose(file);
    H5Sclose(memory);
  }
  if (wrote < 0)
    broke(fmt::format("variable {}: appending {} rows after row {}{}", c.name, n, written,
                      errno != 0 ? fmt::format(" ({})", std::strerror(errno)) : ""));
}

void MatRecorder::Impl::close_datasets() {
  auto close = [](auto& c) {
    if (c.dataset >= 0) H5Dclose(std::exchange(c.dataset, -1));
  };
  close(step);
  for (auto& c : reals) close(c);
  for (auto& c : codes) close(c);
}

hid_t MatRecorder::Impl::open_hdf5_file(const std::string& name) {
  const ssize_t count = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_FILE);
  if (count <= 0) return -1;
  std::vector<hid_t> ids(static_cast<std::size_t>(count));
  const ssize_t got = H5Fget_obj_ids(H5F_OBJ_ALL, H5F_OBJ_FILE, ids.size(), ids.data());
  for (ssize_t i = 0; i < got; ++i) {
    std::string file(1024, '\0');
    const ssize_t length = H5Fget_name(ids[static_cast<std::size_t>(i)], file.data(), file.size());
    if (length > 0 && file.compare(0, static_cast<std::size_t>(length), name) == 0 &&
        static_cast<std::size_t>(length) == name.size())
      return ids[static_cast<std::size_t>(i)];
  }
  return -1;
}

void MatRecorder::Impl::append_pending(std::size_t n) {
  // The disk about to be full (or the process's file size limit): the recording stops
  // while the file can still be completed. HDF5 meeting a full disk itself leaves a file
  // that no reader opens ("truncated file": its superblock written, its data not).
  if (reserve_bytes > 0) {
    const std::uint64_t room = room_left();
    const std::uint64_t need = n * row_bytes() + reserve_bytes;
    if (room < need) {
      rows = written;
      stop(
          fmt::format("its file system is almost full ({} bytes left, the next chunk and the "
                      "file's end need {})",
                      room, need));
    }
  }
  errno = 0;
  const std::lock_guard hdf5(g_hdf5_mutex);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // this thread's errors: exceptions too
  append(step, n);
  for (auto& c : reals) append(c, n);
  for (auto& c : codes) append(c, n);
  // HDF5 keeps the file's metadata in memory until it is flushed: a recorder killed without
  // a flush (SIGKILL, a crash) left a file with no variable at all. Flushed at each chunk, it
  // keeps every chunk written (without the legends and meta, which close() writes).
  if (hdf5_file >= 0 && H5Fflush(hdf5_file, H5F_SCOPE_LOCAL) < 0)
    broke(fmt::format("flushing a chunk after row {}", written));
  written += n;
  keep_allocation_ahead();
}

namespace {

// The HDF5 superblock, version 0 (the HDF5 file format specification, "Superblock"): the
// signature, eight version and size bytes, the two group K values, the consistency flags,
// then four addresses: base, free-space info, end of allocation ("End of File Address") and
// driver info. HDF5 writes its addresses little-endian.
constexpr std::array<unsigned char, 8> kHdf5Signature = {0x89, 'H',  'D',  'F',
                                                         '\r', '\n', 0x1a, '\n'};
constexpr std::uint64_t kBaseAddressAt = 24, kEndOfAllocationAt = 40;

std::uint64_t little_endian(const unsigned char* b) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | b[i];
  return v;
}

int descriptor_of(hid_t hdf5_file) {
  void* handle = nullptr;
  if (H5Fget_vfd_handle(hdf5_file, H5P_DEFAULT, &handle) < 0 || !handle) return -1;
  return *static_cast<int*>(handle);
}

}  // namespace

void MatRecorder::Impl::find_superblock(int fd) {
  // Where HDF5 looks for it: 0, then 512 and each power of two (matio writes a 512-byte
  // user block, the MAT header, before it).
  for (std::uint64_t at = 0; at <= (1u << 20); at = at == 0 ? 512 : 2 * at) {
    std::array<unsigned char, 56> b{};
    if (::pread(fd, b.data(), b.size(), static_cast<off_t>(at)) != static_cast<ssize_t>(b.size()))
      return;
    if (!std::equal(kHdf5Signature.begin(), kHdf5Signature.end(), b.begin())) continue;
    // Version 0 with 8-byte addresses and lengths, its base the superblock itself: anything
    // else is left as HDF5 writes it.
    if (b[8] != 0 || b[13] != 8 || b[14] != 8 || little_endian(&b[kBaseAddressAt]) != at) return;
    eoa_field_offset = at + kEndOfAllocationAt;
    return;
  }
}

void MatRecorder::Impl::keep_allocation_ahead() {
  if (hdf5_file < 0) return;
  const int fd = descriptor_of(hdf5_file);
  if (fd < 0) return;
  if (!superblock_probed) {
    superblock_probed = true;
    find_superblock(fd);
  }
  // HDF5's end of allocation: an absolute offset in the file, the user block included, as
  // the superblock holds it too.
  haddr_t eoa = 0;
  if (H5Fget_eoa(hdf5_file, &eoa) < 0) return;
  hdf5_end.store(eoa, std::memory_order_release);
  if (eoa_field_offset == 0) return;
  // What the next chunk set may add before its flush: its rows twice over (the chunks, and
  // room for the index nodes, object header blocks and heaps they may need) and 1 MiB.
  std::uint64_t end = eoa + 2 * chunk_rows * row_bytes() + (1u << 20);
  // Within the process's file size limit: beyond it the extension fails (EFBIG, SIGXFSZ).
  rlimit limit{};
  if (::getrlimit(RLIMIT_FSIZE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY)
    end = std::min<std::uint64_t>(end, limit.rlim_cur);
  if (end <= eoa) return;
  // The file first: a reader refuses an end of allocation past the file's size ("truncated
  // file"). The extension is sparse; close() trims it.
  struct stat st {};
  if (::fstat(fd, &st) != 0) return;
  if (static_cast<std::uint64_t>(st.st_size) < end && ::ftruncate(fd, static_cast<off_t>(end)) != 0)
    return;
  std::array<unsigned char, 8> field{};
  for (int i = 0; i < 8; ++i) field[i] = static_cast<unsigned char>(end >> (8 * i));
  // One 8-byte write inside a page: a kill leaves the old value or the new one.
  (void)::pwrite(fd, field.data(), field.size(), static_cast<off_t>(eoa_field_offset));
}

void MatRecorder::Impl::trim_to_allocation(const std::string& path,
                                           std::uint64_t eoa_field_offset) {
  // HDF5 wrote its own end of allocation at close; what lies past it is the part kept ahead.
  if (eoa_field_offset == 0) return;
  const int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) return;
  std::array<unsigned char, 8> field{};
  struct stat st {};
  if (::pread(fd, field.data(), field.size(), static_cast<off_t>(eoa_field_offset)) == 8 &&
      ::fstat(fd, &st) == 0) {
    const std::uint64_t end = little_endian(field.data());
    if (end < static_cast<std::uint64_t>(st.st_size))
      (void)::ftruncate(fd, static_cast<off_t>(end));
  }
  ::close(fd);
}

void MatRecorder::Impl::close_broken() {
  // Nothing more reaches the file (its descriptor is the memory file's). A failed write may
  // leave an object of the file open (matio's failed appends left their dataset open),
  // which kept the file open past Mat_Close for HDF5's exit handler to crash on: every
  // object of the file is closed here, then the file.
  if (hdf5_file >= 0) {
    const ssize_t count =
        H5Fget_obj_count(hdf5_file, H5F_OBJ_LOCAL | H5F_OBJ_DATASET | H5F_OBJ_GROUP |
                                        H5F_OBJ_DATATYPE | H5F_OBJ_ATTR);
    if (count > 0) {
      std::vector<hid_t> ids(static_cast<std::size_t>(count));
      const ssize_t got = H5Fget_obj_ids(
          hdf5_file,
          H5F_OBJ_LOCAL | H5F_OBJ_DATASET | H5F_OBJ_GROUP | H5F_OBJ_DATATYPE | H5F_OBJ_ATTR,
          ids.size(), ids.data());
      for (ssize_t i = 0; i < got; ++i) {
        const hid_t id = ids[static_cast<std::size_t>(i)];
        switch (H5Iget_type(id)) {
          case H5I_DATASET:
            H5Dclose(id);
            break;
          case H5I_GROUP:
            H5Gclose(id);
            break;
          case H5I_DATATYPE:
            H5Tclose(id);
            break;
          case H5I_ATTR:
            H5Aclose(id);
            break;
          default:
            break;
        }
      }
    }
  }
  // A close may fail still (the memory file under a file size limit refuses HDF5 too): the
  // file is left to the process's exit then, which H5dont_atexit keeps HDF5 out of.
  hdf5_file = -1;
  Mat_Close(std::exchange(mat, nullptr));
  throw std::runtime_error(*failure);
}

}  // namespace suspftc
