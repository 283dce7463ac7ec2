// io: atomic whole-file writes and the CSV series writer.
#include "isph/io/files.hpp"

#include "isph/core/error.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <system_error>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

namespace isph::io
{

namespace
{

std::string errno_message(int err)
{
    return std::error_code(err, std::generic_category()).message();
}

/// Write all of `data` to `fd`, retrying on EINTR and short writes; returns 0 or an errno.
int write_all(int fd, const char* data, std::size_t size)
{
    while (size > 0)
    {
        const ssize_t n = ::write(fd, data, size);
        if (n < 0)
        {
            if (errno == EINTR)
                continue;
            return errno;
        }
        data += n;
        size -= static_cast<std::size_t>(n);
    }
    return 0;
}

/// Best-effort fsync of the folder holding `path`, so the rename itself is durable.
void sync_parent_folder(const std::filesystem::path& path)
{
    std::filesystem::path folder = path.parent_path();
    if (folder.empty())
        folder = ".";
    const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return;
    ::fsync(fd);
    ::close(fd);
}

} // namespace

bool is_temporary_name(const std::string& filename)
{
    const std::size_t at = filename.rfind(".tmp.");
    if (filename.empty() || filename[0] != '.' || at == std::string::npos || at == 0)
        return false;
    const std::string pid = filename.substr(at + 5);
    return !pid.empty() && pid.find_first_not_of("0123456789") == std::string::npos;
}

int remove_stale_temporaries(const std::string& folder)
{
    std::error_code ec;
    if (!std::filesystem::is_directory(folder, ec))
        return 0;
    int removed = 0;
    for (const auto& entry : std::filesystem::directory_iterator(folder, ec))
        if (entry.is_regular_file(ec) && is_temporary_name(entry.path().filename().string()))
        {
            std::error_code ignored;
            if (std::filesystem::remove(entry.path(), ignored))
                ++removed;
        }
    return removed;
}

void write_file_atomic(const std::string& path, const std::string& content)
{
    const std::string_view part(content);
    write_file_atomic(path, std::span<const std::string_view>(&part, 1));
}

void write_file_atomic(const std::string& path, std::span<const std::string_view> parts)
{
    const std::filesystem::path target(path);
    // Appends, not operator+ on a temporary: GCC 12 warns falsely (-Wrestrict) on "." + s.
    std::string hidden(1, '.');
    hidden.append(target.filename().string()).append(".tmp.").append(std::to_string(::getpid()));
    const std::string tmp = (target.parent_path() / hidden).string();
    const auto fail = [&](const std::string& reason)
    {
        std::error_code ignored;
        std::filesystem::remove(tmp, ignored);
        throw Error("cannot write " + path + ": " + reason);
    };

    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0)
        throw Error("cannot write " + path + ": " + errno_message(errno));
    int err = 0;
    for (const std::string_view part : parts)
        if (err == 0)
            err = write_all(fd, part.data(), part.size());
    if (err == 0 && ::fsync(fd) != 0)
        err = errno;
    if (::close(fd) != 0 && err == 0)
        err = errno;
    if (err != 0)
        fail(errno_message(err));

    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec)
        fail(ec.message());
    sync_parent_folder(path);
}

void make_directories(const std::string& path)
{
    if (path.empty())
        return;
    std::error_code ec;
    std::filesystem::create_directories(path, ec);
    if (ec)
        throw Error("cannot create directory " + path + ": " + ec.message());
    // create_directories reports success when the path exists as a regular file.
    if (!std::filesystem::is_directory(path, ec))
        throw Error("cannot create directory " + path + ": exists and is not a directory");
}

FolderLock::FolderLock(const std::string& folder)
{
    const std::string path = folder + "/.lock";
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0)
        throw Error("cannot open " + path + ": " + errno_message(errno));
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0)
    {
        const int err = errno;
        char buf[32] = {};
        const auto n = ::pread(fd_, buf, sizeof buf - 1, 0);
        std::string pid = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : "";
        while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' '))
            pid.pop_back();
        ::close(fd_);
        fd_ = -1;
        if (err == EWOULDBLOCK)
            throw InputError("--out", 0, "",
                             "output folder " + folder + " is in use by another isph run" +
                                 (pid.empty() ? std::string() : " (process " + pid + ")") +
                                 "; wait for it to end or give another --out");
        throw Error("cannot lock " + path + ": " + errno_message(err));
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    // The id only names the holder in a refused second run's message: a failed write leaves the
    // lock held all the same.
    [[maybe_unused]] const bool written =
        ::ftruncate(fd_, 0) == 0 &&
        ::pwrite(fd_, pid.data(), pid.size(), 0) == static_cast<ssize_t>(pid.size());
}

FolderLock::~FolderLock()
{
    if (fd_ >= 0)
        ::close(fd_); // releases the flock
}

std::vector<std::string> folder_entries(const std::string& folder)
{
    std::vector<std::string> names;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(folder, ec))
    {
        const std::string name = e.path().filename().string();
        if (name != ".lock" && !is_temporary_name(name))
            names.push_back(name);
    }
    if (ec)
        throw Error("cannot list " + folder + ": " + ec.message());
    std::sort(names.begin(), names.end());
    return names;
}

