// io: atomic whole-file writes and the CSV series writer (units in column names).
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace isph::io
{

/// Write `content` to `path` through a temporary file in the same folder and a rename, so the
/// file is either the old one or the complete new one. Throws isph::Error naming the path; a
/// failed write (disk full) leaves the old file and no temporary behind.
/// The temporary is the hidden file ".<name>.tmp.<pid>" beside `path`: after a kill -9 it is
/// the only possibly incomplete file, and remove_stale_temporaries() deletes it.
void write_file_atomic(const std::string& path, const std::string& content);

/// The same for content given as consecutive parts (written in order, never joined in memory:
/// a VTU frame's arrays go to the file from where they are).
void write_file_atomic(const std::string& path, std::span<const std::string_view> parts);

/// True for a name write_file_atomic uses as a temporary (".<name>.tmp.<digits>").
bool is_temporary_name(const std::string& filename);

/// Delete the temporaries left by a killed process in `folder` (not recursive); returns how many.
int remove_stale_temporaries(const std::string& folder);

/// Create a folder and its parents; throws isph::Error naming the path if impossible.
/// An empty path (the current folder) is a no-op.
void make_directories(const std::string& path);

/// An exclusive lock on an output folder, held while the object lives: an advisory flock(2) on
/// FOLDER/.lock, which holds the owner's process id. The kernel releases it when the process
/// ends, however it ends (kill -9 included), so a lock is never left stale.
class FolderLock
{
public:
    /// Lock `folder` (which must exist). Throws isph::InputError (key "--out") naming the folder
    /// and the process id of the run holding it if another process holds the lock.
    explicit FolderLock(const std::string& folder);
    ~FolderLock();
    FolderLock(FolderLock&& other) noexcept : fd_(other.fd_) { other.fd_ = -1; }
    FolderLock(const FolderLock&) = delete;
    FolderLock& operator=(const FolderLock&) = delete;
    FolderLock& operator=(FolderLock&&) = delete;

private:
    int fd_ = -1;
};

/// The names in `folder` (not recursive, sorted), without the lock file and the temporaries.
std::vector<std::string> folder_entries(const std::string& folder);

/// Delete everything in `folder` except its lock file. Throws isph::Error naming what could
/// not be removed.
void clear_folder(const std::string& folder);

/// A number as printf "%.9g" in the C locale; NaN is "nan", infinities "inf" / "-inf".
std::string format_number(double value);

/// An append-only CSV file: '#' comment lines, a header row, then rows of numbers. Rows are
/// buffered and written on flush() (and on destruction) with whole-line write(2) calls, so the
/// file always ends with a complete row, even after kill -9. Throws isph::Error naming the path
/// on any write failure; a failed flush (disk full) cuts the file back to its last complete row.
class CsvWriter
{
public:
    /// `resume_at_bytes` >= 0: restart mode, the existing file is cut to that size and appended
    /// to (no header is written).
    CsvWriter(const std::string& path, const std::vector<std::string>& comments,
              const std::vector<std::string>& columns, long resume_at_bytes = -1);
    /// Bytes written so far (after flush()).
    long bytes_written();
    /// Append one row (size must equal the number of columns). NaN is written as "nan".
    void row(const std::vector<double>& values);
    void flush();
    const std::string& path() const { return path_; }
    std::size_t columns() const { return columns_; }

    CsvWriter(const CsvWriter&) = delete;
    CsvWriter& operator=(const CsvWriter&) = delete;
    ~CsvWriter();

private:
    /// Throws unless the file's header row (within its first `size` bytes) is `columns`.
    void check_resumed_header(const std::vector<std::string>& columns, long size) const;

    std::string path_;
    std::size_t columns_ = 0;
    int fd_ = -1;
    long size_ = 0;       ///< bytes in the file (all complete rows)
    std::string pending_; ///< complete rows not yet written
};

} // namespace isph::io
