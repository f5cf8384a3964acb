// rollerdem — the journaled HDF5 file driver and the rollback. See h5_journal.hpp.
#include "core/io/h5_journal.hpp"

#include <H5FDpublic.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

namespace rd::io {
namespace {

// Journal layout (little-endian, as the host): a 24-byte header {kMagic, kVersion, base}, then records
// {kRecord, offset, length} + length old bytes. Records lie below base; they are undone newest first.
constexpr std::uint64_t kMagic = 0x4c4e524a35484452ULL;   // "RDH5JRNL"
constexpr std::uint64_t kRecord = 0x3130434552354852ULL;  // "RH5REC01"
constexpr std::uint64_t kVersion = 1;
constexpr std::size_t kHeader = 24;

long g_kill_at = 0;
bool g_torn = false;
long g_writes = 0;

bool write_all(int fd, const void* buf, std::size_t n, off_t at) {
  const char* p = static_cast<const char*>(buf);
  while (n > 0) {
    const ssize_t w = ::pwrite(fd, p, n, at);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w;
    n -= static_cast<std::size_t>(w);
    at += w;
  }
  return true;
}

// Reads up to n bytes; returns how many (short only at end of file), -1 on error.
ssize_t read_upto(int fd, void* buf, std::size_t n, off_t at) {
  char* p = static_cast<char*>(buf);
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = ::pread(fd, p + got, n - got, at + static_cast<off_t>(got));
    if (r < 0) {
      if (errno == EINTR) continue;
      return -1;
    }
    if (r == 0) break;
    got += static_cast<std::size_t>(r);
  }
  return static_cast<ssize_t>(got);
}

// The driver's file: HDF5's public part first (the library reads it through the H5FD_t pointer we return).
struct JFile {
  H5FD_t pub;
  int fd;
  int jfd;           // journal, -1 until the first commit
  haddr_t eoa, eof;  // HDF5's end of allocation; the file's size
  haddr_t base;      // the file's size at the last commit: bytes below it are journaled before they change
  off_t jend;        // end of the journal's records
  dev_t dev;
  ino_t ino;
  char* jpath;
};

herr_t push_error(const char* func, const char* what) {
  H5Epush2(H5E_DEFAULT, __FILE__, func, __LINE__, H5E_ERR_CLS, H5E_VFL, H5E_WRITEERROR, "%s", what);
  return -1;
}

std::string errno_text(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

// Copies the bytes [lo, hi) of the file, as they are now, to the journal (the part of them the file still has).
bool journal_old(JFile* f, haddr_t lo, haddr_t hi) {
  hi = std::min({hi, f->base, f->eof});
  if (f->jfd < 0 || lo >= hi) return true;
  const std::size_t len = static_cast<std::size_t>(hi - lo);
  std::vector<char> rec(kHeader + len);
  const std::uint64_t head[3] = {kRecord, static_cast<std::uint64_t>(lo), static_cast<std::uint64_t>(len)};
  std::memcpy(rec.data(), head, kHeader);
  if (read_upto(f->fd, rec.data() + kHeader, len, static_cast<off_t>(lo)) != static_cast<ssize_t>(len)) return false;
  if (!write_all(f->jfd, rec.data(), rec.size(), f->jend)) return false;
  f->jend += static_cast<off_t>(rec.size());
  return true;
}

H5FD_t* j_open(const char* name, unsigned flags, hid_t /*fapl*/, haddr_t maxaddr) {
  if (name == nullptr || *name == '\0') {
    push_error("j_open", "invalid file name");
    return nullptr;
  }
  int o = (flags & H5F_ACC_RDWR) ? O_RDWR : O_RDONLY;
  if (flags & H5F_ACC_TRUNC) o |= O_TRUNC;
  if (flags & H5F_ACC_CREAT) o |= O_CREAT;
  if (flags & H5F_ACC_EXCL) o |= O_EXCL;
  const int fd = ::open(name, o | O_CLOEXEC, 0666);
  if (fd < 0) {
    push_error("j_open", errno_text("cannot open file").c_str());
    return nullptr;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    ::close(fd);
    push_error("j_open", errno_text("cannot stat file").c_str());
    return nullptr;
  }
  auto* f = static_cast<JFile*>(std::calloc(1, sizeof(JFile)));
  if (f == nullptr) {
    ::close(fd);
    push_error("j_open", "out of memory");
    return nullptr;
  }
  (void)maxaddr;
  f->fd = fd;
  f->jfd = -1;
  f->eof = static_cast<haddr_t>(st.st_size);
  f->base = 0;
  f->dev = st.st_dev;
  f->ino = st.st_ino;
  f->jpath = ::strdup(journal_path(name).c_str());
  return &f->pub;
}

herr_t j_close(H5FD_t* file) {
  auto* f = reinterpret_cast<JFile*>(file);
  herr_t r = 0;
  if (::close(f->fd) != 0) r = push_error("j_close", errno_text("cannot close file").c_str());
  if (f->jfd >= 0) ::close(f->jfd);  // the journal stays: the writer removes it once H5Fclose has succeeded
  std::free(f->jpath);
  std::free(f);
  return r;
}

int j_cmp(const H5FD_t* a, const H5FD_t* b) {
  const auto* x = reinterpret_cast<const JFile*>(a);
  const auto* y = reinterpret_cast<const JFile*>(b);
  if (x->dev != y->dev) return x->dev < y->dev ? -1 : 1;
  if (x->ino != y->ino) return x->ino < y->ino ? -1 : 1;
  return 0;
}

herr_t j_query(const H5FD_t*, unsigned long* flags) {
  if (flags != nullptr)
    *flags = H5FD_FEAT_AGGREGATE_METADATA | H5FD_FEAT_ACCUMULATE_METADATA | H5FD_FEAT_DATA_SIEVE |
             H5FD_FEAT_AGGREGATE_SMALLDATA | H5FD_FEAT_DEFAULT_VFD_COMPATIBLE;
  return 0;
}

haddr_t j_get_eoa(const H5FD_t* file, H5FD_mem_t) { return reinterpret_cast<const JFile*>(file)->eoa; }
herr_t j_set_eoa(H5FD_t* file, H5FD_mem_t, haddr_t addr) {
  reinterpret_cast<JFile*>(file)->eoa = addr;
  return 0;
}
haddr_t j_get_eof(const H5FD_t* file, H5FD_mem_t) { return reinterpret_cast<const JFile*>(file)->eof; }

herr_t j_get_handle(H5FD_t* file, hid_t, void** handle) {
  if (handle == nullptr) return push_error("j_get_handle", "no handle pointer");
  *handle = file;  // the JFile itself: journal_commit needs it
  return 0;
}

herr_t j_read(H5FD_t* file, H5FD_mem_t, hid_t, haddr_t addr, size_t size, void* buf) {
  auto* f = reinterpret_cast<JFile*>(file);
  if (addr == HADDR_UNDEF || addr + size > f->eoa) return push_error("j_read", "read past the end of allocation");
  const ssize_t got = read_upto(f->fd, buf, size, static_cast<off_t>(addr));
  if (got < 0) return push_error("j_read", errno_text("cannot read file").c_str());
  // past the end of the file: zeros, as HDF5's own drivers give
  std::memset(static_cast<char*>(buf) + got, 0, size - static_cast<std::size_t>(got));
  return 0;
}

herr_t j_write(H5FD_t* file, H5FD_mem_t, hid_t, haddr_t addr, size_t size, const void* buf) {
  auto* f = reinterpret_cast<JFile*>(file);
  if (addr == HADDR_UNDEF || addr + size > f->eoa) return push_error("j_write", "write past the end of allocation");
  if (!journal_old(f, addr, addr + size))
    return push_error("j_write", errno_text(("cannot write the rollback journal " + std::string(f->jpath)).c_str()).c_str());
  ++g_writes;
  if (g_kill_at > 0 && --g_kill_at == 0) {
    if (g_torn) write_all(f->fd, buf, size / 2, static_cast<off_t>(addr));
    std::raise(SIGKILL);
  }
  if (!write_all(f->fd, buf, size, static_cast<off_t>(addr)))
    return push_error("j_write", errno_text("cannot write file").c_str());
  f->eof = std::max(f->eof, addr + size);
  return 0;
}

herr_t j_truncate(H5FD_t* file, hid_t, hbool_t) {
  auto* f = reinterpret_cast<JFile*>(file);
  if (f->eoa == f->eof) return 0;
  if (f->eoa < f->eof && !journal_old(f, f->eoa, f->eof))
    return push_error("j_truncate", errno_text("cannot write the rollback journal").c_str());
  if (::ftruncate(f->fd, static_cast<off_t>(f->eoa)) != 0)
    return push_error("j_truncate", errno_text("cannot truncate file").c_str());
  f->eof = f->eoa;
  return 0;
}

herr_t j_lock(H5FD_t* file, hbool_t rw) {
  auto* f = reinterpret_cast<JFile*>(file);
  if (::flock(f->fd, (rw ? LOCK_EX : LOCK_SH) | LOCK_NB) != 0 && errno != ENOSYS)
    return push_error("j_lock", errno_text("unable to lock file").c_str());
  return 0;
}
herr_t j_unlock(H5FD_t* file) {
  auto* f = reinterpret_cast<JFile*>(file);
  if (::flock(f->fd, LOCK_UN) != 0 && errno != ENOSYS)
    return push_error("j_unlock", errno_text("unable to unlock file").c_str());
  return 0;
}

hid_t driver_id() {
  static const hid_t id = [] {
    static H5FD_class_t c;
    std::memset(&c, 0, sizeof c);
    c.name = "rollerdem_journal";
    c.maxaddr = (static_cast<haddr_t>(1) << 62) - 1;
    c.fc_degree = H5F_CLOSE_WEAK;
    c.open = j_open;
    c.close = j_close;
    c.cmp = j_cmp;
    c.query = j_query;
    c.get_eoa = j_get_eoa;
    c.set_eoa = j_set_eoa;
    c.get_eof = j_get_eof;
    c.get_handle = j_get_handle;
    c.read = j_read;
    c.write = j_write;
    c.truncate = j_truncate;
    c.lock = j_lock;
    c.unlock = j_unlock;
    const H5FD_mem_t map[] = H5FD_FLMAP_DICHOTOMY;
    std::copy(std::begin(map), std::end(map), std::begin(c.fl_map));
    return H5FDregister(&c);
  }();
  return id;
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw std::runtime_error("rollerdem: cannot recover '" + path + "': " + what);
}

}  // namespace

std::string journal_path(const std::string& h5_path) { return h5_path + "-journal"; }

namespace detail {

herr_t set_journaled_driver(hid_t fapl) {
  const hid_t id = driver_id();
  if (id < 0) return -1;
  return H5Pset_driver(fapl, id, nullptr);
}

std::string journal_commit(hid_t file) {
  void* h = nullptr;
  if (H5Fget_vfd_handle(file, H5P_DEFAULT, &h) < 0 || h == nullptr) return "cannot reach the file driver";
  auto* f = static_cast<JFile*>(h);
  if (f->jfd < 0) {
    f->jfd = ::open(f->jpath, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (f->jfd < 0) return errno_text(("cannot create the rollback journal " + std::string(f->jpath)).c_str());
  }
  // Emptied first, so that a kill between the two steps leaves an empty journal: nothing to undo, and the file
  // is then at this commit.
  if (::ftruncate(f->jfd, 0) != 0) return errno_text("cannot reset the rollback journal");
  const std::uint64_t head[3] = {kMagic, kVersion, static_cast<std::uint64_t>(f->eof)};
  if (!write_all(f->jfd, head, kHeader, 0)) return errno_text("cannot write the rollback journal");
  f->base = f->eof;
  f->jend = static_cast<off_t>(kHeader);
  return {};
}

void kill_at_write(long n, bool torn) {
  g_kill_at = n;
  g_torn = torn;
}
long writes_done() { return g_writes; }

}  // namespace detail

Recovery recover_output(const std::string& h5_path) {
  Recovery r;
  const std::string jpath = journal_path(h5_path);
  const int jfd = ::open(jpath.c_str(), O_RDONLY | O_CLOEXEC);
  if (jfd < 0) {
    if (errno == ENOENT) return r;
    fail(h5_path, errno_text(("cannot open its journal " + jpath).c_str()));
  }
  struct Closer {
    int fd;
    ~Closer() {
      if (fd >= 0) ::close(fd);
    }
  } jc{jfd}, hc{-1};
  r.journal_found = true;
  hc.fd = ::open(h5_path.c_str(), O_RDWR | O_CLOEXEC);
  if (hc.fd < 0) fail(h5_path, errno_text("cannot open it"));
  // the writer holds an open-file-description lock on its file while it writes (h5_writer.cpp)
  struct flock fl {};
  fl.l_type = F_WRLCK;
  fl.l_whence = SEEK_SET;
  if (::fcntl(hc.fd, F_OFD_SETLK, &fl) != 0 && (errno == EAGAIN || errno == EACCES))
    fail(h5_path, "another run is writing this file (its lock is held): its journal is live");
  struct stat hs {}, js {};
  if (::fstat(hc.fd, &hs) != 0 || ::fstat(jfd, &js) != 0) fail(h5_path, errno_text("cannot stat"));
  r.size_before = r.size_after = static_cast<std::uint64_t>(hs.st_size);
  const auto jsize = static_cast<std::uint64_t>(js.st_size);
  if (jsize >= kHeader) {
    std::uint64_t head[3];
    if (read_upto(jfd, head, kHeader, 0) != static_cast<ssize_t>(kHeader)) fail(h5_path, errno_text("cannot read its journal"));
    if (head[0] != kMagic) fail(h5_path, jpath + " is not a rollerdem rollback journal");
    if (head[1] != kVersion)
      fail(h5_path, jpath + " has journal version " + std::to_string(head[1]) + ", this build reads " + std::to_string(kVersion));
    const std::uint64_t base = head[2];
    struct Rec {
      std::uint64_t at, off, len;
    };
    std::vector<Rec> recs;
    for (std::uint64_t at = kHeader; at + kHeader <= jsize;) {
      std::uint64_t rh[3];
      if (read_upto(jfd, rh, kHeader, static_cast<off_t>(at)) != static_cast<ssize_t>(kHeader))
        fail(h5_path, errno_text("cannot read its journal"));
      if (rh[0] != kRecord || rh[1] > base || rh[2] > base - rh[1])
        fail(h5_path, jpath + ": record at byte " + std::to_string(at) + " is damaged");
      if (at + kHeader + rh[2] > jsize) break;  // torn: its write to the file never started
      recs.push_back({at + kHeader, rh[1], rh[2]});
      at += kHeader + rh[2];
    }
    std::vector<char> buf;
    for (auto it = recs.rbegin(); it != recs.rend(); ++it) {
      buf.resize(static_cast<std::size_t>(it->len));
      if (read_upto(jfd, buf.data(), buf.size(), static_cast<off_t>(it->at)) != static_cast<ssize_t>(buf.size()))
        fail(h5_path, errno_text("cannot read its journal"));
      if (!write_all(hc.fd, buf.data(), buf.size(), static_cast<off_t>(it->off))) fail(h5_path, errno_text("cannot write it"));
      ++r.records;
      r.bytes_restored += it->len;
    }
    if (::ftruncate(hc.fd, static_cast<off_t>(base)) != 0) fail(h5_path, errno_text("cannot truncate it"));
    if (::fsync(hc.fd) != 0) fail(h5_path, errno_text("cannot sync it"));
    r.size_after = base;
  }
  if (::unlink(jpath.c_str()) != 0) fail(h5_path, errno_text(("cannot remove its journal " + jpath).c_str()));
  return r;
}

std::string describe(const Recovery& r, const std::string& h5_path) {
  if (!r.journal_found) return h5_path + ": no rollback journal (closed cleanly, or never flushed): nothing to do";
  if (r.records == 0 && r.size_before == r.size_after)
    return h5_path + ": already at its last flush (journal removed)";
  return h5_path + ": rolled back to its last flush (" + std::to_string(r.records) + " overwrites undone, " +
         std::to_string(r.bytes_restored) + " bytes restored, size " + std::to_string(r.size_before) + " -> " +
         std::to_string(r.size_after) + " bytes)";
}

}  // namespace rd::io