void clear_folder(const std::string& folder)
{
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(folder, ec))
    {
        if (e.path().filename() == ".lock")
            continue;
        std::error_code rm;
        std::filesystem::remove_all(e.path(), rm);
        if (rm)
            throw Error("cannot remove " + e.path().string() + ": " + rm.message());
    }
    if (ec)
        throw Error("cannot list " + folder + ": " + ec.message());
}

std::string format_number(double value)
{
    if (std::isnan(value))
        return "nan";
    // to_chars with a precision is specified as printf "%.9g" in the C locale, whatever the
    // global locale is.
    char buffer[32];
    const auto result =
        std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::general, 9);
    return std::string(buffer, result.ptr);
}

CsvWriter::CsvWriter(const std::string& path, const std::vector<std::string>& comments,
                     const std::vector<std::string>& columns, long resume_at_bytes)
    : path_(path), columns_(columns.size())
{
    if (columns.empty())
        throw Error("cannot write " + path_ + ": CSV file without columns");
    for (const std::string& column : columns)
        if (column.empty() || column.find_first_of(",\"\r\n") != std::string::npos)
            throw Error("cannot write " + path_ + ": bad CSV column name '" + column +
                        "' (empty, or holds a comma, quote or line break)");

    if (resume_at_bytes >= 0)
    {
        // Restart: keep the first resume_at_bytes bytes (the rows up to the checkpoint), drop
        // the rows a stopped run wrote after it, and append from there.
        check_resumed_header(columns, resume_at_bytes);
        fd_ = ::open(path_.c_str(), O_WRONLY | O_CLOEXEC);
        if (fd_ < 0)
            throw Error("cannot resume " + path_ + ": " + errno_message(errno));
        if (::ftruncate(fd_, static_cast<off_t>(resume_at_bytes)) != 0 ||
            ::lseek(fd_, 0, SEEK_END) < 0)
        {
            const int err = errno;
            ::close(fd_);
            fd_ = -1;
            throw Error("cannot resume " + path_ + ": " + errno_message(err));
        }
        size_ = resume_at_bytes;
        return;
    }
    fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd_ < 0)
        throw Error("cannot open " + path_ + " for writing: " + errno_message(errno));

    for (const std::string& comment : comments)
    {
        // One '# ' line per line of the comment, so a line break cannot start a data line.
        std::size_t begin = 0;
        while (true)
        {
            const std::size_t end = comment.find('\n', begin);
            pending_ += "# " + comment.substr(begin, end - begin) + '\n';
            if (end == std::string::npos)
                break;
            begin = end + 1;
        }
    }
    for (std::size_t i = 0; i < columns.size(); ++i)
        pending_ += (i > 0 ? "," : "") + columns[i];
    pending_ += '\n';
    flush();
}

/// A resumed file must have the columns this run writes: a checkpoint of a build that wrote
/// other columns would otherwise append rows under the wrong header.
void CsvWriter::check_resumed_header(const std::vector<std::string>& columns, long size) const
{
    std::string expected;
    for (std::size_t i = 0; i < columns.size(); ++i)
        expected += (i > 0 ? "," : "") + columns[i];
    std::ifstream in(path_);
    if (!in)
        return; // the open below names the path and the errno
    std::string line;
    long offset = 0;
    while (std::getline(in, line) && offset < size)
    {
        offset += static_cast<long>(line.size()) + 1;
        if (line.empty() || line[0] == '#')
            continue;
        if (line == expected)
            return;
        break;
    }
    throw Error("cannot resume " + path_ + ": its header row is '" + line +
                "', this build writes '" + expected +
                "' (the checkpoint was written by a build with other columns: continue "
                "with that build, or start the run afresh)");
}

CsvWriter::~CsvWriter()
{
    try
    {
        flush();
    }
    catch (...)
    {
        // A destructor must not throw; the error was reported by the flush that failed first.
    }
    if (fd_ >= 0)
        ::close(fd_);
}

long CsvWriter::bytes_written()
{
    flush();
    return size_;
}

void CsvWriter::row(const std::vector<double>& values)
{
    if (values.size() != columns_)
        throw Error("cannot write " + path_ + ": row of " + std::to_string(values.size()) +
                    " values, the file has " + std::to_string(columns_) + " columns");
    for (std::size_t i = 0; i < values.size(); ++i)
    {
        if (i > 0)
            pending_ += ',';
        pending_ += format_number(values[i]);
    }
    pending_ += '\n';
}

void CsvWriter::flush()
{
    if (pending_.empty() || fd_ < 0)
        return;
    // pending_ holds complete rows only (a few kB: the caller flushes every output interval),
    // written in one write(2), so a kill -9 leaves the file ending at a row boundary; on a
    // failure (disk full) the file is cut back to its last complete row.
    const int err = write_all(fd_, pending_.data(), pending_.size());
    if (err != 0)
    {
        if (::ftruncate(fd_, static_cast<off_t>(size_)) == 0)
            ::lseek(fd_, 0, SEEK_END);
        pending_.clear();
        throw Error("cannot write " + path_ + ": " + errno_message(err));
    }
    size_ += static_cast<long>(pending_.size());
    pending_.clear();
}

} // namespace isph::io
