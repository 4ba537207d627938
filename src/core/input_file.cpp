// SPDX-License-Identifier: BSD-3-Clause
// Bounded, non-blocking reads of input files (see input_file.hpp).
#include "core/input_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <new>
#include <sstream>

#include "core/error.hpp"

namespace granflow {

namespace {

constexpr std::uint64_t kMiB = 1024ull * 1024ull;

std::string what_it_is(mode_t m) {
  if (S_ISDIR(m)) return "is a folder";
  if (S_ISFIFO(m)) return "is a FIFO (named pipe)";
  if (S_ISCHR(m)) return "is a character device";
  if (S_ISBLK(m)) return "is a block device";
  if (S_ISSOCK(m)) return "is a socket";
  return "is not a regular file";
}

std::string size_text(std::uint64_t bytes) {
  std::ostringstream os;
  if (bytes >= kMiB) {
    os.precision(3);
    os << static_cast<double>(bytes) / static_cast<double>(kMiB) << " MiB";
  } else {
    os << bytes << " bytes";
  }
  return os.str();
}

[[noreturn]] void fail(InputKind kind, const std::string& msg) {
  if (kind == InputKind::Mesh) throw MeshError(msg);
  throw InputError(msg);
}

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

}  // namespace

std::uint64_t input_size_limit(InputKind kind) {
  switch (kind) {
    case InputKind::Case:
    case InputKind::Material:
    case InputKind::Stage: return 4 * kMiB;
    case InputKind::ImpactTable: return 16 * kMiB;
    case InputKind::Mesh: {
      std::uint64_t lim = 4096 * kMiB;
      const long pages = ::sysconf(_SC_PHYS_PAGES);
      const long page = ::sysconf(_SC_PAGESIZE);
      if (pages > 0 && page > 0) lim = std::min(lim, static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page) / 2);
      return lim;
    }
  }
  return 4 * kMiB;
}

const char* input_kind_name(InputKind kind) {
  switch (kind) {
    case InputKind::Case: return "case file";
    case InputKind::Material: return "material file";
    case InputKind::Stage: return "stage case file";
    case InputKind::ImpactTable: return "impact-test table";
    case InputKind::Mesh: return "Gmsh mesh file";
  }
  return "input file";
}

std::string not_a_regular_file(const std::string& path) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    if (errno == ENOENT || errno == ENOTDIR) return "does not exist";
    return std::string("cannot be read (") + std::strerror(errno) + ")";
  }
  return S_ISREG(st.st_mode) ? std::string() : what_it_is(st.st_mode);
}

std::string read_input_file(const std::string& path, InputKind kind) {
  const std::string what = input_kind_name(kind);
  // O_NONBLOCK: opening a FIFO for reading returns at once instead of waiting for a writer; the
  // type check below then refuses it. Symlinks are followed: an input may be a link to a file.
  Fd f;
  f.fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (f.fd < 0) {
    const int err = errno;
    if (err == ENOENT || err == ENOTDIR) fail(kind, path + ": cannot open the " + what + ": it does not exist");
    fail(kind, path + ": cannot open the " + what + " (" + std::strerror(err) + ")");
  }
  struct stat st {};
  if (::fstat(f.fd, &st) != 0) fail(kind, path + ": cannot inspect the " + what + " (" + std::strerror(errno) + ")");
  if (!S_ISREG(st.st_mode))
    fail(kind, path + ": the " + what + " " + what_it_is(st.st_mode) + "; only a regular file is read");
  const std::uint64_t limit = input_size_limit(kind);
  const std::uint64_t size = static_cast<std::uint64_t>(st.st_size);
  if (size > limit)
    fail(kind, path + ": the " + what + " is " + size_text(size) + ", over the limit of " + size_text(limit) +
                   " for a " + what);
  // A regular file: back to blocking reads.
  const int fl = ::fcntl(f.fd, F_GETFL);
  if (fl >= 0) (void)::fcntl(f.fd, F_SETFL, fl & ~O_NONBLOCK);
  std::string text;
  try {
    text.resize(static_cast<std::size_t>(size));
  } catch (const std::bad_alloc&) {
    fail(kind, path + ": not enough memory to read the " + what + " (" + size_text(size) + ")");
  } catch (const std::length_error&) {
    fail(kind, path + ": not enough memory to read the " + what + " (" + size_text(size) + ")");
  }
  std::size_t got = 0;
  while (got < text.size()) {
    const ssize_t n = ::read(f.fd, &text[got], text.size() - got);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail(kind, path + ": read error in the " + what + " (" + std::strerror(errno) + ")");
    }
    if (n == 0) fail(kind, path + ": the " + what + " became shorter while it was read");
    got += static_cast<std::size_t>(n);
  }
  char extra = 0;
  ssize_t n = 0;
  do n = ::read(f.fd, &extra, 1);
  while (n < 0 && errno == EINTR);
  if (n > 0) fail(kind, path + ": the " + what + " grew while it was read");
  return text;
}

}  // namespace granflow
