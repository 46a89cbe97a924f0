// Output files through a temporary, synced and renamed (see atomic_file.h for the policy).

#include "turtle/atomic_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <set>
#include <system_error>

namespace sylva::turtle {

namespace fs = std::filesystem;

namespace {

// Guards the set of temporaries and every rename, so that a program ending on a signal
// (abandonOutputFilesForExit) never cuts a commit of several files in half.
std::mutex gLock;
std::set<std::string> gTemporaries;  // paths of temporaries not yet committed or removed
std::atomic<unsigned> gCounter{0};   // makes temporary names unique within the process

lsys::Diagnostic error(const fs::path& path, std::string message) {
    return lsys::Diagnostic{path.string(), 0, 0, std::move(message), ""};
}

fs::path folderOf(const fs::path& path) {
    return path.has_parent_path() ? path.parent_path() : fs::path(".");
}

// `target` with symbolic links followed to the name they finally point to (which need not
// exist); an error after 40 links, as the kernel's ELOOP.
bool resolveLinks(const fs::path& target, fs::path& resolved, std::string& problem) {
    resolved = target;
    for (int hops = 0; hops < 40; ++hops) {
        std::error_code ec;
        if (!fs::is_symlink(resolved, ec)) return true;
        fs::path dest = fs::read_symlink(resolved, ec);
        if (ec) {
            problem = fmt::format("cannot read the symbolic link: {}", ec.message());
            return false;
        }
        resolved = dest.is_absolute() ? dest : folderOf(resolved) / dest;
    }
    problem = "too many levels of symbolic links";
    return false;
}

std::string modeText(mode_t mode) { return fmt::format("{:04o}", unsigned(mode & 07777)); }

// The checks on a resolved target; `shown` is the name the user gave.
std::vector<lsys::Diagnostic> checkResolved(const fs::path& shown, const fs::path& resolved) {
    const fs::path dir = folderOf(resolved);
    struct stat folder {};
    if (::stat(dir.c_str(), &folder) != 0)
        return {error(shown, fmt::format("the directory '{}' does not exist", dir.string()))};
    if (!S_ISDIR(folder.st_mode))
        return {error(shown, fmt::format("'{}' is not a directory", dir.string()))};
    if (::access(dir.c_str(), W_OK | X_OK) != 0)
        return {error(shown, fmt::format("the directory '{}' is not writable ({})", dir.string(),
                                         std::strerror(errno)))};
    struct stat st {};
    if (::lstat(resolved.c_str(), &st) != 0) return {};  // absent: it will be created
    if (S_ISDIR(st.st_mode)) return {error(shown, "the output is a directory")};
    if (!S_ISREG(st.st_mode))
        return {error(shown,
                      "the output is a device node, a FIFO or a socket, not a regular "
                      "file; it is never replaced: give the name of a file")};
    if ((st.st_mode & 0222) == 0 || ::access(resolved.c_str(), W_OK) != 0)
        return {error(shown, fmt::format("the output exists and is read-only (mode {}); it is "
                                         "not replaced: make it writable or remove it first",
                                         modeText(st.st_mode)))};
    if (::geteuid() != 0 && st.st_uid != ::geteuid())
        return {error(shown,
                      "the output belongs to another user; replacing it would change "
                      "its owner: remove it first or write another name")};
    return {};
}

// Syncs a folder, so that a rename in it survives a crash.
void syncFolder(const fs::path& dir) {
    const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0) return;
    ::fsync(fd);
    ::close(fd);
}

}  // namespace

std::vector<lsys::Diagnostic> checkOutputTarget(const fs::path& target) {
    fs::path resolved;
    std::string problem;
    if (!resolveLinks(target, resolved, problem)) return {error(target, problem)};
    return checkResolved(target, resolved);
}

lsys::Result<OutputFile> OutputFile::create(const fs::path& target) {
    lsys::Result<OutputFile> r;
    fs::path resolved;
    std::string problem;
    if (!resolveLinks(target, resolved, problem)) {
        r.diagnostics.push_back(error(target, problem));
        return r;
    }
    r.diagnostics = checkResolved(target, resolved);
    if (!r.diagnostics.empty()) return r;

    OutputFile f;
    f.display_ = target;
    f.target_ = resolved;
    f.temporary_ = folderOf(resolved) / fmt::format(".{}.tmp-{}-{}", resolved.filename().string(),
                                                    ::getpid(), gCounter++);
    std::lock_guard<std::mutex> hold(gLock);
    const int fd = ::open(f.temporary_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0) {
        r.diagnostics.push_back(
            error(target, fmt::format("cannot create a file in '{}': {}",
                                      folderOf(resolved).string(), std::strerror(errno))));
        f.temporary_.clear();
        return r;
    }
    gTemporaries.insert(f.temporary_.string());
    // A replaced file keeps its permission bits, and its owner where we may set it.
    if (struct stat st{}; ::stat(resolved.c_str(), &st) == 0 && S_ISREG(st.st_mode)) {
        ::fchmod(fd, st.st_mode & 07777);
        if (::geteuid() == 0 && ::fchown(fd, st.st_uid, st.st_gid) != 0) {
            // Keeping the owner is best effort (a file system may not allow it).
        }
    }
    f.file_ = ::fdopen(fd, "wb");
    if (!f.file_) {
        ::close(fd);
        r.diagnostics.push_back(error(target, "cannot open the file for writing"));
        return r;  // f's destructor removes the temporary
    }
    r.value = std::move(f);
    return r;
}

