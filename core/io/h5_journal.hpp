// rollerdem — a rollback journal for the HDF5 output, so that a process killed at any moment (during a flush too)
// leaves a file that recover_output() returns to its last completed flush, byte for byte.
//
// Why: HDF5 1.10 without SWMR updates its metadata in place and journals nothing; a kill while H5Fflush writes it
// left a damaged file (2 in 591 timed kills, core/io/README.md). SWMR does not fit the writer (it may not create
// groups once on, and every snapshot is a group).
//
// How: the writer's file goes through a virtual file driver of our own (POSIX pread/pwrite, like HDF5's sec2, and
// files HDF5's default driver reads: no driver info in the superblock). After each completed flush the writer
// "commits": the file's size then is the base, and until the next commit every write and truncation that would
// change a byte below the base first copies the old bytes to `<file>-journal` (the copy is written before the
// overwrite, so the journal always holds what a rollback needs; a torn last record belongs to a write that never
// started). A clean close removes the journal. recover_output() applies the records newest first and truncates
// the file to the base. This guards against killed processes (SIGKILL, crash, OOM, a sweep's time limit), not a
// power failure: nothing is fsync'ed between commits.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <string>

namespace rd::io {

/// The journal beside an output file: "<h5_path>-journal".
std::string journal_path(const std::string& h5_path);

struct Recovery {
  bool journal_found = false;    ///< false: nothing to do (no journal: closed cleanly, or never committed)
  std::uint64_t records = 0;     ///< overwrites undone
  std::uint64_t bytes_restored = 0;
  std::uint64_t size_before = 0, size_after = 0;  ///< file size (bytes) before and after the rollback
};

/// Rolls an output file back to its last completed flush when a journal lies beside it, then removes the journal.
/// Throws std::runtime_error naming the file when a live writer still holds it ("another run is writing this
/// file"), when the journal is not one of ours, or on an I/O error (the journal is then kept).
Recovery recover_output(const std::string& h5_path);

/// One line for a user: what recover_output did.
std::string describe(const Recovery& r, const std::string& h5_path);

namespace detail {

/// Makes `fapl` use the journaled driver (registered with HDF5 on first use). Returns < 0 on failure.
herr_t set_journaled_driver(hid_t fapl);
/// After a successful H5Fflush of `file` (opened with the journaled driver): the file as it is now becomes the
/// state a rollback returns to. Returns an error message, empty on success.
std::string journal_commit(hid_t file);

/// Test hook: the journaled driver raises SIGKILL at its n-th write from now (n >= 1; 0 disarms), before the
/// write, or when `torn` after writing its first half.
void kill_at_write(long n, bool torn);
/// Writes the journaled driver has done in this process (for the test to size its kill loop).
long writes_done();

}  // namespace detail
}  // namespace rd::io