OutputFile::OutputFile(OutputFile&& o) noexcept
    : file_(o.file_),
      display_(std::move(o.display_)),
      target_(std::move(o.target_)),
      temporary_(std::move(o.temporary_)),
      failed_(o.failed_) {
    o.file_ = nullptr;
    o.temporary_.clear();
}

OutputFile& OutputFile::operator=(OutputFile&& o) noexcept {
    if (this != &o) {
        discard();
        file_ = o.file_;
        display_ = std::move(o.display_);
        target_ = std::move(o.target_);
        temporary_ = std::move(o.temporary_);
        failed_ = o.failed_;
        o.file_ = nullptr;
        o.temporary_.clear();
    }
    return *this;
}

OutputFile::~OutputFile() { discard(); }

void OutputFile::discard() {
    if (file_) {
        std::fclose(file_);
        file_ = nullptr;
    }
    if (temporary_.empty()) return;
    std::lock_guard<std::mutex> hold(gLock);
    ::unlink(temporary_.c_str());
    gTemporaries.erase(temporary_.string());
    temporary_.clear();
}

bool OutputFile::write(const void* data, size_t size) {
    if (!file_ || failed_) return false;
    if (size && std::fwrite(data, 1, size, file_) != size) failed_ = true;
    return !failed_;
}

std::vector<lsys::Diagnostic> commitOutputFiles(std::span<OutputFile* const> files) {
    // 1. The data, synced, before any name changes.
    for (OutputFile* f : files) {
        bool ok = f->file_ && !f->failed_ && std::fflush(f->file_) == 0 &&
                  ::fsync(::fileno(f->file_)) == 0;
        const int err = errno;
        if (f->file_ && std::fclose(f->file_) != 0) ok = false;
        f->file_ = nullptr;
        if (!ok) {
            const fs::path shown = f->display_;
            for (OutputFile* g : files) g->discard();
            return {error(
                shown, fmt::format("cannot write the file: {}", std::strerror(err ? err : EIO)))};
        }
    }
    // 2. The renames, all or none. An old target is kept under a second name (a hard link)
    //    until every rename has succeeded, so a failure can put it back.
    std::lock_guard<std::mutex> hold(gLock);
    std::vector<fs::path> backups(files.size());
    std::vector<bool> existed(files.size(), false);
    if (files.size() > 1) {
        for (size_t i = 0; i < files.size(); ++i) {
            const fs::path& t = files[i]->target_;
            struct stat st {};
            if (::lstat(t.c_str(), &st) != 0) continue;
            existed[i] = true;
            if (!S_ISREG(st.st_mode)) continue;
            fs::path b = folderOf(t) / fmt::format(".{}.old-{}-{}", t.filename().string(),
                                                   ::getpid(), gCounter++);
            if (::link(t.c_str(), b.c_str()) == 0) {
                backups[i] = b;
                gTemporaries.insert(b.string());
            }
        }
    }
    auto forget = [&](const fs::path& p) {
        if (p.empty()) return;
        ::unlink(p.c_str());
        gTemporaries.erase(p.string());
    };
    for (size_t i = 0; i < files.size(); ++i) {
        OutputFile& f = *files[i];
        if (::rename(f.temporary_.c_str(), f.target_.c_str()) == 0) {
            gTemporaries.erase(f.temporary_.string());
            f.temporary_.clear();
            continue;
        }
        const int err = errno;
        for (size_t j = i; j-- > 0;) {
            const fs::path& t = files[j]->target_;
            if (!backups[j].empty() && ::rename(backups[j].c_str(), t.c_str()) == 0) {
                gTemporaries.erase(backups[j].string());
                backups[j].clear();
            } else if (!existed[j]) {
                ::unlink(t.c_str());
            }
        }
        for (OutputFile* g : files) {
            forget(g->temporary_);
            g->temporary_.clear();
        }
        for (const fs::path& b : backups) forget(b);
        return {error(f.display_, fmt::format("cannot rename the finished file into place: {}",
                                              std::strerror(err)))};
    }
    for (const fs::path& b : backups) forget(b);
    std::set<std::string> folders;
    for (OutputFile* f : files) folders.insert(folderOf(f->target_).string());
    for (const std::string& dir : folders) syncFolder(dir);
    return {};
}

std::vector<lsys::Diagnostic> writeFileAtomically(const fs::path& target, std::string_view bytes) {
    lsys::Result<OutputFile> f = OutputFile::create(target);
    if (!f.ok()) return f.diagnostics;
    f.value->write(bytes);
    OutputFile* one[] = {&*f.value};
    return commitOutputFiles(one);
}

void abandonOutputFilesForExit() {
    // Never unlocked: the process ends right after, and no file may be created or renamed
    // between the removal and the end.
    gLock.lock();
    for (const std::string& p : gTemporaries) ::unlink(p.c_str());
    gTemporaries.clear();
}

}  // namespace sylva::turtle
